//! Road networks from OpenStreetMap (`.osm`, `.osm.xml`) and OpenDRIVE (`.xodr`) files: SUMO's
//! `netconvert` turns them into SUMO networks with the options SUMO and CARLA document for
//! such imports, once per file content, into the town cache (like the generated towns).
//! Each may be gzip-compressed (`.gz`); netconvert reads it as it is.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::error::Result;
use crate::net_check::probe_net_file;
use crate::tools::{io, run_tool, sumo_home, sumo_tool};
use crate::town_cache::cached_net;

/// The format of a road network file, by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NetFormat {
    /// A SUMO network (`.net.xml`, or any other name): loaded as it is.
    Sumo,
    /// An OpenStreetMap extract (`.osm`, `.osm.xml`).
    OpenStreetMap,
    /// An OpenDRIVE map (`.xodr`), the format of CARLA's towns.
    OpenDrive,
}

impl NetFormat {
    /// The format a file's name says (`.gz` aside).
    pub fn of(path: &Path) -> NetFormat {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        if name.ends_with(".osm") || name.ends_with(".osm.xml") {
            NetFormat::OpenStreetMap
        } else if name.ends_with(".xodr") {
            NetFormat::OpenDrive
        } else {
            NetFormat::Sumo
        }
    }

    /// The file name without its format's suffixes (`city.osm.xml.gz` -> `city`).
    pub fn stem(path: &Path) -> String {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        let mut stem = name.as_str();
        for suffix in [".gz", ".xml", ".net", ".osm", ".xodr"] {
            if stem.len() > suffix.len() && stem.to_ascii_lowercase().ends_with(suffix) {
                stem = &stem[..stem.len() - suffix.len()];
            }
        }
        stem.to_owned()
    }

    /// netconvert's options for this format, after the input and before the output.
    ///
    /// OpenStreetMap: SUMO's recommended import (docs "Networks/Import/OpenStreetMap"): geometry
    /// nodes merged, on- and off-ramps guessed, clusters of junctions joined into one, traffic
    /// lights where OSM tags signals (simple ones discarded, close ones joined, fixed-time
    /// programs), roundabouts guessed. OpenDRIVE: CARLA's `netconvert_carla.py` options (every
    /// lane type kept, so sidewalks and shoulders exist with their vehicle classes; curves at
    /// 1 m; tiny radii fixed); its signals are kept as they are loaded. Both: no turning around
    /// except at dead ends, and only the largest connected part of the network (pieces cut
    /// off at the extract's border would be routes to nowhere).
    pub fn netconvert_args(self) -> &'static [&'static str] {
        match self {
            NetFormat::Sumo => &[],
            NetFormat::OpenStreetMap => &[
                "--geometry.remove",
                "--ramps.guess",
                "--junctions.join",
                "--tls.guess-signals",
                "--tls.discard-simple",
                "--tls.join",
                "--tls.default-type=static",
                "--roundabouts.guess",
                "--output.street-names",
                "--no-turnarounds.except-deadend",
                "--keep-edges.components=1",
            ],
            NetFormat::OpenDrive => &[
                "--geometry.min-radius.fix",
                "--geometry.remove",
                "--opendrive.curve-resolution=1",
                "--opendrive.import-all-lanes",
                "--tls.default-type=static",
                "--no-turnarounds.except-deadend",
                "--keep-edges.components=1",
            ],
        }
    }

    fn input_option(self) -> &'static str {
        match self {
            NetFormat::Sumo => "--sumo-net-file",
            NetFormat::OpenStreetMap => "--osm-files",
            NetFormat::OpenDrive => "--opendrive-files",
        }
    }

    fn tag(self) -> &'static str {
        match self {
            NetFormat::Sumo => "net",
            NetFormat::OpenStreetMap => "osm",
            NetFormat::OpenDrive => "xodr",
        }
    }
}

/// The SUMO network of an OpenStreetMap or OpenDRIVE file: netconvert's conversion, made once
/// into `cache_dir` as `<stem>-<format>-<hash>.net.xml` and reused while the file's bytes and
/// the options stay the same. Loaded once by `sumo` in a child process before it is published,
/// so a conversion SUMO cannot load is refused here, naming the file.
pub fn imported_net(path: &Path, format: NetFormat, cache_dir: &Path) -> Result<PathBuf> {
    let bytes = std::fs::read(path).map_err(io("reading", path))?;
    let mut hash = Sha256::new();
    hash.update(&bytes);
    for option in format.netconvert_args() {
        hash.update(option.as_bytes());
        hash.update([0]);
    }
    let digest: String = hash.finalize()[..6]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let name = format!(
        "{}-{}-{digest}.net.xml",
        NetFormat::stem(path),
        format.tag()
    );
    cached_net(&cache_dir.join(name), probe_net_file, |temporary| {
        let home = sumo_home();
        let converted = temporary()?;
        let mut netconvert = sumo_tool(&home, "netconvert");
        netconvert
            .arg(format!("{}={}", format.input_option(), path.display()))
            .args(format.netconvert_args())
            .arg(format!("--output-file={}", converted.path().display()));
        run_tool(netconvert)?;
        std::fs::read_to_string(converted.path()).map_err(io("reading", converted.path()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_and_stems_come_from_the_file_name() {
        let cases = [
            ("maps/berlin.osm", NetFormat::OpenStreetMap, "berlin"),
            ("berlin.osm.xml.gz", NetFormat::OpenStreetMap, "berlin"),
            ("Town01.xodr", NetFormat::OpenDrive, "Town01"),
            ("Town01.XODR.gz", NetFormat::OpenDrive, "Town01"),
            ("city.net.xml", NetFormat::Sumo, "city"),
            ("ingolstadt.net.xml.gz", NetFormat::Sumo, "ingolstadt"),
            ("plain.xml", NetFormat::Sumo, "plain"),
        ];
        for (name, format, stem) in cases {
            assert_eq!(NetFormat::of(Path::new(name)), format, "{name}");
            assert_eq!(NetFormat::stem(Path::new(name)), stem, "{name}");
        }
    }
}
