//! TransFuser++'s restart after standing (carla_garage `team_code/sensor_agent.py`, its
//! `stuck_detector` and `force_move`, with `stuck_threshold`, `creep_duration`,
//! `creep_throttle` and the safety box from `config.py`). A waypoint model that has come to a
//! stop sees itself standing and predicts standing: it never starts again, light green or not
//! (the inertia of imitation learning). The agent counts the steps it stands; after
//! 1100 (55 s at 20 Hz, longer than any red light's wait) it creeps forward with at least
//! 0.4 throttle for 20 steps, unless a LiDAR point is in the safety box just ahead of the
//! vehicle. Applied after the waypoint controller, to the controls that drive the vehicle.

use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::boxes::OrientedBox;
use crate::dynamics::Control;
use crate::geometry::Vec2;
use crate::scene::NearbyActor;
use crate::sensors::lidar::LidarPoint;

/// Slower than this counts as standing, m/s (carla_garage: "an arbitrary low number").
pub const STUCK_SPEED_MPS: f64 = 0.1;
/// Standing this many 20 Hz steps in a row starts a creep (`stuck_threshold`).
pub const STUCK_THRESHOLD_STEPS: u32 = 1100;
/// A creep lasts this many steps (`creep_duration`) ...
pub const CREEP_STEPS: u32 = 20;
/// ... with at least this throttle (`creep_throttle`).
pub const CREEP_THROTTLE: f64 = 0.4;
/// The safety box: from the vehicle's front (`ego_extent_x`) this far ahead (+2.5 m) ...
pub const SAFETY_BOX_DEPTH_M: f64 = 2.5;
/// ... this share of its half-width to either side (0.8 x `ego_extent_y`) ...
pub const SAFETY_BOX_WIDTH_SHARE: f64 = 0.8;
/// ... and from this height to this one above the ground (`safety_box_z_min` / `_max`), m.
pub const SAFETY_BOX_Z_M: (f64, f64) = (0.5, 1.5);

/// The box ahead of the vehicle that must be free of LiDAR points for it to creep, in the ego
/// frame (x forward from the box centre, y left, z up from the ground). TransFuser++'s is sized
/// by its one car's extent; here by each vehicle's own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyBox {
    pub x_m: (f64, f64),
    pub half_width_m: f64,
    pub z_m: (f64, f64),
}

impl SafetyBox {
    pub fn for_vehicle(length_m: f64, width_m: f64) -> SafetyBox {
        let front_m = 0.5 * length_m;
        SafetyBox {
            x_m: (front_m, front_m + SAFETY_BOX_DEPTH_M),
            half_width_m: SAFETY_BOX_WIDTH_SHARE * 0.5 * width_m,
            z_m: SAFETY_BOX_Z_M,
        }
    }

    /// Whether a road user's box reaches into the box (in plan, for an ego at `ego`): what
    /// takes the LiDAR's place when a policy reads no LiDAR.
    pub fn overlaps(&self, ego: Pose2, actor: &NearbyActor) -> bool {
        let depth_m = self.x_m.1 - self.x_m.0;
        let centre =
            ego.position + Vec2::from_heading(ego.yaw_rad) * (0.5 * (self.x_m.0 + self.x_m.1));
        let region = OrientedBox::new(
            Pose2 {
                position: centre,
                yaw_rad: ego.yaw_rad,
            },
            depth_m,
            2.0 * self.half_width_m,
        );
        region.intersects(&OrientedBox::new(actor.pose, actor.length_m, actor.width_m))
    }

    pub fn contains(&self, p: &LidarPoint) -> bool {
        let (x, y, z) = (f64::from(p.x), f64::from(p.y), f64::from(p.z));
        // carla_garage's bounds are strict on both ends.
        x > self.x_m.0
            && x < self.x_m.1
            && y.abs() < self.half_width_m
            && z > self.z_m.0
            && z < self.z_m.1
    }
}

/// What the restart did at one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CreepState {
    /// Not creeping: the controls are the controller's.
    #[default]
    Off,
    /// Creeping forward.
    Creeping,
    /// A creep is due, but something is in the safety box: full brake.
    Blocked,
}

/// The restart of one episode: counts standing steps and creeps when stuck.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Creep {
    standing_steps: u32,
    creep_left: u32,
}

impl Creep {
    pub fn new() -> Creep {
        Creep::default()
    }

