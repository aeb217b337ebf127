//! A well-formedness check of a network file before libsumo loads it: SUMO's XML handlers
//! crash the whole process on some malformed input (a truncated attribute segfaults inside
//! its SAX handler), so a broken file must be refused here with a clear error instead.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;

use quick_xml::Reader;
use quick_xml::events::Event;

use crate::error::{Result, TrafficError};

/// Whether a file is gzip-compressed (SUMO loads `.net.xml.gz` as it is), by its magic bytes.
fn is_gzip(path: &Path) -> std::io::Result<bool> {
    let mut magic = [0u8; 2];
    let mut file = File::open(path)?;
    Ok(file.read(&mut magic)? == 2 && magic == [0x1f, 0x8b])
}

/// A network file's XML as a stream, decompressed if it is gzip-compressed.
fn open_net_xml(path: &Path) -> std::io::Result<Box<dyn BufRead>> {
    let file = File::open(path)?;
    Ok(if is_gzip(path)? {
        Box::new(BufReader::new(MultiGzDecoder::new(file)))
    } else {
        Box::new(BufReader::new(file))
    })
}

/// A network file's XML, decompressed if it is gzip-compressed.
pub fn read_net_xml(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    open_net_xml(path)?.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Fails unless the file (plain or gzip-compressed) is well-formed XML whose root element is
/// `<net>`.
pub fn check_net_file(path: &Path) -> Result<()> {
    let invalid = |reason: String| TrafficError::NetInvalid {
        path: path.to_owned(),
        reason,
    };
    let source = open_net_xml(path).map_err(|e| invalid(mvdata_schemas::error_chain(&e)))?;
    let mut reader = Reader::from_reader(source);
    reader.config_mut().check_end_names = true;
    let mut buf = Vec::new();
    let mut depth: usize = 0;
    let mut root_seen = false;
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| invalid(format!("at byte {position}: {e}")))?;
        let element = match &event {
            Event::Start(e) | Event::Empty(e) => Some(e),
            _ => None,
        };
        if let Some(e) = element {
            if depth == 0 {
                if root_seen {
                    return Err(invalid(format!(
                        "at byte {position}: a second root element"
                    )));
                }
                if e.name().as_ref() != b"net" {
                    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                    return Err(invalid(format!("the root element is <{name}>, not <net>")));
                }
                root_seen = true;
            }
            for attribute in e.attributes().with_checks(true) {
                attribute.map_err(|err| invalid(format!("at byte {position}: {err}")))?;
            }
        }
        match event {
            Event::Start(_) => depth += 1,
            Event::End(_) => depth = depth.saturating_sub(1),
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    match (root_seen, depth) {
        (false, _) => Err(invalid(
            "no <net> element (empty or not a SUMO network)".into(),
        )),
        (true, 0) => Ok(()),
        (true, open) => Err(invalid(format!(
            "the file ends with {open} element(s) still open (truncated?)"
        ))),
    }
}

/// Loads a user's network once in a child `sumo` process. SUMO crashes the whole process on
/// some semantically broken nets (e.g. an edge between unknown junctions), so a net that was
/// not generated here is tried out of process before a worker loads it in-process.
pub fn probe_net_file(path: &Path) -> Result<()> {
    check_net_file(path)?;
    let mut command = crate::tools::sumo_tool(&crate::tools::sumo_home(), "sumo");
    let sumo = PathBuf::from(command.get_program());
    if !sumo.is_file() {
        return Err(TrafficError::ToolMissing(sumo));
    }
    let output = command
        .arg("--net-file")
        .arg(path)
        .args([
            "--end",
            "0",
            "--no-step-log",
            "--no-warnings",
            "--duration-log.disable",
        ])
        .output()
        .map_err(|source| TrafficError::Io {
            action: "running",
            path: sumo.clone(),
            source,
        })?;
    if output.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&output.stderr).trim().to_owned();
    let reason = match output.status.code() {
        Some(code) => format!("SUMO refused it (exit {code}): {stderr}"),
        None => format!(
            "SUMO crashed loading it ({}){}",
            output.status,
            if stderr.is_empty() {
                String::new()
            } else {
                format!(": {stderr}")
            }
        ),
    };
    Err(TrafficError::NetInvalid {
        path: path.to_owned(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::check_net_file;

    fn check(text: &str) -> Result<(), String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.net.xml");
        std::fs::write(&path, text).unwrap();
        check_net_file(&path).map_err(|e| e.to_string())
    }

    #[test]
    fn accepts_a_net_and_rejects_broken_files() {
        assert_eq!(
            check("<?xml version=\"1.0\"?>\n<net version=\"1.20\"><edge id=\"a\"/></net>\n"),
            Ok(())
        );
        for (text, needle) in [
            ("<net><edge id=", "at byte"),
            ("<net><edge id=\"a\">", "still open"),
            ("<routes></routes>", "not <net>"),
            ("", "no <net>"),
            ("<net></net><net></net>", "second root"),
            ("<net><edge id=\"a\" id=\"b\"/></net>", "at byte"),
            ("<net><a></b></net>", "at byte"),
        ] {
            let err = check(text).unwrap_err();
            assert!(
                err.contains(needle) && err.contains("t.net.xml"),
                "{text:?}: {err}"
            );
        }
    }
}
