//! Why the ego stands: every spell of standing still (slower than the infraction monitor's
//! [`BLOCKED_SPEED_MPS`]) that lasts at least [`LONG_STANDING_S`], with the reason the driver's plan gave at most of its steps (a red
//! light, a leader, a vehicle the forecast meets, a pedestrian in the path) and the actor
//! behind it. A route timeout then says where and why the ego waited, so a user can find the
//! junction or the jam that holds it.

use serde::{Deserialize, Serialize};

use crate::driver::Plan;
use crate::geometry::Vec2;
use crate::infractions::BLOCKED_SPEED_MPS;

/// Spells at least this long are reported, s.
pub const LONG_STANDING_S: f64 = 20.0;

/// What the plan waited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StandReason {
    /// A red (or yellow) light ahead.
    Light,
    /// A pedestrian in the path.
    Pedestrian,
    /// A vehicle the forecast meets (crossing or oncoming traffic, a gap for a lane change).
    Vehicle,
    /// The leader ahead in its lane, standing itself.
    Leader,
    /// No hazard: the plan wanted to move (a learned policy, or the ego's own limits).
    None,
}

impl StandReason {
    /// The reason's name (as in the summary JSON).
    pub fn as_str(self) -> &'static str {
        match self {
            StandReason::Light => "light",
            StandReason::Pedestrian => "pedestrian",
            StandReason::Vehicle => "vehicle",
            StandReason::Leader => "leader",
            StandReason::None => "none",
        }
    }

    /// The reason a plan gives, and the actor behind it when it names one.
    pub fn of(plan: &Plan) -> (StandReason, Option<String>) {
        if plan.light_hazard {
            (StandReason::Light, None)
        } else if plan.walker_hazard {
            (StandReason::Pedestrian, plan.blocker.clone())
        } else if plan.vehicle_hazard {
            (StandReason::Vehicle, plan.blocker.clone())
        } else if plan.leader.is_some() && plan.target_speed_mps < BLOCKED_SPEED_MPS {
            (StandReason::Leader, plan.leader.clone())
        } else {
            (StandReason::None, None)
        }
    }
}

/// One long spell of standing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandingSpell {
    /// When it began, s from the episode's start.
    pub start_s: f64,
    pub duration_s: f64,
    /// Where the ego stood: along its route, m, and in the network's frame.
    pub route_s_m: f64,
    pub position_m: Vec2,
    /// The ego stood inside a junction.
    pub in_junction: bool,
    /// The reason at most of the spell's steps, and its actor (the first named) if any.
    pub reason: StandReason,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actor: Option<String>,
}

/// The spell under way.
#[derive(Debug, Clone)]
struct Spell {
    start_s: f64,
    route_s_m: f64,
    position_m: Vec2,
    in_junction: bool,
    /// Steps per reason, in [`StandReason`] order, with the first actor named for it.
    steps: Vec<(StandReason, u64, Option<String>)>,
    last_s: f64,
}

impl Spell {
    fn count(&mut self, reason: StandReason, actor: Option<String>) {
        match self.steps.iter_mut().find(|(r, _, _)| *r == reason) {
            Some((_, n, first)) => {
                *n += 1;
                if first.is_none() {
                    *first = actor;
                }
            }
            None => self.steps.push((reason, 1, actor)),
        }
    }

    fn finish(self) -> Option<StandingSpell> {
        let duration_s = self.last_s - self.start_s;
        if duration_s < LONG_STANDING_S {
            return None;
        }
        // The most frequent reason; ties to the first in the enum's order.
        let (reason, _, actor) = self
            .steps
            .into_iter()
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))?;
        Some(StandingSpell {
            start_s: self.start_s,
            duration_s,
            route_s_m: self.route_s_m,
            position_m: self.position_m,
            in_junction: self.in_junction,
            reason,
            actor,
        })
    }
}

