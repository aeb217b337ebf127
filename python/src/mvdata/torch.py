"""A PyTorch Dataset over mvdata shards (`pip install './python[torch]'`). The physics vector
and its mask are the conditioning input of MVAdapt-style models.

    from torch.utils.data import DataLoader
    from mvdata.torch import MVDataset, collate
    loader = DataLoader(MVDataset("shards/", "train"), batch_size=32, shuffle=True, num_workers=4,
                        collate_fn=collate)

Each item is a dict of tensors (`sample_tensors`) plus the `waypoints` label and the `vehicle`
and `episode` names; `collate` stacks the tensors and lists the names. Worker processes open the
shard files for themselves (mvdata.shards).
"""
import os
from typing import Any, Dict, List, Mapping, Union

import numpy as np
import torch
from torch.utils.data import default_collate

from mvdata.jpeg import decode_jpeg
from mvdata.shards import ShardDataset

Item = Dict[str, Any]


class MVDataset(torch.utils.data.Dataset[Item]):
    """`camera=False` leaves the camera out (no JPEG decoded): for models that do not read it."""

    def __init__(self, root: Union[str, "os.PathLike[str]"], split: str = "train", camera: bool = True) -> None:
        self.shards = ShardDataset(root, split)
        self.camera = camera

    def __len__(self) -> int:
        return len(self.shards)

    def __getitem__(self, k: int) -> Item:
        s = self.shards[k]
        out: Item = sample_tensors(s, camera=self.camera)
        out["waypoints"] = torch.from_numpy(s["waypoints"].copy())
        out["vehicle"] = s["vehicle"]
        out["episode"] = s["episode"]
        return out


def sample_tensors(s: Mapping[str, Any], camera: bool = True) -> Dict[str, torch.Tensor]:
    """A sample's (or a policy observation's) model inputs as tensors: the same transform at
    training time and in closed-loop evaluation (python/examples/torch_policy.py). Without
    `camera`, no `rgb`."""
    out: Dict[str, torch.Tensor] = {}
    if camera:
        if "rgb" in s:
            rgb = s["rgb"]
        elif "rgb_jpeg" in s:
            rgb = decode_jpeg(s["rgb_jpeg"])
        else:
            raise KeyError(f"{s.get('episode', 'this sample')} has no camera (recorded with --no-camera); "
                           "read it with camera=False")
        if not rgb.flags.writeable:
            rgb = rgb.copy()
        out["rgb"] = torch.from_numpy(rgb).permute(2, 0, 1)     # uint8 [3, H, W]
    out.update({
        "lidar_bev": torch.from_numpy(np.divide(s["lidar_bev"], np.float32(5.0), dtype=np.float32)),  # TF++ scaling
        "target_point": torch.from_numpy(s["target_point"].copy()),
        "command": torch.tensor(s["command"] - 1),                         # RoadOption -> 0..5
        "speed": torch.tensor(s["speed"], dtype=torch.float32),
        "physics": torch.from_numpy(s["physics"].copy()),
        "physics_mask": torch.from_numpy(s["physics_mask"].astype(np.float32)),
        # The privileged light fields (a dataset made before them: no signal within 100 m).
        "light_state": torch.tensor(int(s.get("light_state", 0)), dtype=torch.long),
        "light_distance_m": torch.tensor(float(s.get("light_distance_m", 100.0)), dtype=torch.float32),
    })
    return out


def collate(items: List[Item]) -> Item:
    """A batch: each tensor field stacked along a new first dimension, every other field (the
    names) a list. In a DataLoader's worker, torch's `default_collate` stacks the tensors straight
    into shared memory, which is how they reach the main process (no second copy)."""
    if not items:
        raise ValueError("an empty batch")
    batch: Item = {}
    for key in items[0]:
        values = [item[key] for item in items]
        batch[key] = default_collate(values) if isinstance(values[0], torch.Tensor) else values
    return batch
