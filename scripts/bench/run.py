#!/usr/bin/env python3
"""Driver of scripts/bench.sh: runs every benchmark on fixed, seeded scenes and writes the table.
Each row: what was measured, the figure, the target, and the reference measured in the same run.
"""
import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# The binaries of the cargo profile scripts/bench.sh built (MVDATA_BENCH_PROFILE: release, or
# the tests' dev profile for the smoke run, so the tests build nothing twice).
_PROFILE = os.environ.get("MVDATA_BENCH_PROFILE", "release")
REL = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / ("debug" if _PROFILE == "dev" else _PROFILE)
PY = ROOT / ".venv" / "bin" / "python"
TORCH_PY = ROOT / ".venv-torch" / "bin" / "python"


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def run(cmd, **kw):
    log("$", " ".join(str(c) for c in cmd))
    return subprocess.run([str(c) for c in cmd], check=True, text=True, capture_output=True, **kw)


def timed(cmd, faults=None):
    """(wall seconds, max RSS in MiB of the command and its children, stdout); the minor page
    faults of the command and its children are appended to `faults` if given."""
    started = time.perf_counter()
    p = run(["/usr/bin/time", "-f", "MAXRSS_KB %M MINFLT %R"] + [str(c) for c in cmd])
    wall = time.perf_counter() - started
    rss = int(re.search(r"MAXRSS_KB (\d+)", p.stderr).group(1)) / 1024
    if faults is not None:
        faults.append(int(re.search(r"MINFLT (\d+)", p.stderr).group(1)))
    return wall, rss, p.stdout


def vehicles_file(path, ids):
    out = run([REL / "mvcollect", "vehicles", "--json"]).stdout
    profiles = [v["profile"] for v in json.loads(out)["vehicles"] if v["id"] in ids]
    # Back to TOML through mvcollect's own format: write JSON profiles as TOML tables.
    lines = []
    for p in profiles:
        lines.append("[[vehicle]]")
        for k, v in p.items():
            lines.append(f"{k} = {toml_value(v)}")
        lines.append("")
    path.write_text("\n".join(lines))
    return path


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def collect(work, name, vehicles, jobs, routes, length, traffic, extra=()):
    """One collection with `jobs` single-threaded workers (one core each)."""
    out = work / name
    report = work / f"{name}.json"
    faults = []
    wall, rss, _ = timed([REL / "mvcollect", "--vehicle-set", vehicles, "--out", out, "--jobs", jobs, "--threads-per-worker", 1,
                          "--routes", routes, "--route-length-m", length, "--traffic", traffic, "--seed", 0, "--quiet",
                          "--report", report, *extra], faults)
    r = json.loads(report.read_text())
    r["max_rss_mib"] = rss
    r["minor_faults"] = faults[0]
    r["out"] = out
    return r


def bare_step_ms():
    """The bare SUMO step with 150 vehicles (best of 3), measured now."""
    out = run([REL / "examples" / "bench_step", "--bare"]).stdout
    return float(re.search(r"bare SUMO step ([\d.]+) ms", out).group(1))


def collect_alternated(work, specs, routes, length, traffic, rounds):
    """Collections (name, vehicles, jobs, extra, bares), each run `rounds` times, the rounds
    alternating them so that a ratio between them does not straddle a swing of the machine's
    speed (two-fold within a minute); each one's run of least wall time. With `bares` (a list),
    the bare SUMO step is measured before each of that collection's runs and appended to it, so
    that its best frame and the step's best come from the same minutes. A collection's runs
    must record the same bytes (the same plan and seed)."""
    runs = [[] for _ in specs]
    for k in range(rounds):
        for (name, vehicles, jobs, extra, bares), done in zip(specs, runs):
            if bares is not None:
                bares.append(bare_step_ms())
            done.append(collect(work, f"{name}.{k}", vehicles, jobs, routes, length, traffic, extra))
    for (name, *_), done in zip(specs, runs):
        if len({r["bytes"] for r in done}) != 1:
            sys.exit(f"bench: {rounds} runs of the collection {name} wrote different bytes: {[r['bytes'] for r in done]}")
    return [min(done, key=lambda r: r["wall_s"]) for done in runs]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--work", type=Path, help="keep the work files here (default: a temporary directory, removed)")
    args = ap.parse_args()
    if not args.smoke and _PROFILE != "release":
        sys.exit("bench: figures are measured on release builds only (unset MVDATA_BENCH_PROFILE)")
    work = args.work or Path(tempfile.mkdtemp(prefix="mvdata-bench-"))
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    try:
        bench(work, args.smoke)
    finally:
        if args.work is None:
            shutil.rmtree(work, ignore_errors=True)


