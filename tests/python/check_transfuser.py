#!/usr/bin/env python3
"""Checks an `mvprep export --format transfuser` directory with the readers TransFuser++ uses
(laspy, PIL, gzip + json) against the episodes read independently with the official MCAP
readers, and its waypoints (computed from `ego_matrix` the way the carla_garage loader does)
against the waypoint labels of `mvprep shards` read with the Python shard reader. Fails (exit 1)
on any mismatch; prints a JSON report.

    python check_transfuser.py EXPORT_DIR EPISODES_DIR SHARDS_DIR
"""
import gzip
import json
import math
import sys
from pathlib import Path

import laspy
import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))
from mvdata_shards import ShardDataset  # noqa: E402

MEASUREMENT_TYPES = {
    "pos_global": list, "theta": float, "speed": float, "target_speed": float,
    "target_point": list, "target_point_next": list, "command": int, "next_command": int,
    "aim_wp": list, "route": list, "steer": float, "throttle": float, "brake": float,
    "junction": bool, "vehicle_hazard": bool, "light_hazard": bool, "walker_hazard": bool,
    "stop_sign_hazard": bool, "ego_matrix": list, "augmentation_translation": float,
    "augmentation_rotation": float,
}
PRED_LEN = 8


def check(condition, what):
    if not condition:
        raise AssertionError(what)


def load_gz(path):
    with gzip.open(path, "rt") as f:
        return json.load(f)


def read_episode(path):
    frames = {}
    states = {}
    physics = None
    topics = ["/camera/front/rgb", "/camera/front/depth", "/camera/front/semantic",
              "/lidar/points", "/ego/state", "/vehicle/physics"]
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, m in reader.iter_decoded_messages(topics=topics):
            t = message.log_time
            if channel.topic == "/ego/state":
                states[t] = m
            elif channel.topic == "/vehicle/physics":
                physics = m
            else:
                frames.setdefault(t, {})[channel.topic] = m
    return [frames[t] | {"t": t} for t in sorted(frames)], states, physics


def their_waypoints(measurements, k):
    """carla_garage data.py: future ego_matrix translations in the current ego frame."""
    origin = np.array(measurements[k]["ego_matrix"])[:3]
    rotation, translation = origin[:, :3], origin[:, 3:4]
    out = []
    for j in range(k + 1, k + 1 + PRED_LEN):
        wp = np.array(measurements[j]["ego_matrix"])[:3][:, 3:4]
        out.append((rotation.T @ (wp - translation))[:2, 0])
    return np.array(out)


