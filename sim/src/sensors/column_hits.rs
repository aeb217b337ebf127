//! All the rays of one camera column cast at once. The rows of a level camera are the same for
//! every column up to a factor: a ray of row `v` rises `rise[v]` per metre of depth (along the
//! optical axis), so per metre of horizontal distance `rise[v] / stretch` in a column whose
//! direction is `stretch` times longer than its depth. The rows are worked out once a view
//! (`ColumnRows`); a column then only casts its spans against them (`ColumnHits::cast`) and
//! keeps, per ray, the distance of its hit and what it ended on (`RayEnd`), not a `Hit`.

use super::cast::Span;
use super::primitives::Prism;

/// What a ray of a column ended on: a face of one of the column's spans (its side, or its top
/// or bottom), the ground or nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RayEnd(u32);

impl RayEnd {
    pub const GROUND: RayEnd = RayEnd(u32::MAX - 1);
    pub const NOTHING: RayEnd = RayEnd(u32::MAX);

    pub(super) fn on_span(index: usize, side: bool) -> RayEnd {
        RayEnd((index as u32) << 1 | u32::from(!side))
    }

    /// The index of the span among the column's and whether the ray met its side (not its
    /// top or bottom); none for the ground and nothing.
    #[inline]
    pub fn span(self) -> Option<(usize, bool)> {
        (self.0 < RayEnd::GROUND.0).then_some(((self.0 >> 1) as usize, self.0 & 1 == 0))
    }
}

/// The rows of a view's columns, top row first.
#[derive(Debug, Clone)]
pub struct ColumnRows {
    /// Rise per metre of depth (decreasing).
    rise: Vec<f64>,
    /// Where each ray ends without a prism, as a depth (the ground's or the far plane's), and
    /// on what (two lists: a column starts from copies of them).
    start_depth: Vec<f64>,
    start_end: Vec<RayEnd>,
    search: SlopeSearch,
}

impl ColumnRows {
    /// Rows of rises per metre of depth (decreasing), from `z_origin` above the ground, with
    /// nothing beyond `max_depth_m`.
    pub fn new(rise: Vec<f64>, z_origin: f64, max_depth_m: f64) -> ColumnRows {
        debug_assert!(rise.windows(2).all(|w| w[0] >= w[1]), "rises decrease");
        let (start_depth, start_end) = rise
            .iter()
            .map(|&k| {
                let ground = if k < 0.0 {
                    -z_origin / k
                } else {
                    f64::INFINITY
                };
                if ground <= max_depth_m {
                    (ground, RayEnd::GROUND)
                } else {
                    (max_depth_m, RayEnd::NOTHING)
                }
            })
            .unzip();
        let search = SlopeSearch::new(&rise);
        ColumnRows {
            rise,
            start_depth,
            start_end,
            search,
        }
    }
}

/// The hits of a column's rays, with buffers kept between columns: per ray the horizontal
/// distance to its hit (the far plane's for nothing) and what it ended on.
#[derive(Debug, Default)]
pub struct ColumnHits {
    pub t: Vec<f64>,
    pub end: Vec<RayEnd>,
    /// Runs of rows closed by a side face, in order, apart (`from..to`).
    closed: Vec<(usize, usize)>,
}

/// Adds the rows `from..to` to the closed runs, merging those it meets or touches.
fn close(closed: &mut Vec<(usize, usize)>, from: usize, to: usize) {
    if from >= to {
        return;
    }
    let first = closed.partition_point(|&(_, end)| end < from);
    let last = closed.partition_point(|&(start, _)| start <= to);
    let merged = if first < last {
        (from.min(closed[first].0), to.max(closed[last - 1].1))
    } else {
        (from, to)
    };
    // Not `splice`: its general machinery costs more than the few runs it moves here.
    if first == last {
        closed.insert(first, merged);
    } else {
        closed[first] = merged;
        closed.drain(first + 1..last);
    }
}