    /// The controls to apply at one 20 Hz step, given the controller's, the vehicle's speed and
    /// whether the safety box holds a point of the latest LiDAR sweep.
    pub fn step(
        &mut self,
        control: Control,
        speed_mps: f64,
        box_occupied: bool,
    ) -> (Control, CreepState) {
        if speed_mps < STUCK_SPEED_MPS {
            self.standing_steps += 1;
        } else {
            self.standing_steps = 0;
        }
        if self.standing_steps > STUCK_THRESHOLD_STEPS {
            self.creep_left = CREEP_STEPS;
        }
        if self.creep_left == 0 {
            return (control, CreepState::Off);
        }
        if box_occupied {
            self.creep_left = CREEP_STEPS;
            let stop = Control {
                throttle: 0.0,
                brake: 1.0,
                ..control
            };
            return (stop, CreepState::Blocked);
        }
        self.creep_left -= 1;
        let creep = Control {
            throttle: control.throttle.max(CREEP_THROTTLE),
            brake: 0.0,
            ..control
        };
        (creep, CreepState::Creeping)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BRAKE: Control = Control {
        throttle: 0.0,
        steer: 0.0,
        brake: 1.0,
    };

    fn point(x: f32, y: f32, z: f32) -> LidarPoint {
        LidarPoint {
            x,
            y,
            z,
            intensity: 0.5,
        }
    }

    #[test]
    fn a_vehicle_standing_for_55_s_creeps_for_one_second_then_drives_on_its_own() {
        let mut creep = Creep::new();
        for _ in 0..STUCK_THRESHOLD_STEPS {
            assert_eq!(creep.step(BRAKE, 0.0, false), (BRAKE, CreepState::Off));
        }
        // Step 1101 of standing: the creep begins, throttle 0.4 and no brake.
        let (control, state) = creep.step(BRAKE, 0.0, false);
        assert_eq!(state, CreepState::Creeping);
        assert_eq!((control.throttle, control.brake), (CREEP_THROTTLE, 0.0));
        // It lasts 20 steps in all once the vehicle moves (the standing count resets) ...
        for _ in 1..CREEP_STEPS {
            assert_eq!(creep.step(BRAKE, 0.5, false).1, CreepState::Creeping);
        }
        // ... and then the controller's controls apply again.
        assert_eq!(creep.step(BRAKE, 0.5, false), (BRAKE, CreepState::Off));
        // A larger throttle of the controller is kept while creeping.
        let mut creep = Creep {
            standing_steps: STUCK_THRESHOLD_STEPS,
            creep_left: 0,
        };
        let go = Control {
            throttle: 0.7,
            steer: 0.1,
            brake: 0.0,
        };
        assert_eq!(creep.step(go, 0.0, false), (go, CreepState::Creeping));
    }

    #[test]
    fn moving_resets_the_count_and_a_point_in_the_safety_box_holds_the_creep() {
        let mut creep = Creep::new();
        for _ in 0..STUCK_THRESHOLD_STEPS {
            creep.step(BRAKE, 0.0, false);
        }
        creep.step(BRAKE, STUCK_SPEED_MPS, false);
        for _ in 0..STUCK_THRESHOLD_STEPS {
            assert_eq!(creep.step(BRAKE, 0.0, false).1, CreepState::Off);
        }
        // Due now, but blocked: full brake, and the creep stays due for as long as it is.
        for _ in 0..100 {
            assert_eq!(creep.step(BRAKE, 0.0, true), (BRAKE, CreepState::Blocked));
        }
        assert_eq!(creep.step(BRAKE, 0.0, false).1, CreepState::Creeping);
    }

    #[test]
    fn the_safety_box_is_the_2_5_m_ahead_of_the_vehicles_front_at_body_height() {
        // A 4.9 m x 2.1 m car: x 2.45 to 4.95 m, |y| below 0.84 m, z 0.5 to 1.5 m.
        let b = SafetyBox::for_vehicle(4.9, 2.1);
        assert!(b.contains(&point(3.0, 0.0, 1.0)));
        assert!(b.contains(&point(4.9, -0.8, 0.6)));
        // Its own body, the ground, a kerb-high point, over the roof, beside the lane, too far.
        for p in [
            point(2.0, 0.0, 1.0),
            point(3.0, 0.0, 0.1),
            point(3.0, 0.0, 0.4),
            point(3.0, 0.0, 1.6),
            point(3.0, 0.9, 1.0),
            point(5.0, 0.0, 1.0),
        ] {
            assert!(!b.contains(&p), "{p:?}");
        }
        // A truck's box starts at its own front.
        let truck = SafetyBox::for_vehicle(10.0, 2.5);
        assert!(!truck.contains(&point(4.0, 0.0, 1.0)));
        assert!(truck.contains(&point(6.0, 0.0, 1.0)));
    }
}
