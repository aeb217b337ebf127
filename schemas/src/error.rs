//! Errors of the schemas crate: every message names the source file, the vehicle and the field.

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T, E = ProfileError> = std::result::Result<T, E>;

/// What can go wrong reading, validating or laying out vehicle profiles.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read at all.
    #[error("cannot read vehicle file {}: {source}", path.display())]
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