impl ColumnHits {
    /// Casts every row's ray of a column whose direction is `stretch` times its depth (`>= 1`)
    /// from `z_origin`: the same hit as `first_hit` with slope `rise / stretch` for each ray,
    /// found span by span. Each span is tested only against the rays that can meet its prism
    /// (found by `SlopeSearch`), so a ray does not walk every span in front of the ground it
    /// meets.
    pub fn cast(
        &mut self,
        rows: &ColumnRows,
        spans: &[Span],
        prisms: &[Prism],
        z_origin: f64,
        stretch: f64,
    ) {
        let per_stretch = 1.0 / stretch;
        self.t.clear();
        self.end.clear();
        self.t.extend(rows.start_depth.iter().map(|&d| d * stretch));
        self.end.extend_from_slice(&rows.start_end);
        let (t_best, end) = (&mut self.t[..], &mut self.end[..]);
        let rise = &rows.rise[..t_best.len()];
        let slope = |v: usize| rise[v] * per_stretch;
        let search = &rows.search;
        debug_assert!(
            spans.windows(2).all(|w| w[0].t_in <= w[1].t_in),
            "spans by t_in"
        );
        let closed = &mut self.closed;
        closed.clear();
        for (index, span) in spans.iter().enumerate() {
            let p = &prisms[span.prism as usize];
            let (t_in, t_out) = (span.t_in, span.t_out);
            // The rows whose rays meet the prism, worked out with `span_hit`'s own arithmetic
            // (so the same rays, bit for bit): a ray's height where it enters the footprint
            // falls row by row, so its side face is met by one run of rows, those above it
            // pass over the top (and meet it if they come down on it before leaving), those
            // below pass under the bottom. Rises are slopes times the stretch.
            let z_in = |v: usize| z_origin + slope(v) * t_in;
            let (low, high) = (p.z0_m - z_origin, p.z1_m - z_origin);
            // Most spans lie behind nearer side faces: one whose rows all lie in a closed run
            // is skipped before its rows are searched. Its rays rise (per metre of depth)
            // from the bottom's at the far edge (or the near one, seen from below it) to the
            // top's at the near edge (or the far one, seen from above it).
            if t_in > 0.0 && !closed.is_empty() {
                let rise_top = stretch
                    * if high < 0.0 {
                        high / t_out
                    } else {
                        high / t_in
                    };
                let rise_bottom = stretch * if low > 0.0 { low / t_out } else { low / t_in };
                let rows = search.rows_between(rise, rise_top, rise_bottom);
                if is_closed(closed, rows) {
                    continue;
                }
            }
            let side_from = search.first_row(rise, high / t_in * stretch, |v| z_in(v) <= p.z1_m);
            let side_to = search
                .first_row(rise, low / t_in * stretch, |v| z_in(v) < p.z0_m)
                .max(side_from);
            // A top is seen only from above it, a bottom only from below it.
            let top_from = if high < 0.0 {
                let onto_top = |v: usize| slope(v) < 0.0 && high / slope(v) <= t_out;
                search.first_row(rise, high / t_out * stretch, onto_top)
            } else {
                side_from
            };
            let bottom_to = if low > 0.0 {
                let onto_bottom = |v: usize| slope(v) > 0.0 && low / slope(v) <= t_out;
                search
                    .first_row(rise, low / t_out * stretch, |v| !onto_bottom(v))
                    .max(side_to)
            } else {
                side_to
            };
            let side = RayEnd::on_span(index, true);
            let cap = RayEnd::on_span(index, false);
            for v in top_from.min(side_from)..side_from {
                let t = high / slope(v);
                if t < t_best[v] {
                    t_best[v] = t;
                    end[v] = cap;
                }
            }
            // A side face closes its rows: every later span enters at least as far, so
            // nothing later is nearer there. Only the rows still open are tested.
            let mut v = side_from;
            for &(from, to) in closed.iter() {
                if v >= side_to || from >= side_to {
                    break;
                }
                for v in v..from.max(v) {
                    if t_in < t_best[v] {
                        t_best[v] = t_in;
                        end[v] = side;
                    }
                }
                v = v.max(to);
            }
            for v in v..side_to.max(v) {
                if t_in < t_best[v] {
                    t_best[v] = t_in;
                    end[v] = side;
                }
            }
            close(closed, side_from, side_to);
            for v in side_to..bottom_to {
                let t = low / slope(v);
                if t < t_best[v] {
                    t_best[v] = t;
                    end[v] = cap;
                }
            }
        }
    }
}

