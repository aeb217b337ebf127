//! The MCAP writer of one episode: zstd chunks with message and chunk indexes, written to a
//! temporary name and renamed only when complete (a crash never leaves a file that looks
//! finished), deterministic (no wall-clock anywhere: log times are simulation time).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use mcap::{Attachment, Compression, WriteOptions, Writer};
use prost::{Message, Name};
use sha2::{Digest, Sha256};

use mvdata_schemas::proto::{FoxgloveEncode, MV_DESCRIPTOR_SET};

/// MCAP chunk size, bytes.
const CHUNK_SIZE: u64 = 4 << 20;
/// zstd level of the chunks. Level 1 finds almost none of the repeats between the sweeps held
/// in a chunk, level 3 most of them, level 4 more: 157, 109 and 97 KiB a frame of points, for
/// about 1-2 ms more a frame than level 1 (docs/data-format.md).
const ZSTD_LEVEL: u32 = 4;
/// Messages held back by [`EpisodeWriter::hold_foxglove`] and written together in one chunk:
/// eight LiDAR sweeps (about 3 MiB, under the chunk size). Consecutive sweeps repeat much of
/// each other in the ego's frame (rays that hit the ground, or a wall the ego passes slowly,
/// land about where they landed a frame before), which zstd finds only within a chunk.
pub const HELD_PER_CHUNK: usize = 8;

/// Errors while writing an episode file.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("MCAP error writing {}: {}", path.display(), describe(source))]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// mcap's I/O errors say only "I/O error from writing"; show the operating system's reason.
fn describe(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => format!("{e}: {io}"),
        other => other.to_string(),
    }
}

/// A finished episode file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenFile {
    pub path: PathBuf,
    pub bytes: u64,
    pub sha256: String,
}

/// Writes one episode.
pub struct EpisodeWriter {
    writer: Option<Writer<BufWriter<File>>>,
    path: PathBuf,
    tmp: PathBuf,
    channels: BTreeMap<&'static str, (u16, u32)>,
    mv_schemas: BTreeMap<String, u16>,
    /// The encoding buffer, reused from message to message (sensor messages are megabytes).
    buf: Vec<u8>,
    /// Messages held for a chunk of their own; the first `held_len` are in use (the buffers
    /// are kept from chunk to chunk).
    held: Vec<Held>,
    held_len: usize,
}

/// A message held back by [`EpisodeWriter::hold_foxglove`], encoded.
struct Held {
    topic: &'static str,
    log_time_ns: u64,
    data: Vec<u8>,
}

