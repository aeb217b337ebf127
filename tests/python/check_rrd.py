#!/usr/bin/env python3
"""Checks a Rerun recording written by `mvprep rerun` with the official Rerun SDK of the same
version (rerun-sdk), against its source read independently: an episode with the official MCAP
readers, or dataset samples with the Python shard reader. Fails (exit 1) on any mismatch and
prints a JSON report of what it counted.

    python check_rrd.py episode FILE.rrd EPISODE.mcap
    python check_rrd.py samples FILE.rrd DATASET SPLIT FIRST COUNT
"""
import collections
import json
import sys
from pathlib import Path

import numpy as np
import rerun as rr
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from mvdata.shards import ShardDataset

F32 = 34  # rerun ChannelDatatype.F32


def check(condition, what):
    if not condition:
        raise AssertionError(what)


class Recording:
    """Rows per entity path, sorted by a timeline, as {column: value} dicts (lazy values)."""

    def __init__(self, path, timeline):
        reader = rr.experimental.RrdReader(path)
        self.recordings = reader.recordings()
        self.static = {}
        rows = collections.defaultdict(list)
        for chunk in reader.stream().to_chunks():
            batch = chunk.to_record_batch()
            names = batch.schema.names
            if chunk.is_static:
                self.static[chunk.entity_path] = batch
                continue
            check(timeline in names, f"{chunk.entity_path} is not on the {timeline} timeline")
            times = batch.column(timeline).to_pylist()
            for i, t in enumerate(times):
                rows[chunk.entity_path].append((t, batch, i))
        self.rows = {k: sorted(v, key=lambda r: r[0]) for k, v in rows.items()}

    def blueprint_origins(self, path):
        """(view kind, origin) of every view of the file's blueprint."""
        reader = rr.experimental.RrdReader(path)
        check(len(reader.blueprints()) == 1, "the file carries one blueprint")
        views = []
        for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
            batch = chunk.to_record_batch()
            if "ViewBlueprint:space_origin" in batch.schema.names:
                kind = batch.column("ViewBlueprint:class_identifier")[0].as_py()[0]
                views.append((kind, batch.column("ViewBlueprint:space_origin")[0].as_py()[0]))
        return views

    def check_layout(self, path):
        """Every view of the blueprint shows logged data: its origin or something under it."""
        entities = set(self.rows) | set(self.static)
        views = self.blueprint_origins(path)
        check(len(views) >= 5, f"a layout with views, not {views}")
        for kind, origin in views:
            check(any(e == origin or e.startswith(origin + "/") for e in entities),
                  f"the {kind} view at {origin} would be empty")
        return len(views)

    def count(self, path):
        return len(self.rows.get(path, []))

    def times(self, path):
        return [t for t, _, _ in self.rows[path]]

    def row(self, path, k, column):
        """The instances of `column` in row k of `path`."""
        _, batch, i = self.rows[path][k]
        return batch.column(column)[i]

    def value(self, path, k, column):
        """The first instance of `column` in row k of `path`."""
        return self.row(path, k, column).values[0]

    def static_value(self, path, column):
        return self.static[path].column(column)[0].values


def as_bytes(list_scalar):
    return np.asarray(list_scalar.values).astype(np.uint8).tobytes()