def sensor_rows(outputs):
    """The sensors' rows from several bench_sensors runs: each figure the best of them."""
    def figures(out):
        lidar = re.search(r"\| LiDAR \((\d+) rays, (\d+) points\) \| ([\d.]+) Mrays/s", out)
        cam = re.search(r"\| camera 1024x256 RGB\+depth\+semantic, front and augmented views \| ([\d.]+) ms/frame", out)
        bev = re.search(r"\| BEV from (\d+) points \| ([\d.]+) ms", out)
        world = re.search(r"\| static world \(ground map, buildings, props\), once an episode \| ([\d.]+) ms", out)
        return {"points": bev.group(1), "lidar": float(lidar.group(3)), "camera": float(cam.group(1)),
                "bev": float(bev.group(2)), "world": float(world.group(1))}
    runs = [figures(out) for out in outputs]
    lidar = max(r["lidar"] for r in runs)
    camera = min(r["camera"] for r in runs)
    bev = min(r["bev"] for r in runs)
    spread = ", ".join(f"{r['camera']:.2f}" for r in runs)
    return [
        ("LiDAR rays per second per core (150 vehicles, 60 pedestrians, parked cars, buildings and props in their shapes)",
         f"{lidar:.1f} Mrays/s", ">= 20 Mrays/s", "C reference with azimuth binning: 39 Mrays/s (issue 5)",
         "yes" if lidar >= 20 else "**no**"),
        ("camera RGB + depth + semantics 1024 x 256, both views (front and augmented), per core",
         f"{camera:.2f} ms/frame", "<= 4 ms", f"the best of {len(runs)} runs minutes apart: {spread} ms",
         "yes" if camera <= 4 else "**no**"),
        (f"BEV histogram from {runs[0]['points']} points", f"{bev:.3f} ms", "<= 0.5 ms", "-", "yes" if bev <= 0.5 else "**no**"),
        ("static world (ground map, buildings, props), built once an episode before its first frame",
         f"{min(r['world'] for r in runs):.1f} ms", "-",
         "86.5 ms before the ground map's polygons were filled row by row (one run, 2026-12-24)", ""),
    ]


