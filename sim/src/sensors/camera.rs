//! A level pinhole camera (TransFuser++: 1024 x 256, 110 degree horizontal field of view,
//! no rotation) rendered in one pass: RGB (flat colours of the episode's look, faces shaded by
//! its sun, its sky's gradient), depth (metres along the optical axis, as CARLA's depth camera; 1000 m
//! for sky) and semantic labels (CARLA 0.9.12 class ids).
//!
//! Because the camera is level, every image column is a vertical fan of rays with one
//! horizontal direction: footprints are intersected once per column and all the column's rays
//! are cast at once (`ColumnHits`), in blocks of columns in parallel; the blocks are then
//! copied out row by row.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::geometry::Vec2;

use super::cast::{Span, column_spans};
use super::column_bins::{ColumnBins, ColumnView};
use super::column_hits::{ColumnHits, ColumnRows, RayEnd};
use super::look::{Lighting, Look};
use super::primitives::{GroundMap, Prism, Surface};
use super::world::StaticWorld;
use mvdata_schemas::carla::class;

/// Depth written for the sky, m (CARLA's far plane).
pub const SKY_DEPTH_M: f32 = 1000.0;
/// Prisms farther than this are not drawn, m.
const DRAW_DISTANCE_M: f64 = 400.0;

/// Camera settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraConfig {
    pub width: usize,
    pub height: usize,
    pub fov_deg: f64,
    /// Position on the vehicle: x, y from the box centre, z above the ground, m.
    pub mount_m: [f64; 3],
}

impl CameraConfig {
    /// TransFuser++'s front camera at a mount.
    pub fn transfuser(mount_m: [f64; 3]) -> Self {
        CameraConfig {
            width: 1024,
            height: 256,
            fov_deg: 110.0,
            mount_m,
        }
    }

    /// Focal length in pixels.
    pub fn focal_px(&self) -> f64 {
        self.width as f64 / 2.0 / (self.fov_deg.to_radians() / 2.0).tan()
    }

    /// The pixel (column, row) an ego-frame point projects to, if in front of the camera.
    pub fn project(&self, point_ego: [f64; 3]) -> Option<(f64, f64)> {
        let [mx, my, mz] = self.mount_m;
        let (fwd, left, up) = (point_ego[0] - mx, point_ego[1] - my, point_ego[2] - mz);
        if fwd <= 0.0 {
            return None;
        }
        let f = self.focal_px();
        Some((
            self.width as f64 / 2.0 - f * left / fwd,
            self.height as f64 / 2.0 - f * up / fwd,
        ))
    }
}

/// TransFuser++'s augmented camera: the front camera shifted sideways and turned about its
/// vertical axis, drawn afresh for every frame (its data agent: uniform within +-1 m and +-5
/// degrees). The loader moves the labels into that camera's frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraShift {
    /// Sideways, m, left positive (TransFuser++'s `augmentation_translation` is `-left_m`:
    /// CARLA's y points right).
    pub left_m: f64,
    /// About z, rad, counter-clockwise positive (TransFuser++'s `augmentation_rotation` is
    /// `-yaw_rad` in degrees).
    pub yaw_rad: f64,
}

/// The largest sideways shift and turn of the augmented camera.
pub const AUGMENT_MAX_SHIFT_M: f64 = 1.0;
pub const AUGMENT_MAX_TURN_DEG: f64 = 5.0;

impl CameraShift {
    /// A vehicle pose moved as the camera is: sideways, then turned (TransFuser++'s data agent
    /// draws the augmented BEV label around the ego moved so).
    pub fn apply(self, pose: Pose2) -> Pose2 {
        let left = Vec2::from_heading(pose.yaw_rad + std::f64::consts::FRAC_PI_2);
        Pose2 {
            position: pose.position + left * self.left_m,
            yaw_rad: pose.yaw_rad + self.yaw_rad,
        }
    }

    /// The shift of a frame: uniform in the ranges above, from the episode's seed and the
    /// frame's step (the same on every machine and for any number of workers).
    pub fn draw(seed: u64, step: u64) -> CameraShift {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x6175_676d_656e_7400);
        rng.set_stream(step);
        CameraShift {
            left_m: rng.random_range(-AUGMENT_MAX_SHIFT_M..=AUGMENT_MAX_SHIFT_M),
            yaw_rad: rng
                .random_range(-AUGMENT_MAX_TURN_DEG..=AUGMENT_MAX_TURN_DEG)
                .to_radians(),
        }
    }
}

/// One rendered frame, row-major from the top-left pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraImage {
    pub width: usize,
    pub height: usize,
    /// Interleaved RGB, 3 bytes per pixel.
    pub rgb: Vec<u8>,
    pub depth_m: Vec<f32>,
    pub semantic: Vec<u8>,
}

