//! TransFuser++'s waypoint controller: the fixed PID controllers its agent turns predicted
//! waypoints into throttle, steer and brake with (carla_garage `team_code/model.py`,
//! `control_pid`, gains from `config.py`). The same gains drive every vehicle, as in the paper:
//! this controller is where a physics-blind policy's vehicle-domain gap shows.

use serde::{Deserialize, Serialize};

use crate::geometry::Vec2;

use crate::dynamics::Control;

/// Steering PID on the angle to the aim waypoint (degrees / 90).
pub const TURN_KP: f64 = 1.25;
pub const TURN_KI: f64 = 0.75;
pub const TURN_KD: f64 = 0.3;
/// Speed PID on the clipped speed error, m/s.
pub const SPEED_KP: f64 = 5.0;
pub const SPEED_KI: f64 = 0.5;
pub const SPEED_KD: f64 = 1.0;
/// Both PIDs' window: the "integral" is the mean of the last 20 errors (zeros at the start).
pub const PID_WINDOW: usize = 20;
/// Brake when the desired speed is below this, m/s (`brake_speed`).
pub const BRAKE_SPEED_MPS: f64 = 0.4;
/// Brake when speed / desired speed exceeds this (`brake_ratio`).
pub const BRAKE_RATIO: f64 = 1.1;
/// The speed error fed to the speed PID is clipped to [0, this], m/s (`clip_delta`).
pub const CLIP_DELTA_MPS: f64 = 0.25;
/// Throttle never exceeds this (`clip_throttle`).
pub const CLIP_THROTTLE: f64 = 0.75;
/// Aim at the first waypoint at least this far away: fast above the threshold, else slow, m.
pub const AIM_DISTANCE_FAST_M: f64 = 3.0;
pub const AIM_DISTANCE_SLOW_M: f64 = 2.25;
pub const AIM_DISTANCE_THRESHOLD_MPS: f64 = 5.5;
/// The waypoints' spacing, s (TransFuser++'s labels: 20 Hz / 5).
pub const WAYPOINT_INTERVAL_S: f64 = 0.25;
/// The desired speed is read between the waypoints 0.5 s and 1.0 s ahead: index 1 and 3.
pub const MIN_WAYPOINTS: usize = 4;

/// carla_garage's `PIDController`: a window of the last errors, its mean as the integral term
/// and the last difference as the derivative term.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowPid {
    kp: f64,
    ki: f64,
    kd: f64,
    window: std::collections::VecDeque<f64>,
}

impl WindowPid {
    pub fn new(kp: f64, ki: f64, kd: f64) -> WindowPid {
        WindowPid {
            kp,
            ki,
            kd,
            window: std::iter::repeat_n(0.0, PID_WINDOW).collect(),
        }
    }

    pub fn step(&mut self, error: f64) -> f64 {
        self.window.pop_front();
        self.window.push_back(error);
        let n = self.window.len();
        let integral = self.window.iter().sum::<f64>() / n as f64;
        let derivative = self.window[n - 1] - self.window[n - 2];
        self.kp * error + self.ki * integral + self.kd * derivative
    }
}

/// What the controller made of one set of waypoints (recorded next to the control).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControllerReadout {
    pub desired_speed_mps: f64,
    /// The waypoint steered at, ego frame.
    pub aim_ego_m: Vec2,
    pub brake: bool,
}

/// The waypoint controller of one episode (its PIDs keep state between steps).
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointController {
    turn: WindowPid,
    speed: WindowPid,
}

impl Default for WaypointController {
    fn default() -> Self {
        WaypointController {
            turn: WindowPid::new(TURN_KP, TURN_KI, TURN_KD),
            speed: WindowPid::new(SPEED_KP, SPEED_KI, SPEED_KD),
        }
    }
}

impl WaypointController {
    pub fn new() -> WaypointController {
        WaypointController::default()
    }

