"""Counterfactual sweeps (docs/baselines.md): the same recorded observations with each test
vehicle's physics, so that only the physics differs.
- Launch: observations where the expert stands at a green light (or none within 100 m) with
  nothing in its path for 15 m and moves off; the predicted distance in 2 s (the last
  waypoint), averaged over them.
- Braking onset: observations approaching a red light 3-60 m ahead with nothing in the path
  before it; the share of them on which the model slows (its waypoint at 1 s short of 0.95 of
  the distance the speed covers): a vehicle that must start braking earlier brakes on more.
A model that uses the physics ranks the vehicles as the expert does (Spearman's rho against
the expert's own figures on the canonical road, `mvcollect vehicles --json`'s `probe`: its
launch distance in 2 s and how far before a red light it starts braking); a physics-blind one
predicts the same for all."""
from typing import Dict, List

import numpy as np
import torch
from planner import ORACLE_FEATURES, POSITION_SCALE_M

SLOWING_SHARE = 0.95
MAX_SET = 128
# Columns of the planner's road-user features (planner.planner_tensors).
ALONG, IN_PATH = 11, 13


def clear_path_m(b: Dict[str, torch.Tensor]) -> torch.Tensor:
    """Per observation, the distance along the route to the nearest road user in the path
    (100 when none), m."""
    a = b["actors"]
    in_path = (a[..., IN_PATH] > 0.5) & (b["actors_mask"] > 0.5) & (a[..., ALONG] > 0)
    along = torch.where(in_path, a[..., ALONG] * POSITION_SCALE_M, torch.full_like(a[..., ALONG], 100.0))
    return along.min(dim=1).values


def launch_set(t: Dict[str, torch.Tensor]) -> torch.Tensor:
    """Indices of standing observations at a green light or none, the path clear for 15 m,
    where the expert moved off (at most MAX_SET, evenly spread)."""
    ok = ((t["speed"] < 0.3) & ((t["light_state"] == 1) | (t["light_state"] == 0))
          & (clear_path_m(t) > 15.0) & (t["waypoints"][:, -1, 0] > 0.5))
    return spread(ok.nonzero().flatten())


def approach_set(t: Dict[str, torch.Tensor]) -> torch.Tensor:
    """Indices of observations moving toward a red light 3-60 m ahead with the path clear to
    10 m past it (at most MAX_SET, evenly spread)."""
    d = t["light_distance_m"]
    ok = (t["light_state"] == 3) & (d > 3.0) & (d < 60.0) & (clear_path_m(t) > d + 10.0) & (t["speed"] > 2.0)
    return spread(ok.nonzero().flatten())


def spread(indices: torch.Tensor) -> torch.Tensor:
    if len(indices) <= MAX_SET:
        return indices
    return indices[torch.linspace(0, len(indices) - 1, MAX_SET).long()]


def with_vehicle(batch: Dict[str, torch.Tensor], vehicle: dict) -> Dict[str, torch.Tensor]:
    """The batch with every observation's physics (and oracle features) the vehicle's."""
    out = dict(batch)
    n = batch["speed"].shape[0]
    for key, default in (("physics", None), ("physics_mask", None), ("physics_log", None),
                         ("oracle", [0.0] * len(ORACLE_FEATURES))):
        value = torch.as_tensor(vehicle.get(key, default), dtype=torch.float32)
        out[key] = value.unsqueeze(0).expand(n, -1)
    return out


@torch.no_grad()
def sweep(model, tensors: Dict[str, torch.Tensor], vehicles: Dict[str, dict]) -> dict:
    """Per vehicle id: the mean predicted launch distance in 2 s (m) and the share of
    approaches braked for, on the launch and approach observations of `tensors` (a split's
    stacked planner inputs); and how many observations each set has."""
    model.eval()
    launch_idx, approach_idx = launch_set(tensors), approach_set(tensors)
    launches = {k: v[launch_idx] for k, v in tensors.items()}
    approaches = {k: v[approach_idx] for k, v in tensors.items()}
    out = {}
    for vid, vehicle in vehicles.items():
        launch = float(model(with_vehicle(launches, vehicle))[:, -1, 0].mean()) if len(launch_idx) else float("nan")
        braking = float("nan")
        if len(approach_idx):
            one_s = model(with_vehicle(approaches, vehicle))[:, 3, 0]
            braking = float((one_s < SLOWING_SHARE * approaches["speed"]).float().mean())
        out[vid] = {"launch_2s_m": launch, "braking_share": braking}
    return {"vehicles": out, "launch_observations": int(len(launch_idx)),
            "approach_observations": int(len(approach_idx))}


def spearman(a: List[float], b: List[float]) -> float:
    """Spearman's rank correlation (average ranks for ties); NaN when either side is constant."""
    def ranks(x):
        x = np.asarray(x, dtype=np.float64)
        order = np.argsort(x, kind="mergesort")
        r = np.empty(len(x))
        r[order] = np.arange(len(x))
        for v in np.unique(x):
            tie = x == v
            r[tie] = r[tie].mean()
        return r
    ra, rb = ranks(a), ranks(b)
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])
