//! Towns: procedural SUMO networks made with `netgenerate` (grid, spider, random; seeded, with
//! signalised junctions), cached by their parameters (safe to share between processes and
//! machines), or a user's network: a SUMO `.net.xml`, or an OpenStreetMap or OpenDRIVE file
//! converted into the same cache (`import`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use mvdata_publish::FileLock;
use serde::{Deserialize, Serialize};

use crate::error::{Result, TrafficError};
use crate::import::{NetFormat, imported_net};
use crate::net_check::check_net_file;
use crate::{signal_timing, speed_limits};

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
        // The suffix names the lane width and the street speed limits (`speed_limits`), so a
        // cache of towns made before either is not taken for these.
        format!("{}-w3.5-limits30-80-tls40", self.layout_name())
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
                format!("--default.lanenumber={lanes}"),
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
                format!("--default.lanenumber={lanes}"),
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
                format!("--default.lanenumber={lanes}"),
            ],
        };
        // 3.5 m lanes (CARLA's towns' and an urban arterial's; netgenerate's 3.2 m leaves a
        // 2.9 m wide truck 15 cm a side) and traffic lights where netgenerate would place them;
        // the speed limits are the streets' own, set after generation (`speed_limits`).
        args.extend(
            [
                "--default.lanewidth=3.5",
                "--default.speed=13.89",
                "--tls.guess",
                "--no-turnarounds.except-deadend",
            ]
            .map(String::from),
        );
        args.extend(signal_timing::netgenerate_args());
        args
    }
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

/// SUMO's install: `SUMO_HOME` when set, else the one the crate was built against.
pub fn sumo_home() -> PathBuf {
    std::env::var_os("SUMO_HOME")
        .map(PathBuf::from)
        .filter(|p| p.join("bin").is_dir())
        .unwrap_or_else(|| PathBuf::from(env!("MVDATA_SUMO_HOME")))
}

/// The cached net of a generated town, made by netgenerate (and netconvert, for its streets'
/// speed limits) if the cache does not hold a complete one.
fn generate(spec: &TownSpec, cache_dir: &Path) -> Result<PathBuf> {
    let path = cache_dir.join(format!("{}.net.xml", spec.name()));
    cached_net(
        &path,
        |_| Ok(()),
        |temporary| {
            let home = sumo_home();
            // netgenerate writes to a temporary file of its own, netconvert gives its streets their
            // speed limits in a second.
            let raw = temporary()?;
            let mut netgenerate = sumo_tool(&home, "netgenerate");
            netgenerate
                .args(spec.netgenerate_args())
                .arg(format!("--output-file={}", raw.path().display()));
            run_tool(netgenerate)?;
            let text = std::fs::read_to_string(raw.path()).map_err(io("reading", raw.path()))?;
            let outline = speed_limits::outline(&text).map_err(|e| TrafficError::NetInvalid {
                path: raw.path().to_owned(),
                reason: e.to_string(),
            })?;
            let limits =
                speed_limits::street_limits_mps(&outline, speed_limits::seed_of(&spec.name()));
            let mut patch = temporary()?;
            patch
                .write_all(speed_limits::edge_patch_xml(&limits).as_bytes())
                .map_err(io("writing", patch.path()))?;
            patch.flush().map_err(io("writing", patch.path()))?;
            let limited = temporary()?;
            let mut netconvert = sumo_tool(&home, "netconvert");
            netconvert
                .arg(format!("--sumo-net-file={}", raw.path().display()))
                .arg(format!("--edge-files={}", patch.path().display()))
                .arg(format!("--output-file={}", limited.path().display()));
            run_tool(netconvert)?;
            let text =
                std::fs::read_to_string(limited.path()).map_err(io("reading", limited.path()))?;
            Ok(signal_timing::stagger_offsets(
                &text,
                speed_limits::seed_of(&spec.name()),
            ))
        },
    )
}

/// A temporary file next to a cached net (removed when dropped).
pub(crate) type Temporary<'a> = &'a dyn Fn() -> Result<tempfile::NamedTempFile>;