/// Watches an episode's steps for long spells of standing.
#[derive(Debug, Clone, Default)]
pub struct StandingWatch {
    current: Option<Spell>,
    spells: Vec<StandingSpell>,
}

impl StandingWatch {
    pub fn new() -> StandingWatch {
        StandingWatch::default()
    }

    /// One step: the ego's speed and where it is, and the plan its driver made.
    pub fn update(
        &mut self,
        time_s: f64,
        speed_mps: f64,
        route_s_m: f64,
        position_m: Vec2,
        plan: &Plan,
    ) {
        if speed_mps.abs() >= BLOCKED_SPEED_MPS {
            self.end_spell();
            return;
        }
        let spell = self.current.get_or_insert_with(|| Spell {
            start_s: time_s,
            route_s_m,
            position_m,
            in_junction: plan.in_junction,
            steps: Vec::new(),
            last_s: time_s,
        });
        spell.last_s = time_s;
        let (reason, actor) = StandReason::of(plan);
        spell.count(reason, actor);
    }

    fn end_spell(&mut self) {
        if let Some(spell) = self.current.take().and_then(Spell::finish) {
            self.spells.push(spell);
        }
    }

    /// The long spells, the one under way at the end included.
    pub fn finish(mut self) -> Vec<StandingSpell> {
        self.end_spell();
        self.spells
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::RoadOption;

    fn plan(light: bool, vehicle: bool, blocker: Option<&str>) -> Plan {
        Plan {
            path: Vec::new(),
            target_speed_mps: 0.0,
            aim_point: Vec2::new(0.0, 0.0),
            command: RoadOption::Left,
            in_junction: true,
            vehicle_hazard: vehicle,
            light_hazard: light,
            walker_hazard: false,
            leader: None,
            blocker: blocker.map(str::to_owned),
            policy: None,
        }
    }

    /// Steps of standing from `from_s` to just before `to_s`.
    fn stand(watch: &mut StandingWatch, from_s: f64, to_s: f64, plan: &Plan) {
        let steps = ((to_s - from_s) / crate::STEP_LENGTH_S).round() as usize;
        for k in 0..steps {
            let t = from_s + k as f64 * crate::STEP_LENGTH_S;
            watch.update(t, 0.0, 120.0, Vec2::new(5.0, 6.0), plan);
        }
    }

    #[test]
    fn a_long_spell_gives_the_reason_of_most_of_its_steps_and_its_first_actor() {
        let mut watch = StandingWatch::new();
        stand(&mut watch, 0.0, 10.0, &plan(true, false, None));
        stand(&mut watch, 10.0, 40.0, &plan(false, true, Some("bg.7")));
        stand(&mut watch, 40.0, 45.0, &plan(false, true, Some("bg.9")));
        watch.update(
            45.0,
            3.0,
            121.0,
            Vec2::new(5.0, 7.0),
            &plan(false, false, None),
        );
        let spells = watch.finish();
        assert_eq!(spells.len(), 1);
        let s = &spells[0];
        assert_eq!(s.reason, StandReason::Vehicle);
        assert_eq!(s.actor.as_deref(), Some("bg.7"));
        assert!(s.in_junction);
        assert_eq!(s.start_s, 0.0);
        assert!((s.duration_s - 44.95).abs() < 1e-6, "{}", s.duration_s);
    }

    #[test]
    fn short_stops_are_not_reported_and_a_spell_at_the_end_is() {
        let mut watch = StandingWatch::new();
        stand(&mut watch, 0.0, 15.0, &plan(true, false, None));
        watch.update(
            15.0,
            2.0,
            121.0,
            Vec2::new(5.0, 7.0),
            &plan(false, false, None),
        );
        stand(&mut watch, 20.0, 50.0, &plan(true, false, None));
        let spells = watch.finish();
        assert_eq!(spells.len(), 1, "{spells:?}");
        assert_eq!(spells[0].reason, StandReason::Light);
        assert_eq!(spells[0].start_s, 20.0);
        assert_eq!(spells[0].actor, None);
    }
}
