//! Towns: procedural SUMO networks made with `netgenerate` (grid, spider, random; seeded, with
//! signalised junctions), cached by their parameters (safe to share between processes and
//! machines), or a user's network: a SUMO `.net.xml`, or an OpenStreetMap or OpenDRIVE file
//! converted into the same cache (`import`).

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Result, TrafficError};
use crate::import::{NetFormat, imported_net};
use crate::tools::{io, run_tool, sumo_home, sumo_tool};
use crate::town_cache::cached_net;
use crate::{parking_links, signal_timing, speed_limits};
use mvdata_sim::road_map::PARKING_CLASS;

/// The parameters of a generated town.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TownSpec {
    /// A Manhattan grid of `junctions` x `junctions` signalised crossings `block_m` apart, with
    /// dead-end streets of the same length around it.
    Grid {
        junctions: u32,
        block_m: f64,
        lanes: u32,
    },
    /// A spider web: `arms` radial roads crossing `circles` ring roads `ring_spacing_m` apart.
    Spider {
        arms: u32,
        circles: u32,
        ring_spacing_m: f64,
        lanes: u32,
    },
    /// An irregular random network grown for `iterations` with netgenerate's seeded generator.
    Random {
        iterations: u32,
        seed: u64,
        lanes: u32,
    },
}

impl Default for TownSpec {
    /// The 500 m x 500 m town of `shared/guides/libsumo.md`: a 4 x 4 grid, 100 m blocks, two
    /// lanes per direction, 16 signalised junctions.
    fn default() -> Self {
        TownSpec::Grid {
            junctions: 4,
            block_m: 100.0,
            lanes: 2,
        }
    }
}

impl TownSpec {
    /// A short, stable name of the parameters, used as the cache file name and as the town's
    /// name in episode metadata (and as the seed of its street speed limits).
    pub fn name(&self) -> String {
        // The suffix names the lane width, the street speed limits (`speed_limits`), the
        // signal cycle, the sidewalks with crossings and the kerbside parking lanes (cut off
        // at junctions: `parking_links`), so a cache of towns made before any of them is not
        // taken for these.
        format!("{}-w3.5-limits30-80-tls40-walk-kerb", self.layout_name())
    }

    fn layout_name(&self) -> String {
        match self {
            TownSpec::Grid {
                junctions,
                block_m,
                lanes,
            } => format!("grid{junctions}x{junctions}-b{block_m}-l{lanes}"),
            TownSpec::Spider {
                arms,
                circles,
                ring_spacing_m,
                lanes,
            } => format!("spider-a{arms}-c{circles}-r{ring_spacing_m}-l{lanes}"),
            TownSpec::Random {
                iterations,
                seed,
                lanes,
            } => format!("random-i{iterations}-s{seed}-l{lanes}"),
        }
    }

    /// netgenerate's arguments: the layout, with one lane per direction more than `lanes`
    /// (the parking lane, made so by `parking_lane_patch`).
    fn netgenerate_args(&self) -> Vec<String> {
        let mut args: Vec<String> = match self {
            TownSpec::Grid {
                junctions,
                block_m,
                lanes,
            } => vec![
                "--grid".into(),
                format!("--grid.number={junctions}"),
                format!("--grid.length={block_m}"),
                format!("--grid.attach-length={block_m}"),
                format!("--default.lanenumber={}", lanes + 1),
            ],
            TownSpec::Spider {
                arms,
                circles,
                ring_spacing_m,
                lanes,
            } => vec![
                "--spider".into(),
                format!("--spider.arm-number={arms}"),
                format!("--spider.circle-number={circles}"),
                format!("--spider.space-radius={ring_spacing_m}"),
                "--spider.omit-center".into(),
                format!("--default.lanenumber={}", lanes + 1),
            ],
            TownSpec::Random {
                iterations,
                seed,
                lanes,
            } => vec![
                "--rand".into(),
                format!("--rand.iterations={iterations}"),
                "--rand.min-distance=80".into(),
                "--rand.max-distance=200".into(),
                "--rand.min-angle=60".into(),
                format!("--seed={seed}"),
                format!("--default.lanenumber={}", lanes + 1),
            ],
        };
        // 3.5 m lanes (CARLA's towns' and an urban arterial's; netgenerate's 3.2 m leaves a
        // 2.9 m wide truck 15 cm a side); the speed limits are the streets' own, set after
        // generation (`speed_limits`).
        args.extend(["--default.lanewidth=3.5", "--default.speed=13.89"].map(String::from));
        args
    }

