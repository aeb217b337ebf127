//! Messages out of MCAP files. An indexed read takes the summary from the end of the file,
//! then reads and decompresses only the chunks that hold a wanted topic, one at a time into
//! reused buffers (episodes keep the large sensor payloads in chunks of their own, which a
//! reader of the other topics never reads). Every chunk's CRC is checked before any of its
//! records is parsed and every length is bounded, so corrupt input is an error, never a panic
//! or a huge allocation.

use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::SeekFrom;
use std::os::unix::fs::FileExt;
use std::path::Path;

use mcap::records::{ChunkIndex, Record};

/// Largest decompressed chunk accepted, bytes (mvcollect writes 4 MiB chunks).
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

const OP_CHUNK: u8 = 0x06;
/// Opcode (1 byte) and length (8 bytes) before every record's body.
const RECORD_PREFIX: usize = 9;

/// Random access to the bytes of an MCAP file: a file on disk, read piece by piece, or bytes
/// in memory.
pub trait Source {
    /// Size in bytes.
    fn size(&self) -> u64;
    /// Fills `buf` with the bytes from `offset` (an error if the file is shorter).
    fn read_at(&self, offset: u64, buf: &mut [u8]) -> std::io::Result<()>;
    /// Every byte (for files without a summary to index them).
    fn read_all(&self) -> std::io::Result<Cow<'_, [u8]>>;
}

impl Source for [u8] {
    fn size(&self) -> u64 {
        self.len() as u64
    }

    fn read_at(&self, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
        let part = usize::try_from(offset)
            .ok()
            .and_then(|at| self.get(at..at.checked_add(buf.len())?))
            .ok_or(std::io::ErrorKind::UnexpectedEof)?;
        buf.copy_from_slice(part);
        Ok(())
    }

    fn read_all(&self) -> std::io::Result<Cow<'_, [u8]>> {
        Ok(Cow::Borrowed(self))
    }
}

/// An MCAP file on disk.
#[derive(Debug)]
pub struct FileSource {
    file: File,
    size: u64,
}

impl FileSource {
    pub fn open(path: &Path) -> std::io::Result<FileSource> {
        let file = File::open(path)?;
        let size = file.metadata()?.len();
        Ok(FileSource { file, size })
    }
}

impl Source for FileSource {
    fn size(&self) -> u64 {
        self.size
    }

    fn read_at(&self, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
        self.file.read_exact_at(buf, offset)
    }

    fn read_all(&self) -> std::io::Result<Cow<'_, [u8]>> {
        let mut bytes = vec![0u8; usize::try_from(self.size).map_err(std::io::Error::other)?];
        self.read_at(0, &mut bytes)?;
        Ok(Cow::Owned(bytes))
    }
}

/// What is wrong with an MCAP container (the text names the record and its byte offset).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct McapError(pub String);

impl From<String> for McapError {
    fn from(what: String) -> McapError {
        McapError(what)
    }
}

impl From<&str> for McapError {
    fn from(what: &str) -> McapError {
        McapError(what.to_owned())
    }
}

/// The MCAP magic at the start of every file.
const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// An error unless the source starts with the MCAP magic.
pub fn check_magic<S: Source + ?Sized>(source: &S) -> Result<(), McapError> {
    let mut magic = [0u8; 8];
    if source.read_at(0, &mut magic).is_err() || &magic != MAGIC {
        return Err(McapError("not an MCAP file (bad magic)".into()));
    }
    Ok(())
}

/// Receives (topic, log time in ns, payload) of each message.
pub type MessageHandler<'a, E> = dyn FnMut(&str, u64, &[u8]) -> Result<(), E> + 'a;

/// Why reading messages stopped early.
#[derive(Debug)]
pub enum MessageError<E> {
    Mcap(McapError),
    Handler(E),
}

fn corrupt<E>(what: impl std::fmt::Display) -> MessageError<E> {
    MessageError::Mcap(McapError(format!("corrupt or truncated MCAP: {what}")))
}

