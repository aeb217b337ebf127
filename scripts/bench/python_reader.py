#!/usr/bin/env python3
"""The Python reader's speed (scripts/bench.sh): samples per second of `mvdata.shards` read at
random, raw and with the camera JPEG decoded, against the same JPEGs decoded alone with the same
decoder (simplejpeg's libjpeg-turbo, and Pillow); and a PyTorch DataLoader over
`mvdata.torch.MVDataset` with 1 and 2 worker processes (batches of 32). One thread per process.

    python_reader.py SHARDS [--samples N] [--loader]     (prints one JSON object)
"""
import argparse
import json
import random
import time
from typing import Any, Callable, Dict, List

from mvdata import jpeg
from mvdata.shards import ShardDataset


def rates(works: Dict[str, Callable[[], Any]], rounds: int = 3) -> Dict[str, float]:
    """The best wall time in seconds of each `works` entry, the entries interleaved in every
    round (a shared machine's load then falls on all of them alike)."""
    best = {name: float("inf") for name in works}
    for _ in range(rounds):
        for name, work in works.items():
            started = time.perf_counter()
            work()
            best[name] = min(best[name], time.perf_counter() - started)
    return best


def reader(root: str, order: List[int]) -> Dict[str, Any]:
    raw = ShardDataset(root, "train")
    jpegs = [raw[k]["rgb_jpeg"] for k in order]
    works: Dict[str, Callable[[], Any]] = {"raw": lambda: [raw[k] for k in order]}
    names = []
    for name in jpeg.DECODERS:
        try:
            decode = jpeg.decoder(name)
        except ImportError:
            continue
        names.append(name)
        ds = ShardDataset(root, "train", decode_rgb=True, jpeg_decoder=name)
        works[f"{name} alone"] = lambda decode=decode: [decode(b) for b in jpegs]
        works[f"{name} reader"] = lambda ds=ds: [ds[k] for k in order]
    wall = rates(works)
    n = len(order)
    out: Dict[str, Any] = {"samples": n, "jpeg_kib": sum(map(len, jpegs)) / n / 1024, "raw_samples_s": n / wall["raw"],
                           "fastest": jpeg.decoder_name()}
    for name in names:
        alone, decoded = n / wall[f"{name} alone"], n / wall[f"{name} reader"]
        out[name] = {"decode_alone_jpeg_s": alone, "decoded_samples_s": decoded, "ratio": decoded / alone}
    return out


def loader(root: str, samples: int) -> Dict[str, Any]:
    import torch
    from torch.utils.data import DataLoader, Subset

    from mvdata.torch import MVDataset, collate

    torch.set_num_threads(1)
    dataset = Subset(MVDataset(root, "train"), list(range(samples)))
    loaders = {}
    for workers in (1, 2):
        def epoch(workers: int = workers) -> None:
            batches = DataLoader(dataset, batch_size=32, shuffle=False, num_workers=workers, collate_fn=collate,
                                 worker_init_fn=lambda _: torch.set_num_threads(1))
            for _ in batches:
                pass
        epoch()  # warm: the page cache and the workers' imports
        loaders[f"{workers}"] = epoch
    wall = rates(loaders)
    out: Dict[str, Any] = {"samples": samples, "workers_1_samples_s": samples / wall["1"],
                           "workers_2_samples_s": samples / wall["2"]}
    out["scaling"] = wall["1"] / wall["2"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("shards")
    ap.add_argument("--samples", type=int, default=400)
    ap.add_argument("--loader", action="store_true", help="the DataLoader figures (needs torch) instead")
    args = ap.parse_args()
    n = len(ShardDataset(args.shards, "train"))
    order = list(range(n))
    random.Random(0).shuffle(order)
    order = order[: args.samples]
    if args.loader:
        print(json.dumps(loader(args.shards, min(args.samples, n))))
    else:
        print(json.dumps(reader(args.shards, order)))


if __name__ == "__main__":
    main()
