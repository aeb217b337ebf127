//! TransFuser++'s BEV semantic label (carla_garage's `bev_semantics/`, the class map its data
//! agent draws ChauffeurNet-style): the LiDAR BEV's grid (256 x 256 cells of 0.25 m around a
//! pose, row 0 the far front, column 0 the far left; `bev::cell_of`) with one class per cell,
//! painted in TransFuser++'s order: road, sidewalk, lane markings, broken lane markings, the
//! stop lines of the signals that govern the ego in their light's colour, vehicles, walkers. The ego
//! itself is not drawn (neither is it in TransFuser++'s classes).

use crate::Pose2;
use crate::geometry::Vec2;
use crate::scene::{ActorKind, LightState, NearbyActor};

use super::primitives::Surface;
use super::world::StaticWorld;
use mvdata_schemas::bev::{BEV_CELLS, BEV_CELLS_PER_M, BEV_HALF_EXTENT_M};

pub use mvdata_schemas::carla::bev_class;

/// A pedestrian is drawn at least this wide and long, m (SUMO's is 0.2 m x 0.5 m, less than
/// the 0.25 m cells sample reliably).
const WALKER_MIN_SIDE_M: f64 = 0.6;

/// TransFuser++ draws a stop line 6 pixels (1.5 m) thick over 0.8 of its lane's width.
pub const STOP_LINE_DEPTH_M: f64 = 1.5;
pub const STOP_LINE_WIDTH_SHARE: f64 = 0.8;

/// A stop line with its light's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LitStopLine {
    pub centre: Vec2,
    /// The direction of travel over the line.
    pub heading_rad: f64,
    pub lane_width_m: f64,
    pub state: LightState,
}

/// The class of a light state's stop line (none for a dark signal).
fn light_class(state: LightState) -> Option<u8> {
    match state {
        LightState::Green => Some(bev_class::LIGHT_GREEN),
        LightState::Yellow | LightState::RedYellow => Some(bev_class::LIGHT_YELLOW),
        LightState::Red => Some(bev_class::LIGHT_RED),
        LightState::Off => None,
    }
}

fn surface_class(s: Surface) -> u8 {
    match s {
        Surface::Ground | Surface::Rail => bev_class::UNLABELED,
        // TransFuser++'s map has no crossings: they are road.
        Surface::Road | Surface::BikeLane | Surface::Crosswalk => bev_class::ROAD,
        Surface::Sidewalk => bev_class::SIDEWALK,
        s if s.is_dashed_line() => bev_class::LANE_MARKING_BROKEN,
        _ => bev_class::LANE_MARKING,
    }
}

/// The label grid around `pose` (row-major, `BEV_CELLS` x `BEV_CELLS`). `stop_lines` are the
/// ones that govern the ego; `actors` the vehicles and pedestrians around it.
pub fn render(
    world: &StaticWorld,
    pose: Pose2,
    stop_lines: &[LitStopLine],
    actors: &[NearbyActor],
) -> Vec<u8> {
    let forward = Vec2::from_heading(pose.yaw_rad);
    let left = Vec2::new(-forward.y, forward.x);
    // A cell's centre is the row's point ahead plus the column's offset to the left; the class
    // of each ground surface by its code.
    let cell_m = |i: usize| BEV_HALF_EXTENT_M - (i as f64 + 0.5) / BEV_CELLS_PER_M;
    let lefts: Vec<Vec2> = (0..BEV_CELLS).map(|col| left * cell_m(col)).collect();
    let classes = Surface::ALL.map(surface_class);
    let mut grid = vec![bev_class::UNLABELED; BEV_CELLS * BEV_CELLS];
    for (row, cells) in grid.chunks_exact_mut(BEV_CELLS).enumerate() {
        let ahead = pose.position + forward * cell_m(row);
        for (cell, &l) in cells.iter_mut().zip(&lefts) {
            *cell = classes[world.ground.surface_code(ahead + l) as usize];
        }
    }
    for line in stop_lines {
        if let Some(class) = light_class(line.state) {
            let footprint = Footprint {
                centre: line.centre,
                heading_rad: line.heading_rad,
                half_length_m: STOP_LINE_DEPTH_M / 2.0,
                half_width_m: line.lane_width_m * STOP_LINE_WIDTH_SHARE / 2.0,
            };
            fill(&mut grid, pose, &footprint, class);
        }
    }
    for a in actors {
        let (class, min_side_m) = match a.kind {
            ActorKind::Vehicle => (bev_class::VEHICLE, 0.0),
            ActorKind::Pedestrian => (bev_class::WALKER, WALKER_MIN_SIDE_M),
        };
        let footprint = Footprint {
            centre: a.pose.position,
            heading_rad: a.pose.yaw_rad,
            half_length_m: a.length_m.max(min_side_m) / 2.0,
            half_width_m: a.width_m.max(min_side_m) / 2.0,
        };
        fill(&mut grid, pose, &footprint, class);
    }
    grid
}

