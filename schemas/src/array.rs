//! A typed n-dimensional array as a map `{dtype, shape, data}` with little-endian bytes: the
//! encoding of every array of a shard sample and of a policy's observation, so any language
//! reads them without mvdata's code.

use serde::{Deserialize, Serialize};

/// A typed n-dimensional array.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Array {
    /// `uint8` or `float32`.
    pub dtype: String,
    pub shape: Vec<u32>,
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

impl Array {
    pub fn f32(shape: &[u32], values: impl IntoIterator<Item = f32>) -> Array {
        let data = values.into_iter().flat_map(f32::to_le_bytes).collect();
        Array {
            dtype: "float32".into(),
            shape: shape.to_vec(),
            data,
        }
    }

    pub fn u8(shape: &[u32], data: Vec<u8>) -> Array {
        Array {
            dtype: "uint8".into(),
            shape: shape.to_vec(),
            data,
        }
    }

    /// The values of a float32 array.
    pub fn as_f32(&self) -> Vec<f32> {
        self.data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    }
}
