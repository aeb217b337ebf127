#!/usr/bin/env python3
"""A trained privileged planner (baselines/planner.py, saved as TorchScript) as a policy of
`mvcollect evaluate --policy`: each observation goes through `planner_tensors`, as in
training, and the model's waypoints drive through mvdata's fixed controller. Its hello names
the privileged fields, so mvdata draws no sensor.

    mvcollect evaluate --vehicle-set holdout --shards shards/ \
        --policy 'python3 baselines/planner_policy.py --model planner.pt [--oracle oracle.json]'

`--oracle` maps vehicle ids to their normalised capability features (the oracle model reads
them; the study writes the file). `--path route` keeps the model's speed and puts its
waypoints on the observation's route (each at the distance along the route that the model's
path covers up to it), as TransFuser++ decouples its path from its speed; `--path model`
(the default) drives the model's own waypoints.
"""
import argparse
import json
import os

import numpy as np
import torch
from planner import planner_tensors

from mvdata.policy import serve

READS = ("route", "speed", "speed_limit_mps", "light_state", "light_distance_m", "actors", "actors_mask",
         "target_point", "command", "physics", "physics_mask", "physics_raw", "vehicle")


def on_route(waypoints: np.ndarray, route: np.ndarray) -> np.ndarray:
    """`waypoints` [N, 2] moved onto the polyline `route` [K, 2] (ego frame): the i-th at the
    route distance, from the ego's projection onto the route, that the waypoints' own path
    covers up to it. Without a route (fewer than 2 points) they stay as they are."""
    if len(route) < 2:
        return waypoints
    start, seg = route[:-1], np.diff(route, axis=0)
    seg_m = np.hypot(seg[:, 0], seg[:, 1])
    along_m = np.concatenate([[0.0], np.cumsum(seg_m)])
    t = np.clip(-(start * seg).sum(axis=1) / np.maximum(seg_m**2, 1e-9), 0.0, 1.0)
    foot = start + t[:, None] * seg
    j = int(np.argmin(np.hypot(foot[:, 0], foot[:, 1])))
    steps = np.diff(np.vstack([[0.0, 0.0], waypoints]), axis=0)
    s = along_m[j] + t[j] * seg_m[j] + np.cumsum(np.hypot(steps[:, 0], steps[:, 1]))
    return np.stack([np.interp(s, along_m, route[:, 0]), np.interp(s, along_m, route[:, 1])], axis=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="TorchScript planner")
    parser.add_argument("--oracle", help="JSON: vehicle id -> normalised capability features")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--path", choices=("model", "route"), default="model",
                        help="drive the model's waypoints, or its speed along the route")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    model = torch.jit.load(args.model, map_location="cpu").eval()
    oracle = json.load(open(args.oracle)) if args.oracle else None

    @torch.no_grad()
    def act(obs):
        batch = {k: v.unsqueeze(0) for k, v in planner_tensors(obs, oracle).items()}
        waypoints = model(batch)[0].float().numpy()
        if args.path == "route":
            waypoints = on_route(waypoints, np.asarray(obs["route"], dtype=np.float64))
        return {"waypoints": waypoints.astype(np.float32)}

    serve(act, name=f"planner {os.path.basename(args.model)}", reads=READS)


if __name__ == "__main__":
    main()
