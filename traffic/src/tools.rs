//! SUMO's programs: where SUMO is installed, running its tools, and the I/O error of a file
//! they read or write.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Result, TrafficError};

/// SUMO's install: `SUMO_HOME` when set, else the one the crate was built against.
pub fn sumo_home() -> PathBuf {
    std::env::var_os("SUMO_HOME")
        .map(PathBuf::from)
        .filter(|p| p.join("bin").is_dir())
        .unwrap_or_else(|| PathBuf::from(env!("MVDATA_SUMO_HOME")))
}

/// Where the SUMO wheel keeps PROJ's database (`proj.db`), which netconvert and libsumo need
/// for geo-referenced networks (OpenStreetMap imports); without it they print
/// `pj_obj_create: Cannot find proj.db`.
pub fn proj_data_dir() -> Option<PathBuf> {
    let dir = sumo_home().join("data").join("proj");
    dir.join("proj.db").is_file().then_some(dir)
}

/// A command for one of SUMO's programs (`bin/NAME` of `home`), with `SUMO_HOME` and PROJ's
/// database (`proj_data_dir`, which geo-referenced nets need) set.
pub fn sumo_tool(home: &Path, name: &str) -> Command {
    let mut command = Command::new(home.join("bin").join(name));
    command.env("SUMO_HOME", home);
    if let Some(proj) = proj_data_dir() {
        command.env("PROJ_DATA", proj);
    }
    command
}

/// Runs one of SUMO's tools quietly; its failure is an error with its command line and stderr.
pub fn run_tool(mut command: Command) -> Result<()> {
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
pub fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> TrafficError {
    let path = path.to_owned();
    move |source| TrafficError::Io {
        action,
        path,
        source,
    }
}
