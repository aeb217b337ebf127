//! Pose conventions between our frame and SUMO's: we use the vehicle's box centre and a yaw in
//! radians counter-clockwise from +x (east); SUMO uses the front-bumper centre and an angle in
//! degrees clockwise from north.

use serde::{Deserialize, Serialize};

use crate::geometry::{Vec2, wrap_angle};

/// A planar pose of a vehicle's box centre.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub position: Vec2,
    pub yaw_rad: f64,
}

impl Pose2 {
    /// A world point in this pose's frame (x forward, y left).
    pub fn to_local(self, p: Vec2) -> Vec2 {
        let d = p - self.position;
        let (s, c) = self.yaw_rad.sin_cos();
        Vec2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
    }
}

/// SUMO's front-bumper position and angle for a box-centre pose of a vehicle `length_m` long.
pub fn sumo_front_pose(pose: Pose2, length_m: f64) -> (Vec2, f64) {
    let front = pose.position + Vec2::from_heading(pose.yaw_rad) * (length_m / 2.0);
    let angle_deg = (90.0 - pose.yaw_rad.to_degrees()).rem_euclid(360.0);
    (front, angle_deg)
}

/// The box-centre pose of a vehicle SUMO reports at `front` with `angle_deg`.
pub fn center_pose_from_sumo(front: Vec2, angle_deg: f64, length_m: f64) -> Pose2 {
    let yaw_rad = wrap_angle((90.0 - angle_deg).to_radians());
    Pose2 {
        position: front - Vec2::from_heading(yaw_rad) * (length_m / 2.0),
        yaw_rad,
    }
}

/// A box along a lane, as SUMO keeps every vehicle: the smallest lane-aligned box that covers
/// a vehicle's footprint when the vehicle is at an angle to its lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneBox {
    /// The box's centre (the vehicle's) and the lane's direction, turned to the vehicle's way
    /// when the vehicle faces against the lane.
    pub pose: Pose2,
    /// `L |cos a| + W |sin a|` for the angle `a` between the vehicle and its lane.
    pub length_m: f64,
    /// `L |sin a| + W |cos a|`: how far across the lane a vehicle mid lane change, or at a
    /// polyline lane's kink, reaches.
    pub width_m: f64,
}

/// The lane-aligned box covering a `length_m` by `width_m` vehicle at `pose` on a lane heading
/// `lane_yaw_rad`.
pub fn lane_aligned_box(pose: Pose2, length_m: f64, width_m: f64, lane_yaw_rad: f64) -> LaneBox {
    let mut yaw_rad = lane_yaw_rad;
    if wrap_angle(pose.yaw_rad - lane_yaw_rad).abs() > std::f64::consts::FRAC_PI_2 {
        yaw_rad = wrap_angle(lane_yaw_rad + std::f64::consts::PI);
    }
    let off = wrap_angle(pose.yaw_rad - yaw_rad);
    let (sin, cos) = (off.sin().abs(), off.cos().abs());
    LaneBox {
        pose: Pose2 {
            position: pose.position,
            yaw_rad,
        },
        length_m: length_m * cos + width_m * sin,
        width_m: length_m * sin + width_m * cos,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four corners of a box of `length_m` by `width_m` at `pose`.
    fn corners(pose: Pose2, length_m: f64, width_m: f64) -> [Vec2; 4] {
        let (h, w) = (length_m / 2.0, width_m / 2.0);
        [(h, w), (h, -w), (-h, w), (-h, -w)]
            .map(|(x, y)| pose.position + Vec2::new(x, y).rotated(pose.yaw_rad))
    }

    #[test]
    fn a_lane_aligned_box_covers_the_vehicle_and_no_more_than_needed() {
        let lane_yaw_rad = 0.4;
        for off_deg in [0.0_f64, 10.0, 28.0, -45.0, 90.0, 170.0, -135.0] {
            let pose = Pose2 {
                position: Vec2::new(3.0, -2.0),
                yaw_rad: lane_yaw_rad + off_deg.to_radians(),
            };
            let b = lane_aligned_box(pose, 4.6, 1.9, lane_yaw_rad);
            // It faces the vehicle's way and lies along the lane.
            let turn = wrap_angle(b.pose.yaw_rad - pose.yaw_rad).abs();
            assert!(
                turn <= std::f64::consts::FRAC_PI_2 + 1e-12,
                "{off_deg}: {turn}"
            );
            assert!(wrap_angle(2.0 * (b.pose.yaw_rad - lane_yaw_rad)).abs() < 1e-12);
            // Every corner of the vehicle is inside the box, and one touches each side.
            let local: Vec<Vec2> = corners(pose, 4.6, 1.9)
                .iter()
                .map(|&c| (c - b.pose.position).rotated(-b.pose.yaw_rad))
                .collect();
            let max_x = local.iter().map(|c| c.x.abs()).fold(0.0, f64::max);
            let max_y = local.iter().map(|c| c.y.abs()).fold(0.0, f64::max);
            assert!(
                (max_x - b.length_m / 2.0).abs() < 1e-9,
                "{off_deg}: {max_x} {b:?}"
            );
            assert!(
                (max_y - b.width_m / 2.0).abs() < 1e-9,
                "{off_deg}: {max_y} {b:?}"
            );
        }
        // Along the lane it is the vehicle itself; a car 28 degrees off its lane at a
        // roundabout's kink is 3.3 m wide to the lanes beside it.
        let along = Pose2 {
            position: Vec2::new(0.0, 0.0),
            yaw_rad: 1.0,
        };
        let b = lane_aligned_box(along, 3.7, 1.8, 1.0);
        assert!((b.length_m - 3.7).abs() < 1e-12 && (b.width_m - 1.8).abs() < 1e-12);
        let angled = Pose2 {
            yaw_rad: 1.0 + 28f64.to_radians(),
            ..along
        };
        let b = lane_aligned_box(angled, 3.7, 1.8, 1.0);
        assert!((b.width_m - 3.33).abs() < 0.01, "{b:?}");
    }

    #[test]
    fn conventions_round_trip() {
        // Heading east: SUMO angle 90, front 2 m ahead of the centre of a 4 m car.
        let east = Pose2 {
            position: Vec2::new(10.0, 5.0),
            yaw_rad: 0.0,
        };
        let (front, angle) = sumo_front_pose(east, 4.0);
        assert!((front.x - 12.0).abs() < 1e-12 && (front.y - 5.0).abs() < 1e-12);
        assert!((angle - 90.0).abs() < 1e-12);
        // Heading north is SUMO angle 0; west is 270.
        let north = Pose2 {
            position: Vec2::new(0.0, 0.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        assert!(sumo_front_pose(north, 4.0).1.abs() < 1e-12);
        let west = Pose2 {
            position: Vec2::new(0.0, 0.0),
            yaw_rad: std::f64::consts::PI,
        };
        assert!((sumo_front_pose(west, 4.0).1 - 270.0).abs() < 1e-9);
        for yaw in [-3.0, -1.0, 0.3, 2.9] {
            let pose = Pose2 {
                position: Vec2::new(3.0, -7.0),
                yaw_rad: yaw,
            };
            let (front, angle) = sumo_front_pose(pose, 5.2);
            let back = center_pose_from_sumo(front, angle, 5.2);
            assert!(back.position.distance(pose.position) < 1e-9);
            assert!((back.yaw_rad - yaw).abs() < 1e-9);
        }
    }
}
