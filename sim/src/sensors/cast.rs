//! The 2.5D column ray caster shared by the LiDAR and the camera. A column is a vertical fan of
//! rays with one horizontal direction from one origin: the footprint of every candidate prism is
//! intersected once per column (a slab test in the prism's frame), and each ray of the column,
//! with height z(t) = z_origin + slope * t over the horizontal distance t, then only compares
//! heights against the sorted spans.

use crate::geometry::Vec2;

use super::primitives::Prism;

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

/// Prisms sorted into azimuth bins round an origin (the LiDAR's; the camera bins by image
/// column, `column_bins`), so a column only tests the prisms whose bounding circle covers its
/// direction. The bins are one list (bin `b` is `items[starts[b]..starts[b + 1]]`, nearest
/// first): a few allocations a frame, not one per bin. It also keeps every prism in range's
/// frame as seen from the origin, worked out once for all the columns that pass it.
#[derive(Debug, Clone)]
pub struct AzimuthBins {
    starts: Vec<u32>,
    items: Vec<u32>,
    frames: Vec<PrismFrame>,
    /// The bins per radian (from +x).
    per_rad: f64,
}

/// A prism's forward axis (unit; zero for a prism out of range) and the origin of the columns
/// in its frame (along that axis and to its left), m.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrismFrame {
    pub forward: Vec2,
    pub origin_forward_m: f64,
    pub origin_left_m: f64,
}

impl AzimuthBins {
    /// Bins every prism within `max_range_m` of `origin` (plus its radius), all round.
    pub fn new(origin: Vec2, prisms: &[Prism], max_range_m: f64, bin_count: usize) -> AzimuthBins {
        let per_rad = bin_count as f64 / std::f64::consts::TAU;
        let last_bin = bin_count as i64 - 1;
        // Each prism's bins, first to last (wrapping round; none when out of range), and the
        // distance to its bounding circle's nearest point.
        let (ranges, near_m): (Vec<Option<(i64, i64)>>, Vec<f64>) = prisms
            .iter()
            .map(|prism| {
                let rel = prism.pose.position - origin;
                let distance = rel.norm();
                let radius = prism.radius_m();
                let near_m = distance - radius;
                if near_m > max_range_m {
                    return (None, near_m);
                }
                if distance <= radius {
                    return (Some((0, last_bin)), near_m);
                }
                let half = (radius / distance).asin();
                let center = rel.heading();
                let first = ((center - half) * per_rad).floor() as i64;
                let last = ((center + half) * per_rad).floor() as i64;
                (Some((first, last)), near_m)
            })
            .unzip();
        // The bins from first to last, wrapping round (one remainder a prism, not one a bin).
        let bins_of = |(first, last): (i64, i64)| {
            let count = (last - first + 1).clamp(0, bin_count as i64) as usize;
            let first = first.rem_euclid(bin_count as i64) as usize;
            (0..count).map(move |k| {
                let b = first + k;
                if b >= bin_count { b - bin_count } else { b }
            })
        };
        // Each bin's prisms nearest first (by the nearest point of their bounding circle), so
        // a column's spans come nearly in the order they are sorted into.
        let mut order: Vec<(i64, u32)> = ranges
            .iter()
            .zip(&near_m)
            .enumerate()
            .filter(|(_, (range, _))| range.is_some())
            .map(|(i, (_, &near_m))| (total_order_key(near_m), i as u32))
            .collect();
        order.sort_unstable();
        let (starts, items) = bin_lists(
            bin_count,
            order
                .iter()
                .map(|&(_, i)| (i, ranges[i as usize].into_iter().flat_map(bins_of))),
        );
        let frames = prisms
            .iter()
            .zip(&ranges)
            .map(|(p, range)| match range {
                Some(_) => PrismFrame::of(p, origin),
                None => PrismFrame::default(),
            })
            .collect();
        AzimuthBins {
            starts,
            items,
            frames,
            per_rad,
        }
    }

    /// Every prism's frame as seen from the origin (zero for a prism out of range).
    pub fn frames(&self) -> &[PrismFrame] {
        &self.frames
    }

