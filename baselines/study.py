#!/usr/bin/env python3
"""The baselines study (docs/baselines.md): does conditioning on the vehicle's physics help a
driving model on vehicles it has never seen?

1. Data: the expert drives the wide sampled family (`wide:N@S`, physics spanning the catalogue
   in every dimension, built from no catalogue vehicle) for training, and the test vehicles:
   unseen wide vehicles of another seed and the catalogue's extremes (fire truck, Microlino,
   Carla Cola, Prius, Mini 2021), none of them in training. `mvprep shards --extended-physics`
   with the test vehicles as the holdout split.
2. The privileged planners (baselines/planner.py, no camera, no LiDAR): physics-blind, concat,
   MVAdapt's encoder with attention, shuffled physics (control) and a capability oracle, each
   trained with several seeds.
3. The LiDAR family (baselines/model.py, now also given the light's state and distance):
   physics-blind and concat.
4. Measures: open loop per group of vehicles; the longitudinal error on launch, braking and
   cruise samples; counterfactual sweeps (the same observations with each test vehicle's
   physics: Spearman's rho of the predicted launch distance and braking against the expert's);
   closed loop through `mvcollect evaluate --policy` and the fixed controller, per vehicle, with
   95 % intervals of the mean DS.

Every stage keeps its output in --work and is skipped when it is there for the same settings:
an interrupted study resumes, and a second run only writes the report.
"""
import argparse
import hashlib
import json
import os
import shlex
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import capability
import closed_loop
import counterfactual
import report
import torch
from data import load_split
from planner import ORACLE_FEATURES
from planner_data import load_planner_split
from planner_train import PlannerConfig, PlannerTraining, shuffled_physics, train_planner
from planner_train import open_loop as planner_open_loop
from planner_train import save as save_planner
from train import ModelConfig, TrainConfig, train_model
from train import open_loop as lidar_open_loop
from train import save as save_lidar

ROOT = Path(__file__).resolve().parent.parent
EXTREMES = ("vehicle.carlamotors.firetruck", "vehicle.micro.microlino", "vehicle.carlamotors.carlacola",
            "vehicle.toyota.prius", "vehicle.mini.cooper_s_2021")
VARIANTS = ("none", "concat", "attention", "shuffled", "oracle", "encoder")


@dataclass
class Settings:
    """Sizes of one study; `quick()` is the toy size the test suite runs."""

    train_vehicles: str = "wide:64@1"
    # Test sets: unseen vehicles of the family (the first `unseen_count` of `unseen_pool` inside
    # the training set's range), and the catalogue's extremes.
    unseen_pool: str = "wide:40@2"
    unseen_count: int = 8
    extremes: str = "ids:" + ",".join(EXTREMES)
    routes: int = 2
    test_routes: int = 2
    route_length_m: float = 250.0
    traffic: int = 60
    seed: int = 0
    test_seed: int = 100
    val_fraction: float = 0.1
    # From the first frame: every episode starts standing, so its first 2 s are a clean launch
    # (mvprep's default skips 2.5 s, TransFuser++'s sensor warm-up, which we do not have).
    skip_first_s: float = 0.0
    planner_steps: int = 1500
    planner_batch: int = 256
    seeds: tuple = (0, 1, 2)
    # The seeds driven closed loop (every seed's open-loop and counterfactual measures are kept).
    closed_loop_seeds: tuple = (0, 1)
    variants: tuple = VARIANTS
    # The capability encoder (the encoder variant): trained on these profiles' own figures.
    encoder_vehicles: str = "wide:3000@9"
    encoder_steps: int = 3000
    lidar_steps: int = 600
    lidar_batch: int = 64
    lidar_variants: tuple = ("none", "concat")
    # Closed loop: every test vehicle and 3 training vehicles (in distribution).
    eval_routes: int = 2
    eval_route_length_m: float = 200.0
    eval_seed: int = 1000
    eval_train_vehicles: int = 3
    policy_hz: int = 10
    # How a planner's waypoints drive (baselines/planner_policy.py --path): "route" keeps the
    # model's speed and puts its path on the route (TransFuser++ decouples path and speed);
    # "model" drives its own waypoints. The diagnosis drives these variants' first seed with
    # their own waypoints too.
    planner_path: str = "route"
    own_path_variants: tuple = ("none", "oracle")

    @staticmethod
    def quick() -> "Settings":
        return Settings(
            train_vehicles="wide:12@1", unseen_pool="wide:40@2", unseen_count=2,
            extremes="ids:vehicle.carlamotors.firetruck,vehicle.micro.microlino",
            routes=2, test_routes=1, route_length_m=70.0, traffic=10, val_fraction=0.3,
            planner_steps=60, planner_batch=64, seeds=(0,), closed_loop_seeds=(0,), lidar_steps=10, lidar_batch=16, lidar_variants=("none",),
            encoder_vehicles="wide:200@9", encoder_steps=200,
            eval_routes=1, eval_route_length_m=50.0, eval_train_vehicles=1, own_path_variants=("none",),
        )