    /// netconvert's arguments when it builds the town from netgenerate's plain files with the
    /// parking lanes: traffic lights where netgenerate would place them, SUMO's 2 m sidewalks
    /// along every street and crossings at every junction, with walking areas joining them (the
    /// town's pedestrians walk there, `pedestrians`). Its connections are its own, so none
    /// leads a vehicle into a parking lane.
    fn netconvert_args() -> Vec<String> {
        let mut args: Vec<String> = [
            "--sidewalks.guess",
            "--crossings.guess",
            "--tls.guess",
            "--no-turnarounds.except-deadend",
            "--default.lanewidth=3.5",
        ]
        .map(String::from)
        .to_vec();
        args.extend(signal_timing::netgenerate_args());
        args
    }
}

/// Width of a generated town's parking lanes, m.
pub const PARKING_LANE_WIDTH_M: f64 = 2.4;

/// netgenerate's plain edge file with every edge's rightmost lane made a parking lane: only
/// SUMO's `custom1` class may use it (`LaneKind::Parking`), so no vehicle drives or is routed
/// there, and it is 2.4 m wide. Edges netgenerate wrote with lanes of their own are left as
/// they are.
fn parking_lane_patch(edges_xml: &str) -> String {
    let lane =
        format!("<lane index=\"0\" allow=\"{PARKING_CLASS}\" width=\"{PARKING_LANE_WIDTH_M}\"/>");
    let mut out = String::with_capacity(edges_xml.len() * 2);
    let mut rest = edges_xml;
    while let Some(start) = rest.find("<edge ") {
        let Some(end) = rest[start..].find('>').map(|e| start + e) else {
            break;
        };
        out.push_str(&rest[..start]);
        let tag = &rest[start..=end];
        match tag.strip_suffix("/>") {
            Some(open) => out.push_str(&format!("{}>{lane}</edge>", open.trim_end())),
            None => out.push_str(tag),
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

/// A town to simulate in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Town {
    Generated(TownSpec),
    /// A user's road network: a SUMO net, or an OpenStreetMap or OpenDRIVE file (converted
    /// with netconvert, `import`).
    File(PathBuf),
}

impl Town {
    pub fn name(&self) -> String {
        match self {
            Town::Generated(spec) => spec.name(),
            Town::File(path) => NetFormat::stem(path),
        }
    }

    /// The network file: the user's SUMO net (checked by loading it once in a child process),
    /// the conversion of the user's OpenStreetMap or OpenDRIVE file, or the generated town
    /// (both made into `cache_dir` once).
    pub fn net_file(&self, cache_dir: &Path) -> Result<PathBuf> {
        match self {
            Town::File(path) if path.is_file() => match NetFormat::of(path) {
                NetFormat::Sumo => {
                    crate::net_check::probe_net_file(path)?;
                    Ok(path.clone())
                }
                format => imported_net(path, format, cache_dir),
            },
            Town::File(path) => Err(TrafficError::NetMissing(path.clone())),
            Town::Generated(spec) => generate(spec, cache_dir),
        }
    }
}

/// The cached net of a generated town if the cache does not hold a complete one: netgenerate
/// lays it out as plain files, its edges get their parking lanes, netconvert builds the net
/// (lights, sidewalks, crossings, connections), and a second netconvert gives its streets
/// their speed limits and deletes the parking lanes' connections.
fn generate(spec: &TownSpec, cache_dir: &Path) -> Result<PathBuf> {
    let path = cache_dir.join(format!("{}.net.xml", spec.name()));
    cached_net(
        &path,
        |_| Ok(()),
        |temporary| {
            let home = sumo_home();
            let plain = temporary()?;
            let prefix = plain.path().display().to_string();
            let plain_file = |suffix: &str| PathBuf::from(format!("{prefix}.{suffix}.xml"));
            let result = (|| {
                let unused = temporary()?;
                let mut netgenerate = sumo_tool(&home, "netgenerate");
                netgenerate
                    .args(spec.netgenerate_args())
                    .arg(format!("--plain-output-prefix={prefix}"))
                    .arg(format!("--output-file={}", unused.path().display()));
                run_tool(netgenerate)?;
                let edges_path = plain_file("edg");
                let edges =
                    std::fs::read_to_string(&edges_path).map_err(io("reading", &edges_path))?;
                std::fs::write(&edges_path, parking_lane_patch(&edges))
                    .map_err(io("writing", &edges_path))?;
                let raw = temporary()?;
                let mut netconvert = sumo_tool(&home, "netconvert");
                netconvert
                    .arg(format!("--node-files={}", plain_file("nod").display()))
                    .arg(format!("--edge-files={}", edges_path.display()))
                    .args(TownSpec::netconvert_args())
                    .arg(format!("--output-file={}", raw.path().display()));
                run_tool(netconvert)?;
                with_speed_limits(spec, &home, raw.path(), temporary)
            })();
            // netgenerate's plain files are the temporary prefix's, not temporaries themselves.
            for suffix in ["nod", "edg", "con", "tll", "typ"] {
                let _ = std::fs::remove_file(plain_file(suffix));
            }
            result
        },
    )
}

/// The net at `raw` with its streets' speed limits (`speed_limits`), its parking lanes cut
/// off at junctions (`parking_links`) and staggered signal offsets (`signal_timing`).
fn with_speed_limits(
    spec: &TownSpec,
    home: &Path,
    raw: &Path,
    temporary: crate::town_cache::Temporary<'_>,
) -> Result<String> {
    let text = std::fs::read_to_string(raw).map_err(io("reading", raw))?;
    let invalid = |e: quick_xml::Error| TrafficError::NetInvalid {
        path: raw.to_owned(),
        reason: e.to_string(),
    };
    // A temporary file holding `contents`, for netconvert to read.
    let written = |contents: &str| -> Result<tempfile::NamedTempFile> {
        let mut file = temporary()?;
        file.write_all(contents.as_bytes())
            .and_then(|()| file.flush())
            .map_err(io("writing", file.path()))?;
        Ok(file)
    };
    let outline = speed_limits::outline(&text).map_err(invalid)?;
    let limits = speed_limits::street_limits_mps(&outline, speed_limits::seed_of(&spec.name()));
    let patch = written(&speed_limits::edge_patch_xml(&limits))?;
    let deletions = written(&parking_links::deletions_xml(&text).map_err(invalid)?)?;
    let limited = temporary()?;
    let mut netconvert = sumo_tool(home, "netconvert");
    netconvert
        .arg(format!("--sumo-net-file={}", raw.display()))
        .arg(format!("--edge-files={}", patch.path().display()))
        .arg(format!("--connection-files={}", deletions.path().display()))
        .arg(format!("--output-file={}", limited.path().display()));
    run_tool(netconvert)?;
    let text = std::fs::read_to_string(limited.path()).map_err(io("reading", limited.path()))?;
    Ok(signal_timing::stagger_offsets(
        &text,
        speed_limits::seed_of(&spec.name()),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_plain_edge_gets_a_parking_lane_and_edges_with_lanes_are_kept() {
        let xml = "<edges>\n    <edge id=\"a\" from=\"1\" to=\"2\" numLanes=\"3\"/>\n    <edge id=\"b\" from=\"2\" to=\"1\">\n        <lane index=\"0\"/>\n    </edge>\n</edges>\n";
        let patched = parking_lane_patch(xml);
        assert_eq!(
            patched,
            "<edges>\n    <edge id=\"a\" from=\"1\" to=\"2\" numLanes=\"3\"><lane index=\"0\" allow=\"custom1\" width=\"2.4\"/></edge>\n    <edge id=\"b\" from=\"2\" to=\"1\">\n        <lane index=\"0\"/>\n    </edge>\n</edges>\n"
        );
    }
}