/// The net at `path` in the town cache, made by `make` if the cache does not hold a complete
/// one (well-formed, `check_net_file`). A net just made must also pass `verify` (loading it in
/// a child `sumo`, for imports) before it is published; a cached one passed it then, so asking
/// again costs a read of the file, not a load.
///
/// Any number of threads, processes or machines may ask for the same net at once: one maker
/// runs at a time per net (an exclusive `flock` on `.NAME.lock` in the cache; the kernel
/// releases it when its holder dies, so a killed maker blocks no one), and the net is written
/// to a unique temporary file, checked, verified, synced, then renamed into place, so a reader
/// never sees a partial net. A cached file that is not complete (truncated, say) is made
/// again.
/// `make` returns the net's XML; the tools' header comment (the date and temporary paths) is
/// dropped, so a net is the same bytes wherever and whenever it is made (episodes attach it).
pub(crate) fn cached_net(
    path: &Path,
    verify: fn(&Path) -> Result<()>,
    make: impl FnOnce(Temporary<'_>) -> Result<String>,
) -> Result<PathBuf> {
    if path.is_file() && check_net_file(path).is_ok() {
        return Ok(path.to_owned());
    }
    let cache_dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(cache_dir).map_err(io("creating the town cache", cache_dir))?;
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let lock_path = cache_dir.join(format!(".{name}.lock"));
    let _lock = FileLock::acquire(&lock_path).map_err(io("locking", &lock_path))?;
    // Another maker may have finished while we waited.
    if path.is_file() && check_net_file(path).is_ok() {
        return Ok(path.to_owned());
    }
    // Holding the lock, no other maker of this net is writing: what temporary files of it
    // there are, killed makers left. Best effort: a leftover that cannot be removed does not
    // stop the net being made.
    let _ = mvdata_publish::remove_temporaries_of(path);
    let temporary =
        || mvdata_publish::temporary_file(path).map_err(io("creating a file in", cache_dir));
    let text = make(&temporary)?;
    let mut net = temporary()?;
    net.write_all(strip_generation_comment(&text).as_bytes())
        .map_err(io("writing", net.path()))?;
    net.flush().map_err(io("writing", net.path()))?;
    check_net_file(net.path())?;
    verify(net.path())?;
    mvdata_publish::publish(net, path).map_err(io("publishing the net to", path))?;
    Ok(path.to_owned())
}

/// A command for one of SUMO's programs (`bin/NAME` of `home`), with `SUMO_HOME` and PROJ's
/// database (`import::proj_data_dir`, which geo-referenced nets need) set.
pub(crate) fn sumo_tool(home: &Path, name: &str) -> Command {
    let mut command = Command::new(home.join("bin").join(name));
    command.env("SUMO_HOME", home);
    if let Some(proj) = crate::import::proj_data_dir() {
        command.env("PROJ_DATA", proj);
    }
    command
}

/// Runs one of SUMO's tools quietly; its failure is an error with its command line and stderr.
pub(crate) fn run_tool(mut command: Command) -> Result<()> {
    let tool = PathBuf::from(command.get_program());
    if !tool.is_file() {
        return Err(TrafficError::ToolMissing(tool));
    }
    let output = command
        .args(["--no-warnings", "--verbose=false"])
        .output()
        .map_err(io("running", &tool))?;
    if output.status.success() {
        return Ok(());
    }
    let args: Vec<String> = command
        .get_args()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    Err(TrafficError::Tool {
        tool: format!("{} {}", tool.display(), args.join(" ")),
        status: output.status.to_string(),
        stderr: String::from_utf8_lossy(&output.stderr).trim().to_owned(),
    })
}

/// An [`TrafficError::Io`] maker for `map_err`.
pub(crate) fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> TrafficError {
    let path = path.to_owned();
    move |source| TrafficError::Io {
        action,
        path,
        source,
    }
}

/// Removes the `<!-- generated on ... -->` comment that SUMO tools put at the top of a file.
fn strip_generation_comment(text: &str) -> String {
    match (text.find("<!-- generated on"), text.find("-->")) {
        (Some(start), Some(end)) if end > start => {
            let rest = text[end + 3..].trim_start_matches(['\r', '\n']);
            format!("{}{}", &text[..start], rest)
        }
        _ => text.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::strip_generation_comment;

    #[test]
    fn the_generation_comment_is_removed() {
        let text = "<?xml version=\"1.0\"?>\n\n<!-- generated on 2026 by netgenerate\n<cfg/>\n-->\n\n<net/>\n";
        assert_eq!(
            strip_generation_comment(text),
            "<?xml version=\"1.0\"?>\n\n<net/>\n"
        );
        assert_eq!(strip_generation_comment("<net/>"), "<net/>");
    }
}
