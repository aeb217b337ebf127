//! Traffic around the ego: instead of over the whole town, the background vehicles and
//! pedestrians live within a radius of the ego, as many as the town's count puts on the lanes
//! (or sidewalks) within it. Those that fall beyond the radius are removed, and replacements
//! start between [`CLEAR_OF_EGO_M`] and the radius, out of what the ego's sensors read.
//! SUMO's step costs about as much per vehicle far away as near, so this keeps what the ego
//! sees while SUMO simulates a fraction of the town (docs/traffic.md has the figures).

use std::collections::BTreeSet;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use mvdata_sim::geometry::{Vec2, arc_lengths};

/// Replacements start no nearer the ego than this, m: beyond the 85 m within which the
/// recorder reads road users (its LiDAR's range; the camera draws only those it reads), so
/// nobody appears out of nothing in a recorded frame.
pub const CLEAR_OF_EGO_M: f64 = 100.0;
/// Road users are removed once farther than the radius plus this, m (one that started at the
/// radius is not removed at once).
pub const REMOVE_MARGIN_M: f64 = 25.0;
/// The smallest radius that leaves room to start replacements beyond [`CLEAR_OF_EGO_M`], m.
pub const MIN_RADIUS_M: f64 = CLEAR_OF_EGO_M + 50.0;
/// The radius measured to keep the density the ego sees in generated grid towns (within
/// 100 m of it, over seeds 300-309 in 100 s drives, 8.5 % fewer vehicles and 7.4 % more
/// people than town-wide), m. Traffic around the ego is an option, not the default: on real
/// nets the same process puts 20 % fewer to 70 % more vehicles round the ego than the
/// town-wide fleet does (docs/traffic.md).
pub const GRID_TOWN_RADIUS_M: f64 = 150.0;
/// `radius_m` if it is 0 (the whole town) or at least [`MIN_RADIUS_M`].
pub fn check_radius(radius_m: f64) -> crate::Result<f64> {
    if radius_m == 0.0 || radius_m >= MIN_RADIUS_M {
        Ok(radius_m)
    } else {
        Err(crate::TrafficError::BadTrafficRadius(radius_m))
    }
}

/// No start is nearer either end of its lane than this share of its length.
const END_SHARE: f64 = 0.05;
/// Random trips that estimate where a town-wide fleet is ([`occupancy`]).
pub(crate) const OCCUPANCY_TRIPS: usize = 256;

/// Of the fleet's road users read near the ego (id and position), the ones to keep (within
/// the radius and [`REMOVE_MARGIN_M`]) and how many of them are within the radius itself (the
/// count the target is for: replacements start within the radius).
pub(crate) fn keep_near(
    near: impl IntoIterator<Item = (String, Vec2)>,
    ego: Vec2,
    radius_m: f64,
) -> (BTreeSet<String>, usize) {
    let mut within = 0;
    let keep = near
        .into_iter()
        .filter_map(|(id, p)| {
            let d = p.distance(ego);
            within += usize::from(d <= radius_m);
            (d <= radius_m + REMOVE_MARGIN_M).then_some(id)
        })
        .collect();
    (keep, within)
}

/// The lanes (or sidewalks) a fleet starts from, each as its centre-line, with how many of
/// the town-wide fleet are on it on average (its weight).
#[derive(Debug)]
pub(crate) struct Places {
    shapes: Vec<Vec<Vec2>>,
    cumulative: Vec<Vec<f64>>,
    weights: Vec<f64>,
}

/// Where starts are drawn: a ring round a centre, with each place's weight in it.
#[derive(Debug)]
pub(crate) struct Ring {
    centre: Vec2,
    clear_m: f64,
    radius_m: f64,
    weights: Vec<f64>,
    total: f64,
}

/// A start: the place's index and how far along it, as a share of its length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Start {
    pub index: usize,
    pub share: f64,
}

impl Places {
    /// Places weighted by their length (a fleet spread evenly over them).
    pub(crate) fn new(shapes: Vec<Vec<Vec2>>) -> Places {
        let cumulative: Vec<Vec<f64>> = shapes.iter().map(|s| arc_lengths(s)).collect();
        let weights = cumulative
            .iter()
            .map(|c| c.last().copied().unwrap_or(0.0))
            .collect();
        Places {
            shapes,
            cumulative,
            weights,
        }
    }

