#!/usr/bin/env python3
"""The straightforward Python pipeline mvprep is compared with (scripts/bench.sh): the same work
on the same episodes with the usual libraries - mcap + mcap-protobuf-support to decode (reading
only the topics a sample needs, as mvprep does), numpy for labels and physics, msgpack +
zstandard to write samples in mvprep's format.

    python_pipeline.py OUT EPISODE.mcap ...    (prints: input bytes, samples, seconds)
"""
import math
import sys
import time
from pathlib import Path

import msgpack
import numpy as np
import zstandard
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

PRED_LEN, INTERVAL, SKIP = 8, 0.25, 2.5
# Only what a sample needs: the indexed reader then skips the chunks of the other topics.
TOPICS = ["/ego/state", "/ego/control", "/route/target", "/camera/front/rgb", "/lidar/bev", "/vehicle/physics"]


def arr(dtype, shape, a):
    return {"dtype": dtype, "shape": list(shape), "data": np.ascontiguousarray(a, dtype="<f4" if dtype == "float32" else "u1").tobytes()}


def main(out, paths):
    started = time.perf_counter()
    cctx = zstandard.ZstdCompressor(level=1)  # mvprep's level (preprocess/src/shard.rs)
    total_bytes = 0
    samples = 0
    with open(out, "wb") as shard:
        for path in paths:
            total_bytes += Path(path).stat().st_size
            poses, frames, physics = [], {}, None
            with open(path, "rb") as f:
                reader = make_reader(f, decoder_factories=[DecoderFactory()])
                for _, channel, message, m in reader.iter_decoded_messages(topics=TOPICS):
                    t = message.log_time
                    topic = channel.topic
                    if topic == "/ego/state":
                        poses.append((m.time_s, m.position_world_m.x, m.position_world_m.y, m.yaw_rad, m.speed_mps))
                    elif topic == "/camera/front/rgb":
                        frames.setdefault(t, {})["rgb"] = bytes(m.data)
                    elif topic == "/lidar/bev":
                        g = np.frombuffer(m.data, np.uint8).reshape(256 * 256, 2)
                        frames.setdefault(t, {})["bev"] = np.stack([g[:, 0], g[:, 1]]).reshape(2, 256, 256)
                    elif topic == "/route/target":
                        frames.setdefault(t, {})["target"] = (m.target_point_ego_m.x, m.target_point_ego_m.y, m.command)
                    elif topic == "/ego/control":
                        frames.setdefault(t, {})["control"] = (m.throttle, m.steer, m.brake)
                    elif topic == "/vehicle/physics":
                        physics = (np.array(m.physics_vector), np.array(m.physics_mask))
            p = np.array(poses)
            raw, mask = physics
            norm = np.where(mask == 1, raw / np.maximum(np.abs(raw).max(), 1e-9), 0.0)
            for k, t in enumerate(sorted(f for f in frames if "rgb" in frames[f])):
                fr = frames[t]
                t_s = t * 1e-9
                if t_s < SKIP - 1e-9 or t_s + PRED_LEN * INTERVAL > p[-1, 0] + 1e-9:
                    continue
                i0 = int(np.argmin(np.abs(p[:, 0] - t_s)))
                c, s = math.cos(p[i0, 3]), math.sin(p[i0, 3])
                ts = t_s + INTERVAL * np.arange(1, PRED_LEN + 1)
                dx, dy = np.interp(ts, p[:, 0], p[:, 1]) - p[i0, 1], np.interp(ts, p[:, 0], p[:, 2]) - p[i0, 2]
                wps = np.stack([c * dx + s * dy, -s * dx + c * dy], axis=1)
                sample = {
                    "rgb_jpeg": fr["rgb"], "lidar_bev": arr("uint8", (2, 256, 256), fr["bev"]),
                    "waypoints": arr("float32", wps.shape, wps), "target_point": arr("float32", (2,), fr["target"][:2]),
                    "command": fr["target"][2], "speed": float(p[i0, 4]), "control": arr("float32", (3,), fr["control"]),
                    "physics": arr("float32", norm.shape, norm), "physics_mask": arr("uint8", mask.shape, mask),
                    "physics_raw": arr("float32", raw.shape, raw), "vehicle": "", "episode": Path(path).stem,
                    "frame": k, "time_s": t_s,
                }
                shard.write(cctx.compress(msgpack.packb(sample, use_bin_type=True)))
                samples += 1
    print(total_bytes, samples, time.perf_counter() - started)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
