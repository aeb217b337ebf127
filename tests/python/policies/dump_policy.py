#!/usr/bin/env python3
"""A test policy: follows the route at 5 m/s (python/examples/route_policy.py's answer) and writes
every observation of a sensor step (step % 5 == 0) to DUMP as length-prefixed MessagePack, as
it arrived, for comparison with the shard samples of the same recorded episodes.

    dump_policy.py DUMP [FIELD,FIELD,...]

With fields, its hello names them as what it reads (mvdata then draws only their sensors).
"""
import sys

import msgpack
import numpy as np

from mvdata import policy as mvdata_policy

dump = open(sys.argv[1], "ab")


def act(obs):
    if obs["step"] % 5 == 0:
        raw = {k: mvdata_policy.encode_array(v, v.dtype) if isinstance(v, np.ndarray) else v for k, v in obs.items()}
        body = msgpack.packb(raw, use_bin_type=True)
        dump.write(len(body).to_bytes(4, "little") + body)
        dump.flush()
    route = obs["route"]
    ahead = route[route[:, 0] > 0.0]
    if len(ahead) == 0:
        ahead = route[-1:] if len(route) else np.zeros((1, 2))
    return {"waypoints": mvdata_policy.waypoints_along(ahead, 5.0).astype(np.float32)}


reads = sys.argv[2].split(",") if len(sys.argv) > 2 else None
mvdata_policy.serve(act, name="dump", reads=reads)
