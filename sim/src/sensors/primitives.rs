//! The primitives the sensors see: a ground cell's surface (`Surface`), the tiled ground map
//! of those cells (`GroundMap`), and the prisms (boxes with a height range) that every
//! building, road user, post and prop is drawn as. `world.rs` assembles an episode's world
//! from them; `shapes.rs` and `props.rs` make road users and street furniture of them.

use crate::Pose2;
use crate::geometry::{Vec2, offset_polyline};

use mvdata_schemas::carla::class;

/// Cell size of the ground map, m.
pub const GROUND_CELL_M: f64 = 0.1;
/// Ground-map tile side in cells (a tile is 25.6 m square).
const TILE_CELLS: usize = 256;
/// A tile's cells, row by row.
type Tile = Box<[u8; TILE_CELLS * TILE_CELLS]>;

/// What covers a ground cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Surface {
    Ground = 0,
    Road = 1,
    Sidewalk = 2,
    LineWhite = 3,
    LineYellow = 4,
    LineWhiteDashed = 5,
    LineYellowDashed = 6,
    /// A bike-only lane (CARLA's class: road).
    BikeLane = 7,
    /// A rail-only lane: tram or railway track.
    Rail = 8,
    /// A pedestrian crossing's stripes (CARLA's class: road line).
    Crosswalk = 9,
}

impl Surface {
    /// Every surface, in code order (`ALL[s as usize] == s`).
    pub const ALL: [Surface; 10] = [
        Surface::Ground,
        Surface::Road,
        Surface::Sidewalk,
        Surface::LineWhite,
        Surface::LineYellow,
        Surface::LineWhiteDashed,
        Surface::LineYellowDashed,
        Surface::BikeLane,
        Surface::Rail,
        Surface::Crosswalk,
    ];

    /// The surface of a code (`Surface as u8`): ground for a code no surface has.
    pub fn from_code(c: u8) -> Surface {
        match c {
            1 => Surface::Road,
            2 => Surface::Sidewalk,
            3 => Surface::LineWhite,
            4 => Surface::LineYellow,
            5 => Surface::LineWhiteDashed,
            6 => Surface::LineYellowDashed,
            7 => Surface::BikeLane,
            8 => Surface::Rail,
            9 => Surface::Crosswalk,
            _ => Surface::Ground,
        }
    }

    /// The CARLA class id of the surface.
    pub fn class(self) -> u8 {
        match self {
            Surface::Ground => class::GROUND,
            Surface::Road | Surface::BikeLane => class::ROAD,
            Surface::Sidewalk => class::SIDEWALK,
            Surface::Rail => class::RAIL_TRACK,
            Surface::LineWhite
            | Surface::LineYellow
            | Surface::LineWhiteDashed
            | Surface::LineYellowDashed
            | Surface::Crosswalk => class::ROAD_LINE,
        }
    }

    /// A painted line that may be crossed (dashed).
    pub fn is_dashed_line(self) -> bool {
        matches!(self, Surface::LineWhiteDashed | Surface::LineYellowDashed)
    }

    /// Any painted line.
    pub fn is_line(self) -> bool {
        self.class() == class::ROAD_LINE
    }
}

/// A tiled raster of surfaces; tiles exist only where something other than ground is.
#[derive(Debug, Clone)]
pub struct GroundMap {
    origin: Vec2,
    tiles_x: usize,
    tiles_y: usize,
    /// The map's size in cells, as floats (a point is compared with it before its cell is
    /// worked out).
    cells_x: f64,
    cells_y: f64,
    tiles: Vec<Option<Tile>>,
}

/// A ray's points on the ground map (`GroundMap::ray`).
#[derive(Debug, Clone, Copy)]
pub struct GroundRay<'a> {
    /// The map's tiles, tiles a row and size in cells (copied out of the map: kept in
    /// registers along a column's lookups).
    tiles: &'a [Option<Tile>],
    tiles_x: usize,
    cells: Vec2,
    /// The ray's origin and its step per metre, in cells from the map's corner.
    from: Vec2,
    step: Vec2,
}

