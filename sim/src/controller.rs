//! The fixed speed controller the expert drives through: one set of gains for every vehicle,
//! as CARLA's autopilot and the TransFuser++ agent use (throttle capped at 0.75). The expert
//! chooses target speeds from what its vehicle can do; this controller turns them into
//! normalised pedals without knowing the vehicle, so the motion a command produces is the
//! vehicle's own: the same speed error opens the same throttle on a truck and a sports car,
//! and they accelerate as their engines, gears and masses make them.

use serde::{Deserialize, Serialize};

/// Throttle never exceeds this (CARLA's local planner and TransFuser++: 0.75).
pub const THROTTLE_CAP: f64 = 0.75;
/// Proportional gain: pedal per m/s of speed error (throttle above the target, brake below).
const KP_PER_MPS: f64 = 0.5;
/// Integral gain, pedal per m (integrated speed error), and the integral's bounds.
const KI_PER_M: f64 = 0.25;
const INTEGRAL_LIMIT_M: f64 = 1.5;
/// The integral only runs while the speed is this close to the target (no wind-up during
/// launches and hard stops), m/s.
const INTEGRATE_WITHIN_MPS: f64 = 1.5;
/// Between these command values neither pedal is pressed (coasting).
const COAST_BAND: f64 = 0.05;
/// At a standstill with a target below this the brake holds the vehicle, m/s.
const HOLD_BELOW_MPS: f64 = 0.05;
const STANDSTILL_MPS: f64 = 0.3;

/// Normalised pedals.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pedals {
    pub throttle: f64,
    pub brake: f64,
}

/// A PI controller from target speed to throttle and brake.
#[derive(Debug, Clone, Default)]
pub struct SpeedController {
    integral_m: f64,
}

impl SpeedController {
    pub fn new() -> SpeedController {
        SpeedController::default()
    }

    /// Pedals toward `target_mps` at the current `speed_mps`, over a step of `dt_s`.
    pub fn control(&mut self, target_mps: f64, speed_mps: f64, dt_s: f64) -> Pedals {
        if target_mps < HOLD_BELOW_MPS && speed_mps < STANDSTILL_MPS {
            self.integral_m = 0.0;
            return Pedals {
                throttle: 0.0,
                brake: 1.0,
            };
        }
        let error = target_mps - speed_mps;
        if error.abs() < INTEGRATE_WITHIN_MPS {
            self.integral_m =
                (self.integral_m + error * dt_s).clamp(-INTEGRAL_LIMIT_M, INTEGRAL_LIMIT_M);
        }
        let command = KP_PER_MPS * error + KI_PER_M * self.integral_m;
        if command > COAST_BAND {
            Pedals {
                throttle: (command - COAST_BAND).min(THROTTLE_CAP),
                brake: 0.0,
            }
        } else if command < -COAST_BAND {
            Pedals {
                throttle: 0.0,
                brake: (-command - COAST_BAND).min(1.0),
            }
        } else {
            Pedals::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pedals_follow_the_speed_error_with_capped_throttle() {
        let mut c = SpeedController::new();
        // Far below the target: the throttle cap.
        let p = c.control(10.0, 0.0, 0.05);
        assert_eq!(
            p,
            Pedals {
                throttle: THROTTLE_CAP,
                brake: 0.0
            }
        );
        // Far above: full brake.
        let p = c.control(0.0, 10.0, 0.05);
        assert_eq!(
            p,
            Pedals {
                throttle: 0.0,
                brake: 1.0
            }
        );
        // Slightly above: a light brake, proportional to the error.
        let mut c = SpeedController::new();
        let p = c.control(10.0, 10.5, 0.05);
        assert!(
            p.throttle == 0.0 && p.brake > 0.15 && p.brake < 0.25,
            "{p:?}"
        );
        // At rest with nothing to do: the brake holds.
        assert_eq!(c.control(0.0, 0.0, 0.05).brake, 1.0);
    }

    #[test]
    fn the_integral_holds_a_speed_against_resistance() {
        // A plant that loses 0.5 m/s² to drag and gains 4 m/s² per unit of throttle: the
        // integral finds the throttle that holds the target without a steady error.
        let mut c = SpeedController::new();
        let mut v: f64 = 9.0;
        for _ in 0..2000 {
            let p = c.control(10.0, v, 0.05);
            v += (4.0 * p.throttle - 6.0 * p.brake - 0.5) * 0.05;
        }
        assert!((v - 10.0).abs() < 0.05, "{v}");
    }
}