def log(message):
    print(f"baselines: {message}", file=sys.stderr, flush=True)


def digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:16]


# Seconds each stage took when it was made (kept with it, so a resumed study still reports them).
STAGE_SECONDS = {}


def cached(path: Path, key, make, outputs=()):
    """`make()`'s JSON result, kept in `path` with `key`: made again when the key changes or a
    file it made (`outputs`) is missing. Written atomically."""
    if path.is_file() and all(Path(o).is_file() for o in outputs):
        stored = json.loads(path.read_text())
        if stored.get("key") == digest(key):
            STAGE_SECONDS[path.stem] = stored.get("seconds", 0.0)
            return stored["value"]
    started = time.monotonic()
    value = make()
    STAGE_SECONDS[path.stem] = time.monotonic() - started
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps({"key": digest(key), "value": value, "seconds": STAGE_SECONDS[path.stem]}, indent=1))
    os.replace(partial, path)
    return value


def run(cmd, what):
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if done.returncode not in (0, 3):
        raise RuntimeError(f"{what}: {shlex.join(str(c) for c in cmd)} exited with {done.returncode}:\n"
                           f"{done.stderr[-3000:]}")
    return done.stdout


def world_args(routes, length_m, traffic, seed, cache: Path) -> list:
    return ["--routes", str(routes), "--route-length-m", str(length_m), "--traffic", str(traffic),
            "--seed", str(seed), "--town-cache", str(cache)]


def collect_one(args, name: str, vehicles: str, world: list) -> dict:
    """One collection (`mvcollect --resume`: a complete one is kept), every vehicle on routes
    of its own (`--distinct-routes`: as many places as episodes), without the camera (no model
    of the study reads it)."""
    out = args.work / f"data-{name}"
    cmd = [args.mvcollect, "--vehicle-set", vehicles, "--out", out, "--jobs", args.jobs,
           "--no-camera", "--distinct-routes", "--resume", "--quiet", *world]

    def make():
        log(f"collecting {name}: {vehicles}")
        run(cmd, f"collecting {name}")
        entries = [json.loads(line) for line in (out / "manifest.jsonl").read_text().splitlines() if line.strip()]
        return {"vehicles": vehicles, "episodes": len(entries),
                "clean": sum(e["status"] == "clean" for e in entries),
                "failed": sum(e["status"] == "failed" for e in entries),
                "frames": sum(e["frames"] for e in entries)}

    stage = args.work / "stages" / f"collect-{name}.json"
    if not (out / "manifest.jsonl").is_file():
        stage.unlink(missing_ok=True)
    return cached(stage, [str(c) for c in cmd[1:]], make)


def vehicles_of(args, vehicle_set: str) -> dict:
    """`mvcollect vehicles --json --extended-physics`: per id, the profile's probe (the expert's
    launch and braking on the canonical road) and oracle figures."""
    out = run([args.mvcollect, "vehicles", "--vehicle-set", vehicle_set, "--json", "--extended-physics"],
              f"listing {vehicle_set}")
    return {v["id"]: {"probe": v["probe"], "oracle": v["oracle"], "role": v["role"],
                      "profile": v["profile"]} for v in json.loads(out)["vehicles"]}


def collect(args, s: Settings, test_sets: dict) -> dict:
    """The training collection and one per test set; every episode on a route of its own, the
    test sets' seeds far from the training ones."""
    cache = args.work / "towns"
    data = {"train": collect_one(args, "train", s.train_vehicles,
                                 world_args(s.routes, s.route_length_m, s.traffic, s.seed, cache))}
    for k, (name, vehicles) in enumerate(test_sets.items()):
        seed = s.test_seed + 1000 * k
        data[name] = collect_one(args, name, vehicles,
                                 world_args(s.test_routes, s.route_length_m, s.traffic, seed, cache))
    return data


