//! The stop lines of the signals around the ego, each with its light's state and whether it is
//! the one the ego must obey next, for the scene entities (TransFuser++'s traffic-light boxes
//! sit on the lane at the stop line) and the BEV semantic label.

use mvdata_sim::Pose2;
use mvdata_sim::scene::{LightState, RouteSignalState};

use super::messages::StopLineEntity;
use mvdata_sim::sensors::bev_semantic::LitStopLine;
use mvdata_sim::sensors::world::StaticWorld;

/// Stop lines this close to the ego are reported, m.
pub const STOP_LINE_RANGE_M: f64 = 50.0;
/// The next signal on the route governs the ego when its stop line is at most this far ahead
/// of the front bumper, m (and not more than 0.5 m behind it).
pub const GOVERNING_RANGE_M: f64 = 40.0;

/// The stop lines near the ego. `signals` are the route's signals with their states,
/// `front_s_m` the front bumper's arc length on the route.
pub fn stop_lines_near(
    world: &StaticWorld,
    ego: Pose2,
    signals: &[RouteSignalState],
    front_s_m: f64,
    light: &dyn Fn(&str, usize) -> LightState,
) -> Vec<StopLineEntity> {
    let next = signals
        .iter()
        .filter(|s| s.stop_s_m >= front_s_m - 0.5 && s.stop_s_m - front_s_m <= GOVERNING_RANGE_M)
        .min_by(|a, b| a.stop_s_m.total_cmp(&b.stop_s_m));
    // The governing signal's approach: its stop line's edge and traffic light.
    let governing = next.and_then(|sig| {
        world
            .stop_lines
            .iter()
            .find(|l| l.signals.contains(&sig.signal))
            .map(|l| (l.edge_id.as_str(), sig))
    });
    world
        .stop_lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.centre().distance(ego.position) <= STOP_LINE_RANGE_M)
        .map(|(index, l)| {
            let affects_ego = governing.is_some_and(|(edge, sig)| {
                l.edge_id == edge && l.signals.iter().any(|s| s.tls_id == sig.signal.tls_id)
            });
            // The ego's own lane shows the state of the link it takes; others their first.
            let (signal, state) = match governing {
                Some((_, sig)) if l.signals.contains(&sig.signal) => (&sig.signal, sig.state),
                _ => (
                    &l.signals[0],
                    light(&l.signals[0].tls_id, l.signals[0].link_index),
                ),
            };
            StopLineEntity {
                index,
                tls_id: signal.tls_id.clone(),
                link_index: signal.link_index,
                lane_id: l.lane_id.clone(),
                centre: l.centre(),
                heading_rad: l.heading_rad(),
                lane_width_m: l.lane_width_m,
                state,
                affects_ego,
            }
        })
        .collect()
}

/// The stop lines drawn in the BEV label: those of the governing signal.
pub fn governing(lines: &[StopLineEntity]) -> Vec<LitStopLine> {
    lines
        .iter()
        .filter(|l| l.affects_ego)
        .map(|l| LitStopLine {
            centre: l.centre,
            heading_rad: l.heading_rad,
            lane_width_m: l.lane_width_m,
            state: l.state,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_sim::geometry::Vec2;
    use mvdata_sim::road_map::SignalRef;
    use mvdata_sim::sensors::world::SignalStopLine;

    fn signal(tls: &str, link: usize) -> SignalRef {
        SignalRef {
            tls_id: tls.into(),
            link_index: link,
        }
    }

    /// A line across a northbound lane at y (its lane `edge_0`), or eastbound at x.
    fn line(
        edge: &str,
        lane: usize,
        at: f64,
        northbound: bool,
        signals: Vec<SignalRef>,
    ) -> SignalStopLine {
        let x = 1.75 + 3.5 * lane as f64;
        let (left, right) = if northbound {
            (Vec2::new(x - 1.75, at), Vec2::new(x + 1.75, at))
        } else {
            (Vec2::new(at, -x + 1.75), Vec2::new(at, -x - 1.75))
        };
        SignalStopLine {
            lane_id: format!("{edge}_{lane}"),
            edge_id: edge.into(),
            lane_width_m: 3.5,
            left,
            right,
            signals,
        }
    }

    #[test]
    fn the_next_signal_on_the_route_governs_its_approach_lanes_only() {
        let mut world = StaticWorld::empty();
        world.stop_lines = vec![
            // The ego's approach: two lanes, links 0 (its own) and 1 (the left lane).
            line("south", 0, 20.0, true, vec![signal("J", 0)]),
            line("south", 1, 20.0, true, vec![signal("J", 1)]),
            // The crossing approach of the same junction, green.
            line("west", 0, -5.0, false, vec![signal("J", 4)]),
            // Far away: not reported.
            line("far", 0, 500.0, true, vec![signal("K", 0)]),
        ];
        let ego = Pose2 {
            position: Vec2::new(1.75, 0.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        let route_signals = [RouteSignalState {
            signal: signal("J", 0),
            stop_s_m: 22.0,
            state: LightState::Red,
        }];
        let states = |_: &str, link: usize| match link {
            0 | 1 => LightState::Red,
            _ => LightState::Green,
        };
        // Front bumper at s = 2 m: the line is 20 m ahead.
        let lines = stop_lines_near(&world, ego, &route_signals, 2.0, &states);
        let summary: Vec<(&str, LightState, bool)> = lines
            .iter()
            .map(|l| (l.lane_id.as_str(), l.state, l.affects_ego))
            .collect();
        assert_eq!(
            summary,
            [
                ("south_0", LightState::Red, true),
                ("south_1", LightState::Red, true),
                ("west_0", LightState::Green, false),
            ]
        );
        // The line faces the direction of travel: north.
        assert!((lines[0].heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(governing(&lines).len(), 2);
        // Once the front bumper is past the line, nothing governs.
        let past = stop_lines_near(&world, ego, &route_signals, 23.0, &states);
        assert!(past.iter().all(|l| !l.affects_ego));
        // 41 m ahead is out of range.
        let far = stop_lines_near(&world, ego, &route_signals, 22.0 - 41.0, &states);
        assert!(far.iter().all(|l| !l.affects_ego));
    }
}
