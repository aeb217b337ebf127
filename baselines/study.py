#!/usr/bin/env python3
"""The baselines study (docs/baselines.md): collect a catalogue dataset, make shards, train a
physics-blind model, a concat-physics model, MVAdapt's physics encoder + cross-attention, and
naive transfer (physics-blind, Lincoln MKZ 2017 only), measure them open loop on val and holdout
and closed loop on train, holdout and sampled vehicles, fine-tune few-shot on the holdout truck,
and write results.json, the report and its plots. scripts/baselines.sh runs it.

Every stage keeps its output in --work and is skipped when it is there for the same settings:
an interrupted study resumes, and a second run only writes the report.
"""
import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import closed_loop  # noqa: E402
import report  # noqa: E402
from data import Split, load_split  # noqa: E402
from train import ModelConfig, TrainConfig, load_checkpoint, open_loop, save, train_model  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
NAIVE_VEHICLE = "vehicle.lincoln.mkz_2017"
TRUCK = "vehicle.carlamotors.carlacola"
HOLDOUT = ("vehicle.carlamotors.carlacola", "vehicle.micro.microlino")
EVAL_TRAIN = (NAIVE_VEHICLE, "vehicle.mini.cooper_s", "vehicle.toyota.prius", "vehicle.carlamotors.firetruck")


@dataclass
class Settings:
    """Sizes of one study; `quick()` is the toy size the test suite runs."""

    vehicles: str = "catalogue"
    routes: int = 8
    route_length_m: float = 250.0
    traffic: int = 60
    seed: int = 0
    val_fraction: float = 0.1
    steps: int = 2000
    batch_size: int = 64
    few_shot_frames: int = 400
    few_shot_steps: int = 300
    # Closed loop: 4 of the 28 train vehicles (the Mini, the Prius, naive transfer's Lincoln and
    # the 10 t firetruck), the holdout vehicles and 2 sampled ones: what one session's budget on
    # 2 cores allowed (every train vehicle takes 7 times as long).
    eval_vehicles: dict = field(default_factory=lambda: {"train": "ids:" + ",".join(EVAL_TRAIN), "holdout": "holdout",
                                                         "sampled": "sampled:2@1"})
    eval_routes: int = 1
    eval_route_length_m: float = 200.0
    eval_seed: int = 1000
    policy_hz: int = 10

    @staticmethod
    def quick() -> "Settings":
        few = ",".join([NAIVE_VEHICLE, "vehicle.carlamotors.firetruck", "vehicle.mini.cooper_s", *HOLDOUT])
        return Settings(
            vehicles=f"ids:{few}",
            routes=2,
            route_length_m=70.0,
            traffic=10,
            val_fraction=0.5,
            steps=40,
            batch_size=32,
            few_shot_frames=40,
            few_shot_steps=10,
            eval_vehicles={"train": f"ids:{NAIVE_VEHICLE}", "holdout": f"ids:{TRUCK}", "sampled": "sampled:1@1"},
            eval_route_length_m=50.0,
        )


# name -> (physics mode, vehicles trained on: None = every train vehicle)
MODELS = {
    "physics-blind": ("none", None),
    "concat": ("concat", None),
    "mvadapt": ("encoder+attention", None),
    "naive-transfer": ("none", [NAIVE_VEHICLE]),
}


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


def world_args(s: Settings, evaluation: bool, cache: Path) -> list:
    routes, length, seed = (s.eval_routes, s.eval_route_length_m, s.eval_seed) if evaluation else (s.routes, s.route_length_m, s.seed)
    return ["--routes", str(routes), "--route-length-m", str(length), "--traffic", str(s.traffic),
            "--seed", str(seed), "--town-cache", str(cache)]