def unseen_within(args, s: Settings) -> Path:
    """The unseen test vehicles: the first `unseen_count` of `unseen_pool` whose every physics
    dimension lies within the training set's range (`mvcollect vehicles --within`), as a
    vehicle file; the test is of vehicles the model has not seen inside what it was taught."""
    listing = json.loads(run([args.mvcollect, "vehicles", "--vehicle-set", s.unseen_pool, "--within",
                              s.train_vehicles, "--extended-physics", "--json"], "choosing the unseen vehicles"))
    inside = [v["profile"] for v in listing["vehicles"] if not v["outside"]][: s.unseen_count]
    if not inside:
        raise RuntimeError(f"no vehicle of {s.unseen_pool} lies within {s.train_vehicles}")
    path = args.work / "unseen-vehicles.toml"
    write_vehicle_file(args, path, inside)
    return path


def make_shards(args, s: Settings, vehicles: dict, groups: dict) -> dict:
    shards = args.work / "shards"
    sources = [args.work / f"data-{name}" for name in ["train", *groups]]
    manifests = b"".join((d / "manifest.jsonl").read_bytes() for d in sources)
    test_ids = sorted(v for ids in groups.values() for v in ids)

    def make():
        if shards.exists():
            subprocess.run(["rm", "-rf", str(shards)], check=True)
        log("shards (extended physics; the test vehicles as holdout)")
        run([args.mvprep, "shards", *sources, "-o", shards, "--jobs", args.jobs, "--extended-physics",
             "--holdout", ",".join(test_ids), "--val-fraction", s.val_fraction, "--skip-first-s", s.skip_first_s],
            "mvprep shards")
        index = json.loads((shards / "index.json").read_text())
        return {k: v["samples"] for k, v in index["splits"].items()}

    return cached(args.work / "stages" / "shards.json",
                  [hashlib.sha256(manifests).hexdigest(), s.val_fraction, test_ids, s.skip_first_s], make,
                  outputs=[shards / "index.json"])


def oracle_features(vehicles: dict, train_ids: list) -> dict:
    """Per vehicle id, its oracle figures min-max normalised over the training vehicles."""
    lo = {k: min(vehicles[v]["oracle"][k] for v in train_ids) for k in ORACLE_FEATURES}
    hi = {k: max(vehicles[v]["oracle"][k] for v in train_ids) for k in ORACLE_FEATURES}
    return {vid: [(v["oracle"][k] - lo[k]) / max(hi[k] - lo[k], 1e-9) for k in ORACLE_FEATURES]
            for vid, v in vehicles.items()}


def physics_of(split) -> dict:
    """Per vehicle of a split: its normalised physics, mask and oracle features."""
    out = {}
    for i, v in enumerate(split.vehicles):
        if v not in out:
            out[v] = {k: split.tensors[k][i].tolist() for k in ("physics", "physics_mask", "physics_log", "oracle")}
    return out


def capability_encoder(args, s: Settings, vehicles: dict, train_ids: list, groups: dict, key) -> dict:
    """The capability encoder, trained on `encoder_vehicles`' profiles (models/capability.pt),
    with its accuracy on the test vehicles."""
    path = args.work / "models" / "capability.pt"
    index = json.loads((args.work / "shards" / "index.json").read_text())
    bounds = index["physics"]["bounds"]
    lo = {k: min(vehicles[v]["oracle"][k] for v in train_ids) for k in ORACLE_FEATURES}
    hi = {k: max(vehicles[v]["oracle"][k] for v in train_ids) for k in ORACLE_FEATURES}

    def make():
        log(f"training the capability encoder on {s.encoder_vehicles}")
        listing = json.loads(run([args.mvcollect, "vehicles", "--vehicle-set", s.encoder_vehicles, "--json",
                                  "--extended-physics"], "listing the encoder's vehicles"))["vehicles"]
        model, stats = capability.fit(listing, bounds, (lo, hi), len(bounds["min"]), s.encoder_steps)
        test = [v for vs in groups.values() for v in vs]
        test_listing = []
        for vehicle_set in args.test_sets.values():
            test_listing += [v for v in json.loads(run([args.mvcollect, "vehicles", "--vehicle-set", vehicle_set,
                                                        "--json", "--extended-physics"], "listing"))["vehicles"]
                             if v["id"] in test]
        stats["test"] = capability.accuracy(model, test_listing, bounds, (lo, hi))
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(path.name + ".partial")
        torch.save(model.state_dict(), partial)
        os.replace(partial, path)
        return stats

    return cached(args.work / "stages" / "capability.json", [key, s.encoder_vehicles, s.encoder_steps], make,
                  outputs=[path])


