//! Waypoint labels as TransFuser++ builds them: future ego positions at exact times (linear
//! interpolation of the 20 Hz poses) expressed in the ego frame of the sample, x and y.

use crate::episode::PoseSample;

/// How labels are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelConfig {
    pub pred_len: usize,
    pub wp_interval_s: f64,
    pub skip_first_s: f64,
}

impl Default for LabelConfig {
    /// TransFuser++: 8 waypoints 0.25 s apart (2 s), the first 2.5 s of an episode skipped.
    fn default() -> Self {
        LabelConfig {
            pred_len: 8,
            wp_interval_s: 0.25,
            skip_first_s: 2.5,
        }
    }
}

/// The pose at time `t` by linear interpolation (yaw through the shorter way); None outside.
pub fn pose_at(poses: &[PoseSample], t: f64) -> Option<(f64, f64, f64)> {
    let (first, last) = (poses.first()?, poses.last()?);
    if t < first.time_s - 1e-9 || t > last.time_s + 1e-9 {
        return None;
    }
    let i = poses
        .partition_point(|p| p.time_s <= t + 1e-9)
        .saturating_sub(1)
        .min(poses.len() - 1);
    let a = &poses[i];
    let Some(b) = poses.get(i + 1) else {
        return Some((a.x_m, a.y_m, a.yaw_rad));
    };
    let span = b.time_s - a.time_s;
    let u = if span > 0.0 {
        ((t - a.time_s) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut dyaw = b.yaw_rad - a.yaw_rad;
    dyaw = (dyaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    Some((
        a.x_m + u * (b.x_m - a.x_m),
        a.y_m + u * (b.y_m - a.y_m),
        a.yaw_rad + u * dyaw,
    ))
}

/// The waypoints of a sample at time `t` in its ego frame, or None when the horizon runs past
/// the episode's end.
pub fn waypoints(poses: &[PoseSample], t: f64, config: &LabelConfig) -> Option<Vec<[f32; 2]>> {
    let (x0, y0, yaw0) = pose_at(poses, t)?;
    let (s, c) = yaw0.sin_cos();
    (1..=config.pred_len)
        .map(|k| {
            let (x, y, _) = pose_at(poses, t + k as f64 * config.wp_interval_s)?;
            let (dx, dy) = (x - x0, y - y0);
            Some([(c * dx + s * dy) as f32, (-s * dx + c * dy) as f32])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waypoints_of_a_car_turning_left_at_constant_speed() {
        // Heading north (+y) at 10 m/s, starting at (5, 0): waypoints go straight ahead (+x ego).
        let poses: Vec<PoseSample> = (0..=100)
            .map(|i| {
                let t = i as f64 * 0.05;
                PoseSample {
                    time_s: t,
                    x_m: 5.0,
                    y_m: 10.0 * t,
                    yaw_rad: std::f64::consts::FRAC_PI_2,
                    speed_mps: 10.0,
                }
            })
            .collect();
        let config = LabelConfig::default();
        let wps = waypoints(&poses, 1.0, &config).unwrap();
        assert_eq!(wps.len(), 8);
        for (k, wp) in wps.iter().enumerate() {
            assert!((wp[0] - 2.5 * (k + 1) as f32).abs() < 1e-4, "{wp:?}");
            assert!(wp[1].abs() < 1e-4);
        }
        // Interpolation at a time between poses.
        let (x, y, _) = pose_at(&poses, 0.125).unwrap();
        assert_eq!(x, 5.0);
        assert!((y - 1.25).abs() < 1e-12);
        // The horizon past the end: no label.
        assert!(waypoints(&poses, 3.5, &config).is_none());
        assert!(waypoints(&poses, 3.0, &config).is_some());
    }
}