def read_mcap(path):
    frames = {"rgb": [], "bev": [], "points": [], "bev_semantic": [], "policy": []}
    poses = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = ["/camera/front/rgb", "/lidar/bev", "/lidar/points", "/ego/state", "/vehicle/physics",
                  "/bev/semantic", "/policy/action"]
        for _, channel, _message, m in reader.iter_decoded_messages(topics=topics, log_time_order=True):
            if channel.topic == "/camera/front/rgb":
                frames["rgb"].append(bytes(m.data))
            elif channel.topic == "/lidar/bev":
                grid = np.frombuffer(m.data, np.uint8).reshape(256, 256, 2)
                frames["bev"].append(np.transpose(grid, (2, 0, 1)).copy())
            elif channel.topic == "/bev/semantic":
                frames["bev_semantic"].append(np.frombuffer(m.data, np.uint8).reshape(256, 256).copy())
            elif channel.topic == "/policy/action":
                frames["policy"].append([(w.x, w.y) for w in m.waypoints_ego_m])
            elif channel.topic == "/lidar/points":
                frames["points"].append(len(m.data) // m.point_stride)
            elif channel.topic == "/ego/state":
                poses.append((m.position_world_m.x, m.position_world_m.y, m.yaw_rad, m.speed_mps))
            else:
                physics = m
    return frames, poses, physics


def check_episode(rrd, mcap_path):
    frames, poses, physics = read_mcap(mcap_path)
    rec = Recording(rrd, "step")
    check(len(rec.recordings) == 1, f"one recording, not {rec.recordings}")
    check(rec.recordings[0].recording_id == Path(mcap_path).stem, "recording id = episode name")
    n_frames, n_steps = len(frames["rgb"]), len(poses)
    per_frame = ["camera/rgb", "camera/depth", "camera/semantic", "bev/grid", "bev/image", "bev/semantic",
                 "world/ego/lidar", "world/ego/waypoints", "world/actors/vehicles",
                 "world/actors/traffic_lights"]
    per_step = ["world/ego", "plots/speed/speed_mps", "plots/speed/target_speed_mps",
                "plots/control/throttle", "plots/control/steer", "plots/control/brake",
                "plots/gear", "plots/engine_rpm", "world/ego/plan", "world/ego/target_points"]
    for p in per_frame:
        check(rec.count("/" + p) == n_frames, f"{p}: {rec.count('/' + p)} rows for {n_frames} frames")
    for p in per_step:
        check(rec.count("/" + p) == n_steps, f"{p}: {rec.count('/' + p)} rows for {n_steps} steps")
    # A learned policy's waypoints, every step it drove (none in collected episodes).
    check(rec.count("/world/ego/policy_waypoints") == len(frames["policy"]),
          f"policy waypoints: {rec.count('/world/ego/policy_waypoints')} rows for {len(frames['policy'])} answers")
    for k in range(0, len(frames["policy"]), 53):
        got = np.asarray(rec.row("/world/ego/policy_waypoints", k, "Points3D:positions").as_py())[:, :2]
        check(np.allclose(got, np.asarray(frames["policy"][k]), atol=1e-4), f"step {k}: the policy's waypoints")
    # Sensor rows sit at steps 0, 5, 10, ...
    check(rec.times("/camera/rgb") == [5 * k for k in range(n_frames)], "camera rows every 5th step")

    for k in (0, n_frames - 1):
        check(str(rec.value("/camera/rgb", k, "EncodedImage:media_type")) == "image/jpeg",
              "media type image/jpeg")
        jpeg = as_bytes(rec.value("/camera/rgb", k, "EncodedImage:blob"))
        check(jpeg[:3] == b"\xff\xd8\xff", "the image is a JPEG")
        check(jpeg == frames["rgb"][k], f"frame {k}: the JPEG is the recorded one")
        t = rec.value("/bev/grid", k, "Tensor:data").as_py()
        check(t["shape"] == [2, 256, 256], f"BEV tensor shape {t['shape']}")
        grid = np.asarray(t["buffer"], np.uint8).reshape(2, 256, 256)
        check(np.array_equal(grid, frames["bev"][k]), f"frame {k}: BEV grid equals the MCAP grid")
        labels = np.asarray(rec.row("/bev/semantic", k, "SegmentationImage:buffer").as_py(), np.uint8)
        check(np.array_equal(labels.reshape(256, 256), frames["bev_semantic"][k]),
              f"frame {k}: the BEV label equals the MCAP one")
        points = len(rec.row("/world/ego/lidar", k, "Points3D:positions"))
        check(points == frames["points"][k], f"frame {k}: {points} LiDAR points, not {frames['points'][k]}")
    depth_format = rec.value("/camera/depth", 0, "DepthImage:format").as_py()
    check((depth_format["width"], depth_format["height"], depth_format["channel_datatype"])
          == (1024, 256, F32), f"depth format {depth_format}")
    # The ego's transform follows /ego/state.
    max_pose_error = 0.0
    for k in range(0, n_steps, 97):
        tr = rec.value("/world/ego", k, "Transform3D:translation").as_py()
        x, y, _, _ = poses[k]
        max_pose_error = max(max_pose_error, abs(tr[0] - x), abs(tr[1] - y))
    check(max_pose_error < 1e-2, f"ego transform off by {max_pose_error} m")
    speed = rec.value("/plots/speed/speed_mps", n_steps // 2, "Scalars:scalars").as_py()
    check(abs(speed - poses[n_steps // 2][3]) < 1e-9, "speed plot = /ego/state speed")

    classes = rec.static_value("/camera/semantic", "AnnotationContext:context")[0].as_py()
    labels = {c["class_id"]: c["class_description"]["info"]["label"] for c in classes}
    check(labels[7] == "Road" and labels[10] == "Vehicles" and len(labels) == 23, "CARLA classes")
    bev_classes = rec.static_value("/bev/semantic", "AnnotationContext:context")[0].as_py()
    bev_labels = {c["class_id"]: c["class_description"]["info"]["label"] for c in bev_classes}
    check(bev_labels[1] == "road" and bev_labels[8] == "red light" and len(bev_labels) == 11,
          "TransFuser++'s BEV classes")
    lanes = rec.static_value("/world/map/lanes", "LineStrips3D:strips")
    check(len(lanes) > 10, "the road map has lanes")
    doc = str(rec.static_value("/vehicle/physics", "TextDocument:text")[0])
    check(physics.id in doc and "physics vector" in doc.lower(), "the physics document names the vehicle")
    check(rec.count("/episode/summary") == 1, "one summary")
    views = rec.check_layout(rrd)
    return {"frames": n_frames, "views": views, "steps": n_steps, "policy_answers": len(frames["policy"]), "lanes": len(lanes),
            "max_pose_error_m": max_pose_error, "entities": sorted(rec.rows) + sorted(rec.static)}


def check_samples(rrd, dataset, split, first, count):
    ds = ShardDataset(dataset, split)
    rec = Recording(rrd, "sample")
    check(len(rec.recordings) == 1, f"one recording, not {rec.recordings}")
    check(rec.count("/sample/rgb") == count, f"{rec.count('/sample/rgb')} rows for {count} samples")
    check(rec.times("/sample/rgb") == list(range(first, first + count)), "sample timeline = index")
    for j in range(count):
        s = ds[first + j]
        jpeg = as_bytes(rec.value("/sample/rgb", j, "EncodedImage:blob"))
        check(jpeg == bytes(s["rgb_jpeg"]) and jpeg[:2] == b"\xff\xd8", f"sample {first + j}: JPEG")
        t = rec.value("/sample/bev/grid", j, "Tensor:data").as_py()
        check(t["shape"] == [2, 256, 256], f"BEV tensor shape {t['shape']}")
        check(np.array_equal(np.asarray(t["buffer"], np.uint8).reshape(2, 256, 256), s["lidar_bev"]),
              "BEV grid = the sample's")
        bars = rec.value("/sample/physics/normalised", j, "BarChart:values").as_py()
        check(bars["shape"] == [len(s["physics"])], "one bar per physics dimension")
        check(np.allclose(np.asarray(bars["buffer"], np.float32), s["physics"]), "bars = physics")
        mask = rec.value("/sample/physics/mask", j, "BarChart:values").as_py()
        check(np.array_equal(np.asarray(mask["buffer"], np.uint8), s["physics_mask"]), "mask bars")
        pixels = np.asarray(rec.row("/sample/bev/image/waypoints", j, "Points2D:positions").as_py(), np.float32)
        wp = s["waypoints"]
        expected = np.stack([(32.0 - wp[:, 1]) / 0.25, (32.0 - wp[:, 0]) / 0.25], axis=1)
        check(np.allclose(pixels, expected, atol=1e-4), "waypoints drawn at their BEV cells")
    table = str(rec.value("/sample/physics/table", 0, "TextDocument:text"))
    names = ds.physics_names
    check(all(n in table for n in names), "the physics table names every dimension")
    return {"samples": count, "dimensions": len(names), "views": rec.check_layout(rrd)}


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "episode":
        report = check_episode(sys.argv[2], sys.argv[3])
    else:
        report = check_samples(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), int(sys.argv[6]))
    print(json.dumps(report))
