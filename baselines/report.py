"""The study's report: docs/baselines.md (tables, the paper's numbers beside ours) and its
figures, PNG drawn with matplotlib in img/baselines/ beside the report. The text between
`<!-- findings -->` and `<!-- /findings -->` of an existing report is kept: the analysis
written by hand survives a new run."""
import math
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

NAMES = {
    "none": "physics-blind",
    "concat": "concat physics",
    "attention": "MVAdapt (physics encoder + attention)",
    "shuffled": "shuffled physics (control)",
    "oracle": "capability oracle",
    "encoder": "capability encoder (pretrained on profiles)",
    "expert": "expert (rule-based)",
    "lidar-none": "LiDAR model, physics-blind",
    "lidar-concat": "LiDAR model, concat physics",
}
COLORS = {"none": "#888888", "concat": "#4c9be8", "attention": "#e8734c", "shuffled": "#b9a13a",
          "oracle": "#9b59b6", "encoder": "#2bb3a8", "expert": "#3aa35b", "lidar-none": "#555555", "lidar-concat": "#1f5fa8"}
# The paper's CARLA Leaderboard 1.0 figures (../shared/guides/mvadapt-model.md), for reference.
PAPER = [
    ("in-distribution (27 vehicles)", "TF++ on its own vehicle", 80.27, 96.33, 0.83),
    ("in-distribution (27 vehicles)", "TF++ naive transfer", 19.31, 46.85, 0.45),
    ("in-distribution (27 vehicles)", "MVAdapt", 78.21, 96.62, 0.80),
    ("unseen (31 vehicles)", "TF++ naive transfer", 28.77, 54.23, 0.51),
    ("unseen (31 vehicles)", "MVAdapt", 63.02, 96.77, 0.65),
    ("ablation, Town05 Long", "TF++ baseline (no physics)", 25.4, 55.2, 0.46),
    ("ablation, Town05 Long", "concat physics only", 32.1, 68.5, 0.47),
    ("ablation, Town05 Long", "MVAdapt", 82.47, 98.49, 0.84),
]
FINDINGS_START, FINDINGS_END = "<!-- findings -->", "<!-- /findings -->"
TEST_GROUPS = ("unseen", "extremes")


def fmt(x, digits=2):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def phases(errors: dict) -> str:
    """The longitudinal errors of launch, braking and cruise samples, "a / b / c" (m)."""
    return " / ".join(fmt(errors.get(f"{phase}_longitudinal_m")) for phase in ("launch", "braking", "cruise"))


def mean_sd(values):
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not values:
        return None, None
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, sd


def ci95(values):
    """Mean and a normal 95 % interval of the mean."""
    m, sd = mean_sd(values)
    if m is None:
        return None, (None, None)
    half = 1.96 * sd / math.sqrt(len(values)) if len(values) > 1 else 0.0
    return m, (m - half, m + half)


def planners_by_variant(results):
    out = {}
    for name, m in results["models"].items():
        if m["family"] == "planner":
            out.setdefault(m["variant"], []).append(name)
    return out


def pooled_ds(results, names, groups):
    """Every episode's DS of those of the models `names` driven closed loop, on `groups`, pooled."""
    c = results["closed_loop"]
    return [ds for n in names if n in c for g in groups for ds in c[n][g]["ds_episodes"]]


def answer(results: dict) -> dict:
    """The study's question in numbers, per planner variant: closed-loop DS on the unseen
    vehicles (both test groups, every seed's episodes pooled) with its 95 % interval;
    counterfactual rho (mean over seeds); longitudinal error on launch, braking and cruise
    test samples (mean over seeds)."""
    out = {}
    for variant, names in planners_by_variant(results).items():
        m = [results["models"][n] for n in names]
        ds, ci = ci95(pooled_ds(results, names, TEST_GROUPS))
        driven = [n for n in names if n in results["closed_loop"]]
        train_completed = mean_sd([results["closed_loop"][n]["train"]["completed_share"] for n in driven])[0]
        train_rc = mean_sd([results["closed_loop"][n]["train"]["rc"] for n in driven])[0]
        test = [x["open_loop"]["test"] for x in m]
        out[variant] = {
            "seeds": len(names),
            "seeds_closed_loop": len(driven),
            "train_rc": train_rc,
            "test_ds": ds, "test_ds_ci95": list(ci),
            "train_completed_share": train_completed,
            "rho_launch": mean_sd([x["counterfactual"]["rho_launch"] for x in m])[0],
            "rho_braking": mean_sd([x["counterfactual"]["rho_braking"] for x in m])[0],
            "test_l1_m": mean_sd([t["l1_m"] for t in test])[0],
            "launch_longitudinal_m": mean_sd([t["launch_longitudinal_m"] for t in test])[0],
            "braking_longitudinal_m": mean_sd([t["braking_longitudinal_m"] for t in test])[0],
            "cruise_longitudinal_m": mean_sd([t["cruise_longitudinal_m"] for t in test])[0],
        }
    blind = out.get("none")
    if blind:
        for a in out.values():
            a["beats_blind_closed_loop"] = (a["test_ds_ci95"][0] is not None and blind["test_ds_ci95"][1] is not None
                                            and a["test_ds_ci95"][0] > blind["test_ds_ci95"][1])
    return out


