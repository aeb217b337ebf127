"""Counterfactual sweeps (docs/baselines.md): the same observations with each test vehicle's
physics. Two canonical scenes, the ones `mvcollect vehicles --json` drives the expert through
(`probe`: sim/src/probe.rs): a straight road at 50 km/h with nothing on it,
- launch: standing, no signal ahead; the predicted distance in 2 s (the last waypoint);
- braking onset: at 5 m/s toward a red light at 1-40 m; the onset is the farthest distance at
  which the model slows (its waypoint at 1 s short of 0.95 x 5 m).
A model that uses the physics ranks the vehicles as the expert does (Spearman's rho against the
expert's own figures); a physics-blind one predicts the same for all."""
from typing import Dict, List

import numpy as np
import torch

from planner import ACTORS, ORACLE_FEATURES, ROUTE_POINTS

LIMIT_MPS = 13.89
APPROACH_MPS = 5.0
ONSET_SHARE = 0.95
DISTANCES_M = np.arange(1.0, 40.01, 0.5)


def scene(count: int, speed_mps: float, light_state: int, light_distance_m: float) -> Dict[str, torch.Tensor]:
    """`count` copies of the canonical scene (physics left to the caller)."""
    route = torch.zeros(count, ROUTE_POINTS, 2)
    route[:, :, 0] = torch.arange(ROUTE_POINTS, dtype=torch.float32)
    return {
        "actors": torch.zeros(count, ACTORS, 8),
        "actors_mask": torch.zeros(count, ACTORS),
        "route": route,
        "light_state": torch.full((count,), light_state, dtype=torch.long),
        "light_distance_m": torch.full((count,), light_distance_m),
        "speed": torch.full((count,), speed_mps),
        "speed_limit_mps": torch.full((count,), LIMIT_MPS),
        "target_point": torch.tensor([[25.0, 0.0]]).repeat(count, 1),
        "command": torch.full((count,), 3, dtype=torch.long),   # lane follow (RoadOption 4)
    }


def with_vehicles(batch: Dict[str, torch.Tensor], vehicles: Dict[str, dict]) -> Dict[str, torch.Tensor]:
    """The scene once per vehicle, with its normalised physics, mask and oracle features."""
    out = dict(batch)
    out["physics"] = torch.stack([torch.as_tensor(v["physics"], dtype=torch.float32) for v in vehicles.values()])
    out["physics_mask"] = torch.stack([torch.as_tensor(v["physics_mask"], dtype=torch.float32)
                                       for v in vehicles.values()])
    out["oracle"] = torch.stack([torch.as_tensor(v.get("oracle", [0.0] * len(ORACLE_FEATURES)),
                                                 dtype=torch.float32) for v in vehicles.values()])
    return out


@torch.no_grad()
def sweep(model, vehicles: Dict[str, dict]) -> Dict[str, Dict[str, float]]:
    """Per vehicle id: the predicted launch distance in 2 s and braking onset, m."""
    model.eval()
    n = len(vehicles)
    launch = model(with_vehicles(scene(n, 0.0, 0, 100.0), vehicles))[:, -1, 0]
    onset = torch.zeros(n)
    for d in DISTANCES_M:
        one_s = model(with_vehicles(scene(n, APPROACH_MPS, 3, float(d)), vehicles))[:, 3, 0]
        slows = one_s < ONSET_SHARE * APPROACH_MPS
        onset = torch.where(slows, torch.full_like(onset, float(d)), onset)
    return {vid: {"launch_2s_m": float(launch[i]), "braking_onset_m": float(onset[i])}
            for i, vid in enumerate(vehicles)}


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
