"""Training and open-loop measures of the privileged planners (baselines/planner.py): the loop,
the errors that can see a physics effect (longitudinal, on launch and braking samples, with
cruising as the negative control), and saving a model for closed loop
(baselines/planner_policy.py)."""
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Dict, List

import torch
from fit import fit
from planner import PlannerModel
from planner_data import PlannerSplit


@dataclass
class PlannerConfig:
    conditioning: str = "none"
    physics_dim: int = 53
    width: int = 128

    def build(self) -> PlannerModel:
        return PlannerModel(self.conditioning, self.physics_dim, self.width)


@dataclass
class PlannerTraining:
    steps: int = 1500
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 0.01
    # Gaussian noise on the normalised physics (and oracle features) of each training batch:
    # with a few dozen vehicles a conditioned model otherwise learns them as ids.
    physics_noise: float = 0.05
    seed: int = 0


def shuffled_physics(data: PlannerSplit, seed: int) -> PlannerSplit:
    """The split with each vehicle's physics (and oracle features) replaced by another training
    vehicle's, one fixed derangement drawn from the seed: the shuffled-physics control."""
    vehicles = sorted(set(data.vehicles))
    g = torch.Generator().manual_seed(1000 + seed)
    order = torch.randperm(len(vehicles), generator=g).tolist()
    # A cyclic shift of a random order: nobody keeps its own physics.
    other = {vehicles[order[i]]: vehicles[order[(i + 1) % len(order)]] for i in range(len(order))}
    first = {v: data.vehicles.index(v) for v in vehicles}
    tensors = dict(data.tensors)
    for key in ("physics", "physics_mask", "physics_log", "oracle"):
        source = torch.tensor([first[other[v]] for v in data.vehicles])
        tensors[key] = data.tensors[key][source]
    return PlannerSplit(tensors, data.vehicles, data.episodes, data.physics_names)


def train_planner(model: PlannerModel, data: PlannerSplit, config: PlannerTraining, log=None) -> dict:
    """AdamW with a cosine schedule for `config.steps` batches drawn with the seed; returns the
    loss curve (the mean L1 of each twentieth of the steps) and the seconds it took."""
    def noisy(batch, generator):
        if config.physics_noise > 0:
            batch["physics"] = batch["physics"] + config.physics_noise * torch.randn(
                batch["physics"].shape, generator=generator) * batch["physics_mask"]
            batch["physics_log"] = batch["physics_log"] + config.physics_noise * torch.randn(
                batch["physics_log"].shape, generator=generator) * batch["physics_mask"]
            batch["oracle"] = batch["oracle"] + config.physics_noise * torch.randn(
                batch["oracle"].shape, generator=generator)
        return batch

    done = fit(model, data, steps=config.steps, batch_size=config.batch_size, lr=config.lr,
               weight_decay=config.weight_decay, seed=config.seed, prepare=noisy, log=log, log_every=5)
    return {**done, "vehicles": len(set(data.vehicles))}


@torch.no_grad()
def predict(model: PlannerModel, data: PlannerSplit, batch_size: int = 1024) -> torch.Tensor:
    model.eval()
    return torch.cat([model(data.batch(range(s, min(s + batch_size, len(data)))))
                      for s in range(0, len(data), batch_size)])


def phases(data: PlannerSplit) -> Dict[str, torch.Tensor]:
    """Masks of the samples where the vehicle shows (launch: standing, then moving off; braking:
    the label slows to under 70 % of the speed over 2 s) and of cruising (within 10 % of the
    speed the 2 s hold, the negative control: there the vehicle's physics barely matters)."""
    t = data.tensors
    speed = t["speed"]
    final = t["waypoints"][:, -1, 0]
    horizon_s = 2.0
    return {
        "launch": (speed < 0.3) & (final > 0.5),
        "braking": (speed > 2.0) & (final < 0.7 * speed * horizon_s),
        "cruise": (speed > 2.0) & ((final - speed * horizon_s).abs() < 0.1 * speed * horizon_s),
    }


def open_loop(model: PlannerModel, data: PlannerSplit, groups: Dict[str, List[str]] = None) -> dict:
    """Waypoint L1 and final-displacement error over the split, per vehicle and per group of
    vehicles; and the longitudinal error of the last waypoint (|predicted x - expert's x|, m)
    on launch, braking and cruise samples."""
    pred = predict(model, data)
    error = pred - data.tensors["waypoints"]
    l1 = error.abs().mean(dim=(1, 2))
    fde = error[:, -1].norm(dim=1)
    longitudinal = error[:, -1, 0].abs()

    def figures(mask: torch.Tensor) -> dict:
        n = int(mask.sum())
        out = {"samples": n, "l1_m": float(l1[mask].mean()) if n else None,
               "fde_m": float(fde[mask].mean()) if n else None}
        for phase, m in phases(data).items():
            k = m & mask
            out[f"{phase}_samples"] = int(k.sum())
            out[f"{phase}_longitudinal_m"] = float(longitudinal[k].mean()) if int(k.sum()) else None
        return out

    everything = torch.ones(len(data), dtype=torch.bool)
    result = figures(everything)
    result["vehicles"] = {v: figures(torch.tensor([x == v for x in data.vehicles]))
                          for v in sorted(set(data.vehicles))}
    if groups:
        result["groups"] = {g: figures(torch.tensor([x in set(ids) for x in data.vehicles]))
                            for g, ids in groups.items()}
    return result


def save(model: PlannerModel, config: PlannerConfig, path: Path):
    """OUT (TorchScript) and OUT.ckpt (configuration and weights), each written atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    model.eval()
    for target, write in (
        (path, lambda p: torch.jit.script(model).save(str(p))),
        (path.with_suffix(".ckpt"), lambda p: torch.save({"config": asdict(config), "state": model.state_dict()}, p)),
    ):
        partial = target.with_name(target.name + ".partial")
        write(partial)
        os.replace(partial, target)
