"""The privileged planner family (docs/baselines.md): a PlanT-like model that reads no sensor,
only the privileged fields of a sample (the road users, the route, the next signal, its speed
and the lane's limit), with a switch for how it sees the vehicle. Sized to train in about a
minute on 2 CPU cores.

    tokens        8 route tokens (8 route points each) and 32 road users (x, y, heading, speed,
                  size, kind, braking, and where they are along and beside the route), each
                  embedded by an MLP; road users max-pooled over those present
    scene         an MLP of [ego (speed, speed limit, target point, command), light (state,
                  distance), route tokens, pooled road users]
    conditioning  none        the scene as it is (physics-blind)
                  concat      the physics vector and its mask join the scene MLP's input
                  shuffled    the same model, trained on another vehicle's physics (a control:
                              physics that says nothing about the motion must not help)
                  oracle      the capability (launch, brake, cruise cap, turning radius from
                              the profile) joins instead: an upper bound
                  attention   MVAdapt's fusion: an MLP physics encoder's embedding, one query
                              per future step, attends to the route and road-user tokens
                  encoder     the capability as a physics encoder predicts it from the physics
                              vector: an MLP trained beforehand on thousands of sampled
                              profiles (no driving) and frozen (baselines/capability.py)
    head          per future step, an MLP of [scene, step] gives the step to the next waypoint

The forward takes the batch dict of `planner_tensors` (a leading batch dimension) and returns
waypoints [B, 8, 2] in the ego frame, 0.25 s apart, as the shards' labels.
"""
from typing import Dict, List, Optional

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from mvdata.route import route_frame

CONDITIONINGS = ("none", "concat", "shuffled", "oracle", "attention", "encoder")
ROUTE_POINTS = 64
ROUTE_TOKENS = 8
ACTORS = 32
ACTOR_INPUTS = 14
COMMANDS = 6
LIGHT_STATES = 4
ORACLE_FEATURES = ("launch_mps2", "brake_mps2", "cruise_cap_mps", "turn_radius_m")
PHYSICS_BOTTLENECK = 8
# Input scales: metres and m/s to about unit range.
POSITION_SCALE_M = 20.0
SPEED_SCALE_MPS = 10.0
SIZE_SCALE_M = 5.0
LIGHT_SCALE_M = 50.0


def planner_tensors(s: dict, oracle: Optional[Dict[str, List[float]]] = None) -> Dict[str, torch.Tensor]:
    """A sample's (or a policy observation's) planner inputs as tensors: the same transform in
    training and in closed-loop evaluation. `oracle` maps vehicle ids to their normalised
    capability (only the oracle model reads it)."""
    route = np.zeros((ROUTE_POINTS, 2), np.float32)
    r = np.asarray(s["route"], np.float32).reshape(-1, 2)[:ROUTE_POINTS]
    if len(r):
        route[: len(r)] = r
        route[len(r):] = r[-1]          # past the route's end: its last point
    raw = np.asarray(s["actors"], np.float32).reshape(ACTORS, 8)
    mask = np.asarray(s["actors_mask"], np.float32).reshape(ACTORS)
    along, offset, _ = route_frame(route, raw[:, :2])
    actors = np.concatenate([
        raw[:, 0:2] / POSITION_SCALE_M,
        np.cos(raw[:, 2:3]), np.sin(raw[:, 2:3]),
        raw[:, 3:4] / SPEED_SCALE_MPS,
        raw[:, 4:6] / SIZE_SCALE_M,
        raw[:, 7:8],
        np.eye(3, dtype=np.float32)[np.clip(raw[:, 6].astype(int), 1, 3) - 1],
        along[:, None] / POSITION_SCALE_M,
        np.clip(offset[:, None], -10.0, 10.0) / SIZE_SCALE_M,
        (np.abs(offset[:, None]) < 2.5).astype(np.float32),
    ], axis=1).astype(np.float32) * mask[:, None]
    out = {
        "actors": torch.from_numpy(actors),
        "actors_mask": torch.from_numpy(mask.copy()),
        "route": torch.from_numpy(route / POSITION_SCALE_M),
        "light_state": torch.tensor(int(s["light_state"]), dtype=torch.long),
        "light_distance_m": torch.tensor(float(s["light_distance_m"]), dtype=torch.float32),
        "speed": torch.tensor(float(s["speed"]), dtype=torch.float32),
        "speed_limit_mps": torch.tensor(float(s["speed_limit_mps"]), dtype=torch.float32),
        "target_point": torch.from_numpy(np.asarray(s["target_point"], np.float32).copy()),
        "command": torch.tensor(int(s["command"]) - 1, dtype=torch.long),
        "physics": torch.from_numpy(np.asarray(s["physics"], np.float32).copy()),
        "physics_mask": torch.from_numpy(np.asarray(s["physics_mask"], np.float32).copy()),
        # The raw vector on a log scale (sign kept): the capabilities that change the motion are
        # products and ratios of its entries (brake force over mass, torque through the gears
        # over the wheel radius), sums here.
        "physics_log": torch.from_numpy(log_scale(np.asarray(s["physics_raw"], np.float32))),
    }
    features = (oracle or {}).get(s["vehicle"])
    out["oracle"] = torch.tensor(features if features is not None else [0.0] * len(ORACLE_FEATURES),
                                 dtype=torch.float32)
    return out


def log_scale(raw: np.ndarray) -> np.ndarray:
    """sign(x) log(1 + |x|), scaled to about unit range (log(1 + 16000) is 9.7)."""
    return (np.sign(raw) * np.log1p(np.abs(raw)) / 5.0).astype(np.float32)


