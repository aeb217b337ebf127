#!/usr/bin/env python3
"""Checks the installed `mvdata` package on a real shard dataset (tests/tests/it/python_package.rs
runs it in a fresh venv): random access and streaming agree, a dataset pickles and reopens its
files, both JPEG decoders give the same picture, a DataLoader's workers give the batches one
process does, and `collate` stacks what it should. Prints a JSON report; fails on any error.

    check_package.py SHARDS
"""
import json
import pickle
import sys

import numpy as np
import torch
from torch.utils.data import DataLoader

import mvdata
from mvdata import jpeg
from mvdata.route import route_frame
from mvdata.shards import ShardDataset
from mvdata.torch import MVDataset, collate


def check(ok: bool, what: str) -> None:
    if not ok:
        sys.exit(f"check_package: {what}")


def main(root: str) -> None:
    ds = ShardDataset(root, "train")
    n = len(ds)
    check(n >= 10, f"{n} samples")
    streamed = list(ds.stream())
    check(len(streamed) == n, f"stream gave {len(streamed)} of {n}")
    for k in (0, n // 2, n - 1, -1):
        a, b = ds[k], streamed[k]
        check(sorted(a) == sorted(b), f"sample {k}: fields differ")
        check(all(np.array_equal(a[f], b[f]) if isinstance(a[f], np.ndarray) else a[f] == b[f] for f in a),
              f"sample {k}: random access and stream differ")
    try:
        ds[n]
        check(False, "ds[len] did not raise")
    except IndexError:
        pass

    # A pickled dataset (a spawned worker's copy) opens its own files and reads the same.
    again = pickle.loads(pickle.dumps(ds))
    check(again.raw(n - 1) == ds.raw(n - 1), "a pickled dataset reads other bytes")

    # Both decoders: the same picture within libjpeg's rounding, the size of the camera.
    decoded = ShardDataset(root, "train", decode_rgb=True, jpeg_decoder="simplejpeg")[0]["rgb"]
    by_pillow = jpeg.decoder("pillow")(ds[0]["rgb_jpeg"])
    check(decoded.dtype == np.uint8 and decoded.ndim == 3 and decoded.shape[2] == 3, f"rgb {decoded.shape}")
    check(decoded.shape == by_pillow.shape, f"decoders: {decoded.shape} vs {by_pillow.shape}")
    diff = np.abs(decoded.astype(int) - by_pillow.astype(int))
    check(diff.mean() < 1.0 and diff.max() <= 16, f"decoders differ: mean {diff.mean():.2f}, max {diff.max()}")

    # The DataLoader: two workers give exactly the batches of one process.
    data = MVDataset(root, "train")
    one = list(DataLoader(data, batch_size=8, num_workers=0, collate_fn=collate))
    two = list(DataLoader(data, batch_size=8, num_workers=2, collate_fn=collate))
    check(len(one) == len(two) == (n + 7) // 8, f"{len(one)} / {len(two)} batches")
    for x, y in zip(one, two):
        for key, value in x.items():
            same = torch.equal(value, y[key]) if isinstance(value, torch.Tensor) else value == y[key]
            check(same, f"batch field {key} differs between 0 and 2 workers")
    first = one[0]
    check(first["rgb"].shape == (8, 3, *decoded.shape[:2]) and first["rgb"].dtype == torch.uint8, f"rgb {first['rgb'].shape}")
    check(first["lidar_bev"].shape == (8, 2, 256, 256) and first["lidar_bev"].dtype == torch.float32, "lidar_bev")
    check(torch.allclose(first["lidar_bev"][0], torch.from_numpy(ds[0]["lidar_bev"].astype(np.float32) / 5.0)), "lidar scale")
    check(first["physics"].shape == (8, len(ds.physics_names)), f"physics {first['physics'].shape}")
    check(isinstance(first["vehicle"], list) and len(first["vehicle"]) == 8, "names are lists")

    # route_frame: a point 1 m left of a straight route 5 m ahead.
    along, offset, heading = route_frame(np.array([[1.0, 0.0], [10.0, 0.0]]), np.array([[5.0, 1.0]]))
    check(abs(along[0] - 5.0) < 1e-9 and abs(offset[0] - 1.0) < 1e-9 and abs(heading[0]) < 1e-9, "route_frame")

    print(json.dumps({"version": mvdata.__version__, "samples": n, "rgb": list(decoded.shape),
                      "decoder_mean_diff": float(diff.mean()), "batches": len(one), "fastest_decoder": jpeg.decoder_name()}))


if __name__ == "__main__":
    main(sys.argv[1])
