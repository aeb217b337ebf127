"""A shard split's privileged fields in memory, through the shard reader (mvdata.shards),
stacked as the planner's input tensors with the labels (docs/baselines.md)."""
from typing import Dict, List, Optional

import torch
from data import Split
from planner import planner_tensors

from mvdata.shards import ShardDataset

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