/// Whether the rows `from..to` all lie in one of the closed runs.
fn is_closed(closed: &[(usize, usize)], (from, to): (usize, usize)) -> bool {
    let run = closed.partition_point(|&(_, end)| end <= from);
    closed
        .get(run)
        .is_some_and(|&(start, end)| start <= from && to <= end)
}

/// Where a run of rows starts among decreasing rises (a level camera's rows are nearly evenly
/// spaced in rise).
#[derive(Debug, Clone)]
struct SlopeSearch {
    /// Rays per unit of slope (zero with fewer than two rays or no spread).
    per_slope: f64,
    /// How many rows a guess may be off by at most (rounded up), and two more: three for a
    /// level camera, whose guesses are off by rounding alone; every row when the guesses mean
    /// nothing.
    margin_rows: f64,
}

impl SlopeSearch {
    fn new(slopes: &[f64]) -> SlopeSearch {
        let spread = match slopes {
            [first, .., last] => first - last,
            _ => 0.0,
        };
        let per_slope = if spread > 0.0 {
            (slopes.len() - 1) as f64 / spread
        } else {
            0.0
        };
        let off_rows = slopes
            .iter()
            .enumerate()
            .map(|(v, &k)| ((slopes[0] - k) * per_slope - v as f64).abs())
            .fold(0.0, f64::max);
        SlopeSearch {
            per_slope,
            margin_rows: if per_slope > 0.0 && off_rows.is_finite() {
                off_rows.ceil() + 2.0
            } else {
                f64::INFINITY
            },
        }
    }

    /// Rows around every row whose rise is from `top` down to `bottom`: the guesses of
    /// `first_row` widened by the most a guess is off by and two rows (a superset of the rows
    /// the exact searches find between the two). A NaN bound gives every row.
    #[inline]
    fn rows_between(&self, rise: &[f64], top: f64, bottom: f64) -> (usize, usize) {
        let Some(&first) = rise.first() else {
            return (0, 0);
        };
        let (from, to) = (
            (first - top) * self.per_slope,
            (first - bottom) * self.per_slope,
        );
        if from.is_nan() || to.is_nan() {
            return (0, rise.len());
        }
        // Truncated after the margin is taken off (negative is zero, huge is the end).
        let from = ((from - self.margin_rows) as u32 as usize).min(rise.len());
        let to = ((to + self.margin_rows) as u32 as usize).min(rise.len());
        (from, to)
    }

    /// The first row from which `below(v)` holds (it holds for no row before it and every
    /// row from it on), guessed from the rise `near` where it starts as if the rows were
    /// evenly spaced in rise, then walked to the exact place: for any decreasing rises and any
    /// such `below`, the binary search's answer.
    #[inline]
    fn first_row(&self, rise: &[f64], near: f64, below: impl Fn(usize) -> bool) -> usize {
        let Some(&first) = rise.first() else {
            return 0;
        };
        // Truncated, not rounded up: the walks below find the place from either (and `ceil`
        // is a libm call); a negative or NaN guess is zero, a huge one the end.
        let guess = (first - near) * self.per_slope;
        let mut i = (guess as u32 as usize).min(rise.len());
        while i > 0 && below(i - 1) {
            i -= 1;
        }
        while i < rise.len() && !below(i) {
            i += 1;
        }
        i
    }
}

