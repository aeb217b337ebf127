//! Oriented 2D boxes (vehicle footprints) and their intersection test (separating axes).

use crate::Pose2;
use crate::geometry::Vec2;

/// A rectangle at a pose: centre, heading, half length (along the heading) and half width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    pub center: Vec2,
    pub yaw_rad: f64,
    pub half_length_m: f64,
    pub half_width_m: f64,
}

impl OrientedBox {
    pub fn new(pose: Pose2, length_m: f64, width_m: f64) -> OrientedBox {
        OrientedBox {
            center: pose.position,
            yaw_rad: pose.yaw_rad,
            half_length_m: length_m / 2.0,
            half_width_m: width_m / 2.0,
        }
    }

    fn axes(&self) -> [Vec2; 2] {
        let forward = Vec2::from_heading(self.yaw_rad);
        [forward, Vec2::new(-forward.y, forward.x)]
    }

    /// The four corners, counter-clockwise from front-left.
    pub fn corners(&self) -> [Vec2; 4] {
        let [f, l] = self.axes();
        let (fl, lw) = (f * self.half_length_m, l * self.half_width_m);
        [
            self.center + fl + lw,
            self.center - fl + lw,
            self.center - fl - lw,
            self.center + fl - lw,
        ]
    }

    fn half_extent_along(&self, axis: Vec2) -> f64 {
        let [f, l] = self.axes();
        self.half_length_m * dot(f, axis).abs() + self.half_width_m * dot(l, axis).abs()
    }

    /// Whether two boxes overlap (touching counts).
    pub fn intersects(&self, other: &OrientedBox) -> bool {
        let d = other.center - self.center;
        self.axes().into_iter().chain(other.axes()).all(|axis| {
            dot(d, axis).abs() <= self.half_extent_along(axis) + other.half_extent_along(axis)
        })
    }
}

fn dot(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(x: f64, y: f64, yaw: f64) -> OrientedBox {
        OrientedBox::new(
            Pose2 {
                position: Vec2::new(x, y),
                yaw_rad: yaw,
            },
            4.0,
            2.0,
        )
    }

    #[test]
    fn separating_axes() {
        let a = boxed(0.0, 0.0, 0.0);
        assert!(a.intersects(&boxed(3.9, 0.0, 0.0)));
        assert!(!a.intersects(&boxed(4.1, 0.0, 0.0)));
        assert!(a.intersects(&boxed(0.0, 1.9, 0.0)));
        assert!(!a.intersects(&boxed(0.0, 2.1, 0.0)));
        // Rotated 90 degrees: its half length now lies along y.
        assert!(!a.intersects(&boxed(0.0, 3.1, std::f64::consts::FRAC_PI_2)));
        assert!(a.intersects(&boxed(0.0, 2.9, std::f64::consts::FRAC_PI_2)));
        // Diagonal: corner gaps that a circle test would get wrong.
        let diagonal = boxed(3.5, 2.5, std::f64::consts::FRAC_PI_4);
        assert!(a.intersects(&boxed(3.4, 2.4, std::f64::consts::FRAC_PI_4)));
        assert!(!a.intersects(&diagonal));
        assert_eq!(a.corners()[0], Vec2::new(2.0, 1.0));
    }
}
