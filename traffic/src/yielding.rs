//! SUMO's vehicles keep to their lanes and see the ego only in its own: SUMO has it as a box
//! along its lane ([`crate::scene`]), with nothing in the lanes beside or across. A long ego
//! that stands after a turn with its tail over the oncoming lane, or takes a tight curve wide,
//! reaches where SUMO's vehicles do not look, and they drive into it (SUMO's kuehne: a 6.3 m
//! truck swept over an ego that stood; A10KW: the fire truck was hit on a curve and after a
//! right turn). Inside a junction SUMO's crossing traffic sees it no better (A10KW seed 5: cars
//! turning left swept the front of egos that stood in their turn). So each step, a background
//! vehicle whose way along its lanes, as far as it needs to stop and a few metres more, runs
//! into the ego's body as it is now (with a margin) is held to a speed from which it stops
//! short of it, as a driver stops for a truck that swings wide. It is let go once its way is
//! clear. One that stands held while the ego's driver waits for it is removed after
//! [`MUTUAL_WAIT_S`]: each waits for the other (docs/traffic.md).

use std::collections::{BTreeMap, BTreeSet};

use mvdata_sim::Pose2;
use mvdata_sim::boxes::OrientedBox;
use mvdata_sim::geometry::wrap_angle;
use mvdata_sim::lane_paths::LanePaths;
use mvdata_sim::road_map::RoadMap;
use mvdata_sim::scene::NearbyActor;

use crate::background::BACKGROUND_PREFIX;
use crate::error::{Result, TrafficError};
use crate::sumo::Sumo;

/// Background vehicles this near the ego (centre to centre) are checked, m.
pub const YIELD_RADIUS_M: f64 = 40.0;
/// A held vehicle plans to stop with this deceleration, m/s² (SUMO's default car brakes at
/// 4.5 at most).
const STOP_DECEL_MPS2: f64 = 3.0;
/// ... this far short of the ego's body, m.
const STOP_SHORT_M: f64 = 1.0;
/// A vehicle's way is checked this far beyond where it can stop, m.
const LOOK_BEYOND_M: f64 = 8.0;
/// ... in steps of this, m.
const STEP_M: f64 = 0.5;
/// The ego's body is grown by this on every side for the check, m.
const EGO_MARGIN_M: f64 = 0.3;
/// A vehicle heading within this of the ego's heading goes its way, rad.
const SAME_WAY_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// The ego drives, for the vehicles going its way, at this speed or faster, m/s.
const DRIVING_MPS: f64 = 1.0;

/// A held vehicle that stands while the ego's driver waits for it (each for the other) is
/// removed after this long, s: a mutual wait only a jam's removal ends (kuehne seed 83: a 6.3 m
/// truck held beside an ego that stood off its lane after a tight turn, the ego waiting for
/// the truck, until the route timed out).
pub const MUTUAL_WAIT_S: f64 = 10.0;
/// Standing, for the mutual wait: slower than this, m/s.
const STANDING_MPS: f64 = 0.1;

/// The vehicles held for the ego.
#[derive(Debug)]
pub struct Yielding {
    paths: LanePaths,
    held: BTreeSet<String>,
    /// How long the held vehicle the ego waits for has stood, by id, s.
    mutual_s: BTreeMap<String, f64>,
}

impl Yielding {
    pub fn new(map: &RoadMap) -> Yielding {
        Yielding {
            paths: LanePaths::of(map),
            held: BTreeSet::new(),
            mutual_s: BTreeMap::new(),
        }
    }

    /// How far along its way `other` first reaches into the ego's body `ego` grown by the
    /// margin, within what it needs to stop and `LOOK_BEYOND_M`: 0 when it is in the margin
    /// already and its way goes on in it (a turning car sweeping past the ego's corner). `None`
    /// when its way is clear, or when it touches the body itself already: it has hit the ego,
    /// and held there the two would stay together.
    fn meets(&self, other: &NearbyActor, ego: &OrientedBox) -> Option<f64> {
        let body = |pose: Pose2| OrientedBox::new(pose, other.length_m, other.width_m);
        if body(other.pose).intersects(ego) {
            return None;
        }
        let zone = OrientedBox {
            half_length_m: ego.half_length_m + EGO_MARGIN_M,
            half_width_m: ego.half_width_m + EGO_MARGIN_M,
            ..*ego
        };
        let reach_m = other.speed_mps.max(0.0).powi(2) / (2.0 * STOP_DECEL_MPS2) + LOOK_BEYOND_M;
        let distances: Vec<f64> = (1..=(reach_m / STEP_M).ceil() as usize)
            .map(|k| k as f64 * STEP_M)
            .collect();
        let poses = self.paths.roll_vehicle(other, &distances);
        if body(other.pose).intersects(&zone) {
            return poses
                .first()
                .is_some_and(|&pose| body(pose).intersects(&zone))
                .then_some(0.0);
        }
        distances
            .iter()
            .zip(poses)
            .find(|(_, pose)| body(*pose).intersects(&zone))
            .map(|(&d, _)| d)
    }