impl CameraImage {
    pub fn new(width: usize, height: usize) -> Self {
        CameraImage {
            width,
            height,
            rgb: vec![0; width * height * 3],
            depth_m: vec![0.0; width * height],
            semantic: vec![0; width * height],
        }
    }
}

fn surface_color(look: &Look, s: Surface) -> [u8; 3] {
    match s {
        Surface::Road => look.road,
        Surface::BikeLane => look.bike_lane,
        Surface::Rail => look.rail,
        Surface::LineWhite | Surface::LineWhiteDashed | Surface::Crosswalk => look.line_white,
        Surface::LineYellow | Surface::LineYellowDashed => look.line_yellow,
        Surface::Sidewalk => look.sidewalk,
        Surface::Ground => look.ground,
    }
}

/// Renders a frame from the ego pose into `out` (which must have the configured size).
pub fn render(
    config: &CameraConfig,
    world: &StaticWorld,
    prisms: &[Prism],
    ego: Pose2,
    out: &mut CameraImage,
) {
    render_shifted(config, world, prisms, ego, CameraShift::default(), out);
}

/// Renders the frame of the camera moved by `shift` (sideways from its mount, then turned
/// about its own vertical axis).
pub fn render_shifted(
    config: &CameraConfig,
    world: &StaticWorld,
    prisms: &[Prism],
    ego: Pose2,
    shift: CameraShift,
    out: &mut CameraImage,
) {
    assert_eq!(
        (out.width, out.height),
        (config.width, config.height),
        "image size"
    );
    let (w, h) = (config.width, config.height);
    let f = config.focal_px();
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let ego_forward = Vec2::from_heading(ego.yaw_rad);
    let ego_left = Vec2::new(-ego_forward.y, ego_forward.x);
    let [mx, my, mz] = config.mount_m;
    let origin = ego.position + ego_forward * mx + ego_left * (my + shift.left_m);
    let forward = Vec2::from_heading(ego.yaw_rad + shift.yaw_rad);
    let left = Vec2::new(-forward.y, forward.x);
    let view = ColumnView {
        origin,
        forward,
        focal_px: f,
        width: w,
    };
    let bins = ColumnBins::new(&view, prisms, DRAW_DISTANCE_M);
    let look = &world.look;
    let palette = Palette {
        lighting: look.lighting(),
        ground_px: std::array::from_fn(|code| {
            let s = Surface::from_code(code as u8);
            (surface_color(look, s), s.class())
        }),
        sky: (0..h)
            .map(|v| look.sky(1.0 - v as f64 / cy.max(1.0)))
            .collect(),
        ground: &world.ground,
        prisms,
    };
    // Per row: its rays' rise per metre of depth.
    let rise: Vec<f64> = (0..h).map(|v| -(v as f64 + 0.5 - cy) / f).collect();
    let rows = ColumnRows::new(rise, mz, f64::from(SKY_DEPTH_M));

    // Blocks of columns, each cast column by column (a column's spans stay in cache while its
    // rays are cast) into buffers laid out block by block, row-major within a block; then
    // copied out row by row. Every block is `BLOCK_COLUMNS` wide (the last one's columns
    // beyond the image are not drawn), so a block's rows are walked with no division. The
    // buffers are taken from this thread's store, not borrowed: a render this thread runs
    // meanwhile (rayon steals work while it waits) finds it empty and allocates its own.
    let block_pixels = w.div_ceil(BLOCK_COLUMNS) * BLOCK_COLUMNS * h;
    let mut blocks = BLOCKS.take();
    blocks.rgb.resize(block_pixels * 3, 0);
    blocks.depth_m.resize(block_pixels, 0.0);
    blocks.semantic.resize(block_pixels, 0);
    blocks
        .rgb
        .par_chunks_mut(BLOCK_COLUMNS * h * 3)
        .zip(blocks.depth_m.par_chunks_mut(BLOCK_COLUMNS * h))
        .zip(blocks.semantic.par_chunks_mut(BLOCK_COLUMNS * h))
        .enumerate()
        .for_each_init(
            ColumnScratch::default,
            |scratch, (block, ((rgb, depth), semantic))| {
                for du in 0..BLOCK_COLUMNS.min(w - block * BLOCK_COLUMNS) {
                    let u = block * BLOCK_COLUMNS + du;
                    let a = (u as f64 + 0.5 - cx) / f;
                    let stretch = (1.0 + a * a).sqrt();
                    let per_stretch = 1.0 / stretch;
                    let dir = (forward - left * a) * per_stretch;
                    column_spans(
                        dir,
                        DRAW_DISTANCE_M,
                        bins.candidates(u),
                        prisms,
                        bins.frames(),
                        &mut scratch.spans,
                    );
                    let hits = &mut scratch.hits;
                    hits.cast(&rows, &scratch.spans, prisms, mz, stretch);
                    let column = BlockColumn {
                        rgb,
                        depth,
                        semantic,
                        column: du,
                    };
                    palette.draw(column, &scratch.spans, hits, origin, dir, per_stretch);
                }
            },
        );

    out.rgb
        .par_chunks_mut(w * 3)
        .zip(out.depth_m.par_chunks_mut(w))
        .zip(out.semantic.par_chunks_mut(w))
        .enumerate()
        .for_each(|(v, ((rgb, depth), semantic))| {
            // Row `v` of each block, one block after another.
            const N: usize = BLOCK_COLUMNS;
            let blocks_rgb = blocks.rgb[3 * N * v..].chunks(3 * N * h);
            for (to, from) in rgb.chunks_mut(3 * N).zip(blocks_rgb) {
                copy_run::<_, { 3 * N }>(to, &from[..to.len()]);
            }
            let blocks_depth = blocks.depth_m[N * v..].chunks(N * h);
            for (to, from) in depth.chunks_mut(N).zip(blocks_depth) {
                copy_run::<_, N>(to, &from[..to.len()]);
            }
            let blocks_semantic = blocks.semantic[N * v..].chunks(N * h);
            for (to, from) in semantic.chunks_mut(N).zip(blocks_semantic) {
                copy_run::<_, N>(to, &from[..to.len()]);
            }
        });
    BLOCKS.set(blocks);
}