def train_planners(args, s: Settings, splits: dict, groups: dict, test_physics: dict, vehicles: dict, key,
                   encoder: dict = None) -> dict:
    models = {}
    for variant in s.variants:
        for seed in s.seeds:
            name = f"planner-{variant}-s{seed}"
            path = args.work / "models" / f"{name}.pt"
            config = PlannerConfig(variant, splits["train"].tensors["physics"].shape[1])
            training = PlannerTraining(s.planner_steps, s.planner_batch, seed=seed)

            def make(name=name, path=path, config=config, training=training, variant=variant, seed=seed):
                data = shuffled_physics(splits["train"], seed) if variant == "shuffled" else splits["train"]
                log(f"training {name} on {len(data)} samples, {training.steps} steps")
                torch.manual_seed(seed)
                model = config.build()
                if variant == "encoder":
                    model.freeze_capability(torch.load(args.work / "models" / "capability.pt"))
                history = train_planner(model, data, training, lambda m: log(f"{name}: {m}"))
                save_planner(model, config, path)
                sweep = counterfactual.sweep(model, splits["holdout"].tensors, test_physics)
                for v in sweep["vehicles"].values():
                    v.update({k: finite(x) for k, x in v.items()})
                return {
                    "family": "planner", "variant": variant, "seed": seed, "model": asdict(config),
                    "parameters": model.parameters_used(),
                    "training": {**asdict(training), **history},
                    "open_loop": {"val": planner_open_loop(model, splits["val"]),
                                  "test": planner_open_loop(model, splits["holdout"], groups)},
                    "counterfactual": {**sweep, **rhos(sweep, vehicles)},
                }

            models[name] = cached(args.work / "stages" / f"model-{name}.json",
                                  [key, asdict(config), asdict(training), encoder if variant == "encoder" else None],
                                  make, outputs=[path, path.with_suffix(".ckpt")])
    return models


def rhos(sweep: dict, vehicles: dict) -> dict:
    """Spearman's rho of the predicted launch distance and braking share against the expert's
    launch distance and braking onset on the canonical road, across the test vehicles (None
    where a side is constant, as a physics-blind model's predictions are)."""
    ids = sorted(sweep["vehicles"])
    pred = sweep["vehicles"]
    return {
        "rho_launch": finite(counterfactual.spearman([pred[i]["launch_2s_m"] for i in ids],
                                                     [vehicles[i]["probe"]["launch_2s_m"] for i in ids])),
        "rho_braking": finite(counterfactual.spearman([pred[i]["braking_share"] for i in ids],
                                                      [vehicles[i]["probe"]["braking_onset_m"] for i in ids])),
    }


def finite(x):
    """A number for JSON: None for NaN (JSON has no NaN)."""
    return None if x is None or x != x else x


def train_lidar(args, s: Settings, key, groups: dict) -> dict:
    """The LiDAR family on the same shards: physics-blind and concat, with the light fields."""
    shards = args.work / "shards"
    if not s.lidar_variants:
        return {}
    splits = {split: load_split(shards, split) for split in ("train", "val", "holdout")}
    models = {}
    for variant in s.lidar_variants:
        name = f"lidar-{variant}"
        path = args.work / "models" / f"{name}.pt"
        config = ModelConfig(physics=variant, physics_dim=splits["train"].tensors["physics"].shape[1])
        training = TrainConfig(s.lidar_steps, s.lidar_batch, seed=args.seed, device=args.device)

        def make(name=name, path=path, config=config, training=training, variant=variant):
            log(f"training {name} on {len(splits['train'])} samples, {training.steps} steps")
            torch.manual_seed(training.seed)
            model = config.build()
            history = train_model(model, splits["train"], training, lambda m: log(f"{name}: {m}"))
            save_lidar(model, config, path)
            test = lidar_open_loop(model, splits["holdout"], args.device)
            test["groups"] = {g: group_of(test["vehicles"], ids) for g, ids in groups.items()}
            return {"family": "lidar", "variant": variant, "seed": training.seed, "model": asdict(config),
                    "parameters": sum(p.numel() for p in model.parameters()),
                    "training": {**asdict(training), **history},
                    "open_loop": {"val": lidar_open_loop(model, splits["val"], args.device), "test": test}}

        models[name] = cached(args.work / "stages" / f"model-{name}.json",
                              [key, asdict(config), asdict(training)], make, outputs=[path])
    return models


