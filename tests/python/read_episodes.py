#!/usr/bin/env python3
"""Independent reader of mvcollect output: opens every episode of OUT/manifest.jsonl with the
official Python `mcap` and `mcap-protobuf-support` packages (no mvdata code) and prints, as JSON,
what it found: message counts per topic, schema names, the physics message, the summary, and
checks of the sensor payloads (JPEG magic, image and grid sizes, point stride, class ids); the
ego's route position at the first and last step; for a policy's episode, its restarts after
standing (`creep`); the scenario events; the pedestrians of `/scene/actors` and the LiDAR points on them (read from
the points' ego frame into the world with `/ego/state`); the topics of each chunk and its
message count per topic (from the message indexes).

    python read_episodes.py OUT
"""
import json
import math
import struct
import sys
from collections import Counter
from pathlib import Path

import numpy
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory


def read_episode(path):
    counts = Counter()
    schemas = {}
    out = {"problems": []}
    problems = out["problems"]
    semantic_classes = set()
    last_time = {}
    ego_poses, pedestrian_cubes, pedestrian_ids, kinds = {}, {}, set(), Counter()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schemas[channel.topic] = summary.schemas[channel.schema_id].name
        out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        out["attachments"] = [a.name for a in reader.iter_attachments()]
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] += 1
            if message.log_time < last_time.get(topic, -1):
                problems.append(f"{topic}: log times go backwards")
            last_time[topic] = message.log_time
            if topic == "/camera/front/rgb":
                if decoded.format != "jpeg" or decoded.data[:2] != b"\xff\xd8":
                    problems.append("rgb is not a JPEG")
            elif topic == "/camera/front/depth":
                if decoded.encoding != "32FC1" or len(decoded.data) != decoded.width * decoded.height * 4:
                    problems.append("bad depth image")
                elif counts[topic] == 1:
                    out["depth_center_m"] = struct.unpack_from("<f", decoded.data, 4 * (decoded.height // 2 * decoded.width + decoded.width // 2))[0]
            elif topic == "/camera/front/semantic":
                if decoded.encoding != "mono8" or len(decoded.data) != decoded.width * decoded.height:
                    problems.append("bad semantic image")
                semantic_classes.update(set(decoded.data))
                out["image_size"] = [decoded.width, decoded.height]
            elif topic == "/lidar/points":
                fields = {f.name: (f.offset, f.type) for f in decoded.fields}
                # x, y, z float32 (type 7), intensity uint8 (type 1), 13 bytes a point.
                packed = {"x": (0, 7), "y": (4, 7), "z": (8, 7), "intensity": (12, 1)}
                if decoded.point_stride != 13 or fields != packed or len(decoded.data) % 13 != 0:
                    problems.append("bad point cloud")
                out.setdefault("points_first_frame", len(decoded.data) // 13)
            elif topic == "/lidar/bev":
                if decoded.column_count != 256 or len(decoded.data) != 256 * 256 * 2:
                    problems.append("bad bev grid")
            elif topic == "/vehicle/physics":
                out["physics"] = MessageToDict(decoded, preserving_proto_field_name=True)
            elif topic == "/episode/summary":
                out["summary"] = MessageToDict(decoded, preserving_proto_field_name=True)
            elif topic == "/policy/action":
                creep = out.setdefault("creep", {"creeping_steps": 0, "held_steps": 0, "first_s": None})
                if decoded.creeping:
                    creep["creeping_steps"] += 1
                    if creep["first_s"] is None:
                        creep["first_s"] = decoded.time_s
                creep["held_steps"] += int(decoded.creep_held)
            elif topic == "/ego/state":
                out.setdefault("route_s_m", [decoded.route_s_m, decoded.route_s_m])[1] = decoded.route_s_m
                ego_poses[message.log_time] = (decoded.position_world_m.x, decoded.position_world_m.y, decoded.yaw_rad)
            elif topic == "/scenario/events":
                out.setdefault("scenario_events", []).append(
                    {"time_s": decoded.time_s, "kind": decoded.kind, "actor": decoded.actor})
            elif topic == "/scene/actors":
                cubes = []
                for entity in decoded.entities:
                    meta = {kv.key: kv.value for kv in entity.metadata}
                    kinds[meta.get("kind", "other" if "state" in meta else "untagged")] += 1
                    if meta.get("kind") == "pedestrian":
                        pedestrian_ids.add(entity.id)
                        cubes.extend(entity.cubes)
                if cubes:
                    pedestrian_cubes[message.log_time] = cubes
            elif topic == "/tf" and counts[topic] == 1:
                out["tf_frames"] = [(t.parent_frame_id, t.child_frame_id) for t in decoded.transforms]
        out["actor_kinds"] = dict(kinds)
        out["pedestrians"] = len(pedestrian_ids)
        out["pedestrian_ids"] = sorted(pedestrian_ids)
        out["lidar_points_on_pedestrians"] = points_on_cubes(reader, ego_poses, pedestrian_cubes)
    out["counts"] = dict(counts)
    out["chunks"] = chunk_topics(path, summary)
    out["schemas"] = schemas
    out["semantic_classes"] = sorted(semantic_classes)
    return out


def chunk_topics(path, summary):
    """Each chunk's messages per topic, in file order (the message index records that follow a
    chunk count its messages per channel; the chunks are not decompressed)."""
    chunks = []
    with open(path, "rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                chunks.append({})
            elif isinstance(record, MessageIndex) and record.records:
                chunks[-1][summary.channels[record.channel_id].topic] = len(record.records)
    return chunks


def cloud_xyz(cloud):
    """The points of a foxglove.PointCloud as float64 [N, 3], read through its fields."""
    types = {7: "<f4", 1: "u1"}  # PackedElementField NumericType: FLOAT32, UINT8
    dtype = numpy.dtype({"names": [f.name for f in cloud.fields],
                         "offsets": [f.offset for f in cloud.fields],
                         "formats": [types[f.type] for f in cloud.fields],
                         "itemsize": cloud.point_stride})
    points = numpy.frombuffer(cloud.data, dtype)
    return numpy.stack([points["x"], points["y"], points["z"]], axis=1).astype(numpy.float64)


def points_on_cubes(reader, ego_poses, cubes_by_time):
    """LiDAR points (ego frame: box centre, z up from the ground) inside any of the cubes
    (world frame) recorded at the same time."""
    inside = 0
    for _, _, message, decoded in reader.iter_decoded_messages(topics=["/lidar/points"], log_time_order=False):
        cubes = cubes_by_time.get(message.log_time)
        pose = ego_poses.get(message.log_time)
        if not cubes or pose is None:
            continue
        ex, ey, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        xyz = cloud_xyz(decoded)
        wx = ex + c * xyz[:, 0] - s * xyz[:, 1]
        wy = ey + s * xyz[:, 0] + c * xyz[:, 1]
        hit = numpy.zeros(len(xyz), dtype=bool)
        for cube in cubes:
            q = cube.pose.orientation
            cube_yaw = 2.0 * math.atan2(q.z, q.w)
            bc, bs = math.cos(cube_yaw), math.sin(cube_yaw)
            dx, dy = wx - cube.pose.position.x, wy - cube.pose.position.y
            hit |= (
                (numpy.abs(bc * dx + bs * dy) <= cube.size.x / 2 + 0.05)
                & (numpy.abs(-bs * dx + bc * dy) <= cube.size.y / 2 + 0.05)
                & (numpy.abs(xyz[:, 2] - cube.pose.position.z) <= cube.size.z / 2 + 0.05)
            )
        inside += int(hit.sum())
    return inside


def main(root):
    root = Path(root)
    report = {}
    for line in (root / "manifest.jsonl").read_text().splitlines():
        entry = json.loads(line)
        if entry["status"] == "failed":
            continue
        report[entry["episode"]] = read_episode(root / entry["path"])
    json.dump(report, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
