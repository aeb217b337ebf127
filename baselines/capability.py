"""The capability encoder (docs/baselines.md): an MLP from a vehicle's physics vector (as the
planners see it: normalised with the dataset's bounds, its mask and its log scale) to the four
capability figures of the oracle (launch, brake, cruise cap, turning radius; normalised as the
oracle's), trained on thousands of sampled profiles: `mvcollect vehicles --json` computes
their figures from each profile alone, so it needs no driving. The encoder variant of the
planners takes it frozen."""
from typing import Dict, List, Tuple

import numpy as np
import torch
from planner import ORACLE_FEATURES, log_scale, mlp

WIDTH = 128


def normalise(raw: np.ndarray, mask: np.ndarray, lo: List[float], hi: List[float]) -> np.ndarray:
    """mvprep's min-max normalisation: padded entries 0, a dimension whose bounds are equal 0."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    span = hi - lo
    out = np.where(span > 0, (raw - lo) / np.where(span > 0, span, 1.0), 0.0)
    return (out * mask).astype(np.float32)


def inputs(listing: List[dict], bounds: dict) -> torch.Tensor:
    """The encoder's input rows [N, 3 D] of `mvcollect vehicles --json` entries: [physics x mask,
    mask, log scale x mask], as `PlannerModel.forward` builds them."""
    raw = np.asarray([v["physics_vector"] for v in listing], np.float64)
    mask = np.asarray([v["physics_mask"] for v in listing], np.float32)
    norm = normalise(raw, mask, bounds["min"], bounds["max"])
    logs = log_scale(raw.astype(np.float32)) * mask
    return torch.from_numpy(np.concatenate([norm * mask, mask, logs], axis=1))


def targets(listing: List[dict], oracle_range: Tuple[dict, dict]) -> torch.Tensor:
    lo, hi = oracle_range
    return torch.tensor([[(v["oracle"][k] - lo[k]) / max(hi[k] - lo[k], 1e-9) for k in ORACLE_FEATURES]
                         for v in listing], dtype=torch.float32)


def r_squared(pred: torch.Tensor, true: torch.Tensor) -> Dict[str, float]:
    out = {}
    for j, k in enumerate(ORACLE_FEATURES):
        residual = ((pred[:, j] - true[:, j]) ** 2).sum()
        total = ((true[:, j] - true[:, j].mean()) ** 2).sum()
        out[k] = float(1 - residual / total) if total > 0 else None
    return out


def fit(listing: List[dict], bounds: dict, oracle_range: Tuple[dict, dict], physics_dim: int,
        steps: int = 3000, seed: int = 0) -> Tuple[torch.nn.Module, dict]:
    """The encoder trained on `listing` (a tenth held back to measure it): MSE, Adam, cosine
    schedule; with its R² per figure on the held-back profiles."""
    x, y = inputs(listing, bounds), targets(listing, oracle_range)
    g = torch.Generator().manual_seed(seed)
    order = torch.randperm(len(x), generator=g)
    held = order[: len(x) // 10]
    train = order[len(x) // 10:]
    torch.manual_seed(seed)
    model = mlp(3 * physics_dim, WIDTH, len(ORACLE_FEATURES))
    optimizer = torch.optim.Adam(model.parameters(), lr=2e-3)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, steps)
    for _ in range(steps):
        idx = train[torch.randint(len(train), (256,), generator=g)]
        loss = ((model(x[idx]) - y[idx]) ** 2).mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        schedule.step()
    model.eval()
    with torch.no_grad():
        fit_r2 = r_squared(model(x[held]), y[held])
    return model, {"profiles": len(x), "held_back": len(held), "steps": steps, "r2_held_back": fit_r2}


@torch.no_grad()
def accuracy(model: torch.nn.Module, listing: List[dict], bounds: dict, oracle_range: Tuple[dict, dict]) -> dict:
    """R² per figure, and each vehicle's predicted and true figures (normalised)."""
    x, y = inputs(listing, bounds), targets(listing, oracle_range)
    pred = model(x)
    return {"r2": r_squared(pred, y),
            "vehicles": {v["id"]: {"predicted": pred[i].tolist(), "true": y[i].tolist()} for i, v in enumerate(listing)}}
