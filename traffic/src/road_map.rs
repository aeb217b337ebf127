//! Fills the simulation core's road map ([`mvdata_sim::RoadMap`]) from the network SUMO has
//! loaded: lanes and their connections, junction shapes, edge ends and the signals of each
//! connection. Markings and stop lines are derived by the core.

use std::collections::BTreeMap;

use mvdata_sim::geometry::Vec2;
use mvdata_sim::road_map::{Junction, Lane, LaneLink, RoadMap, RoadParts, SignalRef, Turn};

use crate::error::Result;
use crate::sumo::{Sumo, XY};

fn v(p: &XY) -> Vec2 {
    Vec2::new(p.x, p.y)
}

fn lane_index(id: &str) -> usize {
    id.rsplit('_')
        .next()
        .and_then(|i| i.parse().ok())
        .unwrap_or(0)
}

/// Whether a signal state lets traffic go: green (with or without priority), off, or a stop
/// sign (go after stopping). Red, red-yellow and yellow close the connection.
fn opens(state: char) -> bool {
    matches!(state, 'G' | 'g' | 'o' | 'O' | 's')
}

/// For each signal index of a program (its phases' durations and state strings, in order), the
/// longest time the signal stays closed at a time, the cycle wrapping round, s; infinite for
/// a signal that never opens.
fn longest_closed_s(phases: &[(f64, String)]) -> Vec<f64> {
    let signals = phases.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    (0..signals)
        .map(|index| {
            let open: Vec<bool> = phases
                .iter()
                .map(|(_, s)| s.chars().nth(index).is_some_and(opens))
                .collect();
            if !open.contains(&true) {
                return f64::INFINITY;
            }
            // Walk the cycle twice from an open phase so a red spell that wraps is whole.
            let start = open.iter().position(|o| *o).unwrap_or(0);
            let (mut longest, mut run) = (0.0_f64, 0.0);
            for k in 0..2 * phases.len() {
                let i = (start + k) % phases.len();
                if open[i] {
                    run = 0.0;
                } else {
                    run += phases[i].0;
                    longest = longest.max(run);
                }
            }
            longest
        })
        .collect()
}

/// Reads the loaded network from SUMO.
pub fn snapshot(sumo: &mut Sumo) -> Result<RoadMap> {
    let (min, max) = sumo.net_boundary()?;

    let mut traffic_lights = sumo.traffic_light_ids()?;
    traffic_lights.sort();
    // (light, signal index) -> the longest the signal stays closed at a time.
    let mut longest_red: BTreeMap<(String, usize), f64> = BTreeMap::new();
    for tls in &traffic_lights {
        let phases: Vec<(f64, String)> = sumo
            .traffic_light_phases(tls)?
            .into_iter()
            .map(|p| (p.duration_s, p.state.to_string()))
            .collect();
        for (index, red_s) in longest_closed_s(&phases).into_iter().enumerate() {
            longest_red.insert((tls.clone(), index), red_s);
        }
    }
    // (from lane, to lane) -> signals controlling that connection.
    let mut signals: BTreeMap<(String, String), Vec<SignalRef>> = BTreeMap::new();
    for tls in &traffic_lights {
        for link in sumo.traffic_light_links(tls)? {
            signals
                .entry((link.from_lane.to_string(), link.to_lane.to_string()))
                .or_default()
                .push(SignalRef {
                    tls_id: tls.clone(),
                    link_index: link.index.max(0) as usize,
                });
        }
    }

    let mut ids = sumo.lane_ids()?;
    ids.sort();
    let mut lanes = Vec::with_capacity(ids.len());
    for id in ids {
        let data = sumo.lane(&id)?;
        let links = data
            .links
            .iter()
            .map(|l| {
                let key = (id.clone(), l.to_lane.to_string());
                let signal = signals.get(&key).and_then(|s| s.first().cloned());
                let longest_red_s = signal.as_ref().map_or(0.0, |s| {
                    longest_red
                        .get(&(s.tls_id.clone(), s.link_index))
                        .copied()
                        .unwrap_or(0.0)
                });
                LaneLink {
                    to_lane: l.to_lane.to_string(),
                    via_lane: l.via_lane.to_string(),
                    turn: Turn::parse(&l.direction),
                    signal,
                    longest_red_s,
                }
            })
            .collect();
        lanes.push(Lane {
            index: lane_index(&id),
            internal: id.starts_with(':'),
            edge_id: data.edge_id,
            shape: data.shape.iter().map(v).collect(),
            width_m: data.width_m,
            length_m: data.length_m,
            speed_limit_mps: data.max_speed_mps,
            allowed: data.allowed,
            disallowed: data.disallowed,
            links,
            id,
        });
    }

    let mut junction_ids = sumo.junction_ids()?;
    junction_ids.retain(|j| !j.starts_with(':'));
    junction_ids.sort();
    let mut junctions = Vec::with_capacity(junction_ids.len());
    for id in junction_ids {
        let shape = sumo.junction_shape(&id)?.iter().map(v).collect();
        junctions.push(Junction { id, shape });
    }

    let mut edge_junctions = BTreeMap::new();
    for edge in sumo.edge_ids()? {
        if !edge.starts_with(':') {
            let ends = sumo.edge_junctions(&edge)?;
            edge_junctions.insert(edge, ends);
        }
    }
    Ok(RoadMap::build(RoadParts {
        boundary_min: v(&min),
        boundary_max: v(&max),
        lanes,
        junctions,
        edge_junctions,
        signals,
        traffic_lights,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_longest_red_spell_of_each_signal_wraps_round_the_cycle() {
        let phases: Vec<(f64, String)> = [
            (30.0, "Grr"),
            (3.0, "yrr"),
            (30.0, "rGr"),
            (3.0, "ryr"),
            (1000.0, "rrr"),
        ]
        .iter()
        .map(|(d, s)| (*d, s.to_string()))
        .collect();
        let red = longest_closed_s(&phases);
        assert_eq!(red[0], 3.0 + 30.0 + 3.0 + 1000.0);
        // Closed from the end of its green round to the start of the next, the cycle wrapping.
        assert_eq!(red[1], 3.0 + 1000.0 + 30.0 + 3.0);
        assert_eq!(red[2], f64::INFINITY);
        // A stop sign and an off signal let traffic go.
        let signs: Vec<(f64, String)> = vec![(10.0, "sO".into()), (10.0, "ro".into())];
        assert_eq!(longest_closed_s(&signs), [10.0, 0.0]);
    }
}