impl GroundRay<'_> {
    /// The code of the surface `t` metres along the ray (`GroundMap::surface_code`).
    #[inline]
    pub fn surface_code(&self, t: f64) -> u8 {
        match cell_at(self.from + self.step * t, self.cells) {
            Some((cx, cy)) => tile_cell(self.tiles, self.tiles_x, cx, cy),
            None => Surface::Ground as u8,
        }
    }
}

/// The cell a point lies in, from its place in cells from the map's corner, if within the
/// map's `cells` (never for NaN; `&`, not `&&`: the four comparisons at once). Within the map
/// truncation equals floor (and avoids a libm call), and the cell fits in a `u32`, whose
/// conversion is a few instructions where a `usize`'s is a dozen.
#[inline]
fn cell_at(at: Vec2, cells: Vec2) -> Option<(usize, usize)> {
    ((at.x >= 0.0) & (at.y >= 0.0) & (at.x < cells.x) & (at.y < cells.y))
        .then_some((at.x as u32 as usize, at.y as u32 as usize))
}

/// The code of a cell of the map (a tile of `tiles`, `tiles_x` a row), ground in a tile that
/// was never painted.
#[inline]
fn tile_cell(tiles: &[Option<Tile>], tiles_x: usize, cx: usize, cy: usize) -> u8 {
    let tile = (cy / TILE_CELLS) * tiles_x + cx / TILE_CELLS;
    match &tiles[tile] {
        Some(cells) => cells[(cy % TILE_CELLS) * TILE_CELLS + cx % TILE_CELLS],
        None => Surface::Ground as u8,
    }
}

impl GroundMap {
    pub(crate) fn new(min: Vec2, max: Vec2) -> GroundMap {
        let tile_m = TILE_CELLS as f64 * GROUND_CELL_M;
        let tiles_x = ((max.x - min.x) / tile_m).ceil().max(1.0) as usize;
        let tiles_y = ((max.y - min.y) / tile_m).ceil().max(1.0) as usize;
        GroundMap {
            origin: min,
            tiles_x,
            tiles_y,
            cells_x: (tiles_x * TILE_CELLS) as f64,
            cells_y: (tiles_y * TILE_CELLS) as f64,
            tiles: vec![None; tiles_x * tiles_y],
        }
    }

    #[inline]
    fn cell(&self, p: Vec2) -> Option<(usize, usize)> {
        cell_at(
            (p - self.origin) * (1.0 / GROUND_CELL_M),
            Vec2::new(self.cells_x, self.cells_y),
        )
    }

    /// The surface at a point (ground outside the map).
    #[inline]
    pub fn surface(&self, p: Vec2) -> Surface {
        Surface::from_code(self.surface_code(p))
    }

    /// The code of the surface at a point (`Surface as u8`; an index into `Surface::ALL` and
    /// the tables the sensors build from it).
    #[inline]
    pub fn surface_code(&self, p: Vec2) -> u8 {
        match self.cell(p) {
            Some((cx, cy)) => tile_cell(&self.tiles, self.tiles_x, cx, cy),
            None => Surface::Ground as u8,
        }
    }