def check_route(route_dir, episode_path, labels):
    frames, states, physics = read_episode(episode_path)
    n = len(frames)
    for sub, ext in [("rgb", "jpg"), ("semantics", "png"), ("depth", "png"), ("lidar", "laz"),
                     ("measurements", "json.gz"), ("boxes", "json.gz")]:
        files = sorted(p.name for p in (route_dir / sub).iterdir())
        check(files == [f"{k:04d}.{ext}" for k in range(n)], f"{route_dir}/{sub}: {len(files)} files for {n} frames")
    measurements = [load_gz(route_dir / "measurements" / f"{k:04d}.json.gz") for k in range(n)]
    max_lidar_error = 0.0
    points_total = 0
    for k in sorted({0, n // 2, n - 1}):
        fr = frames[k]
        rgb = (route_dir / "rgb" / f"{k:04d}.jpg").read_bytes()
        check(rgb == bytes(fr["/camera/front/rgb"].data), f"frame {k}: rgb is the recorded JPEG")
        with Image.open(route_dir / "rgb" / f"{k:04d}.jpg") as im:
            check(im.format == "JPEG" and im.size == (1024, 256), f"rgb {im.format} {im.size}")
        sem_msg = fr["/camera/front/semantic"]
        with Image.open(route_dir / "semantics" / f"{k:04d}.png") as im:
            check(im.mode == "L", f"semantics mode {im.mode}")
            sem = np.asarray(im)
        check(np.array_equal(sem, np.frombuffer(sem_msg.data, np.uint8).reshape(sem_msg.height, sem_msg.width)),
              f"frame {k}: semantics are the class ids")
        depth_msg = fr["/camera/front/depth"]
        depth_m = np.frombuffer(depth_msg.data, "<f4").reshape(depth_msg.height, depth_msg.width)
        with Image.open(route_dir / "depth" / f"{k:04d}.png") as im:
            check(im.mode == "L", f"depth mode {im.mode}")
            depth = np.asarray(im)
        expected = np.floor(np.clip(depth_m / 1000.0, 0, 1) * 255.0 + 0.5).astype(np.uint8)
        check(np.array_equal(depth, expected), f"frame {k}: depth = round(d / 1000 * 255)")
        cloud = fr["/lidar/points"]
        pts = np.frombuffer(cloud.data, "<f4").reshape(-1, cloud.point_stride // 4)[:, :3].astype(np.float64)
        las = laspy.read(route_dir / "lidar" / f"{k:04d}.laz")
        check(las.header.point_format.id == 0, "LAS point format 0")
        check(np.allclose(las.header.scales, [0.001] * 3), f"scales {las.header.scales}")
        carla = pts * np.array([1.0, -1.0, 1.0])
        check(np.allclose(las.header.offsets, carla.min(axis=0), atol=1e-9), "offset = min")
        xyz = np.stack([las.x, las.y, las.z], axis=1)
        check(len(xyz) == len(pts), f"frame {k}: {len(xyz)} LiDAR points, not {len(pts)}")
        max_lidar_error = max(max_lidar_error, float(np.abs(xyz - carla).max()))
        points_total += len(xyz)
        # Measurements: types, and the pose in CARLA's frame.
        m = measurements[k]
        for key, typ in MEASUREMENT_TYPES.items():
            value = m[key]
            ok = isinstance(value, typ) or (typ is float and isinstance(value, int) and not isinstance(value, bool))
            check(ok, f"measurement {key} is {type(value).__name__}, not {typ.__name__}")
        check(np.array(m["ego_matrix"]).shape == (4, 4), "ego_matrix is 4 x 4")
        check(1 <= len(m["route"]) <= 20 and all(len(p) == 2 for p in m["route"]), "route: up to 20 points")
        s = states[fr["t"]]
        check(abs(m["pos_global"][0] - s.position_world_m.x) < 1e-9
              and abs(m["pos_global"][1] + s.position_world_m.y) < 1e-9, "pos_global (CARLA: y mirrored)")
        check(abs(m["theta"] + s.yaw_rad) < 1e-9, "theta = CARLA yaw")
        check(abs(m["speed"] - s.speed_mps) < 1e-9, "speed")
        check(m["augmentation_translation"] == 0 and m["augmentation_rotation"] == 0, "no augmentation")
        boxes = load_gz(route_dir / "boxes" / f"{k:04d}.json.gz")
        check(boxes[0]["class"] == "ego_car" and boxes[0]["id"] == physics.id, "the ego box comes first")
        check(abs(boxes[0]["extent"][0] - physics.length_m / 2) < 1e-9, "ego extent = half length")
        for b in boxes[1:]:
            check(b["class"] in ("car", "traffic_light"), f"class {b['class']}")
            check(math.hypot(b["position"][0], b["position"][1]) <= 40.0 + 1e-6, "within 40 m")
            check(np.array(b["matrix"]).shape == (4, 4) and len(b["extent"]) == 3, "box matrix and extent")
            if b["class"] == "car":
                check(isinstance(b["num_points"], int) and b["num_points"] >= 0, "num_points")
    check(max_lidar_error <= 0.0005 + 1e-9, f"LiDAR off by {max_lidar_error} m")

    # Waypoints as their loader computes them = the shard labels, y mirrored (CARLA's y: right).
    max_wp_error, compared = 0.0, 0
    for k in range(n - PRED_LEN):
        label = labels.get(k)
        if label is None:
            continue
        theirs = their_waypoints(measurements, k)
        ours = label * np.array([1.0, -1.0])
        max_wp_error = max(max_wp_error, float(np.abs(theirs - ours).max()))
        compared += 1
    check(compared > 0, "some frames have shard labels to compare")
    check(max_wp_error < 1e-4, f"waypoints differ from the shard labels by {max_wp_error} m")
    results = load_gz(route_dir / "results.json.gz")
    return {"frames": n, "points_checked": points_total, "waypoints_compared": compared,
            "max_waypoint_error_m": max_wp_error, "max_lidar_error_m": max_lidar_error,
            "score_composed": results["scores"]["score_composed"], "status": results["status"]}, physics


def main(export_dir, episodes_dir, shards_dir):
    export_dir, episodes_dir = Path(export_dir), Path(episodes_dir)
    labels = {}
    for split in ("train", "val", "holdout"):
        ds = ShardDataset(shards_dir, split)
        for i in range(len(ds)):
            s = ds[i]
            labels.setdefault(s["episode"], {})[s["frame"]] = np.asarray(s["waypoints"], np.float64)
    vehicles = json.loads((export_dir / "vehicles.json").read_text())["vehicles"]
    report = {"routes": {}}
    for line in (episodes_dir / "manifest.jsonl").read_text().splitlines():
        entry = json.loads(line)
        if entry["status"] != "clean":
            continue
        route_dir = (export_dir / entry["vehicle"] / f"Routes_{entry['town']}_Repetition{entry['seed']}"
                     / f"{entry['town']}_route{entry['route_index']:03d}_seed{entry['seed']}")
        r, physics = check_route(route_dir, episodes_dir / entry["path"], labels.get(entry["episode"], {}))
        check(r["score_composed"] == entry["driving_score"], "results score = the manifest's DS")
        v = vehicles[entry["vehicle"]]
        check(v["physics_vector"] == list(physics.physics_vector), "vehicles.json physics vector")
        check(v["profile"]["id"] == physics.id, "vehicles.json profile")
        report["routes"][entry["episode"]] = r
    report["vehicles"] = sorted(vehicles)
    print(json.dumps(report))


if __name__ == "__main__":
    main(*sys.argv[1:4])
