#!/usr/bin/env python3
"""A test policy that misbehaves by vehicle, 2 s into the episode: with the Audi TT it answers
NaN waypoints, with the Mini it exits (status 7), with the Prius it hangs; every other vehicle
it drives along the route at 5 m/s. It prints to stdout on start (importing the helper keeps
that off the protocol) and `misbehaving: <vehicle> <what>` to stderr when it misbehaves.
"""
import sys
import time

import numpy as np

from mvdata import policy as mvdata_policy

print("a policy that prints to stdout")
episode = {}


def on_episode(m):
    episode.update(m)


def act(obs):
    vehicle = episode.get("vehicle", "")
    if obs["step"] >= 40:
        if vehicle == "vehicle.audi.tt":
            print(f"misbehaving: {vehicle} nan", file=sys.stderr, flush=True)
            return {"waypoints": np.full((8, 2), np.nan, dtype=np.float32)}
        if vehicle == "vehicle.mini.cooper_s":
            print(f"misbehaving: {vehicle} exit", file=sys.stderr, flush=True)
            sys.exit(7)
        if vehicle == "vehicle.toyota.prius":
            print(f"misbehaving: {vehicle} hang", file=sys.stderr, flush=True)
            time.sleep(3600)
    route = obs["route"]
    ahead = route[route[:, 0] > 0.0]
    if len(ahead) == 0:
        ahead = route[-1:] if len(route) else np.zeros((1, 2))
    return {"waypoints": mvdata_policy.waypoints_along(ahead, 5.0).astype(np.float32)}


mvdata_policy.serve(act, name="misbehaving", on_episode=on_episode)
