//! The LiDAR BEV grid of episode files and samples (TransFuser++'s): 256 x 256 cells of 0.25 m
//! (4 per metre) over x and y in [-32, 32] m around the ego, two channels (points at or below
//! 0.2 m above the ground, and above it), counts clipped at 5, stored as u8.
//!
//! Orientation (docs/data-format.md): `bev[channel][row][col]`, row 0 is the far front
//! (x = +32 m) and rows go backwards; column 0 is the far left (y = +32 m) and columns go right.
//! The semantic BEV label (`/bev/semantic`) uses the same cells.

/// Cells per side.
pub const BEV_CELLS: usize = 256;
/// Cells per metre.
pub const BEV_CELLS_PER_M: f64 = 4.0;
/// Half the side of the grid, m.
pub const BEV_HALF_EXTENT_M: f64 = 32.0;
/// Channels of the LiDAR grid (below and above the split height).
pub const BEV_CHANNELS: usize = 2;
/// Points at or below this height above the ground go to channel 0, m.
pub const BEV_SPLIT_HEIGHT_M: f32 = 0.2;
/// Counts are clipped at this value.
pub const BEV_MAX_COUNT: u8 = 5;
