"""The privileged planner family (docs/baselines.md): a PlanT-like model that reads no sensor,
only the privileged fields of a sample (the road users, the route, the next signal, its speed
and the lane's limit), with a switch for how it sees the vehicle.

    tokens        ego (speed, speed limit, target point, command), light (state, distance),
                  8 route tokens (8 route points each), 32 road users (x, y, heading, speed,
                  size, kind, braking), masked where absent
    encoder       a transformer encoder over the tokens
    conditioning  none        the ego token as it comes out (physics-blind)
                  concat      an MLP of [ego token, physics, mask]
                  shuffled    the same model, trained on another vehicle's physics (a control:
                              physics that says nothing about the motion must not help)
                  oracle      an MLP of [ego token, capability] (launch, brake, cruise cap,
                              turning radius from the profile: an upper bound)
                  attention   MVAdapt's fusion: an MLP physics encoder whose embedding, one
                              query per future step, attends to the encoder's tokens
    decoder       8 step queries through a GRU; each output is the step to the next waypoint

The forward takes the batch dict of `planner_tensors` (a leading batch dimension) and returns
waypoints [B, 8, 2] in the ego frame, 0.25 s apart, as the shards' labels.
"""
from typing import Dict, List

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

CONDITIONINGS = ("none", "concat", "shuffled", "oracle", "attention")
ROUTE_POINTS = 64
ROUTE_TOKENS = 8
ACTORS = 32
COMMANDS = 6
LIGHT_STATES = 4
ORACLE_FEATURES = ("launch_mps2", "brake_mps2", "cruise_cap_mps", "turn_radius_m")
# Input scales: metres and m/s to about unit range.
POSITION_SCALE_M = 20.0
SPEED_SCALE_MPS = 10.0
SIZE_SCALE_M = 5.0
LIGHT_SCALE_M = 50.0


def planner_tensors(s: dict, oracle: Dict[str, List[float]] = None) -> Dict[str, torch.Tensor]:
    """A sample's (or a policy observation's) planner inputs as tensors: the same transform in
    training and in closed-loop evaluation. `oracle` maps vehicle ids to their normalised
    capability (only the oracle model reads it)."""
    route = np.zeros((ROUTE_POINTS, 2), np.float32)
    r = np.asarray(s["route"], np.float32).reshape(-1, 2)[:ROUTE_POINTS]
    if len(r):
        route[: len(r)] = r
        route[len(r):] = r[-1]          # past the route's end: its last point
    out = {
        "actors": torch.from_numpy(np.asarray(s["actors"], np.float32).copy()),
        "actors_mask": torch.from_numpy(np.asarray(s["actors_mask"], np.float32).copy()),
        "route": torch.from_numpy(route),
        "light_state": torch.tensor(int(s["light_state"]), dtype=torch.long),
        "light_distance_m": torch.tensor(float(s["light_distance_m"]), dtype=torch.float32),
        "speed": torch.tensor(float(s["speed"]), dtype=torch.float32),
        "speed_limit_mps": torch.tensor(float(s["speed_limit_mps"]), dtype=torch.float32),
        "target_point": torch.from_numpy(np.asarray(s["target_point"], np.float32).copy()),
        "command": torch.tensor(int(s["command"]) - 1, dtype=torch.long),
        "physics": torch.from_numpy(np.asarray(s["physics"], np.float32).copy()),
        "physics_mask": torch.from_numpy(np.asarray(s["physics_mask"], np.float32).copy()),
    }
    features = (oracle or {}).get(s["vehicle"])
    out["oracle"] = torch.tensor(features if features is not None else [0.0] * len(ORACLE_FEATURES),
                                 dtype=torch.float32)
    return out