/// Calls `f(topic, log_time_ns, data)` for every message of a whole file in memory, in file
/// order.
pub fn for_each_message<E>(
    bytes: &[u8],
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    precheck_chunks(bytes).map_err(MessageError::Mcap)?;
    walk(bytes, &mut BTreeMap::new(), f)
}

/// Calls `f(topic, log_time_ns, data)` for the messages of `topics`, chunk by chunk in file
/// order, reading only the chunks that hold any of them (through the summary's chunk indexes).
/// A file without a summary is read whole.
pub fn for_each_message_of<E, S: Source + ?Sized>(
    source: &S,
    topics: &[&str],
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    let Ok(Some(summary)) = read_summary(source) else {
        let bytes = source.read_all().map_err(corrupt)?;
        return for_each_message(&bytes, f);
    };
    let mut channels: BTreeMap<u16, String> = summary
        .channels
        .iter()
        .map(|(id, c)| (*id, c.topic.clone()))
        .collect();
    let wanted: BTreeSet<u16> = channels
        .iter()
        .filter(|(_, t)| topics.contains(&t.as_str()))
        .map(|(id, _)| *id)
        .collect();
    let mut chunks: Vec<&ChunkIndex> = summary
        .chunk_indexes
        .iter()
        .filter(|c| c.message_index_offsets.keys().any(|id| wanted.contains(id)))
        .collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    let mut reader = ChunkReader::default();
    for chunk in chunks {
        let records = reader.read(source, chunk)?;
        for_each_record(records, &mut channels, Some(&wanted), f)?;
    }
    Ok(())
}

/// The summary section of a file (None if it has none), read from its end.
fn read_summary<S: Source + ?Sized>(source: &S) -> Result<Option<mcap::Summary>, McapError> {
    use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
    let size = source.size();
    let options = SummaryReaderOptions::default()
        .with_file_size(size)
        .with_record_length_limit(MAX_CHUNK_BYTES as usize);
    let mut reader = SummaryReader::new_with_options(options);
    let mut pos = 0u64;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            SummaryReadEvent::SeekRequest(to) => {
                pos = match to {
                    SeekFrom::Start(p) => Some(p),
                    SeekFrom::End(d) => size.checked_add_signed(d),
                    SeekFrom::Current(d) => pos.checked_add_signed(d),
                }
                .ok_or("a seek before the start of the file")?;
                reader.notify_seeked(pos);
            }
            SummaryReadEvent::ReadRequest(n) => {
                let n = n.min(usize::try_from(size.saturating_sub(pos)).unwrap_or(usize::MAX));
                source
                    .read_at(pos, reader.insert(n))
                    .map_err(|e| e.to_string())?;
                pos += n as u64;
                reader.notify_read(n);
            }
        }
    }
    Ok(reader.finish())
}

/// Reads chunks into buffers reused from chunk to chunk, with one decompression context.
#[derive(Default)]
struct ChunkReader {
    record: Vec<u8>,
    records: Vec<u8>,
    zstd: Option<zstd::bulk::Decompressor<'static>>,
}