    /// The places' lengths, m.
    pub(crate) fn lengths_m(&self) -> Vec<f64> {
        self.cumulative
            .iter()
            .map(|c| c.last().copied().unwrap_or(0.0))
            .collect()
    }

    /// The same places with these weights (the town-wide fleet's occupancy: [`occupancy`]).
    pub(crate) fn weighted(mut self, weights: Vec<f64>) -> Places {
        if weights.len() == self.weights.len() && weights.iter().sum::<f64>() > 0.0 {
            self.weights = weights;
        }
        self
    }

    /// The share of the places' weight that lies within `radius_m` of `centre` (each place's
    /// weight spread evenly along it).
    pub(crate) fn share_within(&self, centre: Vec2, radius_m: f64) -> f64 {
        let total: f64 = self.weights.iter().sum();
        if total <= 0.0 {
            return 0.0;
        }
        let within: f64 = (0..self.shapes.len())
            .map(|i| self.weight_per_m(i) * length_within(&self.shapes[i], centre, radius_m))
            .sum();
        within / total
    }

    fn weight_per_m(&self, i: usize) -> f64 {
        let length_m = self.cumulative[i].last().copied().unwrap_or(0.0);
        if length_m > 0.0 {
            self.weights[i] / length_m
        } else {
            0.0
        }
    }

    /// The ring between `clear_m` and `radius_m` of `centre`, with each place's weight in it
    /// (for the starts of one upkeep: the ego does not move in between).
    pub(crate) fn ring(&self, centre: Vec2, clear_m: f64, radius_m: f64) -> Ring {
        let weights: Vec<f64> = (0..self.shapes.len())
            .map(|i| {
                let s = &self.shapes[i];
                let ring_m = length_within(s, centre, radius_m) - length_within(s, centre, clear_m);
                self.weight_per_m(i) * ring_m.max(0.0)
            })
            .collect();
        Ring {
            centre,
            clear_m,
            radius_m,
            total: weights.iter().sum(),
            weights,
        }
    }

    /// The point `at_m` along place `index`.
    pub(crate) fn point(&self, index: usize, at_m: f64) -> Vec2 {
        mvdata_sim::geometry::point_at(&self.shapes[index], &self.cumulative[index], at_m).0
    }

    /// Place `index` as a walk takes it ([`crate::drift::Walk::through`]): its index, its two
    /// ends and its length, m.
    pub(crate) fn ends(&self, index: usize) -> (usize, [Vec2; 2], f64) {
        let length_m = self.cumulative[index].last().copied().unwrap_or(0.0);
        (
            index,
            [self.point(index, 0.0), self.point(index, length_m)],
            length_m,
        )
    }

    /// A random start in `ring`, distributed as the places' weight there; `None` when no
    /// place reaches into it.
    pub(crate) fn pick(&self, ring: &Ring, rng: &mut ChaCha8Rng) -> Option<Start> {
        let Ring {
            centre,
            clear_m,
            radius_m,
            ref weights,
            total,
        } = *ring;
        if total <= 0.0 {
            return None;
        }
        let mut left = rng.random_range(0.0..total);
        let index = weights
            .iter()
            .position(|&w| {
                left -= w;
                left < 0.0
            })
            .unwrap_or(weights.len() - 1);
        let (shape, cumulative) = (&self.shapes[index], &self.cumulative[index]);
        let length_m = *cumulative.last()?;
        // Uniform over the stretches of the place in the ring, away from its ends.
        let (first_m, last_m) = (END_SHARE * length_m, (1.0 - END_SHARE) * length_m);
        let stretches: Vec<(f64, f64)> =
            ring_stretches(shape, cumulative, centre, clear_m, radius_m)
                .into_iter()
                .map(|(a, b)| (a.max(first_m), b.min(last_m)))
                .filter(|(a, b)| b > a)
                .collect();
        let total_m: f64 = stretches.iter().map(|(a, b)| b - a).sum();
        if total_m <= 0.0 {
            return None;
        }
        let mut left_m = rng.random_range(0.0..total_m);
        let &(a, b) = stretches.iter().find(|(a, b)| {
            let fits = left_m < b - a;
            if !fits {
                left_m -= b - a;
            }
            fits
        })?;
        Some(Start {
            index,
            share: (a + left_m.min(b - a)) / length_m,
        })
    }
}

