//! Normalisation of physics vectors: min-max per dimension with bounds computed over the train
//! vehicles (or read from a file), the same bounds for every split; padded entries are 0 with
//! mask 0; values outside [0, 1] are kept and counted.

use serde::{Deserialize, Serialize};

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
}