    /// The prisms that may lie in a world-frame direction (radians CCW from +x).
    #[inline]
    pub fn candidates(&self, azimuth_rad: f64) -> &[u32] {
        let n = self.starts.len() - 1;
        let from_start = azimuth_rad.rem_euclid(std::f64::consts::TAU);
        let b = ((from_start * self.per_rad) as usize).min(n - 1);
        &self.items[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}

impl PrismFrame {
    /// The frame of `prism` seen from `origin`.
    pub fn of(prism: &Prism, origin: Vec2) -> PrismFrame {
        let forward = Vec2::from_heading(prism.pose.yaw_rad);
        let left = Vec2::new(-forward.y, forward.x);
        let rel = origin - prism.pose.position;
        PrismFrame {
            forward,
            origin_forward_m: dot(rel, forward),
            origin_left_m: dot(rel, left),
        }
    }
}

/// The spans of a column: unit horizontal direction in the world frame, the candidate prisms
/// and every prism's frame as seen from the column's origin (`AzimuthBins::frames`). Spans
/// beyond `max_t` are dropped; the result is sorted by `t_in`.
pub fn column_spans(
    dir: Vec2,
    max_t: f64,
    candidates: &[u32],
    prisms: &[Prism],
    frames: &[PrismFrame],
    out: &mut Vec<Span>,
) {
    out.clear();
    for &i in candidates {
        let p = &prisms[i as usize];
        let frame = &frames[i as usize];
        let forward = frame.forward;
        let left = Vec2::new(-forward.y, forward.x);
        // Ray in the prism's frame.
        let (ox, oy) = (frame.origin_forward_m, frame.origin_left_m);
        let (dx, dy) = (dot(dir, forward), dot(dir, left));
        let (Some((x_in, x_out)), Some((y_in, y_out))) =
            (slab(ox, dx, p.half_length_m), slab(oy, dy, p.half_width_m))
        else {
            continue;
        };
        let (t_in, t_out) = (x_in.max(y_in), x_out.min(y_out));
        if t_in > t_out || t_out < 0.0 || t_in > max_t {
            continue;
        }
        // Entering through the face whose outward normal points against the ray: across the
        // slab entered last.
        let normal = if y_in > x_in {
            if dy > 0.0 { left * -1.0 } else { left }
        } else if dx > 0.0 {
            forward * -1.0
        } else {
            forward
        };
        out.push(Span {
            t_in: t_in.max(0.0),
            t_out,
            prism: i,
            normal,
            top_from_here_m: p.z1_m,
        });
    }
    // A prism is a column's candidate once, so no two spans have the same key and the
    // unstable sort's order is the stable one's.
    out.sort_unstable_by_key(|s| (total_order_key(s.t_in), s.prism));
    let mut top = f64::NEG_INFINITY;
    for span in out.iter_mut().rev() {
        top = top.max(span.top_from_here_m);
        span.top_from_here_m = top;
    }
}

/// Bins as one list (bin `b` is `items[starts[b]..starts[b + 1]]`): each prism with its bins,
/// placed in the order given (so each bin keeps that order). Returns `(starts, items)`.
pub(super) fn bin_lists<B: Iterator<Item = usize>>(
    bin_count: usize,
    prisms: impl Iterator<Item = (u32, B)> + Clone,
) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; bin_count + 1];
    for (_, bins) in prisms.clone() {
        for b in bins {
            starts[b + 1] += 1;
        }
    }
    for b in 0..bin_count {
        starts[b + 1] += starts[b];
    }
    let mut next = starts.clone();
    let mut items = vec![0u32; starts[bin_count] as usize];
    for (prism, bins) in prisms {
        for b in bins {
            items[next[b] as usize] = prism;
            next[b] += 1;
        }
    }
    (starts, items)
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
        if let Some((t, side)) = span_hit(span, &prisms[span.prism as usize], z_origin, slope)
            && t < best_t
        {
            best_t = t;
            best = Hit::Prism {
                t,
                prism: span.prism,
                normal: if side { span.normal } else { Vec2::default() },
            };
        }
    }
    best
}

/// Where a ray `o + d t` (along one of a prism's axes) is within `half` of the axis: its
/// entry and exit, the whole ray when it runs along the slab inside it, none outside it.
#[inline]
fn slab(o: f64, d: f64, half: f64) -> Option<(f64, f64)> {
    if d.abs() < 1e-12 {
        return (o.abs() <= half).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    // One division, not two.
    let per_d = 1.0 / d;
    let (a, b) = ((-half - o) * per_d, (half - o) * per_d);
    Some(if a < b { (a, b) } else { (b, a) })
}

/// Where a ray meets the prism of one of its column's spans, if it does, and whether on its
/// side face (at `t_in`, through the span's normal) or on its top or bottom within the span.
#[inline]
pub(super) fn span_hit(span: &Span, p: &Prism, z_origin: f64, slope: f64) -> Option<(f64, bool)> {
    let z_in = z_origin + slope * span.t_in;
    if z_in >= p.z0_m && z_in <= p.z1_m {
        Some((span.t_in, true))
    } else if z_in > p.z1_m && slope < 0.0 {
        let t = (p.z1_m - z_origin) / slope;
        (t <= span.t_out).then_some((t, false))
    } else if z_in < p.z0_m && slope > 0.0 {
        let t = (p.z0_m - z_origin) / slope;
        (t <= span.t_out).then_some((t, false))
    } else {
        None
    }
}

/// An integer in the order of `f64::total_cmp` (as it works it out).
#[inline]
fn total_order_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ ((((bits >> 63) as u64) >> 1) as i64)
}

#[inline]
fn dot(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

#[cfg(test)]
mod tests {
    use super::super::primitives::cube_at;
    use super::*;

    fn frames_of(prisms: &[Prism]) -> Vec<PrismFrame> {
        prisms
            .iter()
            .map(|p| PrismFrame::of(p, Vec2::default()))
            .collect()
    }

    #[test]
    fn rays_hit_faces_tops_and_ground() {
        let prisms = [cube_at(10.0, 0.0), cube_at(20.0, 0.0)];
        let mut spans = Vec::new();
        column_spans(
            Vec2::new(1.0, 0.0),
            100.0,
            &[0, 1],
            &prisms,
            &frames_of(&prisms),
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
