//! Errors of the traffic crate; SUMO's own messages are kept verbatim.

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T, E = TrafficError> = std::result::Result<T, E>;

/// What can go wrong running SUMO.
#[derive(Debug, thiserror::Error)]
pub enum TrafficError {
    /// libsumo raised an error (its TraCIException or ProcessError message).
    #[error("SUMO error in {call}: {message}")]
    Sumo { call: &'static str, message: String },
    /// A second simulation was started while one is loaded (libsumo is one per process).
    #[error(
        "a SUMO simulation is already running in this process (libsumo is a singleton; close it first or use another process)"
    )]
    AlreadyRunning,
    /// The network file does not exist.
    #[error("SUMO network file not found: {}", .0.display())]
    NetMissing(PathBuf),
    /// The network file is not a well-formed SUMO network.
    #[error("not a valid SUMO network: {reason}: {}", path.display())]
    NetInvalid { path: PathBuf, reason: String },
    /// A vehicle id that SUMO does not know.
    #[error("unknown vehicle `{0}`")]
    UnknownVehicle(String),
    /// netgenerate or another SUMO tool failed.
    #[error("{tool} failed ({status}): {stderr}")]
    Tool {
        tool: String,
        status: String,
        stderr: String,
    },
    /// SUMO's tools were not found.
    #[error("SUMO tool {} not found; run scripts/bootstrap.sh or set SUMO_HOME", .0.display())]
    ToolMissing(PathBuf),
    /// A file operation failed.
    #[error("{action} {}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// SUMO took the ego away (removed it).
    #[error("the ego vehicle was lost in SUMO: {0}")]
    EgoLost(String),
    /// No route could be built with the requested properties.
    #[error("no ego route: {0}")]
    NoRoute(String),
    /// A traffic radius too small to start road users beyond what the ego's sensors read.
    #[error(
        "traffic radius {0} m: expected 0 (traffic over the whole town) or at least {min} m (road users start beyond {clear} m of the ego)",
        min = crate::around::MIN_RADIUS_M,
        clear = crate::around::CLEAR_OF_EGO_M
    )]
    BadTrafficRadius(f64),
    /// The simulation core found no ego route.
    #[error(transparent)]
    Route(#[from] mvdata_sim::RouteError),
}