    /// The surface codes along a ray from `origin` in direction `dir`: the ray's points are
    /// worked out in cells from the map's corner (its origin and direction scaled once), not
    /// each in the world's frame and then moved (the same cells but where a point lies within
    /// a rounding error of a cell's edge).
    pub fn ray(&self, origin: Vec2, dir: Vec2) -> GroundRay<'_> {
        let per_cell = 1.0 / GROUND_CELL_M;
        GroundRay {
            tiles: &self.tiles,
            tiles_x: self.tiles_x,
            cells: Vec2::new(self.cells_x, self.cells_y),
            from: (origin - self.origin) * per_cell,
            step: dir * per_cell,
        }
    }

    pub(crate) fn set(&mut self, cx: usize, cy: usize, s: Surface, only_over: Option<Surface>) {
        let tile = (cy / TILE_CELLS) * self.tiles_x + cx / TILE_CELLS;
        let cells =
            self.tiles[tile].get_or_insert_with(|| Box::new([0u8; TILE_CELLS * TILE_CELLS]));
        let cell = &mut cells[(cy % TILE_CELLS) * TILE_CELLS + cx % TILE_CELLS];
        if only_over.is_none_or(|o| *cell == o as u8) {
            *cell = s as u8;
        }
    }

    /// The cells of a polygon's bounding box (clamped to the map) and its orientation (1 for
    /// counter-clockwise, so "inside" is the same side of every edge); none for fewer than three
    /// corners.
    fn polygon_cells(&self, poly: &[Vec2]) -> Option<PolygonCells> {
        if poly.len() < 3 {
            return None;
        }
        let (mut lo, mut hi) = (Vec2::new(f64::MAX, f64::MAX), Vec2::new(f64::MIN, f64::MIN));
        for p in poly {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let area: f64 = poly
            .iter()
            .zip(poly.iter().cycle().skip(1))
            .map(|(a, b)| a.x * b.y - b.x * a.y)
            .sum();
        let (x0, y0) = self.cell(lo).or_else(|| self.cell(self.origin))?;
        let x1 = ((hi.x - self.origin.x) / GROUND_CELL_M).floor().max(0.0) as usize;
        let y1 = ((hi.y - self.origin.y) / GROUND_CELL_M).floor().max(0.0) as usize;
        Some(PolygonCells {
            x0,
            y0,
            x1: x1.min(self.tiles_x * TILE_CELLS - 1),
            y1: y1.min(self.tiles_y * TILE_CELLS - 1),
            sign: if area >= 0.0 { 1.0 } else { -1.0 },
        })
    }

    /// Paints a convex polygon (cells whose centre lies inside every edge's half-plane).
    ///
    /// Row by row: the half-planes cut the row's line of cell centres to one interval, worked
    /// out per edge; the cells well inside it are painted at once, and only those within a cell
    /// of its ends are tested edge by edge, as every cell of the bounding box once was (the
    /// same cells: `tests::scanline_fills_the_cells_the_edge_test_fills`).
    pub(crate) fn fill_convex(&mut self, poly: &[Vec2], s: Surface, only_over: Option<Surface>) {
        let Some(PolygonCells {
            x0,
            y0,
            x1,
            y1,
            sign,
        }) = self.polygon_cells(poly)
        else {
            return;
        };
        // The cell column whose centre is at or right of x (may be negative or past the map).
        let origin = self.origin;
        let column_at = |x: f64| ((x - origin.x) / GROUND_CELL_M - 0.5).ceil();
        for cy in y0..=y1 {
            let py = origin.y + (cy as f64 + 0.5) * GROUND_CELL_M;
            // Edge (a, b) keeps sign * ((b.x - a.x)(py - a.y) - (b.y - a.y)(px - a.x)) >= 0:
            // px on one side of where the edge's line crosses the row, or every px or none.
            let (mut from_x, mut to_x) = (f64::NEG_INFINITY, f64::INFINITY);
            let mut none = false;
            for (a, b) in poly.iter().zip(poly.iter().cycle().skip(1)) {
                let rise = sign * (b.y - a.y);
                let run = sign * (b.x - a.x) * (py - a.y);
                if rise == 0.0 {
                    none |= run < 0.0;
                    continue;
                }
                let cross_x = a.x + run / rise;
                if rise > 0.0 {
                    to_x = to_x.min(cross_x);
                } else {
                    from_x = from_x.max(cross_x);
                }
            }
            if none {
                continue;
            }
            // Cells within a cell of either end are tested (both ends, where rounding put them
            // the wrong way round at a vertex); those between are inside.
            let first = column_at(from_x.min(to_x) - GROUND_CELL_M).max(x0 as f64);
            let last = (column_at(from_x.max(to_x) + GROUND_CELL_M) - 1.0).min(x1 as f64);
            if first > last {
                continue;
            }
            let sure_from = column_at(from_x + GROUND_CELL_M);
            let sure_to = column_at(to_x - GROUND_CELL_M) - 1.0;
            for cx in first as usize..=last as usize {
                let c = cx as f64;
                let px = origin.x + (c + 0.5) * GROUND_CELL_M;
                if (c >= sure_from && c <= sure_to) || inside_every_edge(poly, sign, px, py) {
                    self.set(cx, cy, s, only_over);
                }
            }
        }
    }

    /// Paints a band along a polyline between two lateral offsets (left positive).
    pub(crate) fn fill_band(
        &mut self,
        line: &[Vec2],
        left_m: f64,
        right_m: f64,
        s: Surface,
        only_over: Option<Surface>,
    ) {
        let a = offset_polyline(line, left_m);
        let b = offset_polyline(line, right_m);
        for i in 0..line.len().saturating_sub(1) {
            self.fill_convex(&[a[i], a[i + 1], b[i + 1], b[i]], s, only_over);
        }
    }
}

