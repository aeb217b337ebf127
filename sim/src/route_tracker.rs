//! Where the ego is along its dense route: progress (arc length), the nearest point and the
//! lateral distance from the route's centre-line, tracked forward step by step.

use crate::EgoRoute;
use crate::geometry::Vec2;

/// How far ahead of the last match the tracker searches, m (one step at any speed is < 3 m).
const SEARCH_AHEAD_M: f64 = 30.0;
/// How far behind (the route can loop back near itself; never match far behind).
const SEARCH_BEHIND_M: f64 = 5.0;

/// The ego's projection onto its route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteProgress {
    /// Index of the nearest dense point.
    pub index: usize,
    /// Arc length of the projection, m.
    pub s_m: f64,
    /// Distance from the centre-line, m.
    pub lateral_m: f64,
}

/// Follows the ego along the route.
#[derive(Debug, Clone)]
pub struct RouteTracker {
    last_index: usize,
}

impl Default for RouteTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl RouteTracker {
    pub fn new() -> Self {
        RouteTracker { last_index: 0 }
    }

    /// Projects a position onto the route near the previous match.
    pub fn update(&mut self, route: &EgoRoute, position: Vec2) -> RouteProgress {
        let progress = project(
            route,
            position,
            self.last_index,
            SEARCH_BEHIND_M,
            SEARCH_AHEAD_M,
        );
        self.last_index = progress.index;
        progress
    }
}

/// The projection of `position` onto the route segments within a window around `around`.
pub fn project(
    route: &EgoRoute,
    position: Vec2,
    around: usize,
    behind_m: f64,
    ahead_m: f64,
) -> RouteProgress {
    let points = &route.points;
    let n = points.len();
    if n < 2 {
        return RouteProgress {
            index: 0,
            s_m: 0.0,
            lateral_m: points
                .first()
                .map_or(0.0, |p| p.position.distance(position)),
        };
    }
    let spacing = (points[1].s_m - points[0].s_m).max(1e-6);
    let lo = around.saturating_sub((behind_m / spacing).ceil() as usize);
    let hi = (around + (ahead_m / spacing).ceil() as usize).min(n - 1);
    let mut best = RouteProgress {
        index: around.min(n - 1),
        s_m: points[around.min(n - 1)].s_m,
        lateral_m: f64::INFINITY,
    };
    for i in lo..hi.max(lo + 1).min(n - 1) {
        let (a, b) = (points[i].position, points[i + 1].position);
        let d = b - a;
        let len2 = d.x * d.x + d.y * d.y;
        let t = if len2 > 0.0 {
            (((position.x - a.x) * d.x + (position.y - a.y) * d.y) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let distance = a.lerp(b, t).distance(position);
        if distance < best.lateral_m {
            best = RouteProgress {
                index: if t < 0.5 { i } else { i + 1 },
                s_m: points[i].s_m + t * (points[i + 1].s_m - points[i].s_m),
                lateral_m: distance,
            };
        }
    }
    best
}
