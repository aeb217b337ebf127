//! Where a town-wide crowd is as time goes on. The crowd starts spread evenly over the
//! sidewalks and each person walks to a random one; the walks cross the town's middle more
//! often than its edges, so the crowd gathers there (in the generated grid town the people
//! within 150 m of its centre rise from 20 to 34 of 60 in 100 s, seeds 1-10). Traffic around
//! the ego ([`crate::around`]) keeps within its radius the share of the crowd that a town-wide
//! crowd would have there at that time: it follows the crowd through a sample of its walks.

use mvdata_sim::geometry::Vec2;

use crate::around::Places;

/// Walks sampled to follow the crowd.
pub(crate) const DRIFT_WALKS: usize = 1024;

/// A stretch of a walk: along place `place` from `from_m` to `to_m` (either way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Leg {
    pub place: usize,
    pub from_m: f64,
    pub to_m: f64,
}

impl Leg {
    fn length_m(&self) -> f64 {
        (self.to_m - self.from_m).abs()
    }
}

/// One sampled walk: its legs in order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Walk {
    pub legs: Vec<Leg>,
}

impl Walk {
    /// A walk from `from_m` along the first of `places` (each a place's index with its two
    /// ends and length) to `to_m` along the last, through the others whole: each place is left
    /// at its end nearer the next place and entered at its end nearer the one before. `None`
    /// for no places.
    pub(crate) fn through(
        places: &[(usize, [Vec2; 2], f64)],
        from_m: f64,
        to_m: f64,
    ) -> Option<Walk> {
        let first = places.first()?;
        if places.len() == 1 {
            let leg = Leg {
                place: first.0,
                from_m,
                to_m,
            };
            return Some(Walk { legs: vec![leg] });
        }
        // The ends (0: the shape's start, 1: its end) where each pair of places meets.
        let joins: Vec<(usize, usize)> = places
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0].1, w[1].1);
                let mut best = (0, 0);
                for i in 0..2 {
                    for j in 0..2 {
                        if a[i].distance(b[j]) < a[best.0].distance(b[best.1]) {
                            best = (i, j);
                        }
                    }
                }
                best
            })
            .collect();
        let at = |end: usize, length_m: f64| if end == 0 { 0.0 } else { length_m };
        let mut legs = vec![Leg {
            place: first.0,
            from_m,
            to_m: at(joins[0].0, first.2),
        }];
        for (k, p) in places.iter().enumerate().skip(1) {
            let entry = at(joins[k - 1].1, p.2);
            let exit = if k + 1 < places.len() {
                at(joins[k].0, p.2)
            } else {
                to_m
            };
            legs.push(Leg {
                place: p.0,
                from_m: entry,
                to_m: exit,
            });
        }
        Some(Walk { legs })
    }

    /// Where along which place the walk is after `walked_m`; `None` once it has arrived.
    fn after(&self, walked_m: f64) -> Option<(usize, f64)> {
        let mut left_m = walked_m.max(0.0);
        for leg in &self.legs {
            let length_m = leg.length_m();
            if left_m <= length_m {
                let towards = (leg.to_m - leg.from_m).signum();
                return Some((leg.place, leg.from_m + towards * left_m));
            }
            left_m -= length_m;
        }
        None
    }
}

/// How far a crowd has walked along its sidewalks since a time, m, at the pace last seen.
#[derive(Debug)]
pub(crate) struct Walked {
    pub m: f64,
    pace_mps: f64,
    last_s: f64,
}

impl Walked {
    pub(crate) fn since(start_s: f64) -> Walked {
        Walked {
            m: 0.0,
            pace_mps: 0.0,
            last_s: start_s,
        }
    }

    /// Walks on to `now_s` at `pace_mps` if one is seen, else at the last pace seen.
    pub(crate) fn advance(&mut self, now_s: f64, pace_mps: Option<f64>) {
        if let Some(pace_mps) = pace_mps {
            self.pace_mps = pace_mps;
        }
        self.m += self.pace_mps * (now_s - self.last_s);
        self.last_s = now_s;
    }
}

/// A town-wide crowd followed through sampled walks.
#[derive(Debug)]
pub(crate) struct Drift {
    walks: Vec<Walk>,
}

impl Drift {
    pub(crate) fn new(walks: Vec<Walk>) -> Drift {
        Drift { walks }
    }