    /// Controls from `waypoints` (ego frame, x forward, y left, 0.25 s apart; at least
    /// [`MIN_WAYPOINTS`]) at `speed_mps`. `target_speed_mps`, when the policy gives one,
    /// replaces the speed read from the waypoints.
    pub fn control(
        &mut self,
        waypoints: &[Vec2],
        target_speed_mps: Option<f64>,
        speed_mps: f64,
    ) -> (Control, ControllerReadout) {
        assert!(
            waypoints.len() >= MIN_WAYPOINTS,
            "the waypoint controller needs {MIN_WAYPOINTS} waypoints"
        );
        // The speed that covers the waypoints 0.5 s and 1.0 s ahead in their 0.5 s.
        let desired_speed_mps = target_speed_mps
            .unwrap_or_else(|| waypoints[1].distance(waypoints[3]) / (2.0 * WAYPOINT_INTERVAL_S));
        let brake =
            desired_speed_mps < BRAKE_SPEED_MPS || speed_mps / desired_speed_mps > BRAKE_RATIO;
        let delta = (desired_speed_mps - speed_mps).clamp(0.0, CLIP_DELTA_MPS);
        let throttle = self.speed.step(delta).clamp(0.0, CLIP_THROTTLE);
        let throttle = if brake { 0.0 } else { throttle };
        let aim_distance_m = if desired_speed_mps < AIM_DISTANCE_THRESHOLD_MPS {
            AIM_DISTANCE_SLOW_M
        } else {
            AIM_DISTANCE_FAST_M
        };
        let aim = waypoints
            .iter()
            .copied()
            .find(|w| w.norm() >= aim_distance_m)
            .unwrap_or(waypoints[waypoints.len() - 1]);
        // Standing or braking, the angle error is not accumulated.
        let angle = if speed_mps < 0.01 || brake {
            0.0
        } else {
            aim.y.atan2(aim.x).to_degrees() / 90.0
        };
        let steer = self.turn.step(angle).clamp(-1.0, 1.0);
        let control = Control {
            throttle,
            // Our waypoints' y and our steer are both positive to the left (CARLA's are both
            // positive to the right), so the sign carries over.
            steer,
            brake: if brake { 1.0 } else { 0.0 },
        };
        (
            control,
            ControllerReadout {
                desired_speed_mps,
                aim_ego_m: aim,
                brake,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(speed_mps: f64) -> Vec<Vec2> {
        (1..=8)
            .map(|i| Vec2::new(speed_mps * WAYPOINT_INTERVAL_S * i as f64, 0.0))
            .collect()
    }

    #[test]
    fn the_window_pid_matches_carla_garages_on_a_sequence() {
        // carla_garage: window of 20 zeros; append e; integral = mean; derivative = last diff.
        let mut pid = WindowPid::new(5.0, 0.5, 1.0);
        let out: Vec<f64> = [0.25, 0.25, 0.1].iter().map(|e| pid.step(*e)).collect();
        let expected = [
            5.0 * 0.25 + 0.5 * (0.25 / 20.0) + 1.0 * 0.25,
            5.0 * 0.25 + 0.5 * (0.5 / 20.0) + 0.0,
            5.0 * 0.1 + 0.5 * (0.6 / 20.0) + 1.0 * (0.1 - 0.25),
        ];
        for (o, e) in out.iter().zip(expected) {
            assert!((o - e).abs() < 1e-12, "{o} vs {e}");
        }
    }

    #[test]
    fn the_desired_speed_comes_from_the_waypoints_half_a_second_to_a_second_ahead() {
        let mut c = WaypointController::new();
        let (control, readout) = c.control(&straight(6.0), None, 3.0);
        assert!((readout.desired_speed_mps - 6.0).abs() < 1e-9);
        assert!(!readout.brake);
        // Error clipped to 0.25: 5 * 0.25 + 0.5 * 0.25 / 20 + 1.0 * 0.25, then clipped to 0.75.
        assert_eq!(control.throttle, CLIP_THROTTLE);
        assert_eq!(control.brake, 0.0);
        assert_eq!(control.steer, 0.0);
        // Aim at the first waypoint 3 m away (fast, 6 m/s > 5.5): the second, 3.0 m.
        assert_eq!(readout.aim_ego_m, Vec2::new(3.0, 0.0));
    }

    #[test]
    fn it_brakes_below_the_brake_speed_and_when_too_fast() {
        let mut c = WaypointController::new();
        let (stop, r) = c.control(&straight(0.2), None, 2.0);
        assert!(r.brake && stop.brake == 1.0 && stop.throttle == 0.0);
        let (over, r) = c.control(&straight(5.0), None, 5.6);
        assert!(r.brake && over.brake == 1.0, "5.6 / 5.0 > 1.1");
        let (ok, r) = c.control(&straight(5.0), None, 5.4);
        assert!(!r.brake && ok.brake == 0.0, "5.4 / 5.0 < 1.1");
    }

    #[test]
    fn waypoints_to_the_left_steer_left_and_a_target_speed_overrides_theirs() {
        let mut c = WaypointController::new();
        let left: Vec<Vec2> = (1..=8)
            .map(|i| Vec2::new(i as f64, 0.3 * (i * i) as f64))
            .collect();
        let (control, readout) = c.control(&left, Some(3.0), 3.0);
        assert_eq!(readout.desired_speed_mps, 3.0);
        // Slow: aim 2.25 m ahead, the second point (2, 1.2) at 2.33 m.
        assert_eq!(readout.aim_ego_m, Vec2::new(2.0, 1.2));
        let angle = (1.2f64).atan2(2.0).to_degrees() / 90.0;
        let expected = TURN_KP * angle + TURN_KI * angle / 20.0 + TURN_KD * angle;
        assert!(
            (control.steer - expected).abs() < 1e-12,
            "{}",
            control.steer
        );
        assert!(control.steer > 0.0, "left is positive steer");
    }
}
