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

/// Reads the loaded network from SUMO.
pub fn snapshot(sumo: &mut Sumo) -> Result<RoadMap> {
    let (min, max) = sumo.net_boundary()?;

    let mut traffic_lights = sumo.traffic_light_ids()?;
    traffic_lights.sort();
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
                LaneLink {
                    to_lane: l.to_lane.to_string(),
                    via_lane: l.via_lane.to_string(),
                    turn: Turn::parse(&l.direction),
                    signal: signals.get(&key).and_then(|s| s.first().cloned()),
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
