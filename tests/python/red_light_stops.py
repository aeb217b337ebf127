#!/usr/bin/env python3
"""Per episode of a recorded collection (or evaluation), with the official MCAP readers: the
steps the ego stood (below 0.1 m/s) with a red light ahead (`/privileged` light_state 3), and
the signal states it drove past a stop line in. Prints JSON by episode.

    red_light_stops.py OUT
"""
import json
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def episode(path):
    stood_at_red, passed = 0, []
    speed = {}
    lights = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(topics=["/ego/state", "/privileged"]):
            if channel.topic == "/ego/state":
                speed[message.log_time] = msg.speed_mps
            else:
                lights.append((message.log_time, msg.light_state, msg.light_distance_m))
    previous = None
    for t, state, distance in lights:
        if state == 3 and speed.get(t, 1.0) < 0.1:
            stood_at_red += 1
        # The line is passed when the distance jumps up (the next signal, or none).
        if previous is not None and distance > previous[1] + 5.0 and previous[1] < 2.0:
            passed.append(previous[0])
        previous = (state, distance)
    return {"stood_at_red_steps": stood_at_red, "states_passed": passed}


def main():
    out = {p.stem: episode(p) for p in sorted(Path(sys.argv[1]).glob("episodes/*.mcap"))}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