def collect(args, s: Settings) -> dict:
    """The dataset (`mvcollect --resume`: an existing complete collection is kept) and its shards."""
    data, shards, cache = args.work / "data", args.work / "shards", args.work / "towns"
    cmd = [str(args.mvcollect), "--vehicle-set", s.vehicles, "--out", str(data), "--jobs", str(args.jobs),
           "--no-augmented-camera", "--resume", "--quiet", *world_args(s, False, cache)]

    def run_collection():
        log(f"collecting: {' '.join(cmd[1:])}")
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if done.returncode not in (0, 3):
            raise RuntimeError(f"mvcollect exited with {done.returncode}:\n{done.stderr[-3000:]}")
        print(done.stdout, file=sys.stderr)
        return cmd[1:]

    stage = args.work / "stages" / "collect.json"
    if not (data / "manifest.jsonl").is_file():
        stage.unlink(missing_ok=True)
    cached(stage, cmd[1:], run_collection)
    manifest = (data / "manifest.jsonl").read_bytes()
    entries = [json.loads(line) for line in manifest.decode().splitlines() if line.strip()]

    def make_shards():
        if shards.exists():
            subprocess.run(["rm", "-rf", str(shards)], check=True)
        cmd = [str(args.mvprep), "shards", str(data), "-o", str(shards), "--jobs", str(args.jobs),
               "--holdout", ",".join(HOLDOUT), "--val-fraction", str(s.val_fraction)]
        log(f"shards: {' '.join(cmd[1:])}")
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if done.returncode not in (0, 3):
            raise RuntimeError(f"mvprep exited with {done.returncode}:\n{done.stderr[-3000:]}")
        index = json.loads((shards / "index.json").read_text())
        return {k: v["samples"] for k, v in index["splits"].items()}

    samples = cached(args.work / "stages" / "shards.json", [hashlib.sha256(manifest).hexdigest(), s.val_fraction], make_shards)
    return {
        "episodes": len(entries),
        "clean": sum(e["status"] == "clean" for e in entries),
        "failed": sum(e["status"] == "failed" for e in entries),
        "frames": sum(e["frames"] for e in entries),
        "samples": samples,
    }


def signal(train: Split) -> dict:
    """Is the physics in the labels? Per vehicle: the distance covered in the label horizon
    (2 s) from a standstill (speed < 0.5 m/s, then moving at least 0.5 m), and from 5-7 m/s."""
    speed = train.tensors["speed"]
    final = train.tensors["waypoints"][:, -1].norm(dim=1)
    out = {}
    for vehicle in sorted(set(train.vehicles)):
        mine = torch.tensor([v == vehicle for v in train.vehicles])
        launch = mine & (speed < 0.5) & (final > 0.5)
        cruise = mine & (speed >= 5.0) & (speed < 7.0)
        out[vehicle] = {
            "launch_samples": int(launch.sum()),
            "launch_distance_m": float(final[launch].mean()) if launch.any() else None,
            "cruise_samples": int(cruise.sum()),
            "cruise_distance_m": float(final[cruise].mean()) if cruise.any() else None,
        }
    return out


def standstill_l1(data: Split) -> float:
    """The L1 of predicting that the vehicle stays where it is: what a model must beat."""
    return float(data.tensors["waypoints"].abs().mean())


def bias(model, data: Split, device) -> dict:
    """Mean signed error of the last waypoint along x (m; positive: the model goes too far) per
    vehicle: a physics-blind model must drive every vehicle alike."""
    with torch.no_grad():
        error = []
        for start in range(0, len(data), 256):
            batch = data.batch(range(start, min(start + 256, len(data))), device)
            error.append((model(batch) - batch["waypoints"])[:, -1, 0].cpu())
        error = torch.cat(error)
    return {v: float(error[torch.tensor([x == v for x in data.vehicles])].mean()) for v in sorted(set(data.vehicles))}


def config_key(config: ModelConfig) -> dict:
    """A model configuration as a stage key: without the camera switch while it is off, so
    the stages made before the switch existed stay valid."""
    return {k: v for k, v in asdict(config).items() if k != "camera" or v}


