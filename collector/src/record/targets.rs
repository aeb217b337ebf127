//! TransFuser++ target points: the route downsampled to keypoints at every road-option change
//! or every 50 m; the target is the next keypoint after popping those closer than 7.5 m, and
//! the command is that keypoint's road option.

use mvdata_traffic::geometry::Vec2;
use mvdata_traffic::route::{EgoRoute, RoadOption};

/// Keypoints are at most this far apart along the route, m.
pub const KEYPOINT_SPACING_M: f64 = 50.0;
/// Keypoints closer than this to the ego are popped, m.
pub const POP_DISTANCE_M: f64 = 7.5;

/// One keypoint: position and the road option of the stretch it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    pub position: Vec2,
    pub option: RoadOption,
}

/// Tracks the target points of an episode.
#[derive(Debug, Clone)]
pub struct TargetPlanner {
    keypoints: Vec<Keypoint>,
    next: usize,
}

impl TargetPlanner {
    pub fn new(route: &EgoRoute) -> TargetPlanner {
        let mut keypoints: Vec<Keypoint> = Vec::new();
        let mut last_s = f64::NEG_INFINITY;
        let mut last_option = None;
        for p in &route.points {
            if Some(p.option) != last_option || p.s_m - last_s >= KEYPOINT_SPACING_M {
                keypoints.push(Keypoint {
                    position: p.position,
                    option: p.option,
                });
                last_s = p.s_m;
                last_option = Some(p.option);
            }
        }
        if let Some(end) = route.points.last()
            && keypoints.last().is_none_or(|k| k.position != end.position)
        {
            keypoints.push(Keypoint {
                position: end.position,
                option: RoadOption::LaneFollow,
            });
        }
        TargetPlanner { keypoints, next: 0 }
    }

    pub fn keypoints(&self) -> &[Keypoint] {
        &self.keypoints
    }

    /// Pops keypoints within 7.5 m of the ego (never the last one) and returns the target
    /// and the one after it.
    pub fn update(&mut self, ego: Vec2) -> (Keypoint, Keypoint) {
        while self.next + 1 < self.keypoints.len()
            && self.keypoints[self.next].position.distance(ego) < POP_DISTANCE_M
        {
            self.next += 1;
        }
        let target = self.keypoints[self.next];
        let after = self.keypoints[(self.next + 1).min(self.keypoints.len() - 1)];
        (target, after)
    }
}
