#!/usr/bin/env python3
"""The zstd work that mvprep and the Python pipeline (python_pipeline.py) both do, timed alone:
decompressing the MCAP chunks that hold the topics a sample needs, and compressing each sample
(the MessagePack maps of an mvprep shard) at the shards' level. Both pipelines call the same C
library for it, so no pipeline doing this work can take less time, and a pipeline's ratio to
the Python one is at most Python's time divided by this (scripts/bench.sh).

    zstd_share.py SHARD_DIR EPISODE.mcap ...    (prints: seconds)
"""
import io
import sys
import time
from pathlib import Path

import numpy as np
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from python_pipeline import TOPICS  # scripts/bench/, the script's own directory


def chunks_read(path):
    """The compressed chunks holding any of TOPICS, as a reader of those topics reads them."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        wanted = {c.id for c in summary.channels.values() if c.topic in TOPICS}
        out = []
        for index in summary.chunk_indexes:
            if wanted.isdisjoint(index.message_index_offsets):
                continue
            f.seek(index.chunk_start_offset)
            data = f.read(index.chunk_length)
            records = StreamReader(io.BytesIO(data), skip_magic=True, emit_chunks=True).records
            out.append(next(r for r in records if isinstance(r, Chunk)))
        return out


def samples(shard_dir):
    """The MessagePack maps of every sample in a dataset directory's shards (every split)."""
    out = []
    for idx in sorted(Path(shard_dir).glob("*/*.idx")):
        offsets = np.fromfile(idx, "<u8").reshape(-1, 2)
        data = (idx.with_suffix(".msgpack.zst")).read_bytes()
        d = zstandard.ZstdDecompressor()
        out += [d.decompress(data[o:o + n]) for o, n in offsets]
    return out


def main(shard_dir, paths):
    chunks = [c for p in paths for c in chunks_read(p)]
    maps = samples(shard_dir)
    cctx = zstandard.ZstdCompressor(level=1)  # mvprep's level (preprocess/src/shard.rs)
    dctx = zstandard.ZstdDecompressor()
    started = time.perf_counter()
    for c in chunks:
        dctx.decompress(c.data, max_output_size=c.uncompressed_size)
    for m in maps:
        cctx.compress(m)
    print(time.perf_counter() - started)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