    /// The share of the crowd within `radius_m` of `centre` once each of it has walked
    /// `walked_m` since it started evenly, where `even_share` is the share an even spread
    /// puts there: that share, plus the share of the sampled walks that are within it now
    /// less those that started within it. A walk that arrived is replaced by one that starts
    /// anywhere (as the town-wide crowd's are): it counts as the even share again. Taking the
    /// change from the even start, not the walks' places alone, keeps the sampling's noise
    /// out of the early spread (nil at the start).
    pub(crate) fn share_within(
        &self,
        places: &Places,
        centre: Vec2,
        radius_m: f64,
        walked_m: f64,
        even_share: f64,
    ) -> f64 {
        if self.walks.is_empty() {
            return even_share;
        }
        // Per walk and upkeep: two points along its legs.
        let within = |(place, at_m): (usize, f64)| {
            f64::from(u8::from(
                places.point(place, at_m).distance(centre) <= radius_m,
            ))
        };
        let moved: f64 = self
            .walks
            .iter()
            .filter_map(|walk| {
                let start = within(walk.after(0.0)?);
                let now = walk.after(walked_m).map_or(even_share, within);
                Some(now - start)
            })
            .sum();
        (even_share + moved / self.walks.len() as f64).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(from: (f64, f64), to: (f64, f64)) -> Vec<Vec2> {
        vec![Vec2::new(from.0, from.1), Vec2::new(to.0, to.1)]
    }

    #[test]
    fn a_walk_leaves_each_place_at_the_end_that_meets_the_next() {
        // Place 0 runs east to (100, 0); place 1 runs from (100, 50) south to it; place 2
        // runs east from (100, 50). A walk along them takes place 1 against its direction.
        let places = Places::new(vec![
            line((0.0, 0.0), (100.0, 0.0)),
            line((100.0, 50.0), (100.0, 0.0)),
            line((100.0, 50.0), (200.0, 50.0)),
        ]);
        let walk = Walk::through(
            &[places.ends(0), places.ends(1), places.ends(2)],
            30.0,
            40.0,
        )
        .unwrap();
        assert_eq!(
            walk.legs,
            vec![
                Leg {
                    place: 0,
                    from_m: 30.0,
                    to_m: 100.0
                },
                Leg {
                    place: 1,
                    from_m: 50.0,
                    to_m: 0.0
                },
                Leg {
                    place: 2,
                    from_m: 0.0,
                    to_m: 40.0
                },
            ]
        );
        // 70 m to the corner, 50 m up place 1 (walked against its direction), then east.
        assert_eq!(walk.after(0.0), Some((0, 30.0)));
        assert_eq!(walk.after(80.0), Some((1, 40.0)));
        assert_eq!(walk.after(130.0), Some((2, 10.0)));
        assert_eq!(walk.after(161.0), None);
        // A walk within one place goes from its start to its end either way.
        let back = Walk::through(&[places.ends(0)], 60.0, 20.0).unwrap();
        assert_eq!(back.after(30.0), Some((0, 30.0)));
        assert_eq!(back.after(41.0), None);
    }

    #[test]
    fn a_crowd_walks_on_at_the_last_pace_seen() {
        let mut walked = Walked::since(10.0);
        walked.advance(12.0, Some(1.5));
        assert!((walked.m - 3.0).abs() < 1e-12);
        // Nobody seen: the last pace.
        walked.advance(14.0, None);
        assert!((walked.m - 6.0).abs() < 1e-12);
        walked.advance(15.0, Some(0.5));
        assert!((walked.m - 6.5).abs() < 1e-12);
    }

    #[test]
    fn the_share_moves_with_the_walks_from_the_even_share() {
        // One road of 1 km; the circle covers its middle 200 m (an even share of 0.2). Two
        // walks: one from 100 m to 600 m, one from 450 m to 900 m.
        let places = Places::new(vec![line((0.0, 0.0), (1000.0, 0.0))]);
        let walks = vec![
            Walk::through(&[places.ends(0)], 100.0, 600.0).unwrap(),
            Walk::through(&[places.ends(0)], 450.0, 900.0).unwrap(),
        ];
        let drift = Drift::new(walks);
        let centre = Vec2::new(500.0, 0.0);
        let share = |walked_m| drift.share_within(&places, centre, 100.0, walked_m, 0.2);
        assert!((share(0.0) - 0.2).abs() < 1e-12);
        // After 60 m the first is still out (at 160 m), the second still in (at 510 m).
        assert!((share(60.0) - 0.2).abs() < 1e-12);
        // After 350 m the first has come in (+1/2), the second gone out (-1/2).
        assert!((share(350.0) - 0.2).abs() < 1e-12);
        // After 470 m the first is in (+1/2); the second has arrived and counts as the even
        // share ((0.2 - 1) / 2).
        assert!((share(470.0) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn walks_through_a_middle_gather_the_crowd_there() {
        // Nine 100 m places in a line, west to east; walks between random ones pass every
        // place between. A circle round the middle three starts with a third of the crowd and
        // holds more after a few minutes' walking; one round an end holds less.
        use rand::{Rng, SeedableRng};
        let places = Places::new(
            (0..9)
                .map(|i| line((100.0 * i as f64, 0.0), (100.0 * (i + 1) as f64, 0.0)))
                .collect(),
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let walks: Vec<Walk> = (0..4000)
            .filter_map(|_| {
                let (from, to) = (rng.random_range(0..9usize), rng.random_range(0..9usize));
                let route: Vec<_> = if from <= to {
                    (from..=to).collect()
                } else {
                    (to..=from).rev().collect()
                };
                let through: Vec<_> = route.iter().map(|&i| places.ends(i)).collect();
                Walk::through(
                    &through,
                    rng.random_range(5.0..95.0),
                    rng.random_range(5.0..95.0),
                )
            })
            .collect();
        let drift = Drift::new(walks);
        let middle = |walked_m| {
            drift.share_within(&places, Vec2::new(450.0, 0.0), 150.0, walked_m, 1.0 / 3.0)
        };
        let end = |walked_m| {
            drift.share_within(&places, Vec2::new(50.0, 0.0), 150.0, walked_m, 2.0 / 9.0)
        };
        assert!((middle(0.0) - 1.0 / 3.0).abs() < 1e-12);
        assert!(middle(150.0) > 0.38, "{}", middle(150.0));
        assert!(end(150.0) < 0.19, "{}", end(150.0));
    }
}
