//! Errors of the simulation core.

/// Result alias of this crate.
pub type Result<T, E = RouteError> = std::result::Result<T, E>;

/// Why no ego route could be planned.
#[derive(Debug, thiserror::Error)]
pub enum RouteError {
    /// No route could be built with the requested properties.
    #[error("no ego route: {0}")]
    NoRoute(String),
}