impl std::fmt::Debug for EpisodeWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpisodeWriter")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl EpisodeWriter {
    /// Starts `path`, written under a unique temporary name (`.NAME.XXXXXX.partial`) until
    /// [`EpisodeWriter::finish`] renames it into place.
    pub fn create(path: &Path) -> Result<EpisodeWriter, WriteError> {
        let io = |source| WriteError::Io {
            path: path.to_owned(),
            source,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let (file, tmp) = mvdata_publish::temporary_file(path)
            .and_then(|t| t.keep().map_err(|e| e.error))
            .map_err(io)?;
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(ZSTD_LEVEL)
            // zstd on the worker's own thread: the workers already keep every core busy, and
            // handing each chunk to a compression thread cost more in locking and switching
            // than it saved (measured). The bytes are fixed by this choice: zstd's
            // multi-threaded format differs from its single-threaded one.
            .compression_threads(0)
            .chunk_size(Some(CHUNK_SIZE))
            .library(format!("mvdata {}", env!("CARGO_PKG_VERSION")))
            .profile("")
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|source| WriteError::Mcap {
                path: tmp.clone(),
                source,
            })?;
        Ok(EpisodeWriter {
            writer: Some(writer),
            path: path.to_owned(),
            tmp,
            channels: BTreeMap::new(),
            mv_schemas: BTreeMap::new(),
            buf: Vec::new(),
            held: Vec::new(),
            held_len: 0,
        })
    }

    fn mcap_err(&self) -> impl Fn(mcap::McapError) -> WriteError + '_ {
        |source| WriteError::Mcap {
            path: self.tmp.clone(),
            source,
        }
    }

    fn writer(&mut self) -> &mut Writer<BufWriter<File>> {
        self.writer
            .as_mut()
            .expect("the writer is open until finish")
    }

    fn write_raw(
        &mut self,
        topic: &'static str,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), WriteError> {
        let (channel_id, sequence) = {
            let entry = self
                .channels
                .get_mut(topic)
                .expect("channel registered before writing");
            entry.1 += 1;
            *entry
        };
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let tmp = self.tmp.clone();
        self.writer()
            .write_to_known_channel(&header, data)
            .map_err(|source| WriteError::Mcap { path: tmp, source })
    }

    /// Writes a Foxglove message on a topic (the channel and schema are added on first use).
    pub fn write_foxglove<T: FoxgloveEncode>(
        &mut self,
        topic: &'static str,
        log_time_ns: u64,
        msg: &T,
    ) -> Result<(), WriteError> {
        self.add_foxglove_channel::<T>(topic)?;
        self.write_encoded(topic, log_time_ns, |buf| {
            msg.encode(buf).expect("a Vec grows as needed")
        })
    }

    /// Holds a Foxglove message back, to be written with the next ones held in a chunk of
    /// their own: when [`HELD_PER_CHUNK`] are held, and at [`EpisodeWriter::finish`]. The
    /// file then has the messages of a topic in log-time order, but not in log-time order
    /// with the other topics' (indexed readers order them by the chunk and message indexes).
    pub fn hold_foxglove<T: FoxgloveEncode>(
        &mut self,
        topic: &'static str,
        log_time_ns: u64,
        msg: &T,
    ) -> Result<(), WriteError> {
        self.add_foxglove_channel::<T>(topic)?;
        if self.held_len == self.held.len() {
            self.held.push(Held {
                topic,
                log_time_ns,
                data: Vec::new(),
            });
        }
        let held = &mut self.held[self.held_len];
        held.topic = topic;
        held.log_time_ns = log_time_ns;
        held.data.clear();
        msg.encode(&mut held.data).expect("a Vec grows as needed");
        self.held_len += 1;
        if self.held_len == HELD_PER_CHUNK {
            self.write_held()?;
        }
        Ok(())
    }

    /// Writes the messages held, in a chunk of their own.
    fn write_held(&mut self) -> Result<(), WriteError> {
        if self.held_len == 0 {
            return Ok(());
        }
        self.end_chunk()?;
        let held = std::mem::take(&mut self.held);
        let written = held[..self.held_len]
            .iter()
            .try_for_each(|m| self.write_raw(m.topic, m.log_time_ns, &m.data));
        self.held = held;
        self.held_len = 0;
        written?;
        self.end_chunk()
    }

    /// Registers a Foxglove message's schema and its topic's channel on first use.
    fn add_foxglove_channel<T: FoxgloveEncode>(
        &mut self,
        topic: &'static str,
    ) -> Result<(), WriteError> {
        if !self.channels.contains_key(topic) {
            let schema = T::get_schema().expect("Foxglove messages have schemas");
            let tmp = self.tmp.clone();
            let err = |source| WriteError::Mcap {
                path: tmp.clone(),
                source,
            };
            let w = self.writer();
            let schema_id = w
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(err)?;
            let channel = w
                .add_channel(
                    schema_id,
                    topic,
                    &T::get_message_encoding(),
                    &BTreeMap::new(),
                )
                .map_err(err)?;
            self.channels.insert(topic, (channel, 0));
        }
        Ok(())
    }

    /// Writes an `mv.*` message on a topic; its schema is named after the type (`mv.EgoState`).
    pub fn write_mv<T: Message + Name>(
        &mut self,
        topic: &'static str,
        log_time_ns: u64,
        msg: &T,
    ) -> Result<(), WriteError> {
        if !self.channels.contains_key(topic) {
            let tmp = self.tmp.clone();
            let err = |source| WriteError::Mcap {
                path: tmp.clone(),
                source,
            };
            let type_name = T::full_name();
            let schema_id = match self.mv_schemas.get(&type_name) {
                Some(id) => *id,
                None => {
                    let id = self
                        .writer()
                        .add_schema(&type_name, "protobuf", MV_DESCRIPTOR_SET)
                        .map_err(err)?;
                    self.mv_schemas.insert(type_name, id);
                    id
                }
            };
            let channel = self
                .writer()
                .add_channel(schema_id, topic, "protobuf", &BTreeMap::new())
                .map_err(err)?;
            self.channels.insert(topic, (channel, 0));
        }
        self.write_encoded(topic, log_time_ns, |buf| {
            msg.encode(buf).expect("a Vec grows as needed")
        })
    }

    /// Encodes a message into the reused buffer and writes it.
    fn write_encoded(
        &mut self,
        topic: &'static str,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), WriteError> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        encode(&mut buf);
        let written = self.write_raw(topic, log_time_ns, &buf);
        self.buf = buf;
        written
    }

    /// Ends the current chunk, so the next messages start a new one (the recorder keeps each
    /// frame's large sensor payloads in chunks of their own, which readers that need only the
    /// other topics skip without decompressing).
    pub fn end_chunk(&mut self) -> Result<(), WriteError> {
        let tmp = self.tmp.clone();
        self.writer()
            .flush()
            .map_err(|source| WriteError::Mcap { path: tmp, source })
    }

    /// Writes a metadata record.
    pub fn write_metadata(
        &mut self,
        name: &str,
        fields: BTreeMap<String, String>,
    ) -> Result<(), WriteError> {
        let metadata = mcap::records::Metadata {
            name: name.to_owned(),
            metadata: fields,
        };
        let tmp = self.tmp.clone();
        self.writer()
            .write_metadata(&metadata)
            .map_err(|source| WriteError::Mcap { path: tmp, source })
    }

    /// Attaches a file's bytes (times 0: deterministic).
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), WriteError> {
        let attachment = Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
            data: std::borrow::Cow::Borrowed(data),
        };
        let tmp = self.tmp.clone();
        self.writer()
            .attach(&attachment)
            .map_err(|source| WriteError::Mcap { path: tmp, source })
    }

    /// Writes the messages still held, finishes the file (summary, indexes), syncs it and
    /// renames it into place.
    pub fn finish(mut self) -> Result<WrittenFile, WriteError> {
        self.write_held()?;
        let mut writer = self.writer.take().expect("finish once");
        let err = self.mcap_err();
        writer.finish().map_err(&err)?;
        let buffered = writer.into_inner();
        let io = |source| WriteError::Io {
            path: self.tmp.clone(),
            source,
        };
        let file = buffered.into_inner().map_err(|e| io(e.into_error()))?;
        // Hash (from the page cache) while the disk syncs: the worker would wait for either.
        let (synced, hashed) = std::thread::scope(|s| {
            let sync = s.spawn(|| file.sync_all());
            let hashed = hash_file(&self.tmp);
            (sync.join().expect("sync_all does not panic"), hashed)
        });
        synced.map_err(io)?;
        drop(file);
        let (bytes, sha256) = hashed.map_err(io)?;
        std::fs::rename(&self.tmp, &self.path).map_err(|source| WriteError::Io {
            path: self.path.clone(),
            source,
        })?;
        if let Some(dir) = self.path.parent()
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        Ok(WrittenFile {
            path: self.path.clone(),
            bytes,
            sha256,
        })
    }
}

