"""Closed-loop driving scores through `mvcollect evaluate` (docs/evaluation.md): a model drives
through its policy script (baselines/planner_policy.py for the privileged planners,
python/examples/torch_policy.py for the LiDAR models) and mvdata's fixed controller; the
expert drives on its own for reference."""
import json
import math
import shlex
import subprocess
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def policy_command(model: Path, device="cpu", python=sys.executable) -> str:
    """The policy process of one evaluation worker: one torch thread (a worker per core)."""
    script = ROOT / "python" / "examples" / "torch_policy.py"
    args = (python, script, "--model", model, "--threads", 1, "--device", device)
    return " ".join(shlex.quote(str(a)) for a in args)


def planner_command(model: Path, oracle: Path, path="route", python=sys.executable) -> str:
    """The policy process of a privileged planner: one torch thread (a worker per core);
    `path` is planner_policy.py's `--path` (the model's speed along the route, or its own
    waypoints)."""
    script = ROOT / "baselines" / "planner_policy.py"
    args = (python, script, "--model", model, "--oracle", oracle, "--threads", 1, "--path", path)
    return " ".join(shlex.quote(str(a)) for a in args)


def evaluate(mvcollect, vehicle_set, world, jobs, policy=None, shards=None, policy_hz=None, log=None,
             what=None) -> list:
    """One `mvcollect evaluate` run: its per-episode results (the `--json` list). Exit code 3 (an
    episode failed) is a result, not an error: failures are counted."""
    cmd = [str(mvcollect), "evaluate", "--vehicle-set", str(vehicle_set), "--json", *[str(w) for w in world]]
    if policy is not None:
        # (The expert's evaluation runs in-process, without workers.)
        cmd += ["--policy", policy, "--shards", str(shards), "--jobs", str(jobs)]
        if policy_hz:
            cmd += ["--policy-hz", str(policy_hz)]
    if log:
        log(f"closed loop: {what or 'expert'} on {vehicle_set}")
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode not in (0, 3):
        raise RuntimeError(f"{shlex.join(cmd)} exited with {done.returncode}:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout)


def scores_of(result: dict):
    """(vehicle, summary scores or None) of an episode result: a policy's (`summary` inside) or
    the expert's (the summary itself)."""
    if "summary" in result or "error" in result:
        summary = result.get("summary")
        return result["vehicle"], (summary or {}).get("scores"), result.get("error")
    return result["vehicle"], result["scores"], None


def end_of(result: dict):
    """(how the episode ended, its infraction kinds) of an episode result; a failed episode ends
    as `failed`. Ends are mvcollect's: completed, route_timeout, blocked, off_route, ..."""
    summary = result.get("summary") if ("summary" in result or "error" in result) else result
    if not summary:
        return "failed", []
    return summary.get("end") or "stopped", [i["kind"] for i in summary.get("infractions", [])]


def summarise(results: list) -> dict:
    """Mean DS, RC and IS (the infraction penalty) per vehicle and over every episode of the group
    with a 95 % interval of the mean DS (normal, over episodes); a failed episode (the policy or
    the simulation broke) counts as DS 0, RC 0, IS 0. With how the episodes ended (`ends`), the
    infractions by kind, red-light runs and rear-end collisions, over the group and per vehicle,
    and every episode's DS (`ds_episodes`)."""
    per_vehicle = defaultdict(list)
    failures = []
    ends, infractions = Counter(), Counter()
    kinds_of = defaultdict(Counter)
    for r in results:
        vehicle, scores, error = scores_of(r)
        if scores is None:
            failures.append({"vehicle": vehicle, "error": error})
            scores = {"driving_score": 0.0, "route_completion": 0.0, "infraction_penalty": 0.0}
        per_vehicle[vehicle].append(scores)
        end, kinds = end_of(r)
        ends[end] += 1
        infractions.update(kinds)
        kinds_of[vehicle].update(kinds)
        summary = r.get("summary") if ("summary" in r or "error" in r) else r
        rear = sum(1 for i in (summary or {}).get("infractions", []) if i.get("rear_end"))
        kinds_of[vehicle]["rear_end"] += rear
        infractions["rear_end"] += rear

    def mean(rows, key):
        return sum(r[key] for r in rows) / len(rows)

    def figures(rows):
        ds = [r["driving_score"] for r in rows]
        m = sum(ds) / len(ds)
        sd = math.sqrt(sum((x - m) ** 2 for x in ds) / (len(ds) - 1)) if len(ds) > 1 else 0.0
        half = 1.96 * sd / math.sqrt(len(ds))
        return {
            "episodes": len(rows),
            "ds": m,
            "ds_ci95": [m - half, m + half],
            "rc": mean(rows, "route_completion"),
            "is": mean(rows, "infraction_penalty"),
            "completed_share": sum(r["route_completion"] >= 99.999 for r in rows) / len(rows),
        }

    every = [s for rows in per_vehicle.values() for s in rows]
    out = figures(every) if every else {"episodes": 0, "ds": 0.0, "ds_ci95": [0.0, 0.0], "rc": 0.0, "is": 0.0,
                                        "completed_share": 0.0}
    out["failed"] = len(failures)
    out["failures"] = failures
    out["ends"] = dict(sorted(ends.items()))
    out["infractions"] = {k: v for k, v in sorted(infractions.items()) if v}
    out["ds_episodes"] = [s["driving_score"] for s in every]
    out["vehicles"] = {v: {**figures(rows), "infractions": {k: n for k, n in sorted(kinds_of[v].items()) if n}}
                       for v, rows in sorted(per_vehicle.items())}
    return out