    /// The background vehicles of `near` whose way runs into the ego's body `ego`, each with
    /// the speed from which it stops `STOP_SHORT_M` short of it (and its margin), m/s.
    ///
    /// While the ego drives (`ego_speed_mps`), vehicles going its way are left to SUMO's car
    /// following. Once it stands they are held too: SUMO has the ego on one lane, and a
    /// vehicle behind it in a junction may come along another that ends in the same place
    /// (A10KW seed 5: a van drove into the back of an ego that stood at the end of a turn).
    fn to_hold(
        &self,
        ego: &OrientedBox,
        ego_speed_mps: f64,
        near: &[NearbyActor],
    ) -> Vec<(String, f64)> {
        let goes_its_way =
            |o: &NearbyActor| wrap_angle(o.pose.yaw_rad - ego.yaw_rad).abs() <= SAME_WAY_RAD;
        let driving = ego_speed_mps >= DRIVING_MPS;
        near.iter()
            .filter(|o| o.id.starts_with(BACKGROUND_PREFIX) && !(driving && goes_its_way(o)))
            .filter_map(|o| {
                let gap_m = (self.meets(o, ego)? - STOP_SHORT_M).max(0.0);
                Some((o.id.clone(), (2.0 * STOP_DECEL_MPS2 * gap_m).sqrt()))
            })
            .collect()
    }

    /// Holds the vehicles `to_hold` names to their speeds, and lets go of those
    /// held before that it does not name; a held vehicle in a mutual wait with the ego for
    /// [`MUTUAL_WAIT_S`] is removed instead. Returns how many were removed (`dt_s` is the time
    /// since the last call).
    pub fn update(
        &mut self,
        sumo: &mut Sumo,
        ego: &OrientedBox,
        ego_speed_mps: f64,
        near: &[NearbyActor],
        waits_for: Option<&str>,
        dt_s: f64,
    ) -> Result<u64> {
        let hold = self.to_hold(ego, ego_speed_mps, near);
        let remove = self.tick_mutual(&hold, near, waits_for, dt_s);
        let mut now = BTreeSet::new();
        for (id, speed_mps) in hold {
            if remove.contains(&id) {
                sumo.remove_vehicle(&id)?;
            } else {
                sumo.set_speed(&id, speed_mps)?;
                now.insert(id);
            }
        }
        for id in self.held.difference(&now) {
            // A vehicle that is gone (arrived, removed from a jam) needs no letting go.
            match sumo.set_speed(id, -1.0) {
                Ok(()) | Err(TrafficError::UnknownVehicle(_)) => {}
                Err(e) => return Err(e),
            }
        }
        self.held = now;
        Ok(remove.len() as u64)
    }

