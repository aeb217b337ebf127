"""The baselines' model family: one small waypoint model, TransFuser++ WP in miniature, with a
switch for how it sees the vehicle's physics (docs/baselines.md).

    scene encoder   LiDAR BEV [2, 256, 256] pooled to 1 m cells (and, with camera=True, the
                    camera) -> a CNN -> 8 x 8 spatial tokens; 8 learned waypoint queries, with the measurements
                    (target point, command, speed, and the next signal's state and distance:
                    the privileged light fields) added, attend to them -> 8 scene tokens
                    (one per future step, as the TF++ features MVAdapt takes)
    physics         none                 the scene tokens as they are (physics-blind)
                    concat               each scene token + an MLP of [token, physics, mask]
                    encoder+attention    an MLP physics encoder; its embedding (plus a step
                                         embedding) is the query of a transformer decoder whose
                                         keys and values are the scene tokens (MVAdapt)
    decoder         a GRU over the 8 fused tokens with the target point as extra input; each
                    output is the step to the next waypoint (TF++'s GRU decoder)

The forward takes the batch dict of `mvdata.torch.sample_tensors` (a leading batch dimension)
and returns waypoints [B, 8, 2] in the ego frame, so a scripted model drives in closed loop
through python/examples/torch_policy.py unchanged. It runs on whatever device its tensors are
on (`--device`).
"""
from typing import Dict

import torch
import torch.nn.functional as F
from torch import nn

PHYSICS_MODES = ("none", "concat", "encoder+attention")
COMMANDS = 6
LIGHT_STATES = 4
# Input scales: metres and m/s to about unit range.
TARGET_SCALE_M = 10.0
SPEED_SCALE_MPS = 10.0
LIGHT_SCALE_M = 50.0
POOLED_BEV_CELLS = 64
POOLED_CAMERA_WIDTH = 256


