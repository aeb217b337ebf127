#!/usr/bin/env python3
"""Checks mvdata shards with the Python reader (mvdata.shards) against the episodes
they came from, read independently with the official MCAP readers: every sample's waypoints are
recomputed from the recorded 20 Hz ego poses the way TransFuser++'s loader does (future
positions in the current ego frame) and compared. Prints a JSON report.

    python check_shards.py SHARDS EPISODES_DIR [EPISODES_DIR ...]
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from mvdata.shards import ShardDataset


def poses_of(path):
    t, x, y, yaw = [], [], [], []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, m in reader.iter_decoded_messages(topics=["/ego/state"]):
            t.append(m.time_s)
            x.append(m.position_world_m.x)
            y.append(m.position_world_m.y)
            yaw.append(m.yaw_rad)
    return np.array(t), np.array(x), np.array(y), np.array(yaw)


def expected_waypoints(poses, t0, pred_len, interval):
    t, x, y, yaw = poses
    i0 = int(np.argmin(np.abs(t - t0)))
    c, s = math.cos(yaw[i0]), math.sin(yaw[i0])
    out = []
    for k in range(1, pred_len + 1):
        tk = t0 + k * interval
        xk, yk = np.interp(tk, t, x), np.interp(tk, t, y)
        dx, dy = xk - x[i0], yk - y[i0]
        out.append([c * dx + s * dy, -s * dx + c * dy])
    return np.array(out, dtype=np.float64)


def main(root, episode_dirs):
    episodes = {}
    for d in episode_dirs:
        for line in (Path(d) / "manifest.jsonl").read_text().splitlines():
            e = json.loads(line)
            episodes[e["episode"]] = Path(d) / e["path"]
    report = {"splits": {}, "max_waypoint_error_m": 0.0, "samples_checked": 0, "first": {}}
    poses_cache = {}
    for split in ["train", "val", "holdout"]:
        ds = ShardDataset(root, split)
        labels = ds.index["labels"]
        streamed = list(ds.stream())
        report["splits"][split] = {"len": len(ds), "streamed": len(streamed), "vehicles": sorted({s["vehicle"] for s in streamed})}
        for k, s in enumerate(streamed):
            r = ds[k]
            assert r["episode"] == s["episode"] and r["frame"] == s["frame"], "random access != stream"
            assert np.array_equal(r["waypoints"], s["waypoints"])
            if s["episode"] not in poses_cache:
                poses_cache[s["episode"]] = poses_of(episodes[s["episode"]])
            exp = expected_waypoints(poses_cache[s["episode"]], s["time_s"], labels["pred_len"], labels["wp_interval_s"])
            err = float(np.max(np.abs(exp - s["waypoints"].astype(np.float64))))
            report["max_waypoint_error_m"] = max(report["max_waypoint_error_m"], err)
            report["samples_checked"] += 1
        if streamed:
            s = streamed[0]
            report["first"][split] = {
                "episode": s["episode"], "frame": s["frame"], "vehicle": s["vehicle"], "time_s": s["time_s"],
                "jpeg_magic": s["rgb_jpeg"][:2].hex(),
                "shapes": {k: list(v.shape) for k, v in s.items() if isinstance(v, np.ndarray)},
                "dtypes": {k: str(v.dtype) for k, v in s.items() if isinstance(v, np.ndarray)},
                "waypoints": s["waypoints"].tolist(), "target_point": s["target_point"].tolist(),
                "physics": s["physics"].tolist(), "physics_mask": s["physics_mask"].tolist(),
                "physics_raw": s["physics_raw"].tolist(), "command": s["command"], "speed": s["speed"],
                "control": s["control"].tolist(), "bev_sum": int(s["lidar_bev"].astype(np.int64).sum()),
            }
    json.dump(report, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
