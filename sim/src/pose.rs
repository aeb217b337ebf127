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

#[cfg(test)]
mod tests {
    use super::*;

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
