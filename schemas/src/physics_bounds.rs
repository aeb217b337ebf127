//! Normalisation of physics vectors: min-max per dimension with bounds computed over the train
//! vehicles (or read from a file), the same bounds for every split; padded entries are 0 with
//! mask 0; values outside [0, 1] are kept and counted. `mvprep shards` writes the bounds into
//! its `index.json`; `mvcollect evaluate --shards` reads them back from there.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::PhysicsLayout;

/// Why a dataset's bounds could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BoundsError {
    #[error("{}: cannot read", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {field}: {message}", path.display())]
    Field {
        path: PathBuf,
        field: &'static str,
        message: String,
    },
}

/// Per-dimension bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub dimension_names: Vec<String>,
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

impl Bounds {
    /// Min and max of the real (mask 1) entries of each dimension over `vectors`; a dimension
    /// no vector fills gets (0, 0).
    pub fn from_vectors(dimension_names: Vec<String>, vectors: &[(&[f64], &[u32])]) -> Bounds {
        let n = dimension_names.len();
        let mut min = vec![f64::INFINITY; n];
        let mut max = vec![f64::NEG_INFINITY; n];
        for (values, mask) in vectors {
            for i in 0..n.min(values.len()) {
                if mask.get(i) == Some(&1) {
                    min[i] = min[i].min(values[i]);
                    max[i] = max[i].max(values[i]);
                }
            }
        }
        for i in 0..n {
            if !min[i].is_finite() {
                (min[i], max[i]) = (0.0, 0.0);
            }
        }
        Bounds {
            dimension_names,
            min,
            max,
        }
    }

    /// The layout and bounds a shard dataset was normalised with: `physics.torque_points`,
    /// `gears`, `extended`, `dimension_names` and `bounds.{min,max}` of its `index.json`.
    pub fn of_dataset(dir: &Path) -> Result<(PhysicsLayout, Bounds), BoundsError> {
        let path = dir.join("index.json");
        let text = std::fs::read_to_string(&path).map_err(|source| BoundsError::Read {
            path: path.clone(),
            source,
        })?;
        let field = |field: &'static str, message: String| BoundsError::Field {
            path: path.clone(),
            field,
            message,
        };
        let index: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| field("(document)", e.to_string()))?;
        let physics = &index["physics"];
        let names: Vec<String> = serde_json::from_value(physics["dimension_names"].clone())
            .map_err(|e| field("physics.dimension_names", e.to_string()))?;
        let min: Vec<f64> = serde_json::from_value(physics["bounds"]["min"].clone())
            .map_err(|e| field("physics.bounds.min", e.to_string()))?;
        let max: Vec<f64> = serde_json::from_value(physics["bounds"]["max"].clone())
            .map_err(|e| field("physics.bounds.max", e.to_string()))?;
        let layout = PhysicsLayout {
            torque_points: serde_json::from_value(physics["torque_points"].clone())
                .map_err(|e| field("physics.torque_points", e.to_string()))?,
            gears: serde_json::from_value(physics["gears"].clone())
                .map_err(|e| field("physics.gears", e.to_string()))?,
            extended: physics["extended"].as_bool().unwrap_or(false),
        };
        if layout.names() != names {
            return Err(field(
                "physics.dimension_names",
                format!(
                    "{} names that are not those of {} torque points and {} gears",
                    names.len(),
                    layout.torque_points,
                    layout.gears
                ),
            ));
        }
        if min.len() != names.len() || max.len() != names.len() {
            return Err(field(
                "physics.bounds",
                format!(
                    "{} names but {} minima and {} maxima",
                    names.len(),
                    min.len(),
                    max.len()
                ),
            ));
        }
        Ok((
            layout,
            Bounds {
                dimension_names: names,
                min,
                max,
            },
        ))
    }

    /// The normalised vector and how many real entries fall outside [0, 1]. A dimension whose
    /// bounds are equal maps to 0.
    pub fn normalize(&self, values: &[f64], mask: &[u32]) -> (Vec<f32>, usize) {
        let mut outside = 0;
        let out = values
            .iter()
            .zip(mask)
            .enumerate()
            .map(|(i, (&v, &m))| {
                if m == 0 {
                    return 0.0;
                }
                let range = self.max[i] - self.min[i];
                let x = if range > 0.0 {
                    (v - self.min[i]) / range
                } else {
                    0.0
                };
                if !(0.0..=1.0).contains(&x) {
                    outside += 1;
                }
                x as f32
            })
            .collect();
        (out, outside)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_max_over_real_entries_padding_stays_zero() {
        let names = vec!["a".into(), "b".into(), "c".into()];
        let v1 = [1.0, 10.0, 0.0];
        let v2 = [3.0, 20.0, 5.0];
        let bounds = Bounds::from_vectors(names, &[(&v1, &[1, 1, 0]), (&v2, &[1, 1, 0])]);
        assert_eq!(bounds.min, [1.0, 10.0, 0.0]);
        assert_eq!(bounds.max, [3.0, 20.0, 0.0]);
        let (n, outside) = bounds.normalize(&[2.0, 25.0, 7.0], &[1, 1, 0]);
        assert_eq!(n, [0.5, 1.5, 0.0]);
        assert_eq!(outside, 1);
    }

    #[test]
    fn a_datasets_bounds_are_read_from_its_index_with_errors_naming_the_field() {
        let dir = std::env::temp_dir().join(format!("mvdata-bounds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let layout = PhysicsLayout::default();
        let names = layout.names();
        let n = names.len();
        let index = serde_json::json!({"physics": {
            "dimension_names": names, "torque_points": 4, "gears": 9, "extended": false,
            "bounds": {"min": vec![1.0; n], "max": vec![2.0; n]}}});
        std::fs::write(dir.join("index.json"), index.to_string()).unwrap();
        let (read_layout, bounds) = Bounds::of_dataset(&dir).unwrap();
        assert_eq!(read_layout, layout);
        assert_eq!((bounds.min[0], bounds.max[n - 1]), (1.0, 2.0));
        let mut bad = index.clone();
        bad["physics"]["bounds"]["max"] = serde_json::json!([2.0]);
        std::fs::write(dir.join("index.json"), bad.to_string()).unwrap();
        let e = Bounds::of_dataset(&dir).unwrap_err().to_string();
        assert!(
            e.contains("index.json: physics.bounds: ") && e.contains("1 maxima"),
            "{e}"
        );
        bad["physics"]["gears"] = serde_json::json!("nine");
        std::fs::write(dir.join("index.json"), bad.to_string()).unwrap();
        let e = Bounds::of_dataset(&dir).unwrap_err().to_string();
        assert!(e.contains("physics.gears"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(matches!(
            Bounds::of_dataset(&dir),
            Err(BoundsError::Read { .. })
        ));
    }
}