impl ChunkReader {
    /// The records of an indexed chunk, CRC-checked.
    fn read<E, S: Source + ?Sized>(
        &mut self,
        source: &S,
        index: &ChunkIndex,
    ) -> Result<&[u8], MessageError<E>> {
        let at = index.chunk_start_offset;
        let length = usize::try_from(index.chunk_length)
            .ok()
            .filter(|l| (RECORD_PREFIX as u64..=MAX_CHUNK_BYTES).contains(&(*l as u64)))
            .ok_or_else(|| corrupt(format!("the chunk index at byte {at} has a bad length")))?;
        let outside = || {
            MessageError::Mcap(McapError(format!(
                "corrupt MCAP: a chunk index points outside the file (offset {at})"
            )))
        };
        // Checked before the buffer grows: a bad index must not cost a large allocation.
        if at
            .checked_add(length as u64)
            .is_none_or(|end| end > source.size())
        {
            return Err(outside());
        }
        self.record.resize(length, 0);
        source
            .read_at(at, &mut self.record)
            .map_err(|_| outside())?;
        let body_length = u64::from_le_bytes(self.record[1..RECORD_PREFIX].try_into().unwrap());
        if self.record[0] != OP_CHUNK || body_length != (length - RECORD_PREFIX) as u64 {
            return Err(corrupt(format!(
                "no chunk at byte {at}, where its index points"
            )));
        }
        let (header, data) = match mcap::parse_record(OP_CHUNK, &self.record[RECORD_PREFIX..]) {
            Ok(Record::Chunk { header, data }) => (header, data),
            Ok(_) => unreachable!("parsed as a chunk"),
            Err(e) => return Err(corrupt(format!("the chunk at byte {at}: {e}"))),
        };
        if header.uncompressed_size > MAX_CHUNK_BYTES {
            return Err(MessageError::Mcap(McapError(format!(
                "corrupt MCAP: a chunk at byte {at} claims {} decompressed bytes",
                header.uncompressed_size
            ))));
        }
        let records: &[u8] = match header.compression.as_str() {
            "" => {
                self.records.clear();
                self.records.extend_from_slice(&data);
                &self.records
            }
            "zstd" => {
                let zstd = match &mut self.zstd {
                    Some(z) => z,
                    None => self
                        .zstd
                        .insert(zstd::bulk::Decompressor::new().map_err(corrupt)?),
                };
                self.records.clear();
                self.records.reserve(header.uncompressed_size as usize);
                zstd.decompress_to_buffer(&data[..], &mut self.records)
                    .map_err(|e| {
                        corrupt(format!("the chunk at byte {at} does not decompress: {e}"))
                    })?;
                &self.records
            }
            other => {
                return Err(MessageError::Mcap(McapError(format!(
                    "unsupported MCAP chunk compression `{other}` at byte {at}"
                ))));
            }
        };
        if records.len() as u64 != header.uncompressed_size
            || (header.uncompressed_crc != 0 && crc32fast::hash(records) != header.uncompressed_crc)
        {
            return Err(corrupt(format!(
                "the chunk at byte {at} fails its size or CRC check"
            )));
        }
        Ok(records)
    }
}

/// Hands on the messages among `records` (a chunk's content), learning channels as they come.
fn for_each_record<E>(
    records: &[u8],
    channels: &mut BTreeMap<u16, String>,
    only: Option<&BTreeSet<u16>>,
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    let mut rest = records;
    while !rest.is_empty() {
        let (op, length) = match rest {
            [op, l @ ..] if l.len() >= 8 => (*op, u64::from_le_bytes(l[..8].try_into().unwrap())),
            _ => return Err(corrupt("a record header is cut off")),
        };
        let body = usize::try_from(length)
            .ok()
            .and_then(|l| rest.get(RECORD_PREFIX..RECORD_PREFIX.checked_add(l)?))
            .ok_or_else(|| corrupt("a record runs past its chunk"))?;
        rest = &rest[RECORD_PREFIX + body.len()..];
        on_record(
            mcap::parse_record(op, body).map_err(corrupt)?,
            channels,
            only,
            f,
        )?;
    }
    Ok(())
}

/// Learns a channel, or hands on a message (of the `only` channels when given).
fn on_record<E>(
    record: Record<'_>,
    channels: &mut BTreeMap<u16, String>,
    only: Option<&BTreeSet<u16>>,
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    match record {
        Record::Channel(c) => {
            channels.insert(c.id, c.topic);
        }
        Record::Message { header, data } => {
            if only.is_some_and(|ids| !ids.contains(&header.channel_id)) {
                return Ok(());
            }
            let topic = channels.get(&header.channel_id).ok_or_else(|| {
                MessageError::Mcap(McapError(format!(
                    "corrupt MCAP: a message on unknown channel {}",
                    header.channel_id
                )))
            })?;
            f(topic, header.log_time, &data).map_err(MessageError::Handler)?;
        }
        _ => {}
    }
    Ok(())
}

