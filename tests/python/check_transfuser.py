#!/usr/bin/env python3
"""Checks an `mvprep export --format transfuser` directory with the readers TransFuser++ uses
(laspy, PIL, gzip + json) against the episodes read independently with the official MCAP
readers, and its waypoints (computed from `ego_matrix` the way the carla_garage loader does)
against the waypoint labels of `mvprep shards` read with the Python shard reader. It also walks
the export the way carla_garage's `config.initialize(root_dir=EXPORT)` and `CARLA_Data` do with
their default configuration (the paths they open, the speed classes, the traffic-light boxes
their filters keep): scripts/check-carla-garage.sh runs their own code where it is available.
Fails (exit 1) on any mismatch; prints a JSON report.

    python check_transfuser.py EXPORT_DIR EPISODES_DIR SHARDS_DIR
"""
import gzip
import json
import math
import os
import re
import sys
from pathlib import Path

import laspy
import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from PIL import Image

from mvdata.shards import ShardDataset

MEASUREMENT_TYPES = {
    "pos_global": list, "theta": float, "speed": float, "target_speed": float,
    "target_point": list, "target_point_next": list, "command": int, "next_command": int,
    "aim_wp": list, "route": list, "steer": float, "throttle": float, "brake": bool,
    "junction": bool, "vehicle_hazard": bool, "light_hazard": bool, "walker_hazard": bool,
    "stop_sign_hazard": bool, "ego_matrix": list, "augmentation_translation": float,
    "augmentation_rotation": float, "target_speed_mps": float, "brake_pedal": float,
}
PRED_LEN = 8
# carla_garage config.py defaults.
SKIP_FIRST = 10
SEQ_LEN = 1
NUM_REPETITIONS = 3
TARGET_SPEED_BINS = [2.1, 5.1, 8.1]
MIN_XY, MAX_XY, MIN_Z, MAX_Z = -32, 32, -4, 4
BEV_CLASSES = 11
PER_FRAME = [("rgb", "jpg"), ("rgb_augmented", "jpg"), ("semantics", "png"),
             ("semantics_augmented", "png"), ("bev_semantics", "png"),
             ("bev_semantics_augmented", "png"), ("depth", "png"), ("depth_augmented", "png"),
             ("lidar", "laz"), ("boxes", "json.gz"), ("measurements", "json.gz")]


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
    for sub, ext in PER_FRAME:
        files = sorted(p.name for p in (route_dir / sub).iterdir())
        check(files == [f"{k:04d}.{ext}" for k in range(n)], f"{route_dir}/{sub}: {len(files)} files for {n} frames")
    measurements = [load_gz(route_dir / "measurements" / f"{k:04d}.json.gz") for k in range(n)]
    shifted = sum(1 for m in measurements if m["augmentation_translation"] != 0.0 or m["augmentation_rotation"] != 0.0)
    if shifted == 0:
        # Recorded without the augmented camera: the front camera's files stand in.
        for sub, ext in [("rgb", "jpg"), ("semantics", "png"), ("depth", "png"), ("bev_semantics", "png")]:
            for k in (0, n - 1):
                a = (route_dir / sub / f"{k:04d}.{ext}").read_bytes()
                b = (route_dir / f"{sub}_augmented" / f"{k:04d}.{ext}").read_bytes()
                check(a == b, f"{sub}_augmented/{k:04d} stands in for the unrecorded camera")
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
        offsets = {f.name: f.offset for f in cloud.fields}
        xyz_dtype = np.dtype({"names": ["x", "y", "z"], "formats": ["<f4"] * 3,
                              "offsets": [offsets[a] for a in "xyz"], "itemsize": cloud.point_stride})
        packed = np.frombuffer(cloud.data, xyz_dtype)
        pts = np.stack([packed["x"], packed["y"], packed["z"]], axis=1).astype(np.float64)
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
        check(abs(m["augmentation_translation"]) <= 1.0 and abs(m["augmentation_rotation"]) <= 5.0,
              f"augmentation within TransFuser++'s +-1 m, +-5 deg: {m['augmentation_translation']}, "
              f"{m['augmentation_rotation']}")
        with Image.open(route_dir / "rgb_augmented" / f"{k:04d}.jpg") as im:
            check(im.format == "JPEG" and im.size == (1024, 256), f"rgb_augmented {im.format} {im.size}")
        for sub in ("bev_semantics", "bev_semantics_augmented"):
            with Image.open(route_dir / sub / f"{k:04d}.png") as im:
                check(im.mode == "L" and im.size == (256, 256), f"{sub} {im.mode} {im.size}")
                bev = np.asarray(im)
            check(int(bev.max()) < BEV_CLASSES, f"{sub}: class {bev.max()}")
            # Around the ego (the centre cells) is road.
            check(bev[126:130, 126:130].min() >= 1, f"{sub}: the ego stands on road")
        boxes = load_gz(route_dir / "boxes" / f"{k:04d}.json.gz")
        check(boxes[0]["class"] == "ego_car" and boxes[0]["id"] == physics.id, "the ego box comes first")
        check(abs(boxes[0]["extent"][0] - physics.length_m / 2) < 1e-9, "ego extent = half length")
        for b in boxes[1:]:
            check(b["class"] in ("car", "walker", "traffic_light"), f"class {b['class']}")
            check(math.hypot(b["position"][0], b["position"][1]) <= 40.0 + 1e-6, "within 40 m")
            check(np.array(b["matrix"]).shape == (4, 4) and len(b["extent"]) == 3, "box matrix and extent")
            if b["class"] in ("car", "walker"):
                check(isinstance(b["num_points"], int) and b["num_points"] >= 0, "num_points")
            if b["class"] == "walker":
                # A pedestrian's box: SUMO's 0.215 m x 0.478 m x 1.72 m, half extents.
                check(b["extent"][2] < 1.0 and max(b["extent"][:2]) < 0.5, f"walker extent {b['extent']}")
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
    return {"frames": n, "shifted_frames": shifted, "points_checked": points_total, "waypoints_compared": compared,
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
    report = {"routes": {}, "loader": their_walk(export_dir)}
    vehicles = set()
    for line in (episodes_dir / "manifest.jsonl").read_text().splitlines():
        entry = json.loads(line)
        if entry["status"] != "clean":
            continue
        route_dir = (export_dir / entry["vehicle"] / f"Routes_{entry['town']}_Repetition0"
                     / f"{entry['town']}_route{entry['route_index']:03d}_seed{entry['seed']}")
        r, physics = check_route(route_dir, episodes_dir / entry["path"], labels.get(entry["episode"], {}))
        check(r["score_composed"] == entry["driving_score"], "results score = the manifest's DS")
        v = json.loads((route_dir / "vehicle.json").read_text())
        check(v["physics_vector"] == list(physics.physics_vector), "vehicle.json physics vector")
        check(v["profile"]["id"] == physics.id, "vehicle.json profile")
        vehicles.add(v["id"])
        report["routes"][entry["episode"]] = r
    report["vehicles"] = sorted(vehicles)
    print(json.dumps(report))


def their_walk(root):
    """What carla_garage's default configuration does with `--root_dir root`: config.initialize
    lists the root's folders and their RepetitionN sub roots, CARLA_Data walks each sub root's
    route folders and opens these files for every sample; then the per-sample labels."""
    sub_roots = []
    for town in os.listdir(root):
        for file in os.listdir(os.path.join(root, town)):
            match = re.search(r"Repetition(\d+)", file)
            check(match is not None, f"{town}/{file}: no Repetition in the name (their regex)")
            check(os.path.isdir(os.path.join(root, town, file)), f"{town}/{file} is not a folder")
            if int(match.group(1)) < NUM_REPETITIONS:
                sub_roots.append(os.path.join(root, town, file))
    samples, classes, light_boxes, lights_kept = 0, [0, 0, 0, 0], 0, 0
    commands = set()
    for sub_root in sub_roots:
        for route in next(os.walk(sub_root))[1]:
            route_dir = os.path.join(sub_root, route)
            results = load_gz(os.path.join(route_dir, "results.json.gz"))
            if results["scores"]["score_composed"] < 100.0:
                continue
            num_seq = len(os.listdir(os.path.join(route_dir, "lidar")))
            for seq in range(SKIP_FIRST, num_seq - PRED_LEN - SEQ_LEN):
                for sub, ext in PER_FRAME:
                    last = seq + PRED_LEN if sub == "measurements" else seq
                    for i in range(seq, last + 1):
                        path = os.path.join(route_dir, sub, f"{i:04d}.{ext}")
                        check(os.path.isfile(path), f"{path} is missing")
                m = load_gz(os.path.join(route_dir, "measurements", f"{seq:04d}.json.gz"))
                check(isinstance(m["brake"], bool), f"brake is {type(m['brake']).__name__}, not bool")
                speed_class = 0 if m["brake"] else 1 + int(np.digitize(m["target_speed"], TARGET_SPEED_BINS))
                check(0 <= speed_class <= 3, f"{route_dir} frame {seq}: speed class {speed_class}")
                classes[speed_class] += 1
                check(m["command"] in range(1, 7) and m["next_command"] in range(1, 7), "commands 1-6")
                commands.add(m["command"])
                for b in load_gz(os.path.join(route_dir, "boxes", f"{seq:04d}.json.gz")):
                    if b["class"] != "traffic_light":
                        continue
                    light_boxes += 1
                    check(b["state"] in ("Red", "Yellow", "Green", "Off", "Unknown"), f"state {b['state']}")
                    check(isinstance(b["id"], int), "light ids are integers")
                    x, y, z = b["position"]
                    # Their filter: red or yellow lights that affect the ego, inside the grid.
                    if (b["affects_ego"] and b["state"] != "Green" and MIN_XY < x < MAX_XY
                            and MIN_XY < y < MAX_XY and MIN_Z < z < MAX_Z):
                        lights_kept += 1
                samples += 1
    check(samples > 0, "their loader finds samples")
    return {"sub_roots": len(sub_roots), "samples": samples, "speed_classes": classes,
            "commands": sorted(commands), "light_boxes": light_boxes,
            "light_boxes_kept": lights_kept}


if __name__ == "__main__":
    main(*sys.argv[1:4])
