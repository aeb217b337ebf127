//! Jams that never clear. SUMO's teleporting is off (`--time-to-teleport -1`), so when its
//! background traffic locks itself nothing ever moves again, the ego included: a vehicle at
//! the end of a lane from which its route cannot go on waits to change into a lane whose queue
//! never lets it in; a queue's first vehicle waits for an exit that a queue fills, and that
//! queue for another (SUMO's Ingolstadt at gneJ21: the ego and a whole street stand behind
//! them through every green). And SUMO's people can stand on the roadway for good: on a
//! crossing a vehicle blocks, or on a junction's walking area drawn over the lanes, where
//! they wait for their own light in the middle of the ego's turn.
//!
//! The vehicle rule: a background vehicle's *stuck time* is the time it has stood while its
//! light let it go (green, off, or no light ahead; a red or yellow pauses it, moving resets
//! it). A vehicle stuck for [`STUCK_S`] is removed if it heads its queue (its leader is not
//! stuck that long too) or, in a ring of such vehicles each waiting for the next, if it has
//! the least id of the ring. The vehicles queued behind a removed one start their stuck time
//! afresh (they may move now). The ego is never moved or removed, and neither is a vehicle
//! queued behind it (it waits for the ego). A queue at a red light, or one whose first
//! vehicle moves within [`STUCK_S`] of green, is never touched, so traffic that flows is
//! exactly as without the rule.
//!
//! The person rule: a background person who has stood on the roadway (inside a lane cars,
//! buses or bicycles drive on, junctions included) for [`PERSON_ON_ROAD_S`] is removed. People
//! waiting at a kerb or walking across are never touched.
//!
//! The fleets' upkeep then adds new vehicles and people away from the ego.

use std::collections::{BTreeMap, BTreeSet};

use mvdata_sim::geometry::{Vec2, distance_to_polyline};
use mvdata_sim::road_map::RoadMap;

use crate::background::BACKGROUND_PREFIX;
use crate::error::Result;
use crate::pedestrians::PEDESTRIAN_PREFIX;
use crate::scene::EGO_ID;
use crate::sumo::Sumo;

/// Time a background vehicle may stand while its light lets it go before it is removed from
/// the head of its queue, s (a queue's first vehicle moves off within a few seconds of green;
/// a green lasts 37-42 s on SUMO's Ingolstadt and kuehne).
pub const STUCK_S: f64 = 30.0;

/// Time a background person may stand on the roadway before they are removed, s (a person
/// crossing stops on it only when something blocks their way; on SUMO's Ingolstadt people
/// waiting for their light on a walking area drawn over the ego's exit lane came one after
/// another, and with 10 s each they held the ego through whole greens).
pub const PERSON_ON_ROAD_S: f64 = 3.0;

/// A person is on the roadway this far inside a lane's side, m (a kerb's walking area meets
/// the lanes; people wait there for their light).
const INSIDE_LANE_M: f64 = 0.5;

/// Longest chain of leaders followed, vehicles.
const MAX_CHAIN: usize = 200;

/// A standing vehicle as the rule sees it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Standing {
    pub id: String,
    /// The vehicle ahead within 100 m, if any.
    pub leader: Option<String>,
    /// Its light is green or off, or it has none ahead.
    pub light_lets_go: bool,
}

/// Background road users removed from jams.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct JamsCleared {
    pub vehicles: u64,
    pub persons: u64,
}

/// The stuck times of one episode's background vehicles and people, and how many were
/// removed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Jams {
    stuck_s: BTreeMap<String, f64>,
    on_road_s: BTreeMap<String, f64>,
    roadway: Roadway,
    cleared: JamsCleared,
}

impl Jams {
    pub fn new(map: &RoadMap) -> Jams {
        Jams {
            roadway: Roadway::of(map),
            ..Jams::default()
        }
    }

    /// Counts background vehicles removed by another rule (a mutual wait with the ego,
    /// `crate::yielding`).
    pub fn count_removed_vehicles(&mut self, n: u64) {
        self.cleared.vehicles += n;
    }

    /// Checks SUMO's vehicles and people, `interval_s` after the last check, and removes the
    /// background vehicles that head a jam and the people stuck on the roadway.
    /// `ego_waits_for` is the road user the ego's driver waits for, if any.
    pub fn clear(
        &mut self,
        sumo: &mut Sumo,
        interval_s: f64,
        ego_waits_for: Option<&str>,
    ) -> Result<()> {
        self.clear_vehicles(sumo, interval_s, ego_waits_for)?;
        self.clear_persons(sumo, interval_s)
    }

    fn clear_persons(&mut self, sumo: &mut Sumo, interval_s: f64) -> Result<()> {
        let mut on_road_s = BTreeMap::new();
        for p in sumo.persons_standing(PEDESTRIAN_PREFIX)? {
            if self.roadway.contains(Vec2::new(p.at.x, p.at.y)) {
                let s = self.on_road_s.get(p.id.as_str()).copied().unwrap_or(0.0) + interval_s;
                on_road_s.insert(p.id, s);
            }
        }
        let (done, waiting): (BTreeMap<_, _>, BTreeMap<_, _>) = on_road_s
            .into_iter()
            .partition(|(_, s)| *s >= PERSON_ON_ROAD_S - 1e-9);
        self.on_road_s = waiting;
        for id in done.into_keys() {
            sumo.remove_person(&id)?;
            self.cleared.persons += 1;
        }
        Ok(())
    }

