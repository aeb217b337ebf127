//! Normalisation of physics vectors (the bounds live in `mvdata_schemas::physics_bounds`, where
//! `mvcollect evaluate` reads the same bounds a dataset was normalised with).

pub use mvdata_schemas::physics_bounds::Bounds;
