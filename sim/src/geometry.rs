//! Plain 2D geometry on polylines in the network frame (metres, x east, y north).

use serde::{Deserialize, Serialize};

/// A 2D point or vector, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    pub fn distance(self, o: Vec2) -> f64 {
        (self - o).norm()
    }
    /// Linear interpolation: `self` at t = 0, `o` at t = 1.
    pub fn lerp(self, o: Vec2, t: f64) -> Vec2 {
        self + (o - self) * t
    }
    /// The unit vector at a heading (radians counter-clockwise from +x).
    pub fn from_heading(yaw_rad: f64) -> Vec2 {
        Vec2::new(yaw_rad.cos(), yaw_rad.sin())
    }
    /// The dot product.
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// Heading of this vector, radians counter-clockwise from +x.
    pub fn heading(self) -> f64 {
        self.y.atan2(self.x)
    }
    /// This vector turned counter-clockwise by an angle, radians.
    pub fn rotated(self, angle_rad: f64) -> Vec2 {
        let (sin, cos) = angle_rad.sin_cos();
        Vec2::new(cos * self.x - sin * self.y, sin * self.x + cos * self.y)
    }
}

impl std::ops::Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl std::ops::Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

/// Cumulative arc length at each vertex (first 0).
pub fn arc_lengths(points: &[Vec2]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    let mut total = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            total += p.distance(points[i - 1]);
        }
        s.push(total);
    }
    s
}