fn dot(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

/// A rectangle on the ground, world frame.
struct Footprint {
    centre: Vec2,
    heading_rad: f64,
    half_length_m: f64,
    half_width_m: f64,
}

/// Sets the cells whose centre lies inside the footprint.
fn fill(grid: &mut [u8], pose: Pose2, f: &Footprint, class: u8) {
    let forward = Vec2::from_heading(pose.yaw_rad);
    let left = Vec2::new(-forward.y, forward.x);
    // The footprint's centre and axes in the grid's frame.
    let d = f.centre - pose.position;
    let (cx, cy) = (dot(d, forward), dot(d, left));
    let rel = f.heading_rad - pose.yaw_rad;
    let (s, c) = rel.sin_cos();
    let reach = f.half_length_m.hypot(f.half_width_m);
    let to_cell = |v: f64| (BEV_HALF_EXTENT_M - v) * BEV_CELLS_PER_M;
    let span = |lo: f64, hi: f64| {
        let a = lo.floor().max(0.0) as usize;
        let b = (hi.ceil().max(0.0) as usize).min(BEV_CELLS);
        a..b
    };
    for row in span(to_cell(cx + reach), to_cell(cx - reach)) {
        let x = BEV_HALF_EXTENT_M - (row as f64 + 0.5) / BEV_CELLS_PER_M;
        for col in span(to_cell(cy + reach), to_cell(cy - reach)) {
            let y = BEV_HALF_EXTENT_M - (col as f64 + 0.5) / BEV_CELLS_PER_M;
            let (dx, dy) = (x - cx, y - cy);
            let along = c * dx + s * dy;
            let across = -s * dx + c * dy;
            if along.abs() <= f.half_length_m && across.abs() <= f.half_width_m {
                grid[row * BEV_CELLS + col] = class;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::bev::cell_of;

    fn car(id: &str, x: f64, y: f64, yaw_rad: f64) -> NearbyActor {
        NearbyActor {
            kind: ActorKind::Vehicle,
            id: id.into(),
            type_id: "car".into(),
            lane_id: "a_0".into(),
            pose: Pose2 {
                position: Vec2::new(x, y),
                yaw_rad,
            },
            speed_mps: 0.0,
            accel_mps2: 0.0,
            length_m: 4.0,
            width_m: 2.0,
            height_m: 1.5,
            braking: false,
            blinker_left: false,
            blinker_right: false,
        }
    }

    fn class_at(grid: &[u8], pose: Pose2, world: Vec2) -> u8 {
        let d = world - pose.position;
        let forward = Vec2::from_heading(pose.yaw_rad);
        let left = Vec2::new(-forward.y, forward.x);
        let (row, col) = cell_of(dot(d, forward), dot(d, left)).expect("inside the grid");
        grid[row * BEV_CELLS + col]
    }

    #[test]
    fn vehicles_and_stop_lines_land_where_they_are_in_the_ego_frame() {
        // The ego at (100, 50) heading north (+y): its front is +y, its left is -x.
        let ego = Pose2 {
            position: Vec2::new(100.0, 50.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        // A car 10 m ahead, turned across the ego's path; another 8 m to the ego's left.
        let cars = [
            car("ahead", 100.0, 60.0, 0.0),
            car("left", 92.0, 50.0, std::f64::consts::FRAC_PI_2),
        ];
        let red = LitStopLine {
            centre: Vec2::new(100.0, 70.0),
            heading_rad: std::f64::consts::FRAC_PI_2,
            lane_width_m: 3.5,
            state: LightState::Red,
        };
        let dark = LitStopLine {
            centre: Vec2::new(100.0, 30.0),
            state: LightState::Off,
            ..red
        };
        let grid = render(&StaticWorld::empty(), ego, &[red, dark], &cars);
        let at = |x: f64, y: f64| class_at(&grid, ego, Vec2::new(x, y));
        assert_eq!(at(100.0, 60.0), bev_class::VEHICLE);
        // The crossing car is 4 m long along world x (the ego's left-right) and 2 m deep.
        assert_eq!(at(101.8, 60.0), bev_class::VEHICLE);
        assert_eq!(at(100.0, 61.3), bev_class::UNLABELED);
        assert_eq!(at(92.0, 51.8), bev_class::VEHICLE);
        assert_eq!(at(93.3, 50.0), bev_class::UNLABELED);
        // The red stop line: 1.5 m deep, 0.8 x 3.5 m wide; a dark signal is not drawn.
        assert_eq!(at(100.0, 70.6), bev_class::LIGHT_RED);
        assert_eq!(at(101.3, 70.0), bev_class::LIGHT_RED);
        assert_eq!(at(101.6, 70.0), bev_class::UNLABELED);
        assert_eq!(at(100.0, 71.0), bev_class::UNLABELED);
        assert_eq!(at(100.0, 30.0), bev_class::UNLABELED);
        let vehicle_cells = grid.iter().filter(|&&c| c == bev_class::VEHICLE).count();
        // Two 4 x 2 m cars at 16 cells per square metre.
        assert_eq!(vehicle_cells, 2 * 8 * 16);
    }
}
