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

/// Prisms sorted into azimuth bins as seen from an origin, so a column only tests the prisms
/// whose bounding circle covers its direction. The bins are one list (bin `b` is
/// `items[starts[b]..starts[b + 1]]`, in prism order): a few allocations a frame, not one per
/// bin. It also keeps every prism in range's frame as seen from the origin, worked out once
/// for all the columns that pass it.
#[derive(Debug, Clone)]
pub struct AzimuthBins {
    starts: Vec<u32>,
    items: Vec<u32>,
    frames: Vec<PrismFrame>,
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
    /// Bins every prism within `max_range_m` of `origin` (plus its radius).
    pub fn new(origin: Vec2, prisms: &[Prism], max_range_m: f64, bin_count: usize) -> AzimuthBins {
        let per_rad = bin_count as f64 / std::f64::consts::TAU;
        // Each prism's bins, first to last (wrapping round); none when out of range.
        let ranges: Vec<Option<(i64, i64)>> = prisms
            .iter()
            .map(|prism| {
                let rel = prism.pose.position - origin;
                let distance = rel.norm();
                let radius = prism.radius_m();
                if distance - radius > max_range_m {
                    None
                } else if distance <= radius {
                    Some((0, bin_count as i64 - 1))
                } else {
                    let center = rel.heading();
                    let half = (radius / distance).asin();
                    Some((
                        ((center - half) * per_rad).floor() as i64,
                        ((center + half) * per_rad).floor() as i64,
                    ))
                }
            })
            .collect();
        let bins_of = |(first, last): (i64, i64)| {
            (first..=last).map(move |b| b.rem_euclid(bin_count as i64) as usize)
        };
        let mut starts = vec![0u32; bin_count + 1];
        for &range in ranges.iter().flatten() {
            for b in bins_of(range) {
                starts[b + 1] += 1;
            }
        }
        for b in 0..bin_count {
            starts[b + 1] += starts[b];
        }
        let mut next = starts.clone();
        let mut items = vec![0u32; starts[bin_count] as usize];
        for (i, range) in ranges.iter().enumerate() {
            for b in range.iter().flat_map(|&r| bins_of(r)) {
                items[next[b] as usize] = i as u32;
                next[b] += 1;
            }
        }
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
        let b = (azimuth_rad.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64)
            as usize;
        let b = b.min(n - 1);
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
        if let Some((t, normal)) = span_hit(span, &prisms[span.prism as usize], z_origin, slope)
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

/// Where a ray meets the prism of one of its column's spans, if it does: its side face at
/// `t_in` (with the span's normal), or its top or bottom within the span (normal zero).
#[inline]
fn span_hit(span: &Span, p: &Prism, z_origin: f64, slope: f64) -> Option<(f64, Vec2)> {
    let z_in = z_origin + slope * span.t_in;
    if z_in >= p.z0_m && z_in <= p.z1_m {
        Some((span.t_in, span.normal))
    } else if z_in > p.z1_m && slope < 0.0 {
        let t = (p.z1_m - z_origin) / slope;
        (t <= span.t_out).then_some((t, Vec2::default()))
    } else if z_in < p.z0_m && slope > 0.0 {
        let t = (p.z0_m - z_origin) / slope;
        (t <= span.t_out).then_some((t, Vec2::default()))
    } else {
        None
    }
}

/// The first hits of all the rays of a column at once, with buffers kept between columns.
#[derive(Debug, Default)]
pub struct ColumnHits {
    hits: Vec<Hit>,
    best_t: Vec<f64>,
}

impl ColumnHits {
    /// The hit of every ray of a column, `slopes` sorted from the top ray down (decreasing),
    /// `ground_t` where each meets the ground (`-z_origin / slope` for a falling ray, worked
    /// out by the caller; infinite for the others): the same as `first_hit` for each, found span
    /// by span. Each span is tested only against the rays that can meet its prism (found by
    /// `SlopeSearch`), so a ray no longer walks every span in front of the ground it meets.
    pub fn cast(
        &mut self,
        spans: &[Span],
        prisms: &[Prism],
        z_origin: f64,
        slopes: &[f64],
        ground_t: &[f64],
        max_t: f64,
    ) -> &[Hit] {
        debug_assert!(slopes.windows(2).all(|w| w[0] >= w[1]), "slopes decrease");
        self.hits.clear();
        self.hits.extend(ground_t.iter().map(|&t| {
            if t <= max_t {
                Hit::Ground { t }
            } else {
                Hit::Nothing
            }
        }));
        self.best_t.clear();
        self.best_t
            .extend(self.hits.iter().map(|hit| hit.t().unwrap_or(max_t)));
        let search = SlopeSearch::new(slopes);
        for span in spans {
            let p = &prisms[span.prism as usize];
            // The slopes that can meet the prism between entering and leaving it (a superset:
            // `span_hit` decides), widened by a ray on each side against rounding.
            let rays = if span.t_in > 0.0 {
                let (low, high) = (p.z0_m - z_origin, p.z1_m - z_origin);
                let lo = (low / span.t_in).min(low / span.t_out);
                let hi = (high / span.t_in).max(high / span.t_out);
                let first = search.count_above(slopes, hi, false).saturating_sub(1);
                let last = (search.count_above(slopes, lo, true) + 1).min(slopes.len());
                first..last
            } else {
                0..slopes.len()
            };
            for v in rays {
                // As `first_hit`: nothing entered from here on is nearer.
                if span.t_in >= self.best_t[v] {
                    continue;
                }
                if let Some((t, normal)) = span_hit(span, p, z_origin, slopes[v])
                    && t < self.best_t[v]
                {
                    self.best_t[v] = t;
                    self.hits[v] = Hit::Prism {
                        t,
                        prism: span.prism,
                        normal,
                    };
                }
            }
        }
        &self.hits
    }
}

/// Where a value falls among decreasing slopes: guessed as if they were evenly spaced (a level
/// camera's rows are, nearly), then walked to the exact place, so any decreasing slopes give the
/// binary search's answer.
struct SlopeSearch {
    /// Rays per unit of slope (zero with fewer than two rays or no spread).
    per_slope: f64,
}

impl SlopeSearch {
    fn new(slopes: &[f64]) -> SlopeSearch {
        let spread = match slopes {
            [first, .., last] => first - last,
            _ => 0.0,
        };
        SlopeSearch {
            per_slope: if spread > 0.0 {
                (slopes.len() - 1) as f64 / spread
            } else {
                0.0
            },
        }
    }

    /// The number of slopes above `x` (at or above it when `or_equal`): the index of the first
    /// one below it, as `partition_point` gives.
    #[inline]
    fn count_above(&self, slopes: &[f64], x: f64, or_equal: bool) -> usize {
        let above = |s: f64| s > x || (or_equal && s == x);
        let Some(&first) = slopes.first() else {
            return 0;
        };
        let guess = ((first - x) * self.per_slope).ceil();
        let mut i = if guess > 0.0 {
            (guess as usize).min(slopes.len())
        } else {
            0
        };
        while i > 0 && !above(slopes[i - 1]) {
            i -= 1;
        }
        while i < slopes.len() && above(slopes[i]) {
            i += 1;
        }
        i
    }
}

#[inline]
fn dot(a: Vec2, b: Vec2) -> f64 {
    a.x * b.x + a.y * b.y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pose2;

    fn frames_of(prisms: &[Prism]) -> Vec<PrismFrame> {
        prisms
            .iter()
            .map(|p| PrismFrame::of(p, Vec2::default()))
            .collect()
    }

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
    fn a_column_cast_at_once_hits_what_each_ray_hits() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // Overlapping boxes of every size and height, turned every way, some around the
        // origin; rays from 1.7 m, level camera rows of a 256-row image.
        let prisms: Vec<Prism> = (0..400)
            .map(|_| {
                let z0 = if rng.random_bool(0.7) {
                    0.0
                } else {
                    rng.random_range(0.0..4.0)
                };
                Prism::new(
                    Pose2 {
                        position: Vec2::new(
                            rng.random_range(-80.0..80.0),
                            rng.random_range(-80.0..80.0),
                        ),
                        yaw_rad: rng.random_range(-3.2..3.2),
                    },
                    rng.random_range(0.2..30.0),
                    rng.random_range(0.2..12.0),
                    (z0, z0 + rng.random_range(0.1..25.0)),
                    10,
                    [0, 0, 0],
                )
            })
            .collect();
        let all: Vec<u32> = (0..prisms.len() as u32).collect();
        let frames = frames_of(&prisms);
        let mut spans = Vec::new();
        let mut column = ColumnHits::default();
        let mut prism_hits = 0;
        for c in 0..720 {
            let dir = Vec2::from_heading(c as f64 * 0.5f64.to_radians());
            let stretch = 1.0 + (c % 7) as f64 * 0.1;
            column_spans(dir, 400.0, &all, &prisms, &frames, &mut spans);
            let slopes: Vec<f64> = (0..256)
                .map(|v| -(v as f64 + 0.5 - 128.0) / 358.5 / stretch)
                .collect();
            let ground_t: Vec<f64> = slopes
                .iter()
                .map(|&s| if s < 0.0 { -1.7 / s } else { f64::INFINITY })
                .collect();
            let hits = column.cast(&spans, &prisms, 1.7, &slopes, &ground_t, 1000.0 * stretch);
            for (v, &slope) in slopes.iter().enumerate() {
                assert_eq!(
                    hits[v],
                    first_hit(&spans, &prisms, 1.7, slope, 1000.0 * stretch),
                    "column {c} ray {v}"
                );
            }
            prism_hits += hits
                .iter()
                .filter(|h| matches!(h, Hit::Prism { .. }))
                .count();
        }
        // Most rays meet a box, the rest the ground or the sky.
        assert!(prism_hits > 720 * 256 / 2, "{prism_hits}");
    }

    #[test]
    fn the_slope_search_finds_the_binary_searchs_place_for_any_decreasing_slopes() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let even: Vec<f64> = (0..256)
            .map(|v| -(v as f64 + 0.5 - 128.0) / 358.5)
            .collect();
        let mut uneven: Vec<f64> = (0..64).map(|_| rng.random_range(-0.5..0.3)).collect();
        uneven.sort_by(|a, b| b.total_cmp(a));
        uneven[10] = uneven[11];
        for slopes in [even, uneven, vec![0.1], vec![], vec![0.2, 0.2, 0.2]] {
            let search = SlopeSearch::new(&slopes);
            let mut probes: Vec<f64> = (0..500).map(|_| rng.random_range(-1.0..1.0)).collect();
            probes.extend(slopes.iter().copied());
            for x in probes {
                assert_eq!(
                    search.count_above(&slopes, x, false),
                    slopes.partition_point(|&s| s > x),
                    "{x} in {slopes:?}"
                );
                assert_eq!(
                    search.count_above(&slopes, x, true),
                    slopes.partition_point(|&s| s >= x),
                    "{x} in {slopes:?}"
                );
            }
        }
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