    fn clear_vehicles(
        &mut self,
        sumo: &mut Sumo,
        interval_s: f64,
        ego_waits_for: Option<&str>,
    ) -> Result<()> {
        let standing = sumo
            .vehicles_standing()?
            .into_iter()
            .map(|v| Standing {
                // The ego waits for whom its driver says, not for SUMO's leader of it.
                leader: if v.id == EGO_ID {
                    ego_waits_for.map(str::to_string)
                } else {
                    (!v.leader.is_empty()).then(|| v.leader.to_string())
                },
                id: v.id,
                light_lets_go: v.light_lets_go,
            })
            .collect();
        for id in self.tick(standing, interval_s) {
            sumo.remove_vehicle(&id)?;
        }
        Ok(())
    }

    /// Advances the stuck times by `interval_s` from the vehicles standing now, and returns
    /// the ones to remove (in id order; they are counted as removed).
    pub(crate) fn tick(&mut self, standing: Vec<Standing>, interval_s: f64) -> Vec<String> {
        let leaders: BTreeMap<&str, Option<&str>> = standing
            .iter()
            .map(|v| (v.id.as_str(), v.leader.as_deref()))
            .collect();
        // The chain of standing vehicles ahead of `id`, itself first (a ring is cut where it
        // closes).
        let chain = |id: &str| -> Vec<String> {
            let mut seen = vec![id.to_string()];
            let mut at = id;
            while let Some(Some(next)) = leaders.get(at) {
                if seen.iter().any(|s| s == next) || seen.len() >= MAX_CHAIN {
                    break;
                }
                seen.push(next.to_string());
                at = next;
            }
            seen
        };
        // Whom the ego waits for (through the vehicles it waits for, while they stand).
        let ego_waits_for = chain(EGO_ID);
        let mut stuck_s = BTreeMap::new();
        for v in standing
            .iter()
            .filter(|v| v.id.starts_with(BACKGROUND_PREFIX))
        {
            // Queued behind the ego, it waits for the ego, unless the ego waits for it in turn
            // (a ring through the ego: the ego is never moved, so this one may be).
            let behind_ego = chain(&v.id).iter().any(|c| c == EGO_ID)
                && !ego_waits_for.iter().skip(1).any(|c| *c == v.id);
            if behind_ego {
                continue;
            }
            let before = self.stuck_s.get(&v.id).copied().unwrap_or(0.0);
            let add = if v.light_lets_go { interval_s } else { 0.0 };
            stuck_s.insert(v.id.clone(), before + add);
        }
        let is_stuck = |id: &str| stuck_s.get(id).is_some_and(|s| *s >= STUCK_S - 1e-9);
        let mut remove = BTreeSet::new();
        for id in stuck_s.keys().filter(|id| is_stuck(id)) {
            let chain = chain(id);
            // The stuck run ahead of it: up to the first vehicle that is not stuck.
            let run: Vec<&String> = chain.iter().take_while(|c| is_stuck(c)).collect();
            let last = run.last().expect("the vehicle itself is stuck");
            let closes_ring = run.len() == chain.len()
                && leaders
                    .get(last.as_str())
                    .copied()
                    .flatten()
                    .is_some_and(|next| run.iter().any(|c| c.as_str() == next));
            if closes_ring {
                // The ring's least id (the vehicles before the ring lead into it).
                let next = leaders[last.as_str()].expect("a ring has a next");
                let start = run
                    .iter()
                    .position(|c| c.as_str() == next)
                    .expect("in the run");
                remove.insert(run[start..].iter().min().expect("non-empty").to_string());
            } else {
                remove.insert(last.to_string());
            }
        }
        // Whoever queued behind a removed vehicle starts afresh.
        let restart: Vec<String> = stuck_s
            .keys()
            .filter(|id| chain(id).iter().skip(1).any(|c| remove.contains(c)))
            .cloned()
            .collect();
        for id in restart {
            stuck_s.insert(id, 0.0);
        }
        for id in &remove {
            stuck_s.remove(id);
        }
        self.stuck_s = stuck_s;
        self.cleared.vehicles += remove.len() as u64;
        remove.into_iter().collect()
    }

    /// The background road users removed so far.
    pub fn cleared(&self) -> JamsCleared {
        self.cleared
    }
}

/// The lanes cars, buses and bicycles drive on (junctions' included), for "is this point on
/// the roadway": each lane's centre-line, half width and bounding box.
#[derive(Debug, Clone, Default, PartialEq)]
struct Roadway {
    lanes: Vec<(Vec<Vec2>, f64, [f64; 4])>,
}