/// What a view's pixels are drawn with, worked out once a view.
struct Palette<'a> {
    lighting: Lighting,
    /// The colour and class of each ground surface, by its code (every `u8`: no bounds
    /// check).
    ground_px: [([u8; 3], u8); 256],
    /// The sky's colour in each row.
    sky: Vec<[u8; 3]>,
    ground: &'a GroundMap,
    prisms: &'a [Prism],
}

/// One column of a block of the image's buffers (row-major within the block).
struct BlockColumn<'a> {
    rgb: &'a mut [u8],
    depth: &'a mut [f32],
    semantic: &'a mut [u8],
    column: usize,
}

impl BlockColumn<'_> {
    /// Writes the pixels of the rows from `from` on, one an item of `items` (a ray's distance,
    /// or a row's sky): `pixel(item)` gives each its colour, depth and class. The block's rows
    /// are walked as chunks of its width, so the column's three writes need no bounds check
    /// each (and the zipped slices are walked by one index).
    #[inline]
    fn put_run<T: Copy>(&mut self, from: usize, items: &[T], mut pixel: impl FnMut(T) -> Pixel) {
        const W: usize = BLOCK_COLUMNS;
        let column = self.column;
        assert!(column < W, "column {column} in a block of {W}");
        let to = from + items.len();
        let rgb = self.rgb[3 * W * from..3 * W * to].chunks_exact_mut(3 * W);
        let depth = self.depth[W * from..W * to].chunks_exact_mut(W);
        let semantic = self.semantic[W * from..W * to].chunks_exact_mut(W);
        for (((rgb, depth), semantic), &item) in rgb.zip(depth).zip(semantic).zip(items) {
            let (color, d, c) = pixel(item);
            rgb[3 * column..3 * column + 3].copy_from_slice(&color);
            depth[column] = d;
            semantic[column] = c;
        }
    }
}

/// A pixel's colour, depth (m) and class.
type Pixel = ([u8; 3], f32, u8);

impl Palette<'_> {
    /// Draws a column's hits, run by run of rays that ended on the same face (one colour and
    /// class, worked out once), on the ground (looked up pixel by pixel) or on nothing.
    fn draw(
        &self,
        mut out: BlockColumn,
        spans: &[Span],
        hits: &ColumnHits,
        origin: Vec2,
        dir: Vec2,
        per_stretch: f64,
    ) {
        let (t, ends) = (&hits.t[..], &hits.end[..]);
        let mut start = 0;
        while start < ends.len() {
            let end = ends[start];
            let stop = start + 1 + run_length(&ends[start + 1..], end);
            let t = &t[start..stop];
            if let Some((span, side)) = end.span() {
                let span = &spans[span];
                let p = &self.prisms[span.prism as usize];
                let light = self.lighting.light(side.then_some(span.normal));
                let shade = |x: u8| (x as f64 * light).min(255.0) as u8;
                let color = [shade(p.color[0]), shade(p.color[1]), shade(p.color[2])];
                out.put_run(start, t, |t| (color, (t * per_stretch) as f32, p.class));
            } else if end == RayEnd::GROUND {
                let ground = self.ground.ray(origin, dir);
                out.put_run(start, t, |t| {
                    let (color, c) = self.ground_px[usize::from(ground.surface_code(t))];
                    (color, (t * per_stretch) as f32, c)
                });
            } else {
                out.put_run(start, &self.sky[start..stop], |sky| {
                    (sky, SKY_DEPTH_M, class::SKY)
                });
            }
            start = stop;
        }
    }
}