/// Whether (px, py) lies inside the half-plane of every edge of `poly` (`sign` is its
/// orientation, as in `PolygonCells`).
fn inside_every_edge(poly: &[Vec2], sign: f64, px: f64, py: f64) -> bool {
    poly.iter()
        .zip(poly.iter().cycle().skip(1))
        .all(|(a, b)| sign * ((b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x)) >= 0.0)
}

/// The cells a polygon may cover ([`GroundMap::polygon_cells`]).
struct PolygonCells {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
    sign: f64,
}

/// A vertical prism: a rectangular footprint from `z0_m` to `z1_m` above the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prism {
    pub pose: Pose2,
    pub half_length_m: f64,
    pub half_width_m: f64,
    pub z0_m: f64,
    pub z1_m: f64,
    pub class: u8,
    pub color: [u8; 3],
}

impl Prism {
    pub fn new(
        pose: Pose2,
        length_m: f64,
        width_m: f64,
        z: (f64, f64),
        class: u8,
        color: [u8; 3],
    ) -> Prism {
        Prism {
            pose,
            half_length_m: length_m / 2.0,
            half_width_m: width_m / 2.0,
            z0_m: z.0,
            z1_m: z.1,
            class,
            color,
        }
    }

    /// Largest distance of the footprint from its centre, m.
    pub fn radius_m(&self) -> f64 {
        self.half_length_m.hypot(self.half_width_m)
    }
}

