//! The 2.5D column ray caster shared by the LiDAR and the camera. A column is a vertical fan of
//! rays with one horizontal direction from one origin: the footprint of every candidate prism is
//! intersected once per column (a slab test in the prism's frame), and each ray of the column,
//! with height z(t) = z_origin + slope * t over the horizontal distance t, then only compares
//! heights against the sorted spans.

use crate::geometry::Vec2;

use super::world::Prism;

/// Where a column's horizontal ray is inside a prism's footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub t_in: f64,
    pub t_out: f64,
    pub prism: u32,
    /// Outward normal of the side face the ray enters through (world frame).
    pub normal: Vec2,
    /// The highest top of this and every later span of the column: a rising ray above it can
    /// stop looking.
    pub top_from_here_m: f64,
}

/// What a ray hits first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hit {
    /// A prism's side face (normal in the world frame) or its top/bottom (normal zero).
    Prism {
        t: f64,
        prism: u32,
        normal: Vec2,
    },
    Ground {
        t: f64,
    },
    Nothing,
}

impl Hit {
    pub fn t(&self) -> Option<f64> {
        match *self {
            Hit::Prism { t, .. } | Hit::Ground { t } => Some(t),
            Hit::Nothing => None,
        }
    }
}

/// Prisms sorted into azimuth bins as seen from an origin, so a column only tests the prisms
/// whose bounding circle covers its direction.
#[derive(Debug, Clone)]
pub struct AzimuthBins {
    bins: Vec<Vec<u32>>,
}

impl AzimuthBins {
    /// Bins every prism within `max_range_m` of `origin` (plus its radius).
    pub fn new(origin: Vec2, prisms: &[Prism], max_range_m: f64, bin_count: usize) -> AzimuthBins {
        let mut bins = vec![Vec::new(); bin_count];
        let per_rad = bin_count as f64 / std::f64::consts::TAU;
        for (i, prism) in prisms.iter().enumerate() {
            let rel = prism.pose.position - origin;
            let distance = rel.norm();
            let radius = prism.radius_m();
            if distance - radius > max_range_m {
                continue;
            }
            if distance <= radius {
                for bin in &mut bins {
                    bin.push(i as u32);
                }
                continue;
            }
            let center = rel.heading();
            let half = (radius / distance).asin();
            let first = ((center - half) * per_rad).floor() as i64;
            let last = ((center + half) * per_rad).floor() as i64;
            for b in first..=last {
                bins[b.rem_euclid(bin_count as i64) as usize].push(i as u32);
            }
        }
        AzimuthBins { bins }
    }

    /// The prisms that may lie in a world-frame direction (radians CCW from +x).
    #[inline]
    pub fn candidates(&self, azimuth_rad: f64) -> &[u32] {
        let n = self.bins.len();
        let b = (azimuth_rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64)
            as usize;
        &self.bins[b.min(n - 1)]
    }
}

/// The spans of a column: origin and unit horizontal direction in the world frame. Spans
/// beyond `max_t` are dropped; the result is sorted by `t_in`.
pub fn column_spans(
    origin: Vec2,
    dir: Vec2,
    max_t: f64,
    candidates: &[u32],
    prisms: &[Prism],
    out: &mut Vec<Span>,
) {
    out.clear();
    for &i in candidates {
        let p = &prisms[i as usize];
        let forward = Vec2::from_heading(p.pose.yaw_rad);
        let left = Vec2::new(-forward.y, forward.x);
        let rel = origin - p.pose.position;
        // Ray in the prism's frame.
        let (ox, oy) = (dot(rel, forward), dot(rel, left));
        let (dx, dy) = (dot(dir, forward), dot(dir, left));
        let (mut t_in, mut t_out) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut normal = Vec2::default();
        let mut hit = true;
        for (o, d, half, axis) in [
            (ox, dx, p.half_length_m, forward),
            (oy, dy, p.half_width_m, left),
        ] {
            if d.abs() < 1e-12 {
                if o.abs() > half {
                    hit = false;
                }
                continue;
            }
            let (a, b) = ((-half - o) / d, (half - o) / d);
            let (near, far) = if a < b { (a, b) } else { (b, a) };
            if near > t_in {
                t_in = near;
                // Entering through the face whose outward normal points against the ray.
                normal = if d > 0.0 { axis * -1.0 } else { axis };
            }
            t_out = t_out.min(far);
        }
        if !hit || t_in > t_out || t_out < 0.0 || t_in > max_t {
            continue;
        }
        out.push(Span {
            t_in: t_in.max(0.0),
            t_out,
            prism: i,
            normal,
            top_from_here_m: p.z1_m,
        });
    }
    out.sort_by(|a, b| a.t_in.total_cmp(&b.t_in).then(a.prism.cmp(&b.prism)));
    let mut top = f64::NEG_INFINITY;
    for span in out.iter_mut().rev() {
        top = top.max(span.top_from_here_m);
        span.top_from_here_m = top;
    }
}

