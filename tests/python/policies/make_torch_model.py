#!/usr/bin/env python3
"""Writes a small TorchScript waypoint model for the closed-loop test of
python/examples/torch_policy.py: it reads the batch dict of `mvdata.torch.sample_tensors`
(camera, LiDAR BEV, target point, command, speed, physics), and answers 8 waypoints 0.25 s apart
toward the target point at 5 m/s. Untrained: the test checks the path from an
observation through the model to the controller, not driving skill.

    make_torch_model.py OUT.pt
"""
import sys
from typing import Dict

import torch


class TowardTarget(torch.nn.Module):
    def forward(self, batch: Dict[str, torch.Tensor]) -> torch.Tensor:
        # Every input is read, as a real model's would be (shapes checked by the ops).
        rgb = batch["rgb"].float().mean() * 0.0
        bev = batch["lidar_bev"].mean() * 0.0
        physics = (batch["physics"] * batch["physics_mask"]).sum() * 0.0
        tp = batch["target_point"]                       # [B, 2]
        direction = tp / torch.linalg.norm(tp, dim=1, keepdim=True).clamp(min=1e-3)
        step_m = 5.0 * 0.25 + rgb + bev + physics + batch["speed"].unsqueeze(1) * 0.0
        steps = torch.arange(1, 9, dtype=torch.float32).unsqueeze(0)   # [1, 8]
        return direction.unsqueeze(1) * (steps * step_m).unsqueeze(2)  # [B, 8, 2]


if __name__ == "__main__":
    torch.jit.save(torch.jit.script(TowardTarget()), sys.argv[1])
