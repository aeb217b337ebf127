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

/// CARLA's `TrafficLightState` value of a recorded state name: Red 0, Yellow 1, Green 2,
/// Off 3, Unknown 4 (red-yellow counts as yellow).
pub fn light_state(state: &str) -> u8 {
    match state {
        "red" => 0,
        "yellow" | "red_yellow" => 1,
        "green" => 2,
        "off" => 3,
        _ => 4,
    }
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
            [0, 1, 1, 2, 3, 4]
        );
    }
}
