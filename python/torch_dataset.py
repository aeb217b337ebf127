"""A PyTorch Dataset over mvdata shards (an example: it needs torch and Pillow; the tests run it
with Debian's python3-torch and python3-pil for the system Python). The physics vector and its
mask are the conditioning input of MVAdapt-style models.

    from torch.utils.data import DataLoader
    loader = DataLoader(MVDataset("shards/", "train"), batch_size=32, shuffle=True, num_workers=4)
"""
import io

import numpy as np
import torch
from PIL import Image


class MVDataset(torch.utils.data.Dataset):
    """`camera=False` leaves the camera out (no JPEG decoded): for models that do not read it."""

    def __init__(self, root, split="train", camera=True):
        # The shard reader (zstandard) only for datasets: `sample_tensors` does without it.
        from mvdata_shards import ShardDataset

        self.shards = ShardDataset(root, split)
        self.camera = camera

    def __len__(self):
        return len(self.shards)

    def __getitem__(self, k):
        s = self.shards[k]
        out = sample_tensors(s, camera=self.camera)
        out["waypoints"] = torch.from_numpy(s["waypoints"].copy())
        out["vehicle"] = s["vehicle"]
        out["episode"] = s["episode"]
        return out


def sample_tensors(s, camera=True):
    """A sample's (or a policy observation's) model inputs as tensors: the same transform at
    training time and in closed-loop evaluation (python/examples/torch_policy.py). Without
    `camera`, no `rgb`."""
    out = {}
    if camera:
        if "rgb_jpeg" not in s:
            raise KeyError(f"{s.get('episode', 'this sample')} has no camera (recorded with --no-camera); "
                           "read it with camera=False")
        rgb = np.asarray(Image.open(io.BytesIO(s["rgb_jpeg"])).convert("RGB"))
        out["rgb"] = torch.from_numpy(rgb.copy()).permute(2, 0, 1)     # uint8 [3, H, W]
    out.update({
        "lidar_bev": torch.from_numpy(s["lidar_bev"].astype(np.float32) / 5.0),  # TF++ scaling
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