def bench(work, smoke):
    rows = []

    def row(what, figure, target, reference, ok=None):
        rows.append((what, figure, target, reference, "" if ok is None else ("yes" if ok else "**no**")))

    # SUMO.
    if not smoke:
        out = run([REL / "examples" / "bench_step"]).stdout
        b = re.search(r"\| bare SUMO step \(ego not moved; (\d+) vehicles driving on average\) \| ([\d.]+)", out)
        bare, bare_vehicles = float(b.group(2)), int(b.group(1))
        row("SUMO: bare step, the fleet kept at its size as an episode keeps it (150 vehicles, 60 pedestrians)", f"{bare:.3f} ms", "-",
            f"{bare_vehicles} vehicles driving on average; stepped alone, the fleet shrank to 53 over the 2000 steps and the step looked cheaper")
        m = re.search(r"\| episode step, readout within 85 m \((\d+) vehicles read\) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \((\d+) %\)", out)
        row("SUMO: our ego move + readout + upkeep around a step (150 vehicles)", f"+{m.group(5)} % ({m.group(4)} ms)", "<= +30 %",
            f"bare SUMO step {bare:.3f} ms", int(m.group(5)) <= 30)
        row("SUMO: whole episode step vs bare step", f"{m.group(3)}x ({m.group(2)} ms)", "-", f"bare SUMO step {bare:.3f} ms")
        d = re.search(r"\| density within 100(?:\.0)? m of the ego \| ([\d.]+) vehicles \| ([\d.]+) pedestrians \| mean of seeds ([\d-]+)", out)
        row("traffic density the ego sees: mean road users within 100 m (150 vehicles, 60 pedestrians town-wide)",
            f"{d.group(1)} vehicles, {d.group(2)} pedestrians", "-",
            f"the ego moved along its route at 8 m/s, counted every 5th step (the frame rate); the mean of seeds {d.group(3)}")
        # Traffic around the ego (the default radius): the same density at a fraction of the cost.
        a = re.search(r"\| density within 100(?:\.0)? m of the ego, traffic within ([\d.]+) m \| ([\d.]+) vehicles \| ([\d.]+) pedestrians"
                      r" \| mean of seeds [\d-]+; one seed against its own town-wide drive: (vehicles [^,]+), (pedestrians [^|]+) \|", out)
        near = [float(a.group(2)) / float(d.group(1)), float(a.group(3)) / float(d.group(2))]
        row(f"traffic density the ego sees with traffic kept within {a.group(1)} m of it (--traffic-radius-m)",
            f"{a.group(2)} vehicles, {a.group(3)} pedestrians ({100 * (near[0] - 1):+.0f} %, {100 * (near[1] - 1):+.0f} %)",
            "within 10 % of town-wide", f"town-wide: {d.group(1)} vehicles, {d.group(2)} pedestrians (the same seeds); one seed against"
            f" its own town-wide drive: {a.group(4)}, {a.group(5).strip()}", all(abs(n - 1) <= 0.10 for n in near))
        s = re.search(r"\| episode step, traffic within ([\d.]+) m of the ego \((\d+) vehicles read\) \| ([\d.]+) \| ([\d.]+) \|", out)
        row(f"SUMO: whole episode step with traffic within {s.group(1)} m of the ego", f"{s.group(4)}x ({s.group(3)} ms)", "-",
            f"bare SUMO step (150 vehicles town-wide) {bare:.3f} ms")

    # Sensors: bench_sensors three times minutes apart (here, after the collections and at the
    # end), each figure the best of the three: the machine's slow phases last minutes (one run's
    # camera 7.23 ms between runs of 4.55 ms), longer than one bench_sensors run. Their rows go here.
    sensor_runs = []
    if not smoke:
        sensor_runs.append(run([REL / "examples" / "bench_sensors"]).stdout)
    sensors_at = len(rows)

    # The policy protocol (mvcollect evaluate --policy): a round trip with a policy that answers
    # at once, through python/mvdata_policy.py.
    out = run([REL / "examples" / "bench_policy", PY, 200 if smoke else 3000]).stdout
    m = re.search(r"\| policy protocol round trip, observation of (\d+) KiB, (\d+) steps \| ([\d.]+) ms/step", out)
    row(f"policy protocol overhead per step (observation of {m.group(1)} KiB, policy time excluded)", f"{m.group(3)} ms",
        "<= 1 ms", "-", float(m.group(3)) <= 1.0)

    # Closed loop at the policy's cost: the same episodes driven by the expert (in-process, no
    # sensor), by a route follower that reads only the route (no sensor drawn) and by the same
    # follower reading every field (camera and LiDAR drawn), one worker; ms per simulated step,
    # each the best of 3 rounds that alternate the three (the machine's speed swings within a
    # minute: three rounds of the same binaries gave the follower 2.6-4.6 ms a step, the expert
    # 1.3-1.7 ms; the follower's step waits on its process's answer every step).
    closed = {}
    world = ["--traffic-radius-m", 0, "--routes", 1 if smoke else 2, "--route-length-m", 60 if smoke else 200, "--traffic", 20 if smoke else 80,
             "--seed", 5, "--town-cache", work / "towns", "--json"]
    follower = f"{PY} {ROOT / 'python' / 'examples' / 'route_policy.py'}"
    for _ in range(1 if smoke else 3):
        for name, extra in (("expert", []), ("privileged", ["--jobs", 1, "--policy", follower]),
                            ("camera", ["--jobs", 1, "--policy", follower + " --reads-everything"])):
            started = time.perf_counter()
            out = run([REL / "mvcollect", "evaluate", "--vehicle-set", "ids:vehicle.lincoln.mkz_2017,vehicle.toyota.prius",
                       *world, *extra]).stdout
            wall = time.perf_counter() - started
            steps = sum((r.get("summary") or r)["steps"] for r in json.loads(out))
            closed[name] = min(closed.get(name, float("inf")), 1000 * wall / steps)
    row("closed loop: a privileged policy's step (reads the route: no sensor drawn), 1 worker",
        f"{closed['privileged']:.2f} ms ({closed['privileged'] / closed['expert']:.2f}x the expert's)", "<= 1.5x the expert's",
        f"the expert's sensor-free step {closed['expert']:.2f} ms", closed["privileged"] <= 1.5 * closed["expert"])
    row("closed loop: a privileged policy's step against a camera-reading one's", f"{closed['privileged'] / closed['camera']:.2f}",
        "<= 1/3", f"every field read (camera and LiDAR drawn): {closed['camera']:.2f} ms",
        closed["privileged"] <= closed["camera"] / 3)

    # Collection: 1 worker on 2 vehicles, 2 workers on 4 vehicles (same routes), 4x the episodes for memory.
    ids = ["vehicle.lincoln.mkz_2017", "vehicle.toyota.prius", "vehicle.carlamotors.firetruck", "vehicle.audi.tt"]
    two = vehicles_file(work / "two.toml", ids[:2])
    four = vehicles_file(work / "four.toml", ids)
    length, traffic = (60, 20) if smoke else (200, 150)
    # The bare SUMO step measured next to the 1-worker and radius collections, for their ratios.
    bares = None if smoke else []
    # Over the whole town, said explicitly (the default; the radius's collections are below).
    town_wide = ["--traffic-radius-m", 0]
    c1, c2 = collect_alternated(work, [("jobs1", two, 1, town_wide, bares), ("jobs2", four, 2, town_wide, None)], 1, length, traffic,
                                1 if smoke else 3)
    fps1 = c1["frames"] / c1["wall_s"]
    fps2 = c2["frames"] / c2["wall_s"]
    row("collection: recorded 4 Hz frames per second, 1 worker on 1 core (full rig, 150 vehicles)", f"{fps1:.1f} frames/s",
        ">= 60 frames/s per core", "CARLA + TransFuser++: about 0.5 saved frames/s per GPU (issue 6)", fps1 >= 60)
    row("collection: 2 workers on 2 cores", f"{fps2:.1f} frames/s ({fps2 / fps1:.2f}x)", ">= 1.8x of 1 worker",
        f"1 worker: {fps1:.1f} frames/s", fps2 / fps1 >= 1.8)
    per_core_row = len(rows)  # filled in by the longer run below
    t = c1["timings"]
    frames = c1["frames"]
    split = {
        "SUMO step and readout": t["sumo_s"], "dynamics and expert": t["drive_s"], "LiDAR + BEV": t["record"]["lidar_s"],
        "camera": t["record"]["camera_s"], "encoding (JPEG, protobuf)": t["record"]["encoding_s"], "MCAP writing (zstd)": t["record"]["mcap_s"],
    }
    accounted = sum(split.values())
    for name, s in split.items():
        row(f"collection per recorded frame: {name}", f"{1000 * s / frames:.2f} ms", "-", f"{100 * s / max(accounted, 1e-9):.0f} % of the frame")
    row("collection per recorded frame: total (1 worker)", f"{1000 * c1['wall_s'] / frames:.2f} ms", "<= 16.7 ms",
        f"{1000 * (t['total_s'] - accounted) / frames:.2f} ms outside the stages")
    frame_ms = 1000 * c1["wall_s"] / frames
    # SUMO's own step inside the collection, over every step of its episodes.
    in_step_ms = 1000 * t["sumo_step_s"] / c1["steps"]
    row("collection per recorded frame: minor page faults (1 worker, the whole run's)", f"{c1['minor_faults'] / frames:.0f}", "-",
        "before workers kept large blocks in glibc's heap (collector/src/worker_env.rs): 817 a frame (one run, 2026-12-24)")
    if not smoke:
        # The frame's cost in units of the bare SUMO step (150 vehicles) measured between the
        # collection's runs: the measure that travels between machines whose absolute speeds
        # differ six-fold.
        bare1 = min(bares)
        row("collection: SUMO's own step inside the collection (1 worker)", f"{in_step_ms:.3f} ms ({in_step_ms / bare1:.2f}x the bare step)", "-",
            "the step after a recorded frame finds the caches filled by the sensors (docs/traffic.md, Cost)")
        row("collection per recorded frame in bare SUMO steps (1 worker)", f"{frame_ms / bare1:.1f} steps", "<= 10",
            f"frame {frame_ms:.2f} ms, bare SUMO step {bare1:.3f} ms (best of 3 x 3 runs between the collection's runs); "
            "the simulation itself needs 5 steps a frame (20 Hz state, 4 Hz sensors)",
            frame_ms / bare1 <= 10)
    # The same collection with the traffic kept around the ego (--traffic-radius-m 150), and
    # that with --no-camera: what the frame costs but for the camera (its drawing, encoding and
    # compression). The two alternated, each with the bare step measured before its runs.
    bares_a = None if smoke else []
    bares_n = None if smoke else []
    ca, cn = collect_alternated(work, [("around", two, 1, ["--traffic-radius-m", 150], bares_a),
                                       ("around-nocam", two, 1, ["--traffic-radius-m", 150, "--no-camera"], bares_n)],
                                1, length, traffic, 1 if smoke else 3)
    around_ms = 1000 * ca["wall_s"] / ca["frames"]
    row("collection per recorded frame with --traffic-radius-m 150 (1 worker)", f"{around_ms:.2f} ms ({frame_ms / around_ms:.2f}x faster)",
        "-", f"SUMO step and readout {1000 * ca['timings']['sumo_s'] / ca['frames']:.2f} ms of it (town-wide: {1000 * t['sumo_s'] / frames:.2f} ms)")
    if not smoke:
        bare_a = min(bares_a)
        row("collection per recorded frame in bare SUMO steps, --traffic-radius-m 150 (1 worker)", f"{around_ms / bare_a:.1f} steps", "<= 10",
            f"frame {around_ms:.2f} ms, bare SUMO step (150 vehicles town-wide) {bare_a:.3f} ms, measured between the runs", around_ms / bare_a <= 10)
    nocam_ms = 1000 * cn["wall_s"] / cn["frames"]
    rec = cn["timings"]["record"]
    row("collection per recorded frame with --traffic-radius-m 150 --no-camera (1 worker): the frame but for the camera",
        f"{nocam_ms:.2f} ms", "-", f"SUMO step and readout {1000 * cn['timings']['sumo_s'] / cn['frames']:.2f} ms, LiDAR + BEV "
        f"{1000 * rec['lidar_s'] / cn['frames']:.2f} ms, MCAP writing {1000 * rec['mcap_s'] / cn['frames']:.2f} ms; "
        f"{cn['bytes'] / 2**20 / cn['frames']:.3f} MB a frame")
    if not smoke:
        bare_n = min(bares_n)
        row("the same in bare SUMO steps, and the camera's share of the radius's frame (drawn, encoded, compressed)",
            f"{nocam_ms / bare_n:.1f} steps; the camera {around_ms / bare_a - nocam_ms / bare_n:.1f} steps", "-",
            f"bare SUMO step {bare_n:.3f} ms, measured between the runs; the radius's frame {around_ms / bare_a:.1f} steps")
    mcap_mb_s = c1["bytes"] / 2**20 / max(t["record"]["mcap_s"], 1e-9)
    row("MCAP writing per core (zstd level 4 chunks, the point clouds eight to a chunk)", f"{mcap_mb_s:.0f} MB/s", "-",
        f"{c1['bytes'] / 2**20 / frames:.2f} MB per frame written")
    row("bytes written per recorded frame (full rig; MB of 2^20 bytes, as every MB here)", f"{c1['bytes'] / 2**20 / frames:.3f} MB",
        "<= 0.25 MB", f"{c1['bytes'] / 2**20:.1f} MB for {frames} frames", c1["bytes"] / 2**20 / frames <= 0.25)

    # mvprep against zstd -d and the Python pipeline on the same episodes.
    episodes = sorted((c2["out"] / "episodes").glob("*.mcap"))
    in_bytes = sum(p.stat().st_size for p in episodes)
    raw = work / "payloads.bin"
    run([REL / "examples" / "mcap_payloads", raw] + episodes)
    run(["zstd", "-q", "-1", "-T1", "-f", raw, "-o", work / "payloads.zst"])
    zst_bytes = (work / "payloads.zst").stat().st_size
    # Runs of a second or two on a shared machine: each figure is the best of 3 rounds, the four
    # commands interleaved in every round.
    walls = {"prep1": [], "prep2": [], "zstd": [], "py": [], "share": []}
    # NumPy's OpenBLAS would otherwise start a thread per core: the Python pipeline gets one.
    one_thread = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    for _ in range(1 if smoke else 3):
        for d in ("ds", "ds2"):
            shutil.rmtree(work / d, ignore_errors=True)
        w, prep_rss, _ = timed([REL / "mvprep", "shards", c2["out"], "-o", work / "ds", "--jobs", 1, "--val-fraction", 0,
                                "--include-infractions"])
        walls["prep1"].append(w)
        w, _, _ = timed([REL / "mvprep", "shards", c2["out"], "-o", work / "ds2", "--jobs", 2, "--val-fraction", 0,
                         "--include-infractions"])
        walls["prep2"].append(w)
        started = time.perf_counter()
        run(["zstd", "-q", "-d", "-T1", "-f", work / "payloads.zst", "-o", os.devnull])
        walls["zstd"].append(time.perf_counter() - started)
        py = run([PY, ROOT / "scripts" / "bench" / "python_pipeline.py", work / "py.shard"] + episodes, env=one_thread).stdout.split()
        walls["py"].append(float(py[2]))
        share = run([PY, ROOT / "scripts" / "bench" / "zstd_share.py", work / "ds"] + episodes, env=one_thread).stdout
        walls["share"].append(float(share))
    wall, wall2 = min(walls["prep1"]), min(walls["prep2"])
    index = json.loads((work / "ds" / "index.json").read_text())
    samples = sum(s["samples"] for s in index["splits"].values())
    prep_mb_s = in_bytes / 2**20 / wall
    zstd_mb_s = zst_bytes / 2**20 / min(walls["zstd"])
    py_mb_s = int(py[0]) / 2**20 / min(walls["py"])
    py_samples_s = int(py[1]) / min(walls["py"])
    row("mvprep shards, 1 thread: input MB/s", f"{prep_mb_s:.0f} MB/s ({samples / wall:.0f} samples/s)", ">= 0.5x zstd -d",
        f"zstd -d -T1 of the same payloads at level 1: {zstd_mb_s:.0f} MB/s ({prep_mb_s / zstd_mb_s:.2f}x)", prep_mb_s >= 0.5 * zstd_mb_s)
    row("mvprep shards vs the Python pipeline (mcap + protobuf + numpy + msgpack + zstandard), 1 thread each",
        f"{prep_mb_s / py_mb_s:.1f}x", ">= 10x", f"Python: {py_mb_s:.1f} MB/s ({py_samples_s:.0f} samples/s)",
        prep_mb_s / py_mb_s >= 10)
    share = min(walls["share"])
    row("the zstd work of both pipelines alone (decompress the chunks read, compress the samples), 1 thread", f"{share:.2f} s",
        "-", f"Python pipeline {min(walls['py']):.2f} s, mvprep {wall:.2f} s: no pipeline calling zstd for this work beats "
        f"Python by more than {min(walls['py']) / share:.1f}x on one thread")
    row("mvprep shards, 2 threads: input MB/s", f"{in_bytes / 2**20 / wall2:.0f} MB/s ({samples / wall2:.0f} samples/s)", "-",
        f"{wall / wall2:.2f}x of 1 thread; {in_bytes / 2**20 / wall2 / py_mb_s:.1f}x the Python pipeline")

    # The Python reader (the mvdata package) on the samples just written: at random, raw and with
    # the camera decoded, against the same JPEGs decoded alone; a DataLoader with 1 and 2 workers.
    reading = json.loads(run([PY, ROOT / "scripts" / "bench" / "python_reader.py", work / "ds", "--samples", 100 if smoke else 600],
                             env=one_thread).stdout)
    row("Python reader (mvdata.shards), 1 thread: samples read at random", f"{reading['raw_samples_s']:.0f} samples/s", "-",
        f"{reading['samples']} samples, camera JPEG {reading['jpeg_kib']:.0f} KiB on average")
    for name in ("simplejpeg", "pillow"):
        if name in reading:
            r = reading[name]
            fastest = name == reading["fastest"]
            row(f"Python reader with the camera decoded ({name}{', the fastest installed' if fastest else ''}), 1 thread",
                f"{r['decoded_samples_s']:.0f} samples/s ({r['ratio']:.2f}x decode alone)", ">= 0.8x decode alone" if fastest else "-",
                f"the same JPEGs decoded alone: {r['decode_alone_jpeg_s']:.0f} /s", r["ratio"] >= 0.8 if fastest else None)
    loading = json.loads(run([TORCH_PY, ROOT / "scripts" / "bench" / "python_reader.py", work / "ds", "--loader",
                              "--samples", 100 if smoke else 600], env=one_thread).stdout)
    row("PyTorch DataLoader over mvdata.torch.MVDataset (camera decoded, batches of 32), 2 workers",
        f"{loading['workers_2_samples_s']:.0f} samples/s ({loading['scaling']:.2f}x)", ">= 1.8x of 1 worker",
        f"1 worker: {loading['workers_1_samples_s']:.0f} samples/s", loading["scaling"] >= 1.8)

    # The other outputs of the same episodes: the TransFuser++ layout and a Rerun recording.
    frames_in = sum(json.loads(line)["frames"] for line in (c2["out"] / "manifest.jsonl").read_text().splitlines())
    wall_tf, tf_rss, _ = timed([REL / "mvprep", "export", c2["out"], "-o", work / "tfpp", "--jobs", 1, "--include-infractions"])
    row("mvprep export --format transfuser, 1 thread", f"{frames_in / wall_tf:.0f} frames/s ({in_bytes / 2**20 / wall_tf:.0f} MB/s)", "-",
        f"mvprep shards on the same episodes: {samples / wall:.0f} samples/s; max RSS {tf_rss:.0f} MiB")
    wall_rr, rr_rss, _ = timed([REL / "mvprep", "rerun", episodes[0], "-o", work / "episode.rrd"])
    ep_frames = next(e["frames"] for e in map(json.loads, (c2["out"] / "manifest.jsonl").read_text().splitlines())
                     if Path(e["path"]).name == episodes[0].name)
    row("mvprep rerun: an episode to .rrd", f"{ep_frames / wall_rr:.0f} frames/s ({wall_rr:.2f} s for {ep_frames} frames)", "-",
        f"{(work / 'episode.rrd').stat().st_size / 2**20:.0f} MiB .rrd from a {episodes[0].stat().st_size / 2**20:.0f} MiB episode; "
        f"max RSS {rr_rss:.0f} MiB")

    if not smoke:
        sensor_runs.append(run([REL / "examples" / "bench_sensors"]).stdout)

    # Memory: a dataset 4x larger.
    c4 = collect(work, "jobs2x4", four, 2, 1 if smoke else 4, length, traffic, town_wide)
    fps4 = c4["frames"] / c4["wall_s"]
    row(f"collection: frames per second per core, every core busy (2 workers, {c4['episodes']} episodes)", f"{fps4 / 2:.1f} frames/s",
        ">= 60 frames/s per core", f"1M frames in {1e6 / fps4 / 3600:.2f} h on this machine", fps4 / 2 >= 60)
    rows.insert(per_core_row, rows.pop())
    _, prep_rss4, _ = timed([REL / "mvprep", "shards", c4["out"], "-o", work / "ds4", "--jobs", 1, "--val-fraction", 0, "--include-infractions"])
    ep1, ep4 = len(episodes), len(list((c4["out"] / "episodes").glob("*.mcap")))
    row("peak memory (max RSS): collection with 2 workers", f"{c2['max_rss_mib']:.0f} MiB", "flat", f"{ep4} episodes: {c4['max_rss_mib']:.0f} MiB")
    row("peak memory (max RSS): mvprep, 1 thread", f"{prep_rss:.0f} MiB ({ep1} episodes)", "flat", f"{ep4} episodes: {prep_rss4:.0f} MiB",
        prep_rss4 <= 1.25 * prep_rss + 50)

    if not smoke:
        sensor_runs.append(run([REL / "examples" / "bench_sensors"]).stdout)
        rows[sensors_at:sensors_at] = sensor_rows(sensor_runs)

    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")), platform.processor())
    header = [
        "# Performance",
        "",
        "Written by `scripts/bench.sh` (do not edit): every figure measured in one run on this machine,",
        "with its reference measured alongside. The machines are shared: compare ratios within a run.",
        "",
        f"- Machine: {os.cpu_count()} cores, {cpu}; {time.strftime('%Y-%m-%d')}.",
        f"- Collection scene: the default town (4 x 4 grid, with its parked cars and street furniture), {traffic} background",
        "  vehicles, 60 pedestrians over the whole town (--traffic-radius-m 0, where a row does not say otherwise), scenario",
        f"  events at 2 a minute (the defaults), {length} m routes, seed 0, full rig",
        "  (camera RGB + depth + semantics at 1024 x 256 and the augmented camera, 64-channel LiDAR, BEV), 4 Hz sensors,",
        "  20 Hz state. The 1-worker, 2-worker, radius and radius-without-camera collections are each the best of 3 runs,",
        "  1 and 2 workers alternated round by round, and the radius with and without the camera: the machine's speed",
        "  swings two-fold within a minute. A frame's ratio to the bare SUMO step divides by the bare step measured before",
        "  that collection's runs (its best of 9: 3 x 3), so that both come from the same minutes.",
        "",
        "| measured | figure | target | reference (same run) | meets target |",
        "| --- | --- | --- | --- | --- |",
    ]
    table = "\n".join(header + [f"| {a} | {b} | {c} | {d} | {e} |" for a, b, c, d, e in rows]) + "\n"
    print(table)
    dest = work / "performance.md" if smoke else ROOT / "docs" / "performance.md"
    dest.write_text(table)
    log(f"wrote {dest}")


if __name__ == "__main__":
    main()
