"""A shard split's privileged fields in memory, through the shard reader (python/mvdata_shards.py),
stacked as the planner's input tensors with the labels (docs/baselines.md)."""
import os
import sys
from typing import Dict, List, Optional

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from mvdata_shards import ShardDataset  # noqa: E402

from data import Split  # noqa: E402
from planner import planner_tensors  # noqa: E402


# The same container as the LiDAR models' split: tensors with their vehicle and episode ids.
PlannerSplit = Split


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
