//! Errors of the schemas crate: every message names the source file, the vehicle and the field;
//! and [`chain`], the one way the workspace turns an error and its causes into text.
//!
//! The workspace's convention: an error that has a cause returns it from `source()` and does
//! not repeat it in its message. The binaries print the whole chain (`{e:#}`); code that keeps
//! an error as text (a report's `error` field, a log line) uses [`chain`].

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T, E = ProfileError> = std::result::Result<T, E>;

/// What can go wrong reading, validating or laying out vehicle profiles.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read at all.
    #[error("cannot read vehicle file {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The text is not TOML, or a profile does not have the expected fields and types.
    #[error("{source_name}: vehicle {vehicle}: {message}")]
    Parse {
        source_name: String,
        vehicle: String,
        message: String,
    },
    /// A field has a value that is not physically sensible.
    #[error("{source_name}: vehicle {vehicle}: field `{field}` = {value}: {reason}")]
    Invalid {
        source_name: String,
        vehicle: String,
        field: String,
        value: String,
        reason: String,
    },
    /// The physics vector layout cannot hold the profile without cutting it.
    #[error(
        "vehicle {vehicle}: {what} has {count} entries but the physics vector layout holds {capacity}"
    )]
    LayoutTooSmall {
        vehicle: String,
        what: &'static str,
        count: usize,
        capacity: usize,
    },
    /// A `--vehicle-set` value that is neither a known set nor a readable file.
    #[error(
        "unknown vehicle set `{0}`: expected catalogue, train, holdout, sampled:N, sampled:N@SEED, wide:N, wide:N@SEED, ids:ID,... or a path to a .toml file"
    )]
    UnknownSet(String),
    /// An `ids:` vehicle set naming a vehicle the catalogue does not have.
    #[error("vehicle set ids: `{0}` is not a catalogue vehicle (`mvcollect vehicles` lists them)")]
    UnknownVehicle(String),
    /// A sampler that could not find enough valid vehicles.
    #[error(
        "vehicle sampler (seed {seed}): only {found} of {count} valid vehicles after {attempts} draws"
    )]
    SamplerExhausted {
        count: usize,
        seed: u64,
        found: usize,
        attempts: usize,
    },
    /// The wide sampler could not move any of its vehicles to a catalogue value and stay
    /// valid.
    #[error(
        "wide:{count}: no vehicle of the set can take {dimension} = {value} and stay valid and drivable; draw more vehicles"
    )]
    SamplerSpan {
        dimension: String,
        value: f64,
        count: usize,
    },
}

/// An error's message followed by its causes, `": "` between them, each printed once (as
/// anyhow's `{:#}` prints a chain).
pub fn chain(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nested_cause_is_printed_once() {
        let missing =
            std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory");
        let e = ProfileError::Io {
            path: "/no/dir/cars.toml".into(),
            source: missing,
        };
        let text = chain(&e);
        assert_eq!(
            text,
            "cannot read vehicle file /no/dir/cars.toml: No such file or directory"
        );
        assert_eq!(text.matches("No such file").count(), 1);
    }
}
