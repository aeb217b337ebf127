//! The TransFuser++ LiDAR BEV histogram of a point cloud, in the grid `mvdata_schemas::bev`
//! defines (256 x 256 cells of 0.25 m, two height channels, counts clipped at 5). The grid
//! reads like a map with the driving direction up.

use mvdata_schemas::bev::{
    BEV_CELLS, BEV_CELLS_PER_M, BEV_HALF_EXTENT_M, BEV_MAX_COUNT, BEV_SPLIT_HEIGHT_M,
};

use super::lidar::LidarPoint;

/// The histogram: two channels of `BEV_CELLS` x `BEV_CELLS`, channel-major.
pub fn histogram(points: &[LidarPoint]) -> Vec<u8> {
    let mut grid = vec![0u8; 2 * BEV_CELLS * BEV_CELLS];
    let scale = BEV_CELLS_PER_M as f32;
    let half = BEV_HALF_EXTENT_M as f32;
    let cells = BEV_CELLS as f32;
    for p in points {
        let row = (half - p.x) * scale;
        let col = (half - p.y) * scale;
        // In range, truncation is floor (and no libm call); NaN fails the test too.
        if !(row >= 0.0 && row < cells && col >= 0.0 && col < cells) {
            continue;
        }
        let channel = usize::from(p.z > BEV_SPLIT_HEIGHT_M);
        let cell =
            &mut grid[channel * BEV_CELLS * BEV_CELLS + row as usize * BEV_CELLS + col as usize];
        if *cell < BEV_MAX_COUNT {
            *cell += 1;
        }
    }
    grid
}

/// The cell (row, col) of an ego-frame point, if inside the grid.
pub fn cell_of(x_m: f64, y_m: f64) -> Option<(usize, usize)> {
    let row = ((BEV_HALF_EXTENT_M - x_m) * BEV_CELLS_PER_M).floor();
    let col = ((BEV_HALF_EXTENT_M - y_m) * BEV_CELLS_PER_M).floor();
    let inside = |v: f64| (0.0..BEV_CELLS as f64).contains(&v);
    (inside(row) && inside(col)).then_some((row as usize, col as usize))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f32, y: f32, z: f32) -> LidarPoint {
        LidarPoint {
            x,
            y,
            z,
            intensity: 1.0,
        }
    }

    #[test]
    fn cells_channels_and_clipping() {
        let mut points = vec![
            point(0.1, 0.1, 0.0),
            point(31.9, 31.9, 1.0),
            point(-31.9, -31.9, 0.2),
        ];
        points.extend((0..9).map(|_| point(10.0, -5.0, 2.0)));
        points.push(point(32.5, 0.0, 1.0));
        let g = histogram(&points);
        let at = |c: usize, r: usize, k: usize| g[c * BEV_CELLS * BEV_CELLS + r * BEV_CELLS + k];
        // Just ahead and left of the ego: the cell up-left of the centre.
        assert_eq!(cell_of(0.1, 0.1), Some((127, 127)));
        assert_eq!(at(0, 127, 127), 1);
        // Far front-left corner, above the split.
        assert_eq!(at(1, 0, 0), 1);
        // Far back-right corner; exactly 0.2 m counts as ground level.
        assert_eq!(at(0, 255, 255), 1);
        // Nine points in one cell clip at 5.
        assert_eq!(cell_of(10.0, -5.0), Some((88, 148)));
        assert_eq!(at(1, 88, 148), 5);
        // Out of the grid: dropped.
        assert_eq!(g.iter().map(|&c| c as usize).sum::<usize>(), 1 + 1 + 1 + 5);
    }
}
