"""Serve a driving policy to `mvcollect evaluate --policy` (docs/evaluation.md), with only
msgpack and numpy.

    from mvdata.policy import serve

    def act(obs):
        # obs: the fields of a shard sample without its labels, plus `step` and `route`
        return {"waypoints": my_model(obs)}      # float [N >= 4, 2], ego frame, 0.25 s apart

    serve(act, name="my-model")                      # every field, every sensor drawn
    serve(act, name="planner", reads=PRIVILEGED_FIELDS)  # no sensor drawn: fast closed loop

The protocol: MessagePack maps, each preceded by its length (4 bytes, little-endian), on stdin
(from mvdata) and stdout (to mvdata). `serve` answers mvdata's hello, calls `on_episode` /
`on_episode_end` (if given) at episode boundaries, and `act` for every observation. Whatever the
policy prints after importing this module goes to stderr: stdout carries only the protocol.

An observation holds rgb_jpeg (bytes), lidar_bev uint8 [2, 256, 256], target_point float32 [2],
command int, speed float (m/s), physics / physics_raw float32 [D], physics_mask uint8 [D],
vehicle, episode, time_s, step (20 Hz), route float32 [K <= 64, 2] (dense route points 1 m
apart, ego frame), and the privileged fields: light_state int (0 no signal within 100 m, 1
green, 2 yellow, 3 red), light_distance_m float (front bumper to its stop line; 100 when none),
actors float32 [32, 8] (x_m, y_m, yaw_rad, speed_mps, length_m, width_m, kind: 1 vehicle, 2
parked, 3 pedestrian, braking) with actors_mask uint8 [32], and speed_limit_mps float.
`reads` names the fields the policy uses: mvdata then draws only the sensors they need (none
without rgb_jpeg and lidar_bev) and leaves the sensor fields it does not draw out.
An action is a dict with `waypoints` (and optionally `target_speed_mps`), or with `control` =
{throttle, steer, brake} (steer positive left).
"""
import struct
import sys
from typing import IO, Any, Callable, Dict, Iterable, Mapping, Optional

import msgpack
import numpy as np

from mvdata.arrays import decode_arrays, encode_array
from mvdata.route import route_frame, waypoints_along

__all__ = ["OBSERVATION_FIELDS", "PRIVILEGED_FIELDS", "decode_observation", "encode_action", "read_message",
           "route_frame", "serve", "waypoints_along", "write_message"]

Observation = Dict[str, Any]
Action = Mapping[str, Any]

PROTOCOL = "mvdata-policy"
PROTOCOL_VERSION = 1
# Every field of an observation (the hello's `observation_fields`).
OBSERVATION_FIELDS = ("rgb_jpeg", "lidar_bev", "target_point", "command", "speed", "physics", "physics_mask",
                      "physics_raw", "vehicle", "episode", "time_s", "step", "route", "light_state",
                      "light_distance_m", "actors", "actors_mask", "speed_limit_mps")
# The fields a planner without sensors reads (PlanT's inputs, docs/evaluation.md).
PRIVILEGED_FIELDS = ("route", "speed", "speed_limit_mps", "light_state", "light_distance_m", "actors",
                     "actors_mask", "target_point", "command", "physics", "physics_mask")

# The protocol owns stdout: from the moment this module is imported, whatever the policy prints
# (print(), a library's progress output) goes to stderr, and `serve` writes to the real stdout.
_PROTOCOL_OUT = sys.stdout.buffer
sys.stdout = sys.stderr


def read_message(stream: IO[bytes]) -> Optional[Dict[str, Any]]:
    """The next message, or None at the end of the stream."""
    head = stream.read(4)
    if len(head) < 4:
        return None
    (length,) = struct.unpack("<I", head)
    body = stream.read(length)
    if len(body) < length:
        return None
    message: Dict[str, Any] = msgpack.unpackb(body, raw=False)
    return message


def write_message(stream: IO[bytes], message: Mapping[str, Any]) -> None:
    """`message` with its length in front, flushed."""
    body = msgpack.packb(message, use_bin_type=True)
    stream.write(struct.pack("<I", len(body)))
    stream.write(body)
    stream.flush()


def decode_observation(message: Dict[str, Any]) -> Observation:
    """An observation message with its arrays as numpy arrays."""
    return decode_arrays(message)


def encode_action(action: Action) -> Dict[str, Any]:
    """An action dict as its message: numpy waypoints become a float32 array."""
    out: Dict[str, Any] = {"type": "action"}
    if "control" in action:
        c = action["control"]
        out["control"] = {k: float(c[k]) for k in ("throttle", "steer", "brake")}
        return out
    wp = action["waypoints"]
    out["waypoints"] = encode_array(wp) if isinstance(wp, np.ndarray) else [[float(x), float(y)] for x, y in wp]
    if action.get("target_speed_mps") is not None:
        out["target_speed_mps"] = float(action["target_speed_mps"])
    return out


def serve(act: Callable[[Observation], Action], name: str = "policy",
          on_episode: Optional[Callable[[Dict[str, Any]], None]] = None,
          on_episode_end: Optional[Callable[[Dict[str, Any]], None]] = None,
          stdin: Optional[IO[bytes]] = None, stdout: Optional[IO[bytes]] = None,
          reads: Optional[Iterable[str]] = None) -> None:
    """Answers mvdata until it says bye or closes the pipe. `act(obs) -> action`. `reads`: the
    observation fields the policy uses (None: every field, every sensor drawn)."""
    stdin = stdin or sys.stdin.buffer
    stdout = stdout or _PROTOCOL_OUT
    hello = read_message(stdin)
    if hello is None:
        return
    if hello.get("type") != "hello" or hello.get("protocol") != PROTOCOL:
        raise RuntimeError(f"expected mvdata's hello, got {hello!r:.200}")
    if hello.get("protocol_version") != PROTOCOL_VERSION:
        raise RuntimeError(f"mvdata speaks protocol version {hello.get('protocol_version')}, this helper {PROTOCOL_VERSION}")
    reply: Dict[str, Any] = {"type": "hello", "protocol_version": PROTOCOL_VERSION, "name": name}
    if reads is not None:
        reply["reads"] = list(reads)
    write_message(stdout, reply)
    while True:
        message = read_message(stdin)
        if message is None or message["type"] == "bye":
            return
        kind = message["type"]
        if kind == "episode":
            if on_episode:
                on_episode(message)
        elif kind == "episode_end":
            if on_episode_end:
                on_episode_end(message)
        elif kind == "observation":
            write_message(stdout, encode_action(act(decode_observation(message))))
        else:
            raise RuntimeError(f"unknown message type {kind!r}")