def group_of(per_vehicle: dict, ids: list) -> dict:
    """Sample-weighted L1 and FDE over the vehicles of a group."""
    rows = [per_vehicle[v] for v in ids if v in per_vehicle]
    n = sum(r["samples"] for r in rows)
    return {"samples": n,
            "l1_m": sum(r["l1_m"] * r["samples"] for r in rows) / n if n else None,
            "fde_m": sum(r["fde_m"] * r["samples"] for r in rows) / n if n else None}


def train_vehicle_file(args, s: Settings, vehicles: dict) -> Path:
    """A TOML file of the first `eval_train_vehicles` training vehicles (in-distribution closed
    loop)."""
    ids = sorted(vehicles)[: s.eval_train_vehicles]
    path = args.work / "eval-train-vehicles.toml"
    write_vehicle_file(args, path, [vehicles[v]["profile"] for v in ids])
    return path


def write_vehicle_file(args, path: Path, profiles: list):
    """Profiles (as `mvcollect vehicles --json` lists them) as a vehicle TOML file, checked by
    `mvcollect vehicles --check` to be sure it reads back."""
    lines = []
    for profile in profiles:
        lines.append("[[vehicle]]")
        lines.extend(toml_table(profile))
        lines.append("")
    partial = path.with_name(path.name + ".partial")
    partial.write_text("\n".join(lines))
    os.replace(partial, path)
    run([args.mvcollect, "vehicles", "--check", path], f"checking {path}")