/// The first thing a ray of the column hits within `max_t`.
#[inline]
pub fn first_hit(spans: &[Span], prisms: &[Prism], z_origin: f64, slope: f64, max_t: f64) -> Hit {
    let mut best = if slope < 0.0 {
        let t = -z_origin / slope;
        if t <= max_t {
            Hit::Ground { t }
        } else {
            Hit::Nothing
        }
    } else {
        Hit::Nothing
    };
    let mut best_t = best.t().unwrap_or(max_t);
    for span in spans {
        let z_in = z_origin + slope * span.t_in;
        if span.t_in >= best_t || (slope >= 0.0 && z_in > span.top_from_here_m) {
            break;
        }
        let p = &prisms[span.prism as usize];
        let candidate = if z_in >= p.z0_m && z_in <= p.z1_m {
            Some((span.t_in, span.normal))
        } else if z_in > p.z1_m && slope < 0.0 {
            let t = (p.z1_m - z_origin) / slope;
            (t <= span.t_out).then_some((t, Vec2::default()))
        } else if z_in < p.z0_m && slope > 0.0 {
            let t = (p.z0_m - z_origin) / slope;
            (t <= span.t_out).then_some((t, Vec2::default()))
        } else {
            None
        };
        if let Some((t, normal)) = candidate
            && t < best_t
        {
            best_t = t;
            best = Hit::Prism {
                t,
                prism: span.prism,
                normal,
            };
        }
    }
    best
}

#[inline]
fn dot(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pose2;

    fn cube_at(x: f64, y: f64) -> Prism {
        Prism::new(
            Pose2 {
                position: Vec2::new(x, y),
                yaw_rad: 0.0,
            },
            2.0,
            2.0,
            (0.0, 2.0),
            10,
            [0, 0, 0],
        )
    }

    #[test]
    fn rays_hit_faces_tops_and_ground() {
        let prisms = [cube_at(10.0, 0.0), cube_at(20.0, 0.0)];
        let mut spans = Vec::new();
        column_spans(
            Vec2::default(),
            Vec2::new(1.0, 0.0),
            100.0,
            &[0, 1],
            &prisms,
            &mut spans,
        );
        assert_eq!(spans.len(), 2);
        assert_eq!((spans[0].t_in, spans[0].t_out), (9.0, 11.0));
        assert_eq!(spans[0].normal, Vec2::new(-1.0, 0.0));
        // Level ray at 1 m: the near face at 9 m.
        assert_eq!(
            first_hit(&spans, &prisms, 1.0, 0.0, 100.0),
            Hit::Prism {
                t: 9.0,
                prism: 0,
                normal: Vec2::new(-1.0, 0.0)
            }
        );
        // From 3 m looking down at 1/10: above the near cube's top at 9 m (2.1 m), hits its
        // top at t = 10.
        match first_hit(&spans, &prisms, 3.0, -0.1, 100.0) {
            Hit::Prism {
                t,
                prism: 0,
                normal,
            } => {
                assert!((t - 10.0).abs() < 1e-12);
                assert_eq!(normal, Vec2::default());
            }
            other => panic!("{other:?}"),
        }
        // Steeply down: the ground at 3 m.
        assert_eq!(
            first_hit(&spans, &prisms, 3.0, -1.0, 100.0),
            Hit::Ground { t: 3.0 }
        );
        // Up and over everything: nothing.
        assert_eq!(first_hit(&spans, &prisms, 3.0, 0.5, 100.0), Hit::Nothing);
        // Beyond range.
        assert_eq!(first_hit(&spans, &prisms, 1.0, 0.0, 5.0), Hit::Nothing);
    }

    #[test]
    fn azimuth_bins_cull_by_direction() {
        let prisms = [cube_at(10.0, 0.0), cube_at(0.0, 10.0), cube_at(500.0, 0.0)];
        let bins = AzimuthBins::new(Vec2::default(), &prisms, 85.0, 360);
        assert_eq!(bins.candidates(0.0), &[0]);
        assert_eq!(bins.candidates(std::f64::consts::FRAC_PI_2), &[1]);
        assert!(bins.candidates(std::f64::consts::PI).is_empty());
        // The bin edge just below zero wraps around.
        assert_eq!(bins.candidates(-0.01), &[0]);
    }
}