/// The stretches of a polyline (from and to, as arc lengths) between `clear_m` and `radius_m`
/// of `centre`.
fn ring_stretches(
    shape: &[Vec2],
    cumulative: &[f64],
    centre: Vec2,
    clear_m: f64,
    radius_m: f64,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (i, w) in shape.windows(2).enumerate() {
        let length_m = cumulative[i + 1] - cumulative[i];
        let Some((a, b)) = inside(w[0], w[1], centre, radius_m) else {
            continue;
        };
        // Inside the radius, less what is inside the clear circle: up to two pieces.
        let pieces = match inside(w[0], w[1], centre, clear_m) {
            Some((c, d)) => vec![(a, c.min(b)), (d.max(a), b)],
            None => vec![(a, b)],
        };
        for (t0, t1) in pieces.into_iter().filter(|(t0, t1)| t1 > t0) {
            out.push((cumulative[i] + t0 * length_m, cumulative[i] + t1 * length_m));
        }
    }
    out
}

/// The part of segment `a`-`b` inside the circle of `radius_m` round `centre`, as the
/// segment's parameters `t0 < t1` in [0, 1]; `None` when it does not enter it.
fn inside(a: Vec2, b: Vec2, centre: Vec2, radius_m: f64) -> Option<(f64, f64)> {
    // |a + t d - c|^2 = r^2, clipped to [0, 1].
    let (a, d) = (a - centre, b - a);
    let len2 = d.dot(d);
    if len2 <= 0.0 {
        return None;
    }
    let half_b = a.dot(d) / len2;
    let disc = half_b * half_b - (a.dot(a) - radius_m * radius_m) / len2;
    if disc <= 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (t0, t1) = ((-half_b - root).max(0.0), (-half_b + root).min(1.0));
    (t1 > t0).then_some((t0, t1))
}

/// How many of a town-wide fleet are on each place on average, up to a common factor: the
/// fleet makes trips between random places, and spends on each place of a trip its share of
/// the trip's length. Estimated from `trips` random trips; `trip(from, to)` gives the places a
/// trip passes (empty: none). Places on many routes (a town's middle) weigh more than their
/// length; an even spread by length puts a fifth too few vehicles around an ego there.
pub(crate) fn occupancy<E>(
    lengths_m: &[f64],
    trips: usize,
    rng: &mut ChaCha8Rng,
    mut trip: impl FnMut(usize, usize) -> Result<Vec<usize>, E>,
) -> Result<Vec<f64>, E> {
    let mut weights = vec![0.0; lengths_m.len()];
    if lengths_m.len() < 2 {
        return Ok(weights);
    }
    for _ in 0..trips {
        let from = rng.random_range(0..lengths_m.len());
        let to = rng.random_range(0..lengths_m.len());
        if from == to {
            continue;
        }
        let places = trip(from, to)?;
        let trip_m: f64 = places.iter().map(|&i| lengths_m[i]).sum();
        if trip_m <= 0.0 {
            continue;
        }
        for &i in &places {
            weights[i] += lengths_m[i] / trip_m;
        }
    }
    Ok(weights)
}