def toml_table(profile: dict) -> list:
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(float(v)) if isinstance(v, float) else str(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        raise TypeError(v)
    return [f"{k} = {value(v)}" for k, v in profile.items() if v is not None]


def closed_loops(args, s: Settings, planners: dict, lidars: dict, key) -> dict:
    cache = args.work / "towns"
    world = world_args(s.eval_routes, s.eval_route_length_m, s.traffic, s.eval_seed, cache)
    shards = args.work / "shards"
    groups = {**{k: str(v) for k, v in args.test_sets.items()}, "train": str(args.train_file)}
    out = {"expert": {}}
    for group, vehicles in groups.items():
        out["expert"][group] = cached(
            args.work / "stages" / f"closed-expert-{group}.json", [key, world, vehicles],
            lambda vehicles=vehicles: closed_loop.summarise(
                closed_loop.evaluate(args.mvcollect, vehicles, world, args.jobs, log=log)))
    driven = {n: m for n, m in planners.items() if m["seed"] in s.closed_loop_seeds}
    own_path = {n: m for n, m in planners.items()
                if m["seed"] == s.closed_loop_seeds[0] and m["variant"] in s.own_path_variants}
    runs = [(name, m, s.planner_path if m["family"] == "planner" else None, "") for name, m in driven.items()]
    runs += [(name, m, None, "") for name, m in lidars.items()]
    runs += [(name, m, "model", "-own-path") for name, m in own_path.items()]
    diagnosis = {}
    for name, m, path, suffix in runs:
        into = diagnosis if suffix else out
        into[name] = {}
        model = args.work / "models" / f"{name}.pt"
        policy = (closed_loop.planner_command(model, args.work / "oracle.json", path) if path
                  else closed_loop.policy_command(model, args.device))
        for group, vehicles in groups.items():
            into[name][group] = cached(
                args.work / "stages" / f"closed-{name}{suffix}-{group}.json",
                [key, world, vehicles, m["training"]["loss_curve"], s.policy_hz, *([path] if path else [])],
                lambda vehicles=vehicles, policy=policy, what=f"{name}{suffix} on {group}": closed_loop.summarise(
                    closed_loop.evaluate(args.mvcollect, vehicles, world, args.jobs, policy=policy, shards=shards,
                                         policy_hz=s.policy_hz, log=log, what=what)))
    return out, diagnosis


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the toy-size study (a few minutes; the tests run it)")
    parser.add_argument("--work", type=Path, help="where data, shards, models and stage results go (default: baselines/work or baselines/work-quick)")
    parser.add_argument("--out", type=Path, help="results.json (default: baselines/, or WORK with --quick); the figures go beside the report")
    parser.add_argument("--report", type=Path, help="the report (default: docs/baselines.md, or WORK/baselines.md with --quick)")
    parser.add_argument("--mvcollect", type=Path, default=ROOT / "target" / "release" / "mvcollect")
    parser.add_argument("--mvprep", type=Path, default=ROOT / "target" / "release" / "mvprep")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="collection and evaluation workers")
    parser.add_argument("--device", default="cpu", help="torch device for the LiDAR models (cuda where there is one)")
    parser.add_argument("--seed", type=int, default=0, help="the LiDAR models' training seed")
    parser.add_argument("--steps", type=int, help="training steps per planner (default 1500; --quick 60)")
    args = parser.parse_args()
    s = Settings.quick() if args.quick else Settings()
    s = replace(s, planner_steps=args.steps or s.planner_steps)
    args.work = args.work or ROOT / "baselines" / ("work-quick" if args.quick else "work")
    args.out = args.out or (args.work if args.quick else ROOT / "baselines")
    args.report = args.report or (args.work / "baselines.md" if args.quick else ROOT / "docs" / "baselines.md")
    for binary in (args.mvcollect, args.mvprep):
        if not binary.is_file():
            sys.exit(f"baselines: {binary} does not exist (scripts/baselines.sh builds it)")
    torch.set_num_threads(os.cpu_count() or 1)
    args.work.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()

    args.test_sets = {"unseen": str(unseen_within(args, s)), "extremes": s.extremes}
    dataset = collect(args, s, args.test_sets)
    vehicles = {}
    for vehicle_set in [s.train_vehicles, *args.test_sets.values()]:
        vehicles.update(vehicles_of(args, vehicle_set))
    train_ids = sorted(vehicles_of(args, s.train_vehicles))
    groups = {name: sorted(vehicles_of(args, v)) for name, v in args.test_sets.items()}
    samples = make_shards(args, s, vehicles, groups)
    oracle = oracle_features(vehicles, train_ids)
    (args.work / "oracle.json").write_text(json.dumps(oracle, indent=1, sort_keys=True))
    args.train_file = train_vehicle_file(args, s, {v: vehicles[v] for v in train_ids})
    shards = args.work / "shards"
    key = (json.loads((shards / "index.json").read_text())["splits"], s.seeds)
    splits = {split: load_planner_split(shards, split, oracle) for split in ("train", "val", "holdout")}
    log(f"dataset: {samples}")
    test_physics = physics_of(splits["holdout"])
    encoder = capability_encoder(args, s, vehicles, train_ids, groups, key) if "encoder" in s.variants else None
    planners = train_planners(args, s, splits, groups, test_physics, vehicles, key, encoder)
    lidars = train_lidar(args, s, key, groups)
    closed, own_path = closed_loops(args, s, planners, lidars, key)
    results = {
        "quick": args.quick,
        "settings": asdict(s),
        "software": {"torch": torch.__version__, "python": sys.version.split()[0],
                     "threads": torch.get_num_threads()},
        "dataset": {"collections": dataset, "samples": samples, "train_vehicles": len(train_ids),
                    "groups": groups},
        "vehicles": {v: {"probe": x["probe"], "oracle": x["oracle"]} for v, x in vehicles.items()
                     if v in test_physics or v in train_ids},
        "coverage": coverage(args, s, args.test_sets),
        "standstill_l1_m": {split: float(d.tensors["waypoints"].abs().mean()) for split, d in splits.items()},
        "capability_encoder": encoder,
        "models": {**planners, **lidars},
        "closed_loop": closed,
        "closed_loop_own_path": own_path,
        "stage_seconds": dict(sorted(STAGE_SECONDS.items())),
        "seconds": sum(STAGE_SECONDS.values()),
    }
    results["answer"] = report.answer(results)
    args.out.mkdir(parents=True, exist_ok=True)
    partial = args.out / "results.json.partial"
    partial.write_text(json.dumps(results, indent=1) + "\n")
    os.replace(partial, args.out / "results.json")
    report.write(results, args.report)
    log(f"done in {time.monotonic() - started:.0f} s (the stages: {results['seconds']:.0f} s): "
        f"{args.out / 'results.json'}, {args.report}")


def coverage(args, s: Settings, test_sets: dict) -> dict:
    """Per test vehicle, the physics dimensions outside the training set's range
    (`mvcollect vehicles --within`)."""
    out = {}
    for vehicle_set in test_sets.values():
        listing = json.loads(run([args.mvcollect, "vehicles", "--vehicle-set", vehicle_set, "--within",
                                  s.train_vehicles, "--extended-physics", "--json"], "coverage"))
        for v in listing["vehicles"]:
            out[v["id"]] = [o["dimension"] for o in v["outside"]]
    return out


if __name__ == "__main__":
    main()
