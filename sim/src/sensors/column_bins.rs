//! The prisms a level pinhole camera may see, binned by image column. A prism's footprint (a
//! box) is projected onto the image by its corners, clipped to the half-plane in front of the
//! camera, so a prism costs four projections, not an angle and its width worked out by
//! trigonometry, and a column finds its candidates by its index, not by its direction's angle.

use crate::geometry::Vec2;

use super::cast::{PrismFrame, bin_lists};
use super::primitives::Prism;

/// Columns a bin covers.
const COLUMNS_PER_BIN: usize = 2;
/// Depth in front of the camera a footprint is clipped at, m (a point nearer is seen in no
/// column but at the image's edges, which the clipped polygon's edge reaches).
const NEAR_M: f64 = 1e-9;
/// Columns a prism's projection is widened by on either side: its corners are projected in
/// floating point, far within this (a column's ray is tested exactly against the prism later;
/// a whole column's margin costs a hundredth more instructions).
const MARGIN_COLUMNS: f64 = 0.01;

/// A level pinhole camera's horizontal geometry: the columns' rays leave `origin`, column `u`'s
/// at `(u + 0.5 - width / 2) / focal_px` to the right of `forward` per metre along it.
#[derive(Debug, Clone, Copy)]
pub struct ColumnView {
    pub origin: Vec2,
    /// Unit.
    pub forward: Vec2,
    pub focal_px: f64,
    pub width: usize,
}

/// Prisms in range sorted into bins of image columns (bin `b` is
/// `items[starts[b]..starts[b + 1]]`, nearest first within a metre), and every binned prism's
/// frame as seen from the camera (zero for the others).
#[derive(Debug, Clone)]
pub struct ColumnBins {
    starts: Vec<u32>,
    items: Vec<u32>,
    frames: Vec<PrismFrame>,
}

impl ColumnBins {
    /// Bins every prism whose bounding circle comes within `max_range_m` of the camera and
    /// whose footprint may lie in a column's ray.
    pub fn new(view: &ColumnView, prisms: &[Prism], max_range_m: f64) -> ColumnBins {
        let bin_count = view.width.div_ceil(COLUMNS_PER_BIN).max(1);
        let last_column = view.width.saturating_sub(1) as f64;
        let (forward, left) = (view.forward, Vec2::new(-view.forward.y, view.forward.x));
        let center_px = view.width as f64 / 2.0;
        let mut frames = vec![PrismFrame::default(); prisms.len()];
        // (prism, first bin, last bin, distance to its bounding circle's nearest point).
        let mut binned: Vec<(u32, usize, usize, f64)> = Vec::new();
        for (i, p) in prisms.iter().enumerate() {
            let rel = p.pose.position - view.origin;
            let radius = p.radius_m();
            // Not `norm` (a libm `hypot`): the cull has a metre's slack.
            let near_m = (rel.x * rel.x + rel.y * rel.y).sqrt() - radius;
            let depth_m = rel.dot(forward);
            // Out of range (a metre's slack: spans beyond the range are dropped anyway), or
            // wholly behind the camera.
            if near_m > max_range_m + 1.0 || depth_m + radius < 0.0 {
                continue;
            }
            let frame = PrismFrame::of(p, view.origin);
            let along = frame.forward * p.half_length_m;
            let across = Vec2::new(-frame.forward.y, frame.forward.x) * p.half_width_m;
            // The corners in order round the box, as (depth, left) in the camera's frame.
            let corners = [
                rel + along + across,
                rel - along + across,
                rel - along - across,
                rel + along - across,
            ]
            .map(|c| (c.dot(forward), c.dot(left)));
            let Some((u_min, u_max)) = clipped_columns(&corners, center_px, view.focal_px) else {
                continue;
            };
            // Column `u`'s ray is at `u + 0.5`.
            let (from, to) = (u_min - 0.5 - MARGIN_COLUMNS, u_max - 0.5 + MARGIN_COLUMNS);
            if to < 0.0 || from > last_column {
                continue;
            }
            // Non-negative here, so truncation is floor.
            let first = from.max(0.0) as usize / COLUMNS_PER_BIN;
            let last = (to.min(last_column) as usize / COLUMNS_PER_BIN).min(bin_count - 1);
            frames[i] = frame;
            binned.push((i as u32, first, last, near_m));
        }
        // Nearest first, a metre at a time (a counting sort: a column's spans then come nearly
        // in the order they are sorted into).
        let bucket = |near_m: f64| (near_m.max(0.0) as usize).min(max_range_m as usize + 1);
        let mut bucket_starts = vec![0u32; max_range_m as usize + 3];
        for &(.., near_m) in &binned {
            bucket_starts[bucket(near_m) + 1] += 1;
        }
        for b in 1..bucket_starts.len() {
            bucket_starts[b] += bucket_starts[b - 1];
        }
        let mut order = vec![0u32; binned.len()];
        for (k, &(.., near_m)) in binned.iter().enumerate() {
            let at = &mut bucket_starts[bucket(near_m)];
            order[*at as usize] = k as u32;
            *at += 1;
        }
        let (starts, items) = bin_lists(
            bin_count,
            order.iter().map(|&k| {
                let (prism, first, last, _) = binned[k as usize];
                (prism, first..=last)
            }),
        );
        ColumnBins {
            starts,
            items,
            frames,
        }
    }