#[cfg(test)]
mod tests {
    use super::super::cast::{Hit, PrismFrame, column_spans, first_hit};
    use super::*;
    use crate::Pose2;
    use crate::geometry::Vec2;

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
        let frames: Vec<PrismFrame> = prisms
            .iter()
            .map(|p| PrismFrame::of(p, Vec2::default()))
            .collect();
        // A level camera's rows (evenly spaced in rise) and rows spaced unevenly (closer
        // towards the bottom), which the skipping of hidden spans must allow for.
        let rise: Vec<f64> = (0..256)
            .map(|v| -(v as f64 + 0.5 - 128.0) / 358.5)
            .collect();
        let uneven: Vec<f64> = (0..256)
            .map(|v| 0.4 - 1.2 * (v as f64 / 255.0).powi(3))
            .collect();
        let rows = ColumnRows::new(rise.clone(), 1.7, 1000.0);
        let uneven_rows = ColumnRows::new(uneven.clone(), 1.7, 1000.0);
        assert!(uneven_rows.search.margin_rows > 10.0);
        let mut spans = Vec::new();
        let mut column = ColumnHits::default();
        let mut ends = [0; 3];
        for c in 0..1440 {
            let (rows, rise) = if c % 2 == 0 {
                (&rows, &rise)
            } else {
                (&uneven_rows, &uneven)
            };
            let dir = Vec2::from_heading((c / 2) as f64 * 0.5f64.to_radians());
            let stretch = 1.0 + (c % 7) as f64 * 0.1;
            column_spans(dir, 400.0, &all, &prisms, &frames, &mut spans);
            column.cast(rows, &spans, &prisms, 1.7, stretch);
            for (v, &k) in rise.iter().enumerate() {
                let slope = k * (1.0 / stretch);
                let expected = first_hit(&spans, &prisms, 1.7, slope, 1000.0 * stretch);
                let got = match column.end[v].span() {
                    Some((i, side)) => Hit::Prism {
                        t: column.t[v],
                        prism: spans[i].prism,
                        normal: if side {
                            spans[i].normal
                        } else {
                            Vec2::default()
                        },
                    },
                    None if column.end[v] == RayEnd::GROUND => Hit::Ground { t: column.t[v] },
                    None => Hit::Nothing,
                };
                // The same hit; the ground's distance is worked out from the row's depth
                // (as the camera does), so it may differ in the last bit.
                let same = match (got, expected) {
                    (Hit::Ground { t: a }, Hit::Ground { t: b }) => (a - b).abs() <= 1e-12 * b,
                    (a, b) => a == b,
                };
                assert!(same, "column {c} ray {v}: {got:?} against {expected:?}");
                ends[match got {
                    Hit::Prism { .. } => 0,
                    Hit::Ground { .. } => 1,
                    Hit::Nothing => 2,
                }] += 1;
            }
        }
        // Most rays meet a box, the rest the ground or the sky.
        assert!(ends[0] > 1440 * 256 / 2, "{ends:?}");
        assert!(ends[1] > 0, "{ends:?}");
        // With nothing in the way: the sky above the horizon and in the first row below it
        // (the ground 1.7 / (0.5 / 358.5) = 1219 m away, beyond the far plane), the ground
        // below.
        column.cast(&rows, &[], &prisms, 1.7, 1.3);
        assert_eq!(column.end[..129], [RayEnd::NOTHING; 129]);
        assert_eq!(column.end[129..], [RayEnd::GROUND; 127]);
        assert_eq!(column.t[0], 1000.0 * 1.3);
        assert!((column.t[255] - 1.7 / (127.5 / 358.5) * 1.3).abs() < 1e-12);
    }

    #[test]
    fn closed_runs_merge_what_they_meet_or_touch_and_stay_in_order() {
        let mut closed = Vec::new();
        for (from, to) in [
            (10, 20),
            (40, 50),
            (30, 35),
            (5, 5),
            (20, 25),
            (34, 41),
            (0, 2),
        ] {
            close(&mut closed, from, to);
        }
        assert_eq!(closed, [(0, 2), (10, 25), (30, 50)]);
        // Against a row-by-row set on random runs.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut closed, mut rows) = (Vec::new(), [false; 256]);
        for _ in 0..60 {
            let from = rng.random_range(0..256);
            let to = rng.random_range(from..=256.min(from + 30));
            close(&mut closed, from, to);
            rows[from..to].fill(true);
            let expected: Vec<bool> = (0..256)
                .map(|v| closed.iter().any(|&(a, b)| (a..b).contains(&v)))
                .collect();
            assert_eq!(expected, rows);
            assert!(closed.windows(2).all(|w| w[0].1 < w[1].0), "{closed:?}");
        }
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
                // Guessed from the value itself and from a wrong one.
                for near in [x, x + 0.3, f64::NAN] {
                    assert_eq!(
                        search.first_row(&slopes, near, |v| slopes[v] <= x),
                        slopes.partition_point(|&s| s > x),
                        "{x} in {slopes:?}"
                    );
                    assert_eq!(
                        search.first_row(&slopes, near, |v| slopes[v] < x),
                        slopes.partition_point(|&s| s >= x),
                        "{x} in {slopes:?}"
                    );
                }
            }
        }
    }
}
