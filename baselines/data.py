"""A shard split in memory, read through `mvdata.torch` (the loader any trainer of our
shards would use), with the BEV grid pooled once to the model's 1 m cells."""
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import torch
from model import pool_bev, pool_camera

from mvdata.torch import MVDataset

TENSOR_FIELDS = ("lidar_bev", "target_point", "command", "speed", "physics", "physics_mask", "light_state",
                 "light_distance_m", "waypoints")
# Pooled once when the split is read (the model pools raw inputs the same way): the BEV to 1 m
# cells, the camera to a quarter of its size, kept as float16 (100 KB a sample).
POOLED = {"lidar_bev": pool_bev, "rgb": lambda rgb: pool_camera(rgb).half()}


@dataclass
class Split:
    """Samples of one split: model inputs and labels as stacked tensors, ids as lists."""

    tensors: Dict[str, torch.Tensor]
    vehicles: List[str]
    episodes: List[str]
    physics_names: List[str] = field(default_factory=list)

    def __len__(self):
        return len(self.vehicles)

    def subset(self, indices) -> "Split":
        idx = torch.as_tensor(indices, dtype=torch.long)
        return Split(
            {k: v[idx] for k, v in self.tensors.items()},
            [self.vehicles[i] for i in idx.tolist()],
            [self.episodes[i] for i in idx.tolist()],
            self.physics_names,
        )

    def of_vehicles(self, vehicles) -> "Split":
        keep = set(vehicles)
        return self.subset([i for i, v in enumerate(self.vehicles) if v in keep])

    def batch(self, indices, device="cpu") -> Dict[str, torch.Tensor]:
        idx = torch.as_tensor(indices, dtype=torch.long)
        return {k: v[idx].to(device) for k, v in self.tensors.items()}


def load_split(root, split, vehicles: Optional[List[str]] = None, camera=False, chunk=256) -> Split:
    """Every sample of `split` (or of `vehicles` only); the camera only with `camera`."""
    dataset = MVDataset(root, split, camera=camera)
    keep = set(vehicles) if vehicles else None
    fields = TENSOR_FIELDS + (("rgb",) if camera else ())
    columns = {k: [] for k in fields}
    ids, episodes, pending = [], [], []

    def flush():
        if not pending:
            return
        for k in fields:
            stacked = torch.stack([s[k] for s in pending])
            columns[k].append(POOLED[k](stacked) if k in POOLED else stacked)
        pending.clear()

    for k in range(len(dataset)):
        s = dataset[k]
        if keep is not None and s["vehicle"] not in keep:
            continue
        ids.append(s["vehicle"])
        episodes.append(s["episode"])
        pending.append(s)
        if len(pending) >= chunk:
            flush()
    flush()
    if not ids:
        raise ValueError(f"{root}: split {split!r} has no samples" + (f" of {sorted(keep)}" if keep else ""))
    tensors = {k: torch.cat(v) for k, v in columns.items()}
    return Split(tensors, ids, episodes, dataset.shards.physics_names)
