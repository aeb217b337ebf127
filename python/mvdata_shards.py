"""Reader of mvdata training shards (docs/shards.md), with only msgpack, zstandard and numpy.

    from mvdata_shards import ShardDataset
    ds = ShardDataset("shards/", "train")
    sample = ds[0]                 # random access through the shard's .idx offsets
    for sample in ds.stream():     # sequential, one zstd stream per shard
        ...

A sample is a dict; arrays ({dtype, shape, data} maps on disk) come back as numpy arrays:
rgb_jpeg (bytes; absent from episodes recorded with --no-camera), lidar_bev uint8
[2, 256, 256], waypoints float32 [pred_len, 2], target_point float32 [2], command int, speed
float, control float32 [3] (throttle, steer, brake), physics / physics_raw float32 [D],
physics_mask uint8 [D], vehicle, episode, frame, time_s; the privileged fields light_state,
light_distance_m, actors float32 [32, 8], actors_mask uint8 [32], route float32 [K, 2] and
speed_limit_mps (episodes recorded with /privileged); and depth float32 [H, W] / semantic
uint8 [H, W] when the dataset has them.
"""
import bisect
import json
from pathlib import Path

import msgpack
import numpy as np
import zstandard

FORMAT_VERSION = 1


def decode_array(a):
    """A {dtype, shape, data} map as a numpy array (little-endian)."""
    return np.frombuffer(a["data"], dtype=np.dtype(a["dtype"]).newbyteorder("<")).reshape(a["shape"])


def decode_sample(raw):
    """One sample from its MessagePack bytes."""
    s = msgpack.unpackb(raw, raw=False)
    return {k: decode_array(v) if isinstance(v, dict) and "dtype" in v else v for k, v in s.items()}


class ShardDataset:
    """The samples of one split, indexable and streamable."""

    def __init__(self, root, split="train"):
        self.root = Path(root)
        self.index = json.loads((self.root / "index.json").read_text())
        if self.index.get("format") != "mvdata-shards" or self.index.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{self.root}: not an mvdata shard dataset of format version {FORMAT_VERSION}")
        if split not in self.index["splits"]:
            raise KeyError(f"{self.root}: no split {split!r} (have {sorted(self.index['splits'])})")
        self.shards = self.index["splits"][split]["shards"]
        self.starts = []
        total = 0
        for shard in self.shards:
            self.starts.append(total)
            total += shard["samples"]
        self.length = total
        self._offsets = {}
        self._dctx = zstandard.ZstdDecompressor()

    @property
    def physics_names(self):
        return self.index["physics"]["dimension_names"]

    def __len__(self):
        return self.length

    def _offsets_of(self, i):
        if i not in self._offsets:
            path = self.root / self.shards[i]["index_path"]
            self._offsets[i] = np.fromfile(path, dtype="<u8").reshape(-1, 2)
        return self._offsets[i]

    def __getitem__(self, k):
        if k < 0:
            k += self.length
        if not 0 <= k < self.length:
            raise IndexError(k)
        i = bisect.bisect_right(self.starts, k) - 1
        offset, length = self._offsets_of(i)[k - self.starts[i]]
        with open(self.root / self.shards[i]["path"], "rb") as f:
            f.seek(int(offset))
            frame = f.read(int(length))
        return decode_sample(self._dctx.decompress(frame))

    def stream(self):
        """Every sample in order, reading each shard as one stream."""
        for shard in self.shards:
            with open(self.root / shard["path"], "rb") as f:
                reader = zstandard.ZstdDecompressor().stream_reader(f, read_across_frames=True)
                unpacker = msgpack.Unpacker(reader, raw=False, max_buffer_size=1 << 30)
                for s in unpacker:
                    yield {k: decode_array(v) if isinstance(v, dict) and "dtype" in v else v for k, v in s.items()}