/// How many of `ends` from the first on are `end`: eight compared at once (vector
/// comparisons), then one by one.
#[inline]
fn run_length(ends: &[RayEnd], end: RayEnd) -> usize {
    let eights = ends.chunks_exact(8);
    let mut n = 0;
    for eight in eights {
        if eight != [end; 8] {
            break;
        }
        n += 8;
    }
    n + ends[n..].iter().take_while(|&&e| e == end).count()
}

/// Copies a block's row out: `N` values at once for a whole block's width (moves the
/// compiler writes in place, not a call to `memcpy` for a few dozen bytes).
#[inline]
fn copy_run<T: Copy, const N: usize>(to: &mut [T], from: &[T]) {
    match (<&mut [T; N]>::try_from(&mut *to), <&[T; N]>::try_from(from)) {
        (Ok(to), Ok(from)) => *to = *from,
        _ => to.copy_from_slice(from),
    }
}

/// Columns cast together into one block of the buffers (a block's rows are short runs the
/// copy-out reads whole).
const BLOCK_COLUMNS: usize = 16;

/// The pixels of a frame, block by block of columns.
#[derive(Default)]
struct Blocks {
    rgb: Vec<u8>,
    depth_m: Vec<f32>,
    semantic: Vec<u8>,
}

thread_local! {
    /// The blocks of the last frame drawn on this thread (reused: no allocation per frame).
    static BLOCKS: std::cell::Cell<Blocks> = std::cell::Cell::new(Blocks::default());
}

/// A worker's buffers for one column at a time.
#[derive(Default)]
struct ColumnScratch {
    spans: Vec<Span>,
    hits: ColumnHits,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_as_long_as_its_ends_are_the_same() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..2000 {
            // Runs of every length against every kind of end, up to a column's length.
            let len = rng.random_range(0..40);
            let pick = |rng: &mut rand_chacha::ChaCha8Rng| match rng.random_range(0..3) {
                0 => RayEnd::GROUND,
                1 => RayEnd::NOTHING,
                _ => RayEnd::on_span(rng.random_range(0..2), rng.random_bool(0.5)),
            };
            let end = pick(&mut rng);
            let same = rng.random_range(0..=len);
            let mut ends = vec![end; same];
            ends.extend((same..len).map(|_| pick(&mut rng)));
            let naive = ends.iter().take_while(|&&e| e == end).count();
            assert_eq!(run_length(&ends, end), naive, "{ends:?}");
        }
    }

    #[test]
    fn shifts_are_seeded_within_transfusers_ranges_and_move_the_pose_sideways() {
        let shifts: Vec<CameraShift> = (0..400)
            .step_by(5)
            .map(|s| CameraShift::draw(3, s))
            .collect();
        assert_eq!(
            shifts,
            (0..400)
                .step_by(5)
                .map(|s| CameraShift::draw(3, s))
                .collect::<Vec<_>>()
        );
        assert_ne!(CameraShift::draw(3, 5), CameraShift::draw(4, 5));
        assert!(shifts.iter().all(|s| s.left_m.abs() <= AUGMENT_MAX_SHIFT_M
            && s.yaw_rad.abs() <= AUGMENT_MAX_TURN_DEG.to_radians()));
        // Spread over the ranges, both signs.
        assert!(shifts.iter().any(|s| s.left_m > 0.5) && shifts.iter().any(|s| s.left_m < -0.5));
        assert!(
            shifts.iter().any(|s| s.yaw_rad > 0.05) && shifts.iter().any(|s| s.yaw_rad < -0.05)
        );
        // Heading north, a shift to the left is towards -x.
        let pose = Pose2 {
            position: Vec2::new(10.0, 20.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        let moved = CameraShift {
            left_m: 1.0,
            yaw_rad: 0.1,
        }
        .apply(pose);
        assert!((moved.position.x - 9.0).abs() < 1e-12 && (moved.position.y - 20.0).abs() < 1e-12);
        assert!((moved.yaw_rad - pose.yaw_rad - 0.1).abs() < 1e-12);
    }
}