impl Drop for EpisodeWriter {
    /// An unfinished episode leaves nothing behind.
    fn drop(&mut self) {
        if let Some(writer) = self.writer.take() {
            drop(writer);
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Size and SHA-256 (hex) of a file.
pub fn hash_file(path: &Path) -> std::io::Result<(u64, String)> {
    let mut file = File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        bytes += n as u64;
    }
    let digest = hasher.finalize();
    Ok((bytes, digest.iter().map(|b| format!("{b:02x}")).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_schemas::proto::foxglove_messages as fg;

    /// A message whose bytes name its time.
    fn log(t: u64) -> fg::Log {
        fg::Log {
            message: format!("at {t}"),
            ..Default::default()
        }
    }

    #[test]
    fn held_messages_are_written_in_chunks_of_their_own_in_their_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.mcap");
        let mut w = EpisodeWriter::create(&path).unwrap();
        let held = 2 * HELD_PER_CHUNK + 3;
        for t in 0..held as u64 {
            w.write_foxglove("/light", t, &log(t)).unwrap();
            w.hold_foxglove("/held", t, &log(t)).unwrap();
        }
        let written = w.finish().unwrap();
        let bytes = std::fs::read(&written.path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        // Each chunk's messages: (topic, log time), in the chunk's order.
        let chunks: Vec<Vec<(String, u64)>> = summary
            .chunk_indexes
            .iter()
            .map(|c| {
                summary
                    .stream_chunk(&bytes, c)
                    .unwrap()
                    .map(|m| {
                        let m = m.unwrap();
                        (m.channel.topic.clone(), m.log_time)
                    })
                    .collect()
            })
            .collect();
        let held_chunks: Vec<Vec<u64>> = chunks
            .iter()
            .filter(|c| c.iter().any(|(topic, _)| topic == "/held"))
            .map(|c| {
                assert!(c.iter().all(|(topic, _)| topic == "/held"), "{c:?}");
                c.iter().map(|(_, t)| *t).collect()
            })
            .collect();
        let full = |from: u64| (from..from + HELD_PER_CHUNK as u64).collect::<Vec<_>>();
        let last = (2 * HELD_PER_CHUNK as u64..held as u64).collect::<Vec<_>>();
        assert_eq!(
            held_chunks,
            vec![full(0), full(HELD_PER_CHUNK as u64), last]
        );
        // Every message is in the file once, the held ones byte for byte as written.
        let mut messages: Vec<(String, u64, Vec<u8>)> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.topic.clone(), m.log_time, m.data.to_vec())
            })
            .collect();
        messages.sort();
        let mut expected: Vec<(String, u64, Vec<u8>)> = ["/held", "/light"]
            .iter()
            .flat_map(|topic| {
                (0..held as u64).map(move |t| (topic.to_string(), t, log(t).encode_to_vec()))
            })
            .collect();
        expected.sort();
        assert_eq!(messages, expected);
    }
}