def answer_text(results):
    a = results["answer"]
    lines = []
    for variant in ("concat", "attention", "encoder", "oracle", "shuffled"):
        if variant not in a or "none" not in a:
            continue
        r, b = a[variant], a["none"]
        lines.append(
            f"- **{NAMES[variant]}** against the physics-blind planner on the unseen vehicles: closed-loop DS "
            f"{fmt(r['test_ds'], 1)} (95 % interval {fmt(r['test_ds_ci95'][0], 1)}-{fmt(r['test_ds_ci95'][1], 1)}) "
            f"against {fmt(b['test_ds'], 1)} ({fmt(b['test_ds_ci95'][0], 1)}-{fmt(b['test_ds_ci95'][1], 1)}): "
            f"{'clearly above' if r['beats_blind_closed_loop'] else 'not clearly above'}; counterfactual rho "
            f"launch {fmt(r['rho_launch'])}, braking {fmt(r['rho_braking'])}; longitudinal error launch / braking "
            f"/ cruise {phases(r)} m (blind {phases(b)} m).")
    return "\n".join(lines)


def summary_table(results):
    a = results["answer"]
    lines = ["| planner | seeds (closed loop) | unseen DS (95 % interval) | train RC / routes completed | rho launch | "
             "rho braking | test L1 (m) | launch / braking / cruise longitudinal error (m) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for variant, r in a.items():
        lines.append(f"| {NAMES.get(variant, variant)} | {r['seeds']} ({r['seeds_closed_loop']}) | {fmt(r['test_ds'], 1)} "
                     f"({fmt(r['test_ds_ci95'][0], 1)}-{fmt(r['test_ds_ci95'][1], 1)}) | {fmt(r['train_rc'], 1)} / "
                     f"{fmt(100 * r['train_completed_share'] if r['train_completed_share'] is not None else None, 0)} % | "
                     f"{fmt(r['rho_launch'])} | {fmt(r['rho_braking'])} | {fmt(r['test_l1_m'], 3)} | "
                     f"{phases(r)} |")
    return "\n".join(lines)


def closed_loop_table(results, c=None):
    """One row per model and group of the closed-loop summaries `c` (default: the study's)."""
    c = results["closed_loop"] if c is None else c
    lines = ["| model | group | episodes (failed) | DS (95 % interval) | RC | IS | completed | red lights | "
             "vehicle collisions (rear-end) | other infractions |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, groups in c.items():
        for group, g in groups.items():
            inf = dict(g.get("infractions", {}))
            red = inf.pop("red_light", 0)
            veh = inf.pop("collision_vehicle", 0)
            rear = inf.pop("rear_end", 0)
            other = ", ".join(f"{k} {v}" for k, v in inf.items()) or "-"
            lines.append(f"| {label(results, name)} | {group} | {g['episodes']} ({g['failed']}) | {fmt(g['ds'], 1)} "
                         f"({fmt(g['ds_ci95'][0], 1)}-{fmt(g['ds_ci95'][1], 1)}) | {fmt(g['rc'], 1)} | {fmt(g['is'])} | "
                         f"{fmt(100 * g['completed_share'], 0)} % | {red} | {veh} ({rear}) | {other} |")
    return "\n".join(lines)


def label(results, name):
    m = results["models"].get(name)
    if m is None:
        return NAMES.get(name, name)
    family = "planner" if m["family"] == "planner" else "LiDAR"
    return f"{family} {NAMES.get(m['variant'], m['variant'])}, seed {m['seed']}"


def per_vehicle_table(results):
    """Closed-loop DS per test vehicle: the expert, and each variant's mean over its seeds."""
    c = results["closed_loop"]
    variants = planners_by_variant(results)
    lidar = [n for n, m in results["models"].items() if m["family"] == "lidar"]
    cols = ["expert"] + list(variants) + lidar
    lines = ["| vehicle | group | " + " | ".join(NAMES.get(x, x) for x in cols) + " |",
             "| --- | --- | " + " | ".join("---" for _ in cols) + " |"]
    for group in TEST_GROUPS:
        for vehicle in c["expert"][group]["vehicles"]:
            cells = [fmt(c["expert"][group]["vehicles"][vehicle]["ds"], 1)]
            for _variant, names in variants.items():
                cells.append(fmt(mean_sd([c[n][group]["vehicles"].get(vehicle, {}).get("ds") for n in names
                                          if n in c])[0], 1))
            for n in lidar:
                cells.append(fmt(c[n][group]["vehicles"].get(vehicle, {}).get("ds"), 1))
            lines.append(f"| {vehicle} | {group} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def counterfactual_table(results):
    """Per test vehicle: the expert's launch and braking onset on the canonical road, and each
    variant's prediction (mean over seeds) on the same observations with that vehicle's physics."""
    variants = planners_by_variant(results)
    first = results["models"][next(iter(variants.values()))[0]]["counterfactual"]
    lines = ["| vehicle | expert launch in 2 s (m) | expert braking onset (m) | "
             + " | ".join(f"{NAMES[v]} launch (m) / braking share" for v in variants) + " |",
             "| --- | --- | --- | " + " | ".join("---" for _ in variants) + " |"]
    for vehicle in first["vehicles"]:
        probe = results["vehicles"][vehicle]["probe"]
        cells = []
        for _variant, names in variants.items():
            launch = mean_sd([results["models"][n]["counterfactual"]["vehicles"][vehicle]["launch_2s_m"] for n in names])[0]
            braking = mean_sd([results["models"][n]["counterfactual"]["vehicles"][vehicle]["braking_share"] for n in names])[0]
            cells.append(f"{fmt(launch)} / {fmt(braking)}")
        lines.append(f"| {vehicle} | {fmt(probe['launch_2s_m'])} | {fmt(probe['braking_onset_m'])} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append(f"The sweeps use {first['launch_observations']} launch and {first['approach_observations']} "
                 "approach observations of the test split.")
    return "\n".join(lines)


def open_loop_table(results):
    lines = ["| model | val L1 (m) | unseen L1 (m) | extremes L1 (m) | test FDE (m) | launch / braking / cruise "
             "longitudinal (m) |", "| --- | --- | --- | --- | --- | --- |"]
    for name, m in results["models"].items():
        v, t = m["open_loop"]["val"], m["open_loop"]["test"]
        g = t.get("groups", {})
        lines.append(f"| {label(results, name)} | {fmt(v['l1_m'], 3)} | {fmt(g.get('unseen', {}).get('l1_m'), 3)} | "
                     f"{fmt(g.get('extremes', {}).get('l1_m'), 3)} | {fmt(t['fde_m'], 3)} | "
                     f"{phases(t)} |")
    return "\n".join(lines)


def coverage_text(results):
    cov = results["coverage"]
    outside = {v: dims for v, dims in cov.items() if dims}
    if not outside:
        return (f"Every one of the {len(cov)} test vehicles lies within the training set's range in every "
                "dimension of the extended physics vector (`mvcollect vehicles --within`).")
    return "Test vehicles with dimensions outside the training set's range: " + "; ".join(
        f"{v}: {', '.join(d)}" for v, d in outside.items()) + "."


def paper_table():
    lines = ["| setting | model | DS | RC | IS |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {ds} | {rc} | {is_} |" for a, b, ds, rc, is_ in PAPER]
    return "\n".join(lines)


def bar_chart(path: Path, title: str, categories: list, series: dict, unit: str, intervals: dict = None):
    """A grouped bar chart as PNG (matplotlib): one group per category, one bar per series
    (name -> values, None for none), with optional (low, high) whiskers per bar. Written through
    a temporary file renamed into place."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(min(16.0, max(8.0, 0.9 * len(categories) + 5)), 5.0), dpi=110)
    width = 0.8 / max(len(series), 1)
    for j, (name, values) in enumerate(series.items()):
        xs = [i - 0.4 + (j + 0.5) * width for i in range(len(categories))]
        heights = [float("nan") if v is None else v for v in values]
        errors = None
        ivs = (intervals or {}).get(name)
        if ivs:
            errors = [[0.0 if v is None or not iv or iv[0] is None else v - iv[0] for v, iv in zip(values, ivs)],
                      [0.0 if v is None or not iv or iv[1] is None else iv[1] - v for v, iv in zip(values, ivs)]]
        ax.bar(xs, heights, width * 0.92, yerr=errors, capsize=2, color=COLORS.get(name, "#555555"),
               label=NAMES.get(name, name))
    ax.set_xticks(range(len(categories)))
    ax.set_xticklabels([c.replace("vehicle.", "") for c in categories], rotation=25, ha="right")
    ax.set_ylabel(unit)
    ax.set_title(title)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.grid(axis="y", color="#dddddd")
    ax.set_axisbelow(True)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.tight_layout()
    partial = path.with_name(path.name + ".partial")
    fig.savefig(partial, format="png", metadata={"Software": None})
    plt.close(fig)
    os.replace(partial, path)


def plots(results, out: Path):
    """The report's figures as PNG in `out`; returns their file names."""
    out.mkdir(parents=True, exist_ok=True)
    a = results["answer"]
    variants = list(a)
    by_variant = planners_by_variant(results)
    lidar = [n for n, m in results["models"].items() if m["family"] == "lidar"]
    c = results["closed_loop"]
    vehicles = [(g, v) for g in TEST_GROUPS for v in c["expert"][g]["vehicles"]]
    names = [v for _, v in vehicles]

    def closed(n, g, v):
        return c.get(n, {}).get(g, {}).get("vehicles", {}).get(v, {}).get("ds")

    files = ["baselines-closed-loop.png", "baselines-counterfactual.png", "baselines-closed-loop-per-vehicle.png",
             "baselines-open-loop-per-vehicle.png"]
    bar_chart(out / files[0], "Planners: closed-loop DS on the unseen vehicles (95 % interval)",
              ["unseen vehicles"], {v: [a[v]["test_ds"]] for v in variants}, "DS",
              {v: [a[v]["test_ds_ci95"]] for v in variants})
    bar_chart(out / files[1], "Planners: counterfactual Spearman rho against the expert",
              ["launch distance", "braking"], {v: [a[v]["rho_launch"], a[v]["rho_braking"]] for v in variants}, "rho")
    series = {"expert": [closed("expert", g, v) for g, v in vehicles]}
    for variant, models in by_variant.items():
        series[variant] = [mean_sd([closed(n, g, v) for n in models if n in c])[0] for g, v in vehicles]
    for n in lidar:
        series[n] = [closed(n, g, v) for g, v in vehicles]
    bar_chart(out / files[2], "Closed loop: DS per test vehicle (planners: mean over seeds)", names, series, "DS")
    test_vehicles = results["models"][next(iter(by_variant.values()))[0]]["open_loop"]["test"]["vehicles"]
    ol_names = list(test_vehicles)

    def l1(n, v):
        return results["models"][n]["open_loop"]["test"]["vehicles"].get(v, {}).get("l1_m")

    series = {variant: [mean_sd([l1(n, v) for n in models])[0] for v in ol_names] for variant, models in by_variant.items()}
    for n in lidar:
        series[n] = [l1(n, v) for v in ol_names]
    bar_chart(out / files[3], "Open loop: waypoint L1 per test vehicle (planners: mean over seeds)", ol_names, series, "L1, m")
    return files


def write(results: dict, path: Path):
    path = Path(path)
    findings = "_(Not written yet: what the numbers say, and why.)_"
    if path.is_file():
        found = re.search(re.escape(FINDINGS_START) + r"\n(.*?)\n" + re.escape(FINDINGS_END), path.read_text(), re.S)
        if found:
            findings = found.group(1)
    figures = path.parent / "img" / "baselines"
    images = plots(results, figures)
    rel = os.path.relpath(figures, path.parent)
    s, d = results["settings"], results["dataset"]
    planner = next(m for m in results["models"].values() if m["family"] == "planner")
    t = planner["training"]
    collections = "; ".join(f"{name}: `{c['vehicles']}`, {c['episodes']} episodes ({c['clean']} clean, "
                            f"{c['failed']} failed), {c['frames']} frames" for name, c in d["collections"].items())
    text = f"""# Baselines: does conditioning on physics help on unseen vehicles?

<!-- Written by baselines/study.py (scripts/baselines.sh){' --quick' if results['quick'] else ''}; edit the findings between the markers only. -->

The MVAdapt paper's question, asked so that the answer can show: privileged planners (PlanT's
inputs: road users, route, the next signal; no camera, no LiDAR, so "blind" is blind) trained on
vehicles with sampled physics that span the catalogue, tested on vehicles none of them saw;
measured where the vehicle shows (launch and braking, with cruising as the negative control),
with counterfactual sweeps, and closed loop through `mvcollect evaluate --policy` and the one
fixed controller (docs/evaluation.md). Every number below is from
`{'results.json' if results['quick'] else 'baselines/results.json'}`, written by
{'a `--quick` run' if results['quick'] else 'the full study'} whose stages took
{results['seconds'] / 60:.0f} min on {os.cpu_count()} CPU cores.

```sh
scripts/baselines.sh            # the full study, the numbers below
scripts/baselines.sh --quick    # the same pipeline at toy size in a few minutes (the test suite runs it)
```

## The answer

{answer_text(results)}

{summary_table(results)}

![closed loop]({rel}/{images[0]})
![counterfactual]({rel}/{images[1]})
![closed loop per vehicle]({rel}/{images[2]})
![open loop per vehicle]({rel}/{images[3]})

{FINDINGS_START}
{findings}
{FINDINGS_END}

## Set-up

- **Data** (the generated grid town, {s['traffic']} background vehicles, routes of
  {s['route_length_m']:g} m): {collections}. `mvprep shards --extended-physics` (53 dimensions;
  min-max over the {d['train_vehicles']} training vehicles) with every test vehicle as holdout:
  samples {', '.join(f'{k} {v}' for k, v in d['samples'].items())}.
- **Coverage.** {coverage_text(results)}
- **Planners** (`baselines/planner.py`, {planner['parameters']} parameters for the physics-blind
  one): route tokens and road-user tokens (with where each is along and beside the route) embedded
  by MLPs, road users max-pooled, an MLP over [ego, light, route, road users] and, per variant,
  the physics, another vehicle's physics, or the capability; MVAdapt's variant instead lets a
  physics embedding, one query per step, attend to the tokens. {len(s['seeds'])} seed(s) each:
  {t['steps']} steps of {t['batch_size']} samples (AdamW, learning rate {t['lr']:g}, cosine
  schedule, Gaussian noise of {t['physics_noise']:g} on the normalised physics), torch
  {results['software']['torch']} on {results['software']['threads']} CPU threads.
- **LiDAR family** (`baselines/model.py`, given the light's state and distance too): physics-blind
  and concat, {s['lidar_steps']} steps of {s['lidar_batch']}.
- **Counterfactual sweeps** (`baselines/counterfactual.py`): the test split's launch and approach
  observations with each test vehicle's physics; Spearman's rho of the predicted launch distance
  and braking share against the expert's launch distance and braking onset on the canonical road
  (`mvcollect vehicles --json`, `probe`).
- **Closed loop.** `mvcollect evaluate --policy ... --shards shards/ --policy-hz {s['policy_hz']}`, the
  planners through `baselines/planner_policy.py --path {s['planner_path']}` (`route`: the model's speed,
  its waypoints put on the route at the distances its own path covers, as TransFuser++ decouples
  path and speed; the LiDAR models drive their own waypoints), on
  {s['eval_routes']} route(s) of {s['eval_route_length_m']:g} m per vehicle with seed {s['eval_seed']} (routes
  and traffic not in the training data), on the test vehicles and {s['eval_train_vehicles']} training vehicles
  (in distribution); the expert on the same routes. A failed episode counts as DS 0; intervals are
  normal 95 % intervals of the mean over episodes (every seed's pooled for the summary).

## Counterfactual sweeps

{counterfactual_table(results)}

## Open loop

{open_loop_table(results)}

## Closed loop

{closed_loop_table(results)}

Per test vehicle (DS; planners: the mean over seeds):

{per_vehicle_table(results)}

The same planners driving their own waypoints (`--path model`; seed {s['closed_loop_seeds'][0]} of
{", ".join(NAMES.get(v, v) for v in s['own_path_variants'])}), the diagnosis of the lateral path:

{closed_loop_table(results, results.get("closed_loop_own_path", {}))}

## The paper's figures (CARLA Leaderboard 1.0), for reference

Not comparable number for number: the paper's models are TF++ with camera and LiDAR trained on
about 1M CARLA frames; ours are CPU-sized privileged planners trained on {d['samples'].get('train', 0)}
samples of our generated town.

{paper_table()}
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    # Paths inside the checkout as a reader's clone has them.
    text = text.replace(f"{ROOT}/", "")
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    os.replace(partial, path)
