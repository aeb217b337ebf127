//! The privileged fields of a shard sample and of a policy observation, made from one
//! `/privileged` message (`mv.PrivilegedObservation`) by this one function, so the two hold
//! the same values (docs/shards.md, docs/evaluation.md).

use serde::{Deserialize, Serialize};

use crate::array::Array;
use crate::proto::mv;

/// Rows of the `actors` array (the nearest road users; unused rows are 0 with mask 0).
pub const ACTOR_ROWS: usize = 32;
/// Columns of an `actors` row, in order.
pub const ACTOR_COLUMNS: [&str; 8] = [
    "x_m",
    "y_m",
    "yaw_rad",
    "speed_mps",
    "length_m",
    "width_m",
    "kind",
    "braking",
];

/// The privileged fields as arrays and numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrivilegedFields {
    /// 0 no signal within 100 m along the route, 1 green, 2 yellow, 3 red.
    pub light_state: u32,
    /// From the front bumper to that signal's stop line along the route; 100 when none, m.
    pub light_distance_m: f32,
    /// float32 `[32, 8]`: the nearest road users within 50 m, nearest first, ego frame, in the
    /// columns of `ACTOR_COLUMNS` (kind 1 vehicle, 2 parked vehicle, 3 pedestrian).
    pub actors: Array,
    /// uint8 `[32]`: 1 for a row that holds a road user.
    pub actors_mask: Array,
    /// float32 [K, 2]: the next dense route points, 1 m apart, ego frame, from the nearest.
    pub route: Array,
    /// The lane's speed limit, m/s.
    pub speed_limit_mps: f32,
}

impl PrivilegedFields {
    /// The fields of one `/privileged` message.
    pub fn of(message: &mv::PrivilegedObservation) -> PrivilegedFields {
        let mut actors = vec![0.0f32; ACTOR_ROWS * ACTOR_COLUMNS.len()];
        let mut mask = vec![0u8; ACTOR_ROWS];
        for (i, a) in message.actors.iter().take(ACTOR_ROWS).enumerate() {
            let p = a.position_ego_m.unwrap_or_default();
            let row = [
                p.x,
                p.y,
                a.yaw_rad,
                a.speed_mps,
                a.length_m,
                a.width_m,
                f64::from(a.kind),
                f64::from(u8::from(a.braking)),
            ];
            for (j, v) in row.into_iter().enumerate() {
                actors[i * ACTOR_COLUMNS.len() + j] = v as f32;
            }
            mask[i] = 1;
        }
        let route: Vec<f32> = message
            .route_ego_m
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32])
            .collect();
        PrivilegedFields {
            light_state: message.light_state,
            light_distance_m: message.light_distance_m as f32,
            actors: Array::f32(&[ACTOR_ROWS as u32, ACTOR_COLUMNS.len() as u32], actors),
            actors_mask: Array::u8(&[ACTOR_ROWS as u32], mask),
            route: Array::f32(&[message.route_ego_m.len() as u32, 2], route),
            speed_limit_mps: message.speed_limit_mps as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actors_fill_rows_in_order_and_the_rest_is_masked() {
        let message = mv::PrivilegedObservation {
            time_s: 1.0,
            light_state: 3,
            light_distance_m: 12.5,
            actors: vec![
                mv::ActorToken {
                    id: "a".into(),
                    position_ego_m: Some(mv::Vec2 { x: 5.0, y: -1.0 }),
                    yaw_rad: 0.5,
                    speed_mps: 2.0,
                    length_m: 4.0,
                    width_m: 1.8,
                    kind: 1,
                    braking: true,
                },
                mv::ActorToken {
                    id: "p".into(),
                    position_ego_m: Some(mv::Vec2 { x: 9.0, y: 3.0 }),
                    kind: 3,
                    ..Default::default()
                },
            ],
            route_ego_m: vec![mv::Vec2 { x: 0.0, y: 0.0 }, mv::Vec2 { x: 1.0, y: 0.1 }],
            speed_limit_mps: 13.9,
        };
        let f = PrivilegedFields::of(&message);
        assert_eq!((f.light_state, f.light_distance_m), (3, 12.5));
        assert_eq!(f.actors.shape, [32, 8]);
        let rows = f.actors.as_f32();
        assert_eq!(rows[..8], [5.0, -1.0, 0.5, 2.0, 4.0, 1.8, 1.0, 1.0]);
        assert_eq!(rows[8..16], [9.0, 3.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0]);
        assert!(rows[16..].iter().all(|v| *v == 0.0));
        assert_eq!(f.actors_mask.data[..3], [1, 1, 0]);
        assert_eq!(f.route.shape, [2, 2]);
        assert_eq!(f.route.as_f32(), [0.0, 0.0, 1.0, 0.1]);
        assert_eq!(f.speed_limit_mps, 13.9);
    }
}
