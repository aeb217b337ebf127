#!/usr/bin/env python3
"""Train one baseline waypoint model on mvdata shards, measure it open loop, and save it as a
TorchScript file that python/examples/torch_policy.py drives with in closed loop.

    python3 baselines/train.py --shards shards/ --physics encoder+attention --steps 3000 \
        --out models/mvadapt.pt [--vehicles vehicle.lincoln.mkz_2017] [--init models/x.ckpt]

Writes OUT (TorchScript), OUT with suffix .ckpt (the configuration and weights, for
fine-tuning with --init) and prints the open-loop metrics of every split as JSON.
"""
import argparse
import json
import os
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from data import Split, load_split
from fit import fit
from model import PHYSICS_MODES, WaypointModel


@dataclass
class ModelConfig:
    physics: str = "none"
    physics_dim: int = 45
    camera: bool = False
    width: int = 128
    layers: int = 2
    heads: int = 4
    feedforward: int = 256

    def build(self) -> WaypointModel:
        return WaypointModel(
            self.physics, self.physics_dim, self.camera, self.width, 8, self.layers, self.heads, self.feedforward
        )


@dataclass
class TrainConfig:
    steps: int = 3000
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 0.01
    seed: int = 0
    device: str = "cpu"


def train_model(model: WaypointModel, data: Split, config: TrainConfig, log=None) -> dict:
    """AdamW with a cosine schedule for `config.steps` batches drawn with the seed; returns the
    loss curve (the mean L1 of each twentieth of the steps) and the seconds it took."""
    return fit(model, data, steps=config.steps, batch_size=config.batch_size, lr=config.lr,
               weight_decay=config.weight_decay, seed=config.seed, device=config.device, log=log)


@torch.no_grad()
def open_loop(model: WaypointModel, data: Split, device="cpu", batch_size=256) -> dict:
    """Waypoint L1 (mean absolute error over every coordinate, m) and final-displacement error
    (m, the last waypoint), over the split and per vehicle."""
    model.to(device).eval()
    l1, fde = [], []
    for start in range(0, len(data), batch_size):
        batch = data.batch(range(start, min(start + batch_size, len(data))), device)
        error = (model(batch) - batch["waypoints"]).cpu()
        l1.append(error.abs().mean(dim=(1, 2)))
        fde.append(error[:, -1].norm(dim=1))
    l1, fde = torch.cat(l1), torch.cat(fde)
    per_vehicle = {}
    for vehicle in sorted(set(data.vehicles)):
        mask = torch.tensor([v == vehicle for v in data.vehicles])
        per_vehicle[vehicle] = {
            "samples": int(mask.sum()),
            "l1_m": float(l1[mask].mean()),
            "fde_m": float(fde[mask].mean()),
        }
    return {"samples": len(data), "l1_m": float(l1.mean()), "fde_m": float(fde.mean()), "vehicles": per_vehicle}


def save(model: WaypointModel, config: ModelConfig, path: Path):
    """OUT (TorchScript, on the CPU) and OUT.ckpt, each written atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    model.to("cpu").eval()
    for target, write in (
        (path, lambda p: torch.jit.script(model).save(str(p))),
        (path.with_suffix(".ckpt"), lambda p: torch.save({"config": asdict(config), "state": model.state_dict()}, p)),
    ):
        partial = target.with_name(target.name + ".partial")
        write(partial)
        os.replace(partial, target)


def load_checkpoint(path) -> tuple:
    checkpoint = torch.load(path, map_location="cpu")
    config = ModelConfig(**checkpoint["config"])
    model = config.build()
    model.load_state_dict(checkpoint["state"])
    return model, config


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shards", required=True)
    parser.add_argument("--physics", choices=PHYSICS_MODES, default="none")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--camera", action="store_true", help="the camera as a second scene input (pooled to 64 x 256)")
    parser.add_argument("--vehicles", help="train on these vehicles only (comma-separated ids)")
    parser.add_argument("--max-frames", type=int, help="at most this many training samples (the first ones)")
    parser.add_argument("--init", type=Path, help="start from this checkpoint (.ckpt): fine-tuning")
    parser.add_argument("--split", default="train", help="the split to train on")
    parser.add_argument("--steps", type=int, default=TrainConfig.steps)
    parser.add_argument("--batch-size", type=int, default=TrainConfig.batch_size)
    parser.add_argument("--lr", type=float, default=TrainConfig.lr)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--device", default="cpu", help="torch device (cuda where there is one)")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (default: every core)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads or os.cpu_count() or 1)

    def log(message):
        print(f"train.py: {message}", file=sys.stderr)

    camera = args.camera
    if args.init:
        model, config = load_checkpoint(args.init)
        camera = config.camera
    data = load_split(args.shards, args.split, args.vehicles.split(",") if args.vehicles else None, camera)
    if args.max_frames:
        data = data.subset(range(min(args.max_frames, len(data))))
    if not args.init:
        config = ModelConfig(physics=args.physics, physics_dim=data.tensors["physics"].shape[1], camera=camera)
        torch.manual_seed(args.seed)  # the initial weights from the seed (torch starts at random)
        model = config.build()
    train = TrainConfig(args.steps, args.batch_size, args.lr, seed=args.seed, device=args.device)
    log(f"{config.physics}: {len(data)} samples, {args.steps} steps of {args.batch_size}")
    history = train_model(model, data, train, log)
    metrics = {}
    for split in ("val", "holdout"):
        try:
            metrics[split] = open_loop(model, load_split(args.shards, split, camera=camera), args.device)
        except (KeyError, ValueError) as e:
            log(f"no open-loop metrics for {split}: {e}")
    save(model, config, args.out)
    json.dump({"model": asdict(config), "training": {**asdict(train), **history}, "open_loop": metrics}, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