def mlp(c_in: int, width: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(c_in, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU(),
                         nn.Linear(width, c_out))


class PlannerModel(nn.Module):
    def __init__(self, conditioning: str = "none", physics_dim: int = 53, width: int = 128, heads: int = 4,
                 steps: int = 8):
        super().__init__()
        if conditioning not in CONDITIONINGS:
            raise ValueError(f"conditioning must be one of {CONDITIONINGS}, not {conditioning!r}")
        self.conditioning = conditioning
        self.uses_oracle = conditioning == "oracle"
        self.uses_camera = False
        self.physics_dim = physics_dim
        self.steps = steps
        # As attributes: TorchScript reads no module-level numbers.
        self.route_tokens = ROUTE_TOKENS
        self.commands = COMMANDS
        self.light_states = LIGHT_STATES
        self.speed_scale_mps = SPEED_SCALE_MPS
        self.position_scale_m = POSITION_SCALE_M
        self.light_scale_m = LIGHT_SCALE_M
        token = width // 2
        self.actor = mlp(ACTOR_INPUTS, token, token)
        self.route = mlp(2 * ROUTE_POINTS // ROUTE_TOKENS + ROUTE_TOKENS, token, token)
        self.light = nn.Embedding(LIGHT_STATES, 8)
        scene_in = 4 + COMMANDS + 8 + 1 + ROUTE_TOKENS * token + token
        # concat: the physics through an MLP to a few numbers first (as many as the oracle's
        # capability figures): a bottleneck, so that 53 dimensions of a few dozen vehicles
        # cannot serve as their ids.
        self.bottleneck = mlp(3 * physics_dim, width, PHYSICS_BOTTLENECK)
        # encoder: the frozen capability encoder (its weights loaded after construction).
        self.capability = mlp(3 * physics_dim, width, len(ORACLE_FEATURES))
        if conditioning in ("concat", "shuffled"):
            scene_in += PHYSICS_BOTTLENECK
        elif conditioning in ("oracle", "encoder"):
            scene_in += len(ORACLE_FEATURES)
        self.scene = mlp(scene_in, 2 * width, width)
        # Built for every conditioning (TorchScript compiles every branch); only attention
        # uses them (`parameters_used` leaves them out of the other models' counts).
        self.physics = mlp(3 * physics_dim, width, token)
        self.step_query = nn.Parameter(torch.randn(1, steps, token) * 0.02)
        self.attend = nn.MultiheadAttention(token, heads, batch_first=True)
        self.fused = nn.Linear(token, width)
        self.head = mlp(width + steps, width, 2)

    def freeze_capability(self, state: Dict[str, torch.Tensor]):
        """Loads the pretrained capability encoder and freezes it (the encoder variant)."""
        self.capability.load_state_dict(state)
        for p in self.capability.parameters():
            p.requires_grad_(False)

    def parameters_used(self) -> int:
        unused = () if self.conditioning == "attention" else (self.physics, self.attend, self.fused)
        if self.conditioning not in ("concat", "shuffled"):
            unused = unused + (self.bottleneck,)
        if self.conditioning != "encoder":
            unused = unused + (self.capability,)
        skip = {id(p) for m in unused for p in m.parameters()}
        skip |= set() if self.conditioning == "attention" else {id(self.step_query)}
        return sum(p.numel() for p in self.parameters() if id(p) not in skip)

    def forward(self, b: Dict[str, torch.Tensor]) -> torch.Tensor:
        n = b["speed"].shape[0]
        present = b["actors_mask"].unsqueeze(2)
        actors = self.actor(b["actors"])
        pooled = (actors * present - 1e4 * (1 - present)).max(dim=1).values
        pooled = pooled * (b["actors_mask"].sum(dim=1, keepdim=True) > 0).float()
        position = torch.eye(self.route_tokens, device=actors.device).unsqueeze(0).expand(n, -1, -1)
        route = self.route(torch.cat([b["route"].reshape(n, self.route_tokens, -1), position], dim=2))
        command = F.one_hot(b["command"].clamp(0, self.commands - 1), self.commands).float()
        parts = [
            (b["speed"] / self.speed_scale_mps).unsqueeze(1),
            (b["speed_limit_mps"] / self.speed_scale_mps).unsqueeze(1),
            b["target_point"] / self.position_scale_m,
            command,
            self.light(b["light_state"].clamp(0, self.light_states - 1)),
            (b["light_distance_m"] / self.light_scale_m).unsqueeze(1),
            route.reshape(n, -1),
            pooled,
        ]
        mask = b["physics_mask"]
        physics = torch.cat([b["physics"] * mask, mask, b["physics_log"] * mask], dim=1)
        if self.conditioning == "concat" or self.conditioning == "shuffled":
            parts.append(self.bottleneck(physics))
        elif self.conditioning == "oracle":
            parts.append(b["oracle"])
        elif self.conditioning == "encoder":
            parts.append(self.capability(physics))
        scene = self.scene(torch.cat(parts, dim=1))
        per_step = scene.unsqueeze(1).expand(-1, self.steps, -1)
        if self.conditioning == "attention":
            query = self.physics(physics).unsqueeze(1) + self.step_query
            keys = torch.cat([route, actors], dim=1)
            absent = torch.cat([torch.zeros(n, self.route_tokens, device=actors.device), 1 - b["actors_mask"]], dim=1) > 0.5
            attended, _ = self.attend(query, keys, keys, key_padding_mask=absent)
            per_step = per_step + self.fused(attended)
        step = torch.eye(self.steps, device=scene.device).unsqueeze(0).expand(n, -1, -1)
        return torch.cumsum(self.head(torch.cat([per_step, step], dim=2)), dim=1)
