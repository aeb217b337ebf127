#!/usr/bin/env python3
"""Compares two camera pictures written by `bench_sensors --dump DIR` (RGB, then depth as
little-endian float32, then the semantic ids, one view of WIDTH x HEIGHT): the share of pixels
whose semantic id agrees, whose depth is within 1 % and whose colour is the same (issue 40's
test of a faster camera: at least 99 % and within 1 %).
  compare_pictures.py A.bin B.bin [--width 1024 --height 256]
"""
import argparse
import sys

import numpy as np


def split(path, pixels):
    raw = np.fromfile(path, dtype=np.uint8)
    if raw.size != 8 * pixels:
        sys.exit(f"{path}: {raw.size} bytes, not the {8 * pixels} of {pixels} pixels")
    rgb = raw[: 3 * pixels].reshape(-1, 3)
    depth = raw[3 * pixels : 7 * pixels].view("<f4")
    return rgb, depth, raw[7 * pixels :]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--height", type=int, default=256)
    args = ap.parse_args()
    pixels = args.width * args.height
    (rgb_a, depth_a, sem_a), (rgb_b, depth_b, sem_b) = split(args.a, pixels), split(args.b, pixels)
    within = np.abs(depth_a - depth_b) <= 0.01 * np.abs(depth_a)
    print(
        f"semantics agree {100 * np.mean(sem_a == sem_b):.4f} %, "
        f"depth within 1 % {100 * np.mean(within):.4f} %, "
        f"colour the same {100 * np.mean((rgb_a == rgb_b).all(axis=1)):.4f} %"
    )


if __name__ == "__main__":
    main()