def train_models(args, s: Settings, splits: dict, key) -> dict:
    models = {}
    for name, (physics, vehicles) in MODELS.items():
        path = args.work / "models" / f"{name}.pt"
        config = ModelConfig(physics=physics, physics_dim=splits["train"].tensors["physics"].shape[1])
        train_config = TrainConfig(s.steps, s.batch_size, seed=args.seed, device=args.device)

        def make(name=name, path=path, config=config, train_config=train_config, vehicles=vehicles):
            data = splits["train"].of_vehicles(vehicles) if vehicles else splits["train"]
            log(f"training {name} ({config.physics}) on {len(data)} samples, {train_config.steps} steps")
            # The initial weights from the seed: this torch seeds its generator at random when
            # it starts, so the first model built in a process was not reproducible.
            torch.manual_seed(train_config.seed)
            model = config.build()
            history = train_model(model, data, train_config, lambda m: log(f"{name}: {m}"))
            save(model, config, path)
            return {
                "physics": config.physics,
                "trained_on": vehicles or "every train vehicle",
                "model": asdict(config),
                "parameters": sum(p.numel() for p in model.parameters()),
                "training": {**asdict(train_config), **history},
                "open_loop": {split: open_loop(model, splits[split], args.device) for split in ("val", "holdout")},
                "final_x_bias_m": {split: bias(model, splits[split], args.device) for split in ("val", "holdout")},
            }

        models[name] = cached(args.work / "stages" / f"model-{name}.json",
                              [key, config_key(config), asdict(train_config), vehicles], make,
                              outputs=[path, path.with_suffix(".ckpt")])
    return models


