"""A shard split's privileged fields in memory, through the shard reader (python/mvdata_shards.py),
stacked as the planner's input tensors with the labels (docs/baselines.md)."""
import os
import sys
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from mvdata_shards import ShardDataset  # noqa: E402

from planner import planner_tensors  # noqa: E402


@dataclass
class PlannerSplit:
    """Samples of one split: planner inputs and labels as stacked tensors, ids as lists."""

    tensors: Dict[str, torch.Tensor]
    vehicles: List[str]
    episodes: List[str]
    physics_names: List[str] = field(default_factory=list)

    def __len__(self):
        return len(self.vehicles)

    def subset(self, indices) -> "PlannerSplit":
        idx = torch.as_tensor(indices, dtype=torch.long)
        return PlannerSplit({k: v[idx] for k, v in self.tensors.items()},
                            [self.vehicles[i] for i in idx.tolist()], [self.episodes[i] for i in idx.tolist()],
                            self.physics_names)

    def of_vehicles(self, vehicles) -> "PlannerSplit":
        keep = set(vehicles)
        return self.subset([i for i, v in enumerate(self.vehicles) if v in keep])

    def batch(self, indices, device="cpu") -> Dict[str, torch.Tensor]:
        idx = torch.as_tensor(indices, dtype=torch.long)
        return {k: v[idx].to(device) for k, v in self.tensors.items()}


def load_planner_split(root, split, oracle: Optional[Dict[str, List[float]]] = None) -> PlannerSplit:
    """Every sample of `split` with its privileged fields (a dataset made from episodes recorded
    before `/privileged` has none: that is an error naming the split)."""
    dataset = ShardDataset(root, split)
    columns: Dict[str, list] = {}
    vehicles, episodes = [], []
    for s in dataset.stream():
        if "actors" not in s:
            raise ValueError(f"{root}: split {split!r} has samples without the privileged fields "
                             "(episodes recorded before /privileged); collect them again")
        t = planner_tensors(s, oracle)
        t["waypoints"] = torch.from_numpy(s["waypoints"].copy())
        for k, v in t.items():
            columns.setdefault(k, []).append(v)
        vehicles.append(s["vehicle"])
        episodes.append(s["episode"])
    if not vehicles:
        raise ValueError(f"{root}: split {split!r} has no samples")
    tensors = {k: torch.stack(v) for k, v in columns.items()}
    return PlannerSplit(tensors, vehicles, episodes, dataset.physics_names)