    /// Advances by `dt_s` the time each vehicle of `hold` has stood while the ego's driver
    /// waits for it, and returns those at [`MUTUAL_WAIT_S`] (to be removed).
    fn tick_mutual(
        &mut self,
        hold: &[(String, f64)],
        near: &[NearbyActor],
        waits_for: Option<&str>,
        dt_s: f64,
    ) -> BTreeSet<String> {
        let standing = |id: &str| {
            near.iter()
                .any(|o| o.id == id && o.speed_mps < STANDING_MPS)
        };
        let mut mutual_s = BTreeMap::new();
        let mut remove = BTreeSet::new();
        for (id, _) in hold {
            if waits_for == Some(id.as_str()) && standing(id) {
                let s = self.mutual_s.get(id).copied().unwrap_or(0.0) + dt_s;
                if s >= MUTUAL_WAIT_S - 1e-9 {
                    remove.insert(id.clone());
                } else {
                    mutual_s.insert(id.clone(), s);
                }
            }
        }
        self.mutual_s = mutual_s;
        remove
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_sim::geometry::Vec2;
    use mvdata_sim::road_map::{Lane, RoadParts};

    fn lane(id: &str, from: Vec2, to: Vec2) -> Lane {
        Lane {
            id: id.into(),
            edge_id: id.trim_end_matches("_0").into(),
            index: 0,
            internal: false,
            length_m: from.distance(to),
            shape: vec![from, to],
            width_m: 3.2,
            speed_limit_mps: 13.9,
            allowed: Vec::new(),
            disallowed: Vec::new(),
            links: Vec::new(),
        }
    }

    /// A two-way road along x: eastbound at y = -1.6, westbound at y = +1.6.
    fn road() -> Yielding {
        Yielding::new(&RoadMap::build(RoadParts {
            boundary_min: Vec2::new(-100.0, -100.0),
            boundary_max: Vec2::new(100.0, 100.0),
            lanes: vec![
                lane("east_0", Vec2::new(-100.0, -1.6), Vec2::new(100.0, -1.6)),
                lane("west_0", Vec2::new(100.0, 1.6), Vec2::new(-100.0, 1.6)),
                // A crossing lane northbound at x = 8.
                lane("north_0", Vec2::new(8.0, -100.0), Vec2::new(8.0, 100.0)),
            ],
            ..RoadParts::default()
        }))
    }

    fn car(id: &str, lane_id: &str, x: f64, y: f64, yaw_rad: f64, speed_mps: f64) -> NearbyActor {
        NearbyActor {
            kind: mvdata_sim::scene::ActorKind::Vehicle,
            id: id.into(),
            type_id: "vehicle.audi.tt".into(),
            lane_id: lane_id.into(),
            pose: Pose2 {
                position: Vec2::new(x, y),
                yaw_rad,
            },
            speed_mps,
            accel_mps2: 0.0,
            length_m: 4.2,
            width_m: 1.9,
            height_m: 1.4,
            braking: false,
            blinker_left: false,
            blinker_right: false,
        }
    }

    const PI: f64 = std::f64::consts::PI;
    /// The fire truck's box.
    const TRUCK: (f64, f64) = (8.468, 2.8911);

    fn truck(pose: Pose2) -> OrientedBox {
        OrientedBox::new(pose, TRUCK.0, TRUCK.1)
    }

    #[test]
    fn an_oncoming_car_stops_short_of_a_truck_over_the_centre_line() {
        let yielding = road();
        let near = [
            car("bg.1", "west_0", 20.0, 1.6, PI, 10.0),
            // Behind the truck in its own lane: SUMO's car following keeps it back.
            car("bg.2", "east_0", -15.0, -1.6, 0.0, 10.0),
            // Far ahead on the oncoming lane, farther than it needs to stop.
            car("bg.3", "west_0", 60.0, 1.6, PI, 5.0),
            // Not a background vehicle (a scenario's).
            car("scenario.car", "west_0", 20.0, 1.6, PI, 10.0),
        ];
        // Standing at 20 degrees across the centre line (after a turn, or wide on a curve):
        // its front left corner reaches 2.6 m over it.
        let wide = Pose2 {
            position: Vec2::new(0.0, -0.3),
            yaw_rad: 20f64.to_radians(),
        };
        let held = yielding.to_hold(&truck(wide), 5.0, &near);
        assert_eq!(held.len(), 1, "{held:?}");
        let (id, speed_mps) = &held[0];
        assert_eq!(id, "bg.1");
        // Its front is 17.9 m from x = 0; the truck's corner reaches to x = 4.5 or so: it may go
        // no faster than it can stop from in what is left, less a metre.
        assert!(*speed_mps < 10.0 && *speed_mps > 5.0, "{speed_mps}");
        // In its own lane, the truck leaves the oncoming lane clear: nobody is held.
        let own_lane = Pose2 {
            position: Vec2::new(0.0, -1.6),
            yaw_rad: 0.0,
        };
        assert!(yielding.to_hold(&truck(own_lane), 5.0, &near).is_empty());
        // A metre and a bit short of the truck's corner, the car is held to a crawl.
        let nearer = [car("bg.1", "west_0", 7.5, 1.6, PI, 3.0)];
        let slow = yielding.to_hold(&truck(wide), 5.0, &nearer)[0].1;
        assert!(slow < 1.5, "{slow}");
    }

    #[test]
    fn a_car_crossing_where_the_truck_reaches_into_its_lane_is_held() {
        let yielding = road();
        let near = [car("bg.1", "north_0", 8.0, -20.0, PI / 2.0, 10.0)];
        // Standing in its lane with its front 1 m into the crossing lane (x = 6.4 to 9.6).
        let into = Pose2 {
            position: Vec2::new(7.4 - TRUCK.0 / 2.0, -1.6),
            yaw_rad: 0.0,
        };
        let held = yielding.to_hold(&truck(into), 0.0, &near);
        assert_eq!(held.len(), 1, "{held:?}");
        // Its front (y = -17.9) meets the truck's side grown by the margin (y = -3.35) after
        // 14.55 m, found at the 15 m step: it may go as fast as it stops from in 14 m.
        let expected_mps = (2.0 * STOP_DECEL_MPS2 * 14.0f64).sqrt();
        assert!((held[0].1 - expected_mps).abs() < 1e-9, "{held:?}");
        // 2 m short of the crossing lane: SUMO's junction logic's.
        let short = Pose2 {
            position: Vec2::new(4.4 - TRUCK.0 / 2.0, -1.6),
            yaw_rad: 0.0,
        };
        assert!(yielding.to_hold(&truck(short), 0.0, &near).is_empty());
    }

    #[test]
    fn a_car_behind_is_held_once_the_truck_stands() {
        let yielding = road();
        let near = [car("bg.1", "east_0", -12.0, -1.6, 0.0, 6.0)];
        let own_lane = Pose2 {
            position: Vec2::new(0.0, -1.6),
            yaw_rad: 0.0,
        };
        // Driving, the truck is SUMO's car following's to keep a distance from.
        assert!(yielding.to_hold(&truck(own_lane), 5.0, &near).is_empty());
        // Standing (where SUMO may have it on another lane than the car's), it is held.
        assert_eq!(yielding.to_hold(&truck(own_lane), 0.0, &near).len(), 1);
    }

    #[test]
    fn a_car_inside_the_margin_is_stopped_while_its_way_goes_on_in_it() {
        let yielding = road();
        // The truck's left side 0.2 m short of the car's right one (at y = 0.65): inside the
        // margin, clear of the body.
        let brushed = Pose2 {
            position: Vec2::new(0.0, 0.45 - TRUCK.1 / 2.0),
            yaw_rad: 0.0,
        };
        // Alongside the truck's front, going on along it: stopped.
        let alongside = [car("bg.1", "west_0", 3.0, 1.6, PI, 4.0)];
        let held = yielding.to_hold(&truck(brushed), 0.0, &alongside);
        assert_eq!(held, vec![("bg.1".to_string(), 0.0)]);
        // Its rear in the margin past the truck's back, driving away: let go.
        let past = [car("bg.1", "west_0", -6.5, 1.6, PI, 4.0)];
        assert!(yielding.to_hold(&truck(brushed), 0.0, &past).is_empty());
        // Already touching the body (it has hit the truck): let go.
        let over = Pose2 {
            position: Vec2::new(0.0, 1.15 - TRUCK.1 / 2.0),
            yaw_rad: 0.0,
        };
        assert!(yielding.to_hold(&truck(over), 0.0, &alongside).is_empty());
    }

    #[test]
    fn a_held_car_the_ego_waits_for_is_removed_after_ten_seconds_of_standing() {
        let mut yielding = road();
        let standing = [car("bg.1", "west_0", 8.0, 1.6, PI, 0.0)];
        let hold = vec![("bg.1".to_string(), 0.0)];
        let ticks = (MUTUAL_WAIT_S / 0.05).round() as usize;
        for _ in 1..ticks {
            assert!(
                yielding
                    .tick_mutual(&hold, &standing, Some("bg.1"), 0.05)
                    .is_empty()
            );
        }
        assert!(
            yielding
                .tick_mutual(&hold, &standing, Some("bg.1"), 0.05)
                .contains("bg.1")
        );
        // Not waited for, or moving: never; and the time starts afresh once the wait stops.
        let mut other = road();
        let moving = [car("bg.1", "west_0", 8.0, 1.6, PI, 1.0)];
        for _ in 0..2 * ticks {
            assert!(
                other
                    .tick_mutual(&hold, &standing, Some("bg.9"), 0.05)
                    .is_empty()
            );
            assert!(
                other
                    .tick_mutual(&hold, &moving, Some("bg.1"), 0.05)
                    .is_empty()
            );
            assert!(other.tick_mutual(&hold, &standing, None, 0.05).is_empty());
        }
    }
}