    /// The prisms that may lie in a column's ray.
    #[inline]
    pub fn candidates(&self, column: usize) -> &[u32] {
        let b = (column / COLUMNS_PER_BIN).min(self.starts.len() - 2);
        &self.items[self.starts[b] as usize..self.starts[b + 1] as usize]
    }

    /// Every binned prism's frame as seen from the camera (zero for the others).
    pub fn frames(&self) -> &[PrismFrame] {
        &self.frames
    }
}

/// The image columns (as positions, not whole columns) a polygon of (depth, left) corners
/// spans once clipped to the depths from `NEAR_M` on; none when nothing is left.
fn clipped_columns(corners: &[(f64, f64)], center_px: f64, focal_px: f64) -> Option<(f64, f64)> {
    let (mut u_min, mut u_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut project = |depth: f64, left: f64| {
        let u = center_px - focal_px * left / depth;
        u_min = u_min.min(u);
        u_max = u_max.max(u);
    };
    for (k, &(d0, l0)) in corners.iter().enumerate() {
        let (d1, l1) = corners[(k + 1) % corners.len()];
        if d0 >= NEAR_M {
            project(d0, l0);
        }
        // An edge crossing the near depth adds the point where it crosses.
        if (d0 >= NEAR_M) != (d1 >= NEAR_M) {
            let s = (NEAR_M - d0) / (d1 - d0);
            project(NEAR_M, l0 + s * (l1 - l0));
        }
    }
    (u_min <= u_max).then_some((u_min, u_max))
}

#[cfg(test)]
mod tests {
    use super::super::cast::column_spans;
    use super::super::primitives::cube_at;
    use super::*;
    use crate::Pose2;

    #[test]
    fn a_columns_candidates_hold_every_prism_its_ray_meets() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // Boxes of every size turned every way, round the camera and over it, some beside
        // it across its depth plane, some beyond the range.
        let prisms: Vec<Prism> = (0..400)
            .map(|k| {
                let reach = if k % 10 == 0 { 6.0 } else { 70.0 };
                Prism::new(
                    Pose2 {
                        position: Vec2::new(
                            1.0 + rng.random_range(-reach..reach),
                            -2.0 + rng.random_range(-reach..reach),
                        ),
                        yaw_rad: rng.random_range(-3.2..3.2),
                    },
                    rng.random_range(0.2..20.0),
                    rng.random_range(0.2..8.0),
                    (0.0, 2.0),
                    10,
                    [0, 0, 0],
                )
            })
            .collect();
        let origin = Vec2::new(1.0, -2.0);
        let all: Vec<u32> = (0..prisms.len() as u32).collect();
        // Every prism's own frame, not the bins' (which leave out what they do not bin).
        let all_frames: Vec<PrismFrame> =
            prisms.iter().map(|p| PrismFrame::of(p, origin)).collect();
        let (mut from_bins, mut from_all) = (Vec::new(), Vec::new());
        let mut met = 0;
        // Cameras facing every way (one along an axis), wide and narrow, even and odd widths.
        for (heading, width, fov_deg) in [
            (0.0, 300, 110.0),
            (3.1, 301, 110.0),
            (-2.0, 64, 30.0),
            (1.0, 1024, 150.0),
        ] {
            let forward = Vec2::from_heading(heading);
            let focal_px = width as f64 / 2.0 / (f64::to_radians(fov_deg) / 2.0).tan();
            let view = ColumnView {
                origin,
                forward,
                focal_px,
                width,
            };
            let bins = ColumnBins::new(&view, &prisms, 50.0);
            let left = Vec2::new(-forward.y, forward.x);
            let mut candidates = 0;
            for u in 0..width {
                let a = (u as f64 + 0.5 - width as f64 / 2.0) / focal_px;
                let dir = (forward - left * a) * (1.0 / (1.0 + a * a).sqrt());
                let frames = bins.frames();
                column_spans(
                    dir,
                    50.0,
                    bins.candidates(u),
                    &prisms,
                    frames,
                    &mut from_bins,
                );
                column_spans(dir, 50.0, &all, &prisms, &all_frames, &mut from_all);
                assert_eq!(from_bins, from_all, "heading {heading}, column {u}");
                met += from_all.len();
                candidates += bins.candidates(u).len();
            }
            // The bins cull: a column has far fewer candidates than there are prisms.
            assert!(candidates < width * prisms.len() / 8, "{candidates}");
        }
        assert!(met > 10_000, "{met} spans");
    }

    #[test]
    fn a_box_ahead_is_binned_in_its_columns_and_one_behind_in_none() {
        // A 90 degree camera of 100 columns looking along +x: the cube 10 m ahead spans
        // 50 -+ 50 / 9 (its near face), so the rays of columns 44 to 55 meet it; in bins of
        // two columns it is a candidate from column 42 to 55. Nothing behind is seen; the
        // cube round the camera is in every column.
        let prisms = [cube_at(10.0, 0.0), cube_at(-10.0, 0.0), cube_at(0.0, 0.0)];
        let view = ColumnView {
            origin: Vec2::default(),
            forward: Vec2::new(1.0, 0.0),
            focal_px: 50.0,
            width: 100,
        };
        let bins = ColumnBins::new(&view, &prisms, 100.0);
        for u in 0..100 {
            let expected: &[u32] = if (42..=55).contains(&u) {
                &[2, 0]
            } else {
                &[2]
            };
            assert_eq!(bins.candidates(u), expected, "column {u}");
        }
    }
}