/// A 2 m cube standing at a point, class 10 (the sensors' tests).
#[cfg(test)]
pub(crate) fn cube_at(x: f64, y: f64) -> Prism {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The cells of the bounding box whose centre passes every edge's test.
    fn edge_test_fill(map: &mut GroundMap, poly: &[Vec2], s: Surface) {
        let PolygonCells {
            x0,
            y0,
            x1,
            y1,
            sign,
        } = map.polygon_cells(poly).unwrap();
        for cy in y0..=y1 {
            let py = map.origin.y + (cy as f64 + 0.5) * GROUND_CELL_M;
            for cx in x0..=x1 {
                let px = map.origin.x + (cx as f64 + 0.5) * GROUND_CELL_M;
                if inside_every_edge(poly, sign, px, py) {
                    map.set(cx, cy, s, None);
                }
            }
        }
    }

    #[test]
    fn scanline_fills_the_cells_the_edge_test_fills() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (min, max) = (Vec2::new(-3.0, 2.0), Vec2::new(47.0, 40.0));
        let mut filled = 0;
        for case in 0..3000 {
            // Triangles and quads, some sliver-thin or self-crossing (a band's quad on a tight
            // bend), some on cell centres exactly, some reaching off the map.
            let n = 3 + case % 2;
            let centre = Vec2::new(rng.random_range(-5.0..50.0), rng.random_range(0.0..42.0));
            let reach = if case % 7 == 0 { 0.05 } else { 6.0 };
            let poly: Vec<Vec2> = (0..n)
                .map(|_| {
                    let p = centre
                        + Vec2::new(
                            rng.random_range(-reach..reach),
                            rng.random_range(-reach..reach),
                        );
                    if case % 5 == 0 {
                        // Onto cell centres and cell edges.
                        let snap = |v: f64, o: f64| o + (((v - o) / 0.05).round() * 0.05);
                        Vec2::new(snap(p.x, min.x), snap(p.y, min.y))
                    } else {
                        p
                    }
                })
                .collect();
            let (mut fast, mut slow) = (GroundMap::new(min, max), GroundMap::new(min, max));
            fast.fill_convex(&poly, Surface::Road, None);
            edge_test_fill(&mut slow, &poly, Surface::Road);
            assert_eq!(fast.tiles, slow.tiles, "polygon {poly:?}");
            filled += fast
                .tiles
                .iter()
                .flatten()
                .map(|t| t.iter().filter(|&&c| c != 0).count())
                .sum::<usize>();
        }
        // The cases paint something (not just empty maps compared).
        assert!(filled > 100_000, "{filled} cells");
    }

    #[test]
    fn a_rays_lookups_find_the_surface_at_each_of_its_points() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // A map of two tiles by two with every surface painted in small squares, some tiles
        // left empty; rays from on and off the map in every direction, out beyond its edges.
        let (min, max) = (Vec2::new(-30.0, 12.0), Vec2::new(21.0, 63.0));
        let mut map = GroundMap::new(min, max);
        for _ in 0..400 {
            let c = Vec2::new(rng.random_range(-30.0..-5.0), rng.random_range(12.0..63.0));
            let s = Surface::ALL[rng.random_range(1..Surface::ALL.len())];
            let r = rng.random_range(0.05..2.0);
            let square = [
                c + Vec2::new(-r, -r),
                c + Vec2::new(r, -r),
                c + Vec2::new(r, r),
                c + Vec2::new(-r, r),
            ];
            map.fill_convex(&square, s, None);
        }
        let (mut painted, mut off_map, mut edges) = (0, 0, 0);
        for _ in 0..2000 {
            let origin = Vec2::new(rng.random_range(-40.0..30.0), rng.random_range(0.0..75.0));
            let dir = Vec2::from_heading(rng.random_range(-3.2..3.2));
            let ray = map.ray(origin, dir);
            for _ in 0..50 {
                let t = rng.random_range(0.0..80.0);
                let p = origin + dir * t;
                let (code, at) = (ray.surface_code(t), map.surface_code(p));
                // The two may part only where the point is within a rounding error of a
                // cell's edge (the ray's points are worked out from the map's corner).
                let cell = (p - min) * (1.0 / GROUND_CELL_M);
                let near_edge = [cell.x, cell.y]
                    .iter()
                    .any(|c| (c - c.round()).abs() < 1e-9);
                if code != at {
                    assert!(near_edge, "ray {origin:?} {dir:?} at {t}: {code} vs {at}");
                    edges += 1;
                }
                painted += usize::from(at != Surface::Ground as u8);
                off_map += usize::from(map.cell(p).is_none());
            }
        }
        // The cases meet painted cells and points off the map, and agree all but at edges.
        assert!(
            painted > 1000 && off_map > 10_000,
            "{painted} painted, {off_map} off"
        );
        assert!(edges < 5, "{edges} lookups parted at cell edges");
    }

    #[test]
    fn every_surface_is_at_its_code_and_reads_back_from_it() {
        for (code, s) in Surface::ALL.into_iter().enumerate() {
            assert_eq!(s as usize, code);
            assert_eq!(Surface::from_code(code as u8), s);
        }
        assert_eq!(
            Surface::from_code(Surface::ALL.len() as u8),
            Surface::Ground
        );
    }
}
