//! Shard files: each sample is one MessagePack map compressed as its own zstd frame, the frames
//! concatenated. Streaming readers decompress the file as one zstd stream and unpack maps one
//! after another; random access reads sample k's (offset, length) from the shard's `.idx` file
//! (little-endian u64 pairs) and decompresses that frame alone.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::sample::Sample;

/// zstd level of sample frames: level 3 made shards only 2.6 % smaller at 1.35x the time of a
/// whole `mvprep shards` run (measured).
pub const ZSTD_LEVEL: i32 = 1;

/// A written shard, as index.json lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Relative to the dataset directory.
    pub path: String,
    pub index_path: String,
    pub samples: u64,
    pub bytes: u64,
    pub sha256: String,
}

/// A thread's zstd context and buffers, reused from sample to sample (a context per sample
/// cost more than compressing some samples; fresh buffers cost page faults).
struct Compression {
    zstd: zstd::bulk::Compressor<'static>,
    msgpack: Vec<u8>,
    frame: Vec<u8>,
}

thread_local! {
    static COMPRESSION: std::cell::RefCell<Compression> = std::cell::RefCell::new(Compression {
        zstd: zstd::bulk::Compressor::new(ZSTD_LEVEL).expect("zstd accepts its own levels"),
        msgpack: Vec::new(),
        frame: Vec::new(),
    });
}

/// Compresses one encoded sample into its frame.
pub fn compress(sample: &Sample) -> Vec<u8> {
    COMPRESSION.with_borrow_mut(|c| {
        c.msgpack.clear();
        sample.write_msgpack(&mut c.msgpack);
        c.frame.clear();
        c.frame
            .reserve(zstd::zstd_safe::compress_bound(c.msgpack.len()));
        c.zstd
            .compress_to_buffer(&c.msgpack, &mut c.frame)
            .expect("the buffer holds zstd's bound");
        c.frame.clone()
    })
}

struct Open {
    file: BufWriter<File>,
    offsets: Vec<u64>,
    hasher: Sha256,
    bytes: u64,
    name: String,
}

/// Writes the shards of one split: `split/shard-00000.msgpack.zst` and `.idx`, a new shard
/// when the current one passes the size limit.
pub struct ShardWriter {
    root: PathBuf,
    split: String,
    max_bytes: u64,
    open: Option<Open>,
    done: Vec<ShardInfo>,
}

impl std::fmt::Debug for ShardWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShardWriter")
            .field("split", &self.split)
            .field("shards", &self.done.len())
            .finish()
    }
}

impl ShardWriter {
    pub fn new(root: &Path, split: &str, max_bytes: u64) -> std::io::Result<ShardWriter> {
        std::fs::create_dir_all(root.join(split))?;
        Ok(ShardWriter {
            root: root.to_owned(),
            split: split.to_owned(),
            max_bytes: max_bytes.max(1),
            open: None,
            done: Vec::new(),
        })
    }

    /// Appends one compressed sample frame.
    pub fn push(&mut self, frame: &[u8]) -> std::io::Result<()> {
        if self
            .open
            .as_ref()
            .is_some_and(|o| o.bytes >= self.max_bytes)
        {
            self.close_current()?;
        }
        if self.open.is_none() {
            let name = format!("{}/shard-{:05}.msgpack.zst", self.split, self.done.len());
            let file = BufWriter::with_capacity(1 << 20, File::create(self.root.join(&name))?);
            self.open = Some(Open {
                file,
                offsets: Vec::new(),
                hasher: Sha256::new(),
                bytes: 0,
                name,
            });
        }
        let open = self.open.as_mut().expect("opened above");
        open.offsets.push(open.bytes);
        open.offsets.push(frame.len() as u64);
        open.file.write_all(frame)?;
        open.hasher.update(frame);
        open.bytes += frame.len() as u64;
        Ok(())
    }

    fn close_current(&mut self) -> std::io::Result<()> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        open.file.flush()?;
        open.file.get_ref().sync_all()?;
        let index_path = open.name.replace(".msgpack.zst", ".idx");
        let mut idx = Vec::with_capacity(open.offsets.len() * 8);
        for v in &open.offsets {
            idx.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(self.root.join(&index_path), idx)?;
        let digest = open.hasher.finalize();
        self.done.push(ShardInfo {
            path: open.name,
            index_path,
            samples: (open.offsets.len() / 2) as u64,
            bytes: open.bytes,
            sha256: digest.iter().map(|b| format!("{b:02x}")).collect(),
        });
        Ok(())
    }

    pub fn finish(mut self) -> std::io::Result<Vec<ShardInfo>> {
        self.close_current()?;
        Ok(self.done)
    }
}

/// Sample k of a shard, by its index.
pub fn read_sample(shard: &Path, index: &Path, k: usize) -> std::io::Result<Sample> {
    use std::io::{Read, Seek, SeekFrom};
    let idx = std::fs::read(index)?;
    let at = |i: usize| -> std::io::Result<u64> {
        idx.get(8 * i..8 * i + 8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("no sample {k} in {}", index.display()),
                )
            })
    };
    let (offset, len) = (at(2 * k)?, at(2 * k + 1)?);
    let mut file = File::open(shard)?;
    file.seek(SeekFrom::Start(offset))?;
    let mut frame = vec![0u8; len as usize];
    file.read_exact(&mut frame)?;
    let bytes = zstd::decode_all(&frame[..])?;
    Sample::from_msgpack(&bytes).map_err(std::io::Error::other)
}

/// Every sample of a shard, streaming.
pub fn read_all(shard: &Path) -> std::io::Result<Vec<Sample>> {
    let bytes = zstd::decode_all(File::open(shard)?)?;
    let mut cursor = std::io::Cursor::new(&bytes[..]);
    let mut out = Vec::new();
    while (cursor.position() as usize) < bytes.len() {
        let sample: Sample = rmp_serde::from_read(&mut cursor).map_err(std::io::Error::other)?;
        out.push(sample);
    }
    Ok(out)
}
