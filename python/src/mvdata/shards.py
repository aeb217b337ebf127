"""Reader of mvdata training shards (docs/shards.md), with only msgpack, zstandard and numpy.

    from mvdata.shards import ShardDataset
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
uint8 [H, W] when the dataset has them. `decode_rgb=True` adds `rgb`, the camera decoded to
uint8 [H, W, 3] (mvdata.jpeg).

A dataset is safe to hand to worker processes (a PyTorch DataLoader's, multiprocessing's):
each process opens the shard files for itself on its first read.
"""
import bisect
import json
import os
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Union

import msgpack
import numpy as np
import numpy.typing as npt
import zstandard

from mvdata.arrays import decode_arrays
from mvdata.jpeg import Decoder, decoder

FORMAT_VERSION = 1

Sample = Dict[str, Any]


def decode_sample(raw: bytes) -> Sample:
    """One sample from its MessagePack bytes."""
    return decode_arrays(msgpack.unpackb(raw, raw=False))


class ShardDataset:
    """The samples of one split, indexable and streamable."""

    def __init__(self, root: Union[str, "os.PathLike[str]"], split: str = "train", decode_rgb: bool = False,
                 jpeg_decoder: str = "auto") -> None:
        self.root = Path(root)
        index_path = self.root / "index.json"
        try:
            self.index: Dict[str, Any] = json.loads(index_path.read_text())
        except FileNotFoundError:
            raise FileNotFoundError(f"{index_path}: no such file (not an mvdata shard dataset?)") from None
        if self.index.get("format") != "mvdata-shards" or self.index.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{index_path}: not an mvdata shard dataset of format version {FORMAT_VERSION} "
                             f"(format {self.index.get('format')!r}, format_version {self.index.get('format_version')!r})")
        if split not in self.index["splits"]:
            raise KeyError(f"{index_path}: no split {split!r} (have {sorted(self.index['splits'])})")
        self.split = split
        self.shards: List[Dict[str, Any]] = self.index["splits"][split]["shards"]
        self.starts: List[int] = []
        total = 0
        for shard in self.shards:
            self.starts.append(total)
            total += shard["samples"]
        self.length = total
        self.decode_rgb = decode_rgb
        self.jpeg_decoder = jpeg_decoder
        self._decode_jpeg: Optional[Decoder] = decoder(jpeg_decoder) if decode_rgb else None
        self._offsets: Dict[int, npt.NDArray[np.uint64]] = {}
        self._open()

    def _open(self) -> None:
        """This process's file descriptors and decompressor (none open until a read)."""
        self._pid = os.getpid()
        self._fds: Dict[int, int] = {}
        self._dctx = zstandard.ZstdDecompressor()

    def __getstate__(self) -> Dict[str, Any]:
        state = self.__dict__.copy()
        for key in ("_fds", "_dctx", "_decode_jpeg", "_pid"):
            state.pop(key)
        return state

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._decode_jpeg = decoder(self.jpeg_decoder) if self.decode_rgb else None
        self._open()

    def __del__(self) -> None:
        if getattr(self, "_pid", None) == os.getpid():
            for fd in self._fds.values():
                os.close(fd)

    @property
    def physics_names(self) -> List[str]:
        names: List[str] = self.index["physics"]["dimension_names"]
        return names

    def __len__(self) -> int:
        return self.length

    def _offsets_of(self, i: int) -> npt.NDArray[np.uint64]:
        if i not in self._offsets:
            path = self.root / self.shards[i]["index_path"]
            self._offsets[i] = np.fromfile(path, dtype="<u8").reshape(-1, 2)
        return self._offsets[i]

    def _fd(self, i: int) -> int:
        if self._pid != os.getpid():
            # A forked worker: its own descriptors and decompressor, the parent's left alone.
            self._open()
        if i not in self._fds:
            self._fds[i] = os.open(self.root / self.shards[i]["path"], os.O_RDONLY)
        return self._fds[i]

    def raw(self, k: int) -> bytes:
        """Sample `k`'s MessagePack bytes."""
        if k < 0:
            k += self.length
        if not 0 <= k < self.length:
            raise IndexError(f"sample {k} of {self.length}")
        i = bisect.bisect_right(self.starts, k) - 1
        offset, length = self._offsets_of(i)[k - self.starts[i]]
        frame = os.pread(self._fd(i), int(length), int(offset))
        out: bytes = self._dctx.decompress(frame)
        return out

    def __getitem__(self, k: int) -> Sample:
        return self._finish(decode_sample(self.raw(k)))

    def __iter__(self) -> Iterator[Sample]:
        return self.stream()

    def stream(self) -> Iterator[Sample]:
        """Every sample in order, reading each shard as one stream."""
        for shard in self.shards:
            with open(self.root / shard["path"], "rb") as f:
                reader = zstandard.ZstdDecompressor().stream_reader(f, read_across_frames=True)
                unpacker = msgpack.Unpacker(reader, raw=False, max_buffer_size=1 << 30)
                for s in unpacker:
                    yield self._finish(decode_arrays(s))

    def _finish(self, s: Sample) -> Sample:
        if self._decode_jpeg is not None and "rgb_jpeg" in s:
            s["rgb"] = self._decode_jpeg(s["rgb_jpeg"])
        return s