/// Walks the records of a whole file and hands on its messages (chunks through the mcap
/// crate's linear reader, which checks their CRCs first).
fn walk<E>(
    buf: &[u8],
    channels: &mut BTreeMap<u16, String>,
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_CHUNK_BYTES as usize);
    let mut reader = LinearReader::new_with_options(options);
    let mut remaining = buf;
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(n) => {
                let k = n.min(remaining.len());
                reader.insert(k).copy_from_slice(&remaining[..k]);
                reader.notify_read(k);
                remaining = &remaining[k..];
            }
            LinearReadEvent::Record { opcode, data } => on_record(
                mcap::parse_record(opcode, data).map_err(corrupt)?,
                channels,
                None,
                f,
            )?,
        }
    }
    Ok(())
}

/// Refuses chunks whose header claims more decompressed bytes than any episode chunk has: the
/// MCAP reader would try to allocate that much at once (found by fuzzing: an edited size field
/// asked for 8 EB and aborted the process).
pub fn precheck_chunks(bytes: &[u8]) -> Result<(), McapError> {
    let le = |b: &[u8], at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let mut at = 8; // after the magic
    while at + RECORD_PREFIX <= bytes.len() {
        let op = bytes[at];
        let Some(len) = le(bytes, at + 1) else { break };
        let body = at + RECORD_PREFIX;
        if op == OP_CHUNK
            && let Some(uncompressed) = le(bytes, body + 16)
            && uncompressed > MAX_CHUNK_BYTES
        {
            return Err(McapError(format!(
                "corrupt MCAP: a chunk at byte {at} claims {uncompressed} decompressed bytes"
            )));
        }
        match usize::try_from(len).ok().and_then(|l| body.checked_add(l)) {
            Some(next) if next <= bytes.len() => at = next,
            // A length past the end: the MCAP reader reports the truncation itself.
            _ => break,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_schemas::topics;

    fn episode() -> Vec<u8> {
        crate::fixture::episode_bytes(
            "vehicle.lincoln.mkz_2017",
            &crate::fixture::Options::default(),
        )
    }

    fn messages(source: &(impl Source + ?Sized), topics: &[&str]) -> Vec<(String, u64, Vec<u8>)> {
        let mut out = Vec::new();
        for_each_message_of::<(), _>(source, topics, &mut |topic, t, data| {
            out.push((topic.to_owned(), t, data.to_vec()));
            Ok(())
        })
        .unwrap();
        out
    }

    #[test]
    fn an_indexed_read_gives_the_messages_of_a_whole_walk_for_its_topics() {
        let bytes = episode();
        let mut all = Vec::new();
        for_each_message::<()>(&bytes, &mut |topic, t, data| {
            all.push((topic.to_owned(), t, data.to_vec()));
            Ok(())
        })
        .unwrap();
        let wanted = [topics::EGO_STATE, topics::LIDAR_BEV];
        let expected: Vec<_> = all
            .iter()
            .filter(|(topic, _, _)| wanted.contains(&topic.as_str()))
            .cloned()
            .collect();
        assert!(expected.len() > 10, "{}", expected.len());
        assert_eq!(messages(&bytes[..], &wanted), expected);

        // The same from a file read piece by piece.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.mcap");
        std::fs::write(&path, &bytes).unwrap();
        let file = FileSource::open(&path).unwrap();
        assert_eq!(file.size(), bytes.len() as u64);
        assert_eq!(messages(&file, &wanted), expected);
    }

    #[test]
    fn a_flipped_byte_in_a_wanted_chunk_is_an_error() {
        let bytes = episode();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunk = &summary.chunk_indexes[0];
        let mut edited = bytes.clone();
        let at = (chunk.chunk_start_offset + chunk.chunk_length - 3) as usize;
        edited[at] ^= 0x40;
        let result =
            for_each_message_of::<(), _>(&edited[..], &[topics::EGO_STATE], &mut |_, _, _| Ok(()));
        let Err(MessageError::Mcap(what)) = result else {
            panic!("a corrupt chunk was read")
        };
        assert!(
            what.0
                .contains(&format!("byte {}", chunk.chunk_start_offset)),
            "{what}"
        );
    }
}
