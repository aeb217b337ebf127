#!/usr/bin/env python3
"""Checks that what a policy saw equals the shard samples of the same recorded episodes, field
for field: every sample of every split of SHARDS must have a dumped observation (from
tests/python/policies/dump_policy.py) of the same episode and time with equal rgb_jpeg bytes,
lidar_bev, target_point, command, speed, physics, physics_mask, physics_raw, vehicle and the
privileged fields (route, light_state, light_distance_m, actors, actors_mask, speed_limit_mps),
and step == 5 * frame. Prints a JSON report.

    check_policy_observations.py DUMP SHARDS
"""
import json
import struct
import sys
from pathlib import Path

import msgpack
import numpy as np

from mvdata.policy import decode_observation
from mvdata.shards import ShardDataset

# Importing the policy helper sends prints to stderr (it keeps stdout for the protocol); this
# script is not a policy.
sys.stdout = sys.__stdout__

FIELDS = ["rgb_jpeg", "lidar_bev", "target_point", "command", "speed", "physics", "physics_mask", "physics_raw", "vehicle",
          "route", "light_state", "light_distance_m", "actors", "actors_mask", "speed_limit_mps"]


def dumped(path):
    out = {}
    data = Path(path).read_bytes()
    i = 0
    while i < len(data):
        (n,) = struct.unpack("<I", data[i:i + 4])
        obs = decode_observation(msgpack.unpackb(data[i + 4:i + 4 + n], raw=False))
        out[(obs["episode"], round(obs["time_s"], 6))] = obs
        i += 4 + n
    return out


def equal(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return a == b


def main():
    observations = dumped(sys.argv[1])
    root = Path(sys.argv[2])
    index = json.loads((root / "index.json").read_text())
    compared, mismatches, missing = 0, [], []
    for split in index["splits"]:
        for sample in ShardDataset(root, split).stream():
            key = (sample["episode"], round(sample["time_s"], 6))
            obs = observations.get(key)
            if obs is None:
                missing.append(key)
                continue
            compared += 1
            for f in FIELDS:
                if not equal(sample[f], obs[f]):
                    mismatches.append({"episode": key[0], "time_s": key[1], "field": f})
            if obs["step"] != 5 * sample["frame"]:
                mismatches.append({"episode": key[0], "time_s": key[1], "field": "step"})
    print(json.dumps({"observations": len(observations), "compared": compared, "missing": missing[:5],
                      "missing_count": len(missing), "mismatches": mismatches[:10],
                      "mismatch_count": len(mismatches)}))


if __name__ == "__main__":
    main()