class Tokens(nn.Module):
    """The scene as tokens [B, 2 + 8 + 32, width] and their padding mask [B, 42] (True: absent)."""

    def __init__(self, width: int):
        super().__init__()
        self.ego = nn.Linear(4 + COMMANDS, width)
        self.light_state = nn.Embedding(LIGHT_STATES, width)
        self.light_distance = nn.Linear(1, width)
        self.route = nn.Linear(2 * ROUTE_POINTS // ROUTE_TOKENS, width)
        self.route_position = nn.Parameter(torch.zeros(1, ROUTE_TOKENS, width))
        self.actor = nn.Linear(9 + 3, width)
        self.kind = nn.Parameter(torch.zeros(1, 4, width))   # ego, light, route, road user

    def forward(self, b: Dict[str, torch.Tensor]):
        n = b["speed"].shape[0]
        command = F.one_hot(b["command"].clamp(0, COMMANDS - 1), COMMANDS).float()
        ego = self.ego(torch.cat([
            (b["speed"] / SPEED_SCALE_MPS).unsqueeze(1),
            (b["speed_limit_mps"] / SPEED_SCALE_MPS).unsqueeze(1),
            b["target_point"] / POSITION_SCALE_M,
            command,
        ], dim=1)).unsqueeze(1)
        light = (self.light_state(b["light_state"].clamp(0, LIGHT_STATES - 1))
                 + self.light_distance((b["light_distance_m"] / LIGHT_SCALE_M).unsqueeze(1))).unsqueeze(1)
        route = self.route((b["route"] / POSITION_SCALE_M).reshape(n, ROUTE_TOKENS, -1)) + self.route_position
        a = b["actors"]
        kind = F.one_hot(a[..., 6].long().clamp(1, 3) - 1, 3).float()
        actors = self.actor(torch.cat([
            a[..., 0:2] / POSITION_SCALE_M,
            torch.cos(a[..., 2:3]), torch.sin(a[..., 2:3]),
            a[..., 3:4] / SPEED_SCALE_MPS,
            a[..., 4:6] / SIZE_SCALE_M,
            a[..., 7:8],
            (a[..., 0:1].abs() + a[..., 1:2].abs()) / (4 * POSITION_SCALE_M),
            kind,
        ], dim=-1))
        tokens = torch.cat([ego + self.kind[:, 0:1], light + self.kind[:, 1:2],
                            route + self.kind[:, 2:3], actors + self.kind[:, 3:4]], dim=1)
        present = torch.ones(n, 2 + ROUTE_TOKENS, dtype=torch.bool, device=tokens.device)
        absent = torch.cat([~present, b["actors_mask"] < 0.5], dim=1)
        return tokens, absent


class PlannerModel(nn.Module):
    def __init__(self, conditioning: str = "none", physics_dim: int = 53, width: int = 96, layers: int = 2,
                 heads: int = 4, feedforward: int = 192, steps: int = 8):
        super().__init__()
        if conditioning not in CONDITIONINGS:
            raise ValueError(f"conditioning must be one of {CONDITIONINGS}, not {conditioning!r}")
        self.conditioning = conditioning
        self.uses_oracle = conditioning == "oracle"
        self.uses_camera = False
        self.physics_dim = physics_dim
        self.tokens = Tokens(width)
        layer = nn.TransformerEncoderLayer(width, heads, feedforward, dropout=0.0, batch_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers)
        if conditioning in ("concat", "shuffled"):
            extra = 2 * physics_dim
        elif conditioning == "oracle":
            extra = len(ORACLE_FEATURES)
        else:
            extra = 0
        self.fuse = nn.Sequential(nn.Linear(width + extra, width), nn.ReLU(), nn.Linear(width, width))
        self.step = nn.Parameter(torch.randn(1, steps, width) * 0.02)
        # Built for every conditioning (TorchScript compiles every branch); only attention
        # uses them, and `parameters_used` leaves them out of the other models' counts.
        self.physics = nn.Sequential(nn.Linear(2 * physics_dim, width), nn.ReLU(), nn.Linear(width, width),
                                     nn.ReLU(), nn.Linear(width, width))
        cross = nn.TransformerDecoderLayer(width, heads, feedforward, dropout=0.0, batch_first=True)
        self.cross = nn.TransformerDecoder(cross, layers)
        self.gru = nn.GRU(width, width, batch_first=True)
        self.head = nn.Linear(width, 2)

    def parameters_used(self) -> int:
        unused = () if self.conditioning == "attention" else (self.physics, self.cross)
        skip = {id(p) for m in unused for p in m.parameters()}
        return sum(p.numel() for p in self.parameters() if id(p) not in skip)

    def forward(self, b: Dict[str, torch.Tensor]) -> torch.Tensor:
        tokens, absent = self.tokens(b)
        encoded = self.encoder(tokens, src_key_padding_mask=absent)
        ego = encoded[:, 0]
        physics = torch.cat([b["physics"] * b["physics_mask"], b["physics_mask"]], dim=1)
        if self.conditioning in ("concat", "shuffled"):
            h = self.fuse(torch.cat([ego, physics], dim=1))
        elif self.conditioning == "oracle":
            h = self.fuse(torch.cat([ego, b["oracle"]], dim=1))
        else:
            h = self.fuse(ego)
        queries = h.unsqueeze(1) + self.step
        if self.conditioning == "attention":
            queries = self.cross(self.physics(physics).unsqueeze(1) + queries, encoded,
                                 memory_key_padding_mask=absent)
        out, _ = self.gru(queries)
        return torch.cumsum(self.head(out), dim=1)