def conv_block(c_in: int, c_out: int, kernel: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, kernel, stride=2, padding=kernel // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class BevEncoder(nn.Module):
    """LiDAR BEV [B, 2, 256, 256] (0.25 m cells), or the same pooled to 1 m cells [B, 2, 64, 64]
    (`pool_bev`: training pools its whole dataset once) -> [B, 64, width] tokens (8 x 8 cells of
    8 m)."""

    def __init__(self, width: int):
        super().__init__()
        self.net = nn.Sequential(
            conv_block(2, 32, 5),       # 64 -> 32
            conv_block(32, 64, 3),      # 16
            conv_block(64, width, 3),   # 8
        )
        self.position = nn.Parameter(torch.zeros(1, 64, width))
        self.pooled_cells = POOLED_BEV_CELLS

    def forward(self, bev: torch.Tensor) -> torch.Tensor:
        if bev.shape[-1] != self.pooled_cells:
            bev = pool_bev(bev)
        x = self.net(bev)
        return x.flatten(2).transpose(1, 2) + self.position


def pool_camera(rgb: torch.Tensor) -> torch.Tensor:
    """The camera uint8 [B, 3, 256, 1024] as [0, 1] averages of 4 x 4 pixels: [B, 3, 64, 256]."""
    return F.avg_pool2d(rgb.float() / 255.0, 4)


def pool_bev(bev: torch.Tensor) -> torch.Tensor:
    """The BEV grid [B, 2, 256, 256] averaged over 4 x 4 cells: [B, 2, 64, 64] (1 m cells)."""
    return F.avg_pool2d(bev, 4)


class CameraEncoder(nn.Module):
    """Camera uint8 [B, 3, 256, 1024], or the same pooled to [B, 3, 64, 256] in [0, 1]
    (`pool_camera`: training pools its dataset once) -> [B, 16, width] tokens (a 2 x 8 grid)."""

    def __init__(self, width: int):
        super().__init__()
        self.net = nn.Sequential(
            conv_block(3, 32, 5),       # pooled to 64 x 256 -> 32 x 128
            conv_block(32, 64, 3),      # 16 x 64
            conv_block(64, 96, 3),      # 8 x 32
            conv_block(96, width, 3),   # 4 x 16
        )
        self.position = nn.Parameter(torch.zeros(1, 16, width))
        self.pooled_width = POOLED_CAMERA_WIDTH

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        x = pool_camera(rgb) if rgb.shape[-1] != self.pooled_width else rgb.float()
        x = F.avg_pool2d(self.net(x), 2)
        return x.flatten(2).transpose(1, 2) + self.position


class NoPhysics(nn.Module):
    def forward(self, scene: torch.Tensor, physics: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        return scene


class ConcatPhysics(nn.Module):
    """Each scene token plus an MLP of the token concatenated with the physics vector."""

    def __init__(self, width: int, physics_dim: int):
        super().__init__()
        self.mlp = nn.Sequential(
            nn.Linear(width + 2 * physics_dim, width), nn.ReLU(inplace=True), nn.Linear(width, width)
        )

    def forward(self, scene: torch.Tensor, physics: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        p = torch.cat([physics * mask, mask], dim=1).unsqueeze(1).expand(-1, scene.shape[1], -1)
        return scene + self.mlp(torch.cat([scene, p], dim=2))


class PhysicsAttention(nn.Module):
    """MVAdapt's fusion: an MLP physics encoder; its embedding, one query per future step, attends
    to the scene tokens (keys and values) through a transformer decoder."""

    def __init__(self, width: int, physics_dim: int, layers: int, heads: int, feedforward: int, steps: int):
        super().__init__()
        self.encoder = nn.Sequential(
            nn.Linear(2 * physics_dim, width), nn.ReLU(inplace=True),
            nn.Linear(width, width), nn.ReLU(inplace=True),
            nn.Linear(width, width),
        )
        self.step = nn.Parameter(torch.zeros(1, steps, width))
        layer = nn.TransformerDecoderLayer(width, heads, feedforward, dropout=0.0, batch_first=True)
        self.decoder = nn.TransformerDecoder(layer, layers)

    def forward(self, scene: torch.Tensor, physics: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        embedding = self.encoder(torch.cat([physics * mask, mask], dim=1))
        query = embedding.unsqueeze(1) + self.step
        return self.decoder(query, scene)


class WaypointModel(nn.Module):
    def __init__(
        self,
        physics: str = "none",
        physics_dim: int = 45,
        camera: bool = False,
        width: int = 128,
        steps: int = 8,
        layers: int = 4,
        heads: int = 8,
        feedforward: int = 512,
    ):
        super().__init__()
        if physics not in PHYSICS_MODES:
            raise ValueError(f"physics must be one of {PHYSICS_MODES}, not {physics!r}")
        self.physics_mode = physics
        self.uses_camera = camera
        self.physics_dim = physics_dim
        self.commands = COMMANDS
        self.light_states = LIGHT_STATES
        self.target_scale_m = TARGET_SCALE_M
        self.speed_scale_mps = SPEED_SCALE_MPS
        self.light_scale_m = LIGHT_SCALE_M
        self.bev = BevEncoder(width)
        self.camera = CameraEncoder(width) if camera else None
        self.measurements = nn.Sequential(nn.Linear(4 + COMMANDS + LIGHT_STATES, width), nn.ReLU(inplace=True),
                                          nn.Linear(width, width))
        self.queries = nn.Parameter(torch.randn(1, steps, width) * 0.02)
        scene_layer = nn.TransformerDecoderLayer(width, 4, 2 * width, dropout=0.0, batch_first=True)
        self.scene = nn.TransformerDecoder(scene_layer, 1)
        if physics == "none":
            self.fusion = NoPhysics()
        elif physics == "concat":
            self.fusion = ConcatPhysics(width, physics_dim)
        else:
            self.fusion = PhysicsAttention(width, physics_dim, layers, heads, feedforward, steps)
        self.gru = nn.GRU(width + 2, width, batch_first=True)
        self.head = nn.Linear(width, 2)

    def forward(self, batch: Dict[str, torch.Tensor]) -> torch.Tensor:
        target = batch["target_point"] / self.target_scale_m
        command = F.one_hot(batch["command"].long().clamp(0, self.commands - 1), self.commands).float()
        speed = (batch["speed"] / self.speed_scale_mps).unsqueeze(1)
        light = F.one_hot(batch["light_state"].long().clamp(0, self.light_states - 1), self.light_states).float()
        light_distance = (batch["light_distance_m"] / self.light_scale_m).unsqueeze(1)
        measured = self.measurements(torch.cat([target, speed, command, light, light_distance], dim=1))
        tokens = self.bev(batch["lidar_bev"])
        camera = self.camera
        if camera is not None:
            tokens = torch.cat([tokens, camera(batch["rgb"])], dim=1)
        scene = self.scene(self.queries + measured.unsqueeze(1), tokens)
        fused = self.fusion(scene, batch["physics"], batch["physics_mask"])
        target_steps = target.unsqueeze(1).expand(-1, fused.shape[1], -1)
        out, _ = self.gru(torch.cat([fused, target_steps], dim=2))
        return torch.cumsum(self.head(out), dim=1)