/// Length of a polyline.
pub fn polyline_length(points: &[Vec2]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point at arc length `s` (clamped to the ends) and the index of its segment's start.
pub fn point_at(points: &[Vec2], cumulative: &[f64], s: f64) -> (Vec2, usize) {
    if points.len() < 2 {
        return (points.first().copied().unwrap_or_default(), 0);
    }
    let last = points.len() - 2;
    let i = cumulative
        .partition_point(|&c| c <= s)
        .saturating_sub(1)
        .min(last);
    let seg = cumulative[i + 1] - cumulative[i];
    let t = if seg > 0.0 {
        ((s - cumulative[i]) / seg).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (points[i].lerp(points[i + 1], t), i)
}

/// `n >= 2` points evenly spaced by arc length along a polyline.
pub fn resample_n(points: &[Vec2], n: usize) -> Vec<Vec2> {
    let cumulative = arc_lengths(points);
    let total = *cumulative.last().unwrap_or(&0.0);
    (0..n)
        .map(|k| {
            point_at(
                points,
                &cumulative,
                total * k as f64 / (n - 1).max(1) as f64,
            )
            .0
        })
        .collect()
}

/// The polyline shifted sideways by `offset_m` (positive: to the left of the direction of travel).
pub fn offset_polyline(points: &[Vec2], offset_m: f64) -> Vec<Vec2> {
    let n = points.len();
    if n < 2 {
        return points.to_vec();
    }
    let left_normal = |a: Vec2, b: Vec2| {
        let d = b - a;
        let len = d.norm().max(1e-9);
        Vec2::new(-d.y / len, d.x / len)
    };
    (0..n)
        .map(|i| {
            let normal = if i == 0 {
                left_normal(points[0], points[1])
            } else if i == n - 1 {
                left_normal(points[n - 2], points[n - 1])
            } else {
                let a = left_normal(points[i - 1], points[i]);
                let b = left_normal(points[i], points[i + 1]);
                let m = a + b;
                let len = m.norm();
                // Keep the offset distance at corners (miter), bounded for sharp turns.
                let cos_half = (len / 2.0).max(0.5);
                if len > 1e-9 {
                    m * (1.0 / len / cos_half)
                } else {
                    a
                }
            };
            points[i] + normal * offset_m
        })
        .collect()
}

/// The distance from a point to a polyline (its nearest segment), m.
pub fn distance_to_polyline(shape: &[Vec2], p: Vec2) -> f64 {
    shape
        .windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let len2 = d.x * d.x + d.y * d.y;
            let t = if len2 > 0.0 {
                (((p.x - w[0].x) * d.x + (p.y - w[0].y) * d.y) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            w[0].lerp(w[1], t).distance(p)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The segment of a polyline nearest to a point, as its two ends (None for a polyline without
/// a segment of non-zero length).
fn nearest_segment(shape: &[Vec2], p: Vec2) -> Option<(Vec2, Vec2)> {
    shape
        .windows(2)
        .filter(|w| w[1] != w[0])
        .map(|w| {
            let d = w[1] - w[0];
            let len2 = d.x * d.x + d.y * d.y;
            let t = (((p.x - w[0].x) * d.x + (p.y - w[0].y) * d.y) / len2).clamp(0.0, 1.0);
            (w[0].lerp(w[1], t).distance(p), (w[0], w[1]))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, segment)| segment)
}

/// The heading of a polyline's segment nearest to a point, radians counter-clockwise from +x.
pub fn heading_of_nearest_segment(shape: &[Vec2], p: Vec2) -> Option<f64> {
    nearest_segment(shape, p).map(|(a, b)| (b - a).heading())
}

/// How far a point is to the left (positive) or right of a polyline: its offset from the line
/// through the nearest segment (so a point before the first vertex is measured square to the
/// first segment), m.
pub fn signed_offset_from_polyline(shape: &[Vec2], p: Vec2) -> Option<f64> {
    nearest_segment(shape, p).map(|(a, b)| {
        let d = b - a;
        (d.x * (p.y - a.y) - d.y * (p.x - a.x)) / d.norm()
    })
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let mut x = a % std::f64::consts::TAU;
    if x <= -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    } else if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_and_offsets() {
        let line = [
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(10.0, 10.0),
        ];
        assert_eq!(polyline_length(&line), 20.0);
        let r = resample_n(&line, 5);
        assert_eq!(r[2], Vec2::new(10.0, 0.0));
        assert_eq!(r[1], Vec2::new(5.0, 0.0));
        assert_eq!(r[3], Vec2::new(10.0, 5.0));
        // Left of +x is +y; the corner keeps 1 m from both legs.
        let off = offset_polyline(&line, 1.0);
        assert!((off[0].y - 1.0).abs() < 1e-12);
        assert!(
            (off[1].x - 9.0).abs() < 1e-9 && (off[1].y - 1.0).abs() < 1e-9,
            "{:?}",
            off[1]
        );
        assert!((off[2].x - 9.0).abs() < 1e-12);
        let cumulative = arc_lengths(&line);
        assert_eq!(
            point_at(&line, &cumulative, 15.0),
            (Vec2::new(10.0, 5.0), 1)
        );
        assert_eq!(point_at(&line, &cumulative, 99.0).0, Vec2::new(10.0, 10.0));
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
        // Nearest to the second leg (north), then to the first (east).
        let north = heading_of_nearest_segment(&line, Vec2::new(11.0, 6.0)).unwrap();
        assert!((north - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(
            heading_of_nearest_segment(&line, Vec2::new(3.0, -1.0)),
            Some(0.0)
        );
        assert_eq!(
            heading_of_nearest_segment(&line[..1], Vec2::new(0.0, 0.0)),
            None
        );
        // Left of the east leg is +y; right of the north leg is +x; before the start, square
        // to the first leg.
        let left = signed_offset_from_polyline(&line, Vec2::new(4.0, 1.5)).unwrap();
        assert!((left - 1.5).abs() < 1e-12);
        let right = signed_offset_from_polyline(&line, Vec2::new(12.0, 7.0)).unwrap();
        assert!((right + 2.0).abs() < 1e-12);
        let before = signed_offset_from_polyline(&line, Vec2::new(-3.0, -0.5)).unwrap();
        assert!((before + 0.5).abs() < 1e-12);
    }
}