/// The length of a polyline that lies within `radius_m` of `centre`, m.
pub(crate) fn length_within(shape: &[Vec2], centre: Vec2, radius_m: f64) -> f64 {
    shape
        .windows(2)
        .filter_map(|w| {
            inside(w[0], w[1], centre, radius_m).map(|(t0, t1)| (t1 - t0) * w[0].distance(w[1]))
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_sim::geometry::point_at;
    use rand::SeedableRng;

    fn line(from: (f64, f64), to: (f64, f64)) -> Vec<Vec2> {
        vec![Vec2::new(from.0, from.1), Vec2::new(to.0, to.1)]
    }

    #[test]
    fn the_length_within_a_circle_is_the_chord_inside_it() {
        let c = Vec2::new(0.0, 0.0);
        // Through the centre: the diameter; 6 m off it: a chord of 2 * 8 m.
        assert!((length_within(&line((-50.0, 0.0), (50.0, 0.0)), c, 10.0) - 20.0).abs() < 1e-9);
        assert!((length_within(&line((-50.0, 6.0), (50.0, 6.0)), c, 10.0) - 16.0).abs() < 1e-9);
        // Starting inside: only the part inside; wholly outside or inside.
        assert!((length_within(&line((0.0, 0.0), (50.0, 0.0)), c, 10.0) - 10.0).abs() < 1e-9);
        assert_eq!(length_within(&line((20.0, 0.0), (50.0, 0.0)), c, 10.0), 0.0);
        assert!((length_within(&line((1.0, 1.0), (4.0, 5.0)), c, 10.0) - 5.0).abs() < 1e-9);
        // A polyline sums its segments: an L of two 30 m legs from the centre.
        let l = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(30.0, 0.0),
            Vec2::new(30.0, 30.0),
        ];
        assert!((length_within(&l, c, 20.0) - 20.0).abs() < 1e-9);
        assert!((length_within(&l, c, 50.0) - 60.0).abs() < 1e-9);
    }

    #[test]
    fn starts_lie_in_the_ring_and_spread_over_its_places() {
        // Two long roads through the centre and one that never comes within the ring.
        let places = Places::new(vec![
            line((-400.0, 0.0), (400.0, 0.0)),
            line((0.0, -400.0), (0.0, 400.0)),
            line((-400.0, 900.0), (400.0, 900.0)),
        ]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let centre = Vec2::new(0.0, 0.0);
        let mut per_place = [0usize; 3];
        let ring = places.ring(centre, 100.0, 250.0);
        for _ in 0..400 {
            let start = places.pick(&ring, &mut rng).expect("a start");
            let shape = &places.shapes[start.index];
            let (p, _) = point_at(shape, &places.cumulative[start.index], start.share * 800.0);
            let d = p.distance(centre);
            assert!((100.0..=250.0).contains(&d), "a start {d} m from the ego");
            per_place[start.index] += 1;
        }
        assert_eq!(per_place[2], 0);
        assert!(per_place[0] > 150 && per_place[1] > 150, "{per_place:?}");
        // Of the 2.4 km of lane, 1 km lies within 250 m of the centre.
        assert!((places.share_within(centre, 250.0) - 1000.0 / 2400.0).abs() < 1e-9);
        // Weighted, a place that takes the whole weight takes every start.
        let places = places.weighted(vec![0.0, 1.0, 0.0]);
        let ring = places.ring(centre, 100.0, 250.0);
        for _ in 0..50 {
            let start = places.pick(&ring, &mut rng).unwrap();
            assert_eq!(start.index, 1);
        }
        assert!((places.share_within(centre, 250.0) - 500.0 / 800.0).abs() < 1e-9);
        // Nothing reaches a ring far from every place.
        assert!(
            places
                .pick(
                    &places.ring(Vec2::new(5000.0, 5000.0), 100.0, 250.0),
                    &mut rng
                )
                .is_none()
        );
    }
}

#[cfg(test)]
mod occupancy_tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_place_every_trip_passes_weighs_more_than_its_length() {
        // Four 100 m arms round a 100 m hub (4): every trip between two arms passes the hub.
        let lengths_m = [100.0, 100.0, 100.0, 100.0, 100.0];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let weights = occupancy::<()>(&lengths_m, 400, &mut rng, |from, to| {
            Ok(if from == 4 || to == 4 {
                vec![from, to]
            } else {
                vec![from, 4, to]
            })
        })
        .unwrap();
        let arm = weights[..4].iter().sum::<f64>() / 4.0;
        assert!(weights[4] > 1.4 * arm, "hub {} arm {arm}", weights[4]);
        // Each trip hands out one unit of weight.
        let trips = weights.iter().sum::<f64>();
        assert!(trips > 300.0 && trips <= 400.0, "{trips}");
    }
}