impl Roadway {
    fn of(map: &RoadMap) -> Roadway {
        let lanes = map
            .lanes
            .iter()
            .filter(|l| l.kind().is_carriageway() && l.shape.len() >= 2)
            .map(|l| {
                let half = l.width_m / 2.0;
                let (mut lo_x, mut lo_y, mut hi_x, mut hi_y) =
                    (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
                for p in &l.shape {
                    lo_x = lo_x.min(p.x - half);
                    lo_y = lo_y.min(p.y - half);
                    hi_x = hi_x.max(p.x + half);
                    hi_y = hi_y.max(p.y + half);
                }
                (l.shape.clone(), half, [lo_x, lo_y, hi_x, hi_y])
            })
            .collect();
        Roadway { lanes }
    }

    fn contains(&self, p: Vec2) -> bool {
        self.lanes
            .iter()
            .any(|(shape, half, [lo_x, lo_y, hi_x, hi_y])| {
                p.x >= *lo_x
                    && p.x <= *hi_x
                    && p.y >= *lo_y
                    && p.y <= *hi_y
                    && distance_to_polyline(shape, p) < *half - INSIDE_LANE_M
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(id: &str, leader: Option<&str>, green: bool) -> Standing {
        Standing {
            id: id.to_string(),
            leader: leader.map(str::to_string),
            light_lets_go: green,
        }
    }

    /// Ticks of half a second until `STUCK_S` is reached.
    fn ticks() -> usize {
        (STUCK_S / 0.5).round() as usize
    }

    fn run(jams: &mut Jams, n: usize, standing: &[Standing]) -> Vec<String> {
        let mut removed = vec![];
        for _ in 0..n {
            removed.extend(jams.tick(standing.to_vec(), 0.5));
        }
        removed
    }

    #[test]
    fn only_the_head_of_a_queue_stuck_at_green_is_removed_and_its_followers_start_afresh() {
        let queue = [
            at("bg.5", None, true),
            at("bg.59", Some("bg.5"), true),
            at("bg.7", Some("bg.59"), true),
        ];
        let mut jams = Jams::default();
        assert!(run(&mut jams, ticks() - 1, &queue).is_empty());
        assert_eq!(jams.tick(queue.to_vec(), 0.5), vec!["bg.5"]);
        // The followers, still standing a moment, are not removed in turn.
        assert!(run(&mut jams, ticks() - 1, &queue[1..]).is_empty());
        assert_eq!(jams.cleared().vehicles, 1);
    }

    #[test]
    fn a_red_light_pauses_the_stuck_time_and_moving_resets_it() {
        let mut jams = Jams::default();
        // 3/4 of the time at green, then red for ten times as long: not yet.
        let green = [at("bg.5", None, true)];
        let red = [at("bg.5", None, false)];
        assert!(run(&mut jams, ticks() * 3 / 4, &green).is_empty());
        assert!(run(&mut jams, ticks() * 10, &red).is_empty());
        // It moves (not standing): the time starts again.
        assert!(jams.tick(vec![], 0.5).is_empty());
        assert!(run(&mut jams, ticks() * 3 / 4, &green).is_empty());
        // The rest of a whole stuck time at green.
        assert_eq!(
            run(&mut jams, ticks() - ticks() * 3 / 4, &green),
            vec!["bg.5"]
        );
    }

    #[test]
    fn a_ring_of_vehicles_waiting_on_each_other_loses_its_least_id() {
        let ring = [
            at("bg.3", Some("bg.9"), true),
            at("bg.9", Some("bg.12"), true),
            at("bg.12", Some("bg.3"), true),
            at("bg.1", Some("bg.12"), true), // queued into the ring
        ];
        let mut jams = Jams::default();
        let removed = run(&mut jams, ticks(), &ring);
        assert_eq!(removed, vec!["bg.12"]);
    }

    #[test]
    fn a_vehicle_waiting_for_the_ego_while_the_ego_waits_for_it_is_removed() {
        // bg.5 stands in the junction with the ego as its leader; the ego's driver waits for
        // bg.5 (its leader here is the driver's blocker). bg.9 queues behind bg.5.
        let ring = [
            at(EGO_ID, Some("bg.5"), true),
            at("bg.5", Some(EGO_ID), true),
            at("bg.9", Some("bg.5"), true),
        ];
        let mut jams = Jams::default();
        assert_eq!(run(&mut jams, ticks(), &ring), vec!["bg.5"]);
        // Without the ego waiting for it, bg.5 is queued behind the ego: never removed.
        let mut jams = Jams::default();
        let queue = [at(EGO_ID, None, true), ring[1].clone(), ring[2].clone()];
        assert!(run(&mut jams, ticks() * 3, &queue).is_empty());
    }

    #[test]
    fn the_ego_and_vehicles_queued_behind_it_are_never_removed() {
        let queue = [
            at(EGO_ID, None, true),
            at("bg.2", Some(EGO_ID), true),
            at("bg.4", Some("bg.2"), true),
            at("bg.8", None, true),
        ];
        let mut jams = Jams::default();
        // bg.8, standing in this test's list for good, is removed once per stuck time.
        assert_eq!(run(&mut jams, ticks() * 3, &queue), vec!["bg.8"; 3]);
    }
}
