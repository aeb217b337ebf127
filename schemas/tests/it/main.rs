//! Integration tests of the schemas crate: catalogue, validation, vehicle sets, physics vector.

mod catalogue;
mod physics_vector;
mod sampler;
mod validation;