def few_shot(args, s: Settings, splits: dict, key, mvadapt: dict) -> dict:
    """MVAdapt fine-tuned on at most `few_shot_frames` samples of the holdout truck's first
    episodes; measured on its other episodes (open loop) and its evaluation routes (closed loop)."""
    truck = splits["holdout"].of_vehicles([TRUCK])
    episodes = sorted(set(truck.episodes))
    if len(episodes) < 2:
        raise ValueError(f"few-shot needs at least 2 episodes of {TRUCK}, the dataset has {len(episodes)}")
    tune_episodes = set(episodes[: len(episodes) // 2])
    tune = truck.subset([i for i, e in enumerate(truck.episodes) if e in tune_episodes][: s.few_shot_frames])
    held = truck.subset([i for i, e in enumerate(truck.episodes) if e not in tune_episodes])
    source = args.work / "models" / "mvadapt.ckpt"
    path = args.work / "models" / "mvadapt-few-shot.pt"
    train_config = TrainConfig(s.few_shot_steps, min(s.batch_size, len(tune)), lr=2e-4, seed=args.seed, device=args.device)

    def make():
        model, config = load_checkpoint(source)
        before = open_loop(model, held, args.device)
        log(f"few-shot: fine-tuning mvadapt on {len(tune)} samples of {TRUCK}")
        history = train_model(model, tune, train_config, lambda m: log(f"few-shot: {m}"))
        save(model, config, path)
        return {
            "vehicle": TRUCK,
            "frames": len(tune),
            "tune_episodes": sorted(tune_episodes),
            "eval_samples": len(held),
            "training": {**asdict(train_config), **history},
            "open_loop_before": before,
            "open_loop_after": open_loop(model, held, args.device),
        }

    return cached(args.work / "stages" / "few-shot.json",
                  [key, mvadapt["training"]["loss_curve"], asdict(train_config), s.few_shot_frames], make,
                  outputs=[path])


def closed_loops(args, s: Settings, models: dict, key) -> dict:
    cache = args.work / "towns"
    world = world_args(s, True, cache)
    shards = args.work / "shards"
    out = {"expert": {}}
    for name in list(models) + (["mvadapt-few-shot"] if "mvadapt-few-shot" in models else []):
        out[name] = {}
    for group, vehicles in s.eval_vehicles.items():
        out["expert"][group] = cached(
            args.work / "stages" / f"closed-expert-{group}.json", [key, world, vehicles],
            lambda: closed_loop.summarise(closed_loop.evaluate(args.mvcollect, vehicles, world, args.jobs, log=log)))
    for name in [n for n in out if n != "expert"]:
        groups = {"holdout": f"ids:{TRUCK}"} if name == "mvadapt-few-shot" else s.eval_vehicles
        model = args.work / "models" / f"{name}.pt"
        for group, vehicles in groups.items():
            out[name][group] = cached(
                args.work / "stages" / f"closed-{name}-{group}.json",
                [key, world, vehicles, models[name]["training"]["loss_curve"], s.policy_hz],
                lambda: closed_loop.summarise(closed_loop.evaluate(
                    args.mvcollect, vehicles, world, args.jobs, model=model, shards=shards,
                    policy_hz=s.policy_hz, device=args.device, log=log)))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the toy-size study (a few minutes; the tests run it)")
    parser.add_argument("--work", type=Path, help="where data, shards, models and stage results go (default: baselines/work or baselines/work-quick)")
    parser.add_argument("--out", type=Path, help="results.json and plots (default: baselines/, or WORK with --quick)")
    parser.add_argument("--report", type=Path, help="the report (default: docs/baselines.md, or WORK/baselines.md with --quick)")
    parser.add_argument("--mvcollect", type=Path, default=ROOT / "target" / "release" / "mvcollect")
    parser.add_argument("--mvprep", type=Path, default=ROOT / "target" / "release" / "mvprep")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="collection and evaluation workers")
    parser.add_argument("--device", default="cpu", help="torch device for training (cuda where there is one)")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--steps", type=int, help="training steps per model (default 2000; --quick 40)")
    parser.add_argument("--routes", type=int, help="collection routes per vehicle (default 8; --quick 2)")
    parser.add_argument("--max-frames", type=int, help="few-shot: truck samples to fine-tune on (default 400)")
    parser.add_argument("--no-few-shot", action="store_true", help="leave out the few-shot fine-tuning")
    args = parser.parse_args()
    s = Settings.quick() if args.quick else Settings()
    s = replace(s, steps=args.steps or s.steps, routes=args.routes or s.routes,
                few_shot_frames=args.max_frames or s.few_shot_frames)
    args.work = args.work or ROOT / "baselines" / ("work-quick" if args.quick else "work")
    args.out = args.out or (args.work if args.quick else ROOT / "baselines")
    args.report = args.report or (args.work / "baselines.md" if args.quick else ROOT / "docs" / "baselines.md")
    for binary in (args.mvcollect, args.mvprep):
        if not binary.is_file():
            sys.exit(f"baselines: {binary} does not exist (scripts/baselines.sh builds it)")
    torch.set_num_threads(os.cpu_count() or 1)
    started = time.monotonic()

    dataset = collect(args, s)
    shards = args.work / "shards"
    key = (json.loads((shards / "index.json").read_text())["splits"], args.seed)
    splits = {split: load_split(shards, split) for split in ("train", "val", "holdout")}
    log(f"dataset: {dataset['episodes']} episodes, {dataset['frames']} frames, samples {dataset['samples']}")
    models = train_models(args, s, splits, key)
    few = None if args.no_few_shot else few_shot(args, s, splits, key, models["mvadapt"])
    if few:
        models_for_eval = {**models, "mvadapt-few-shot": few}
    else:
        models_for_eval = models
    closed = closed_loops(args, s, models_for_eval, key)
    results = {
        "quick": args.quick,
        "settings": asdict(s),
        "software": {"torch": torch.__version__, "python": sys.version.split()[0], "device": args.device,
                     "threads": torch.get_num_threads()},
        "dataset": dataset,
        "signal": signal(splits["train"]),
        "standstill_l1_m": {split: standstill_l1(data) for split, data in splits.items()},
        "models": models,
        "few_shot": few,
        "closed_loop": closed,
        "stage_seconds": dict(sorted(STAGE_SECONDS.items())),
        "seconds": sum(STAGE_SECONDS.values()),
    }
    results["answer"] = report.answer(results)
    args.out.mkdir(parents=True, exist_ok=True)
    partial = args.out / "results.json.partial"
    partial.write_text(json.dumps(results, indent=1) + "\n")
    os.replace(partial, args.out / "results.json")
    report.write(results, args.report, args.out)
    log(f"done in {time.monotonic() - started:.0f} s (the stages: {results['seconds']:.0f} s): "
        f"{args.out / 'results.json'}, {args.report}")


if __name__ == "__main__":
    main()
