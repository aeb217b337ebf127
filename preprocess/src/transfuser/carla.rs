//! From mvdata's frames to CARLA's: CARLA is left-handed (x forward, y right, z up), ours
//! right-handed (x forward, y left, z up). Mirroring y maps one onto the other: positions and
//! ego-frame vectors get (x, -y), yaw and steer change sign.

/// A world or ego-frame point in CARLA's frame.
pub fn point(x: f64, y: f64) -> [f64; 2] {
    [x, -y]
}

/// A yaw (or any angle about z) in CARLA's frame, rad.
pub fn yaw(yaw_rad: f64) -> f64 {
    -yaw_rad
}

/// CARLA's `Transform.get_matrix()` of a pose given in our world frame: rotation about z by
/// the CARLA yaw, translation the CARLA position. Row-major 4 x 4.
pub fn matrix(x: f64, y: f64, z: f64, yaw_rad: f64) -> [[f64; 4]; 4] {
    let [cx, cy] = point(x, y);
    let (s, c) = yaw(yaw_rad).sin_cos();
    [
        [c, -s, 0.0, cx],
        [s, c, 0.0, cy],
        [0.0, 0.0, 1.0, z],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// The angle into (-pi, pi].
pub fn normalize_angle(a: f64) -> f64 {
    let a = a.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// CARLA's `TrafficLightState` as TransFuser++ writes it (`str(state)`) for a recorded state
/// name. Red-yellow (SUMO's "about to turn green") still means stop: Red.
pub fn light_state(state: &str) -> &'static str {
    match state {
        "red" | "red_yellow" => "Red",
        "yellow" => "Yellow",
        "green" => "Green",
        "off" => "Off",
        _ => "Unknown",
    }
}

/// TransFuser++'s expert speed set points, m/s (`config.py`: walker, junction, elsewhere).
pub const TARGET_SPEEDS_MPS: [f64; 3] = [2.0, 5.0, 8.0];
/// Below this target speed the expert is taken to brake (TransFuser++'s boolean `brake`), m/s.
pub const BRAKE_BELOW_MPS: f64 = 1.0;

/// TransFuser++'s `target_speed` and `brake` for our expert's continuous target speed: brake
/// when it wants to stand (below 1 m/s), else the highest set point not above the target (the
/// lowest for a target between 1 and 2 m/s), so the loader's speed classes are 0-3.
pub fn target_speed_and_brake(target_speed_mps: f64) -> (f64, bool) {
    if target_speed_mps < BRAKE_BELOW_MPS {
        return (0.0, true);
    }
    let set_point = TARGET_SPEEDS_MPS
        .iter()
        .copied()
        .rev()
        .find(|&v| v <= target_speed_mps)
        .unwrap_or(TARGET_SPEEDS_MPS[0]);
    (set_point, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TransFuser++'s loader: a future position in the current ego frame is
    /// R0^T (p - p0) with R0, p0 from the current ego_matrix.
    fn their_waypoint(m0: &[[f64; 4]; 4], m: &[[f64; 4]; 4]) -> [f64; 2] {
        let d = [m[0][3] - m0[0][3], m[1][3] - m0[1][3]];
        [
            m0[0][0] * d[0] + m0[1][0] * d[1],
            m0[0][1] * d[0] + m0[1][1] * d[1],
        ]
    }

    #[test]
    fn their_waypoints_are_ours_mirrored() {
        // Ours: heading 30 deg left of +x, then 10 m straight ahead and 2 m to the left.
        let yaw = 30f64.to_radians();
        let (s, c) = yaw.sin_cos();
        let (x0, y0) = (5.0, -3.0);
        let (x1, y1) = (x0 + 10.0 * c - 2.0 * s, y0 + 10.0 * s + 2.0 * c);
        let w = their_waypoint(&matrix(x0, y0, 0.0, yaw), &matrix(x1, y1, 0.0, yaw));
        assert!(
            (w[0] - 10.0).abs() < 1e-12 && (w[1] + 2.0).abs() < 1e-12,
            "{w:?}"
        );
    }

    #[test]
    fn angles_and_states() {
        assert!((normalize_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((normalize_angle(-0.5) + 0.5).abs() < 1e-12);
        assert_eq!(
            ["red", "yellow", "red_yellow", "green", "off", "?"].map(light_state),
            ["Red", "Yellow", "Red", "Green", "Off", "Unknown"]
        );
    }

    #[test]
    fn target_speeds_fall_in_their_classes() {
        // carla_garage data.py: class 0 if brake, else digitize(speed, [2.1, 5.1, 8.1]) + 1.
        let class = |v: f64| {
            let (speed, brake) = target_speed_and_brake(v);
            if brake {
                0
            } else {
                1 + [2.1, 5.1, 8.1].iter().filter(|&&b| speed >= b).count()
            }
        };
        let classes: Vec<usize> = [0.0, 0.9, 1.0, 2.5, 4.99, 5.0, 7.9, 8.0, 13.2, 30.0]
            .into_iter()
            .map(class)
            .collect();
        assert_eq!(classes, [0, 0, 1, 1, 1, 2, 2, 3, 3, 3]);
        assert_eq!(target_speed_and_brake(13.2), (8.0, false));
        assert_eq!(target_speed_and_brake(0.3), (0.0, true));
    }
}
