//! The expert's lateral control: pure pursuit from the rear axle (the wheelbase sets the
//! geometry, so a longer vehicle's body swings wider through a turn), and the ego's pose
//! rolled out along that steering for the forecast.

use super::Expert;
use super::hazards::FORECAST_STEP_S;
use crate::Pose2;
use crate::driver::Observation;
use crate::geometry::{Vec2, wrap_angle};
use crate::route::EgoRoute;
use crate::route_tracker::project;

/// Pure pursuit aims at most this many radii of the tightest bend within its reach ahead, but
/// never nearer than the vehicle's turning radius at its speed or `MIN_LOOKAHEAD_M`.
const BEND_LOOKAHEAD_RADII: f64 = 0.5;
const MIN_LOOKAHEAD_M: f64 = 2.5;

impl Expert {
    /// Pure pursuit from the rear axle: steer in [-1, 1] and the aim point.
    pub(super) fn steer(&self, obs: &Observation<'_>) -> (f64, Vec2) {
        let s = obs.state;
        let position = s.position_m;
        let (steer, aim, _) = self.pursuit(
            obs.route,
            position,
            s.yaw_rad,
            s.speed_mps(),
            obs.progress.index,
        );
        (steer, aim)
    }

    /// Pure pursuit from the rear axle of a box centre at `position` heading `yaw_rad` at
    /// `speed_mps`, near route point `around`: the steer in [-1, 1], the aim point and the rear
    /// axle's route index.
    pub(super) fn pursuit(
        &self,
        route: &EgoRoute,
        position: Vec2,
        yaw_rad: f64,
        speed_mps: f64,
        around: usize,
    ) -> (f64, Vec2, usize) {
        let heading = Vec2::from_heading(yaw_rad);
        let wheelbase = self.params.wheelbase_m;
        let rear = position - heading * (wheelbase / 2.0);
        let rear_progress = project(route, rear, around, 10.0, 10.0);
        let points = &route.points;
        let lookahead = self.lookahead_m(speed_mps);
        let reach_s = rear_progress.s_m + lookahead;
        let reach_index = points
            .partition_point(|p| p.s_m < reach_s)
            .min(points.len() - 1);
        let max_angle =
            self.params.max_road_wheel_angle_rad * self.profile.steer_factor_at(speed_mps);
        // A bend within reach shortens the lookahead: aimed further than its radius, pure
        // pursuit cuts the bend and overshoots its exit. Not below the vehicle's own turning
        // radius: a bend tighter than the vehicle can turn (a hook in a junction's lane) is cut
        // smoothly, not chased at full lock.
        let tightest = self.curvature_per_m[rear_progress.index.min(reach_index)..=reach_index]
            .iter()
            .fold(0.0, |a: f64, &k| a.max(k));
        let turning_radius = wheelbase / max_angle.tan();
        let bend_lookahead = (BEND_LOOKAHEAD_RADII / tightest.max(1e-6))
            .max(turning_radius)
            .max(MIN_LOOKAHEAD_M);
        let aim_s = rear_progress.s_m + lookahead.min(bend_lookahead);
        let aim_index = points
            .partition_point(|p| p.s_m < aim_s)
            .min(points.len() - 1);
        let aim = points[aim_index].position;
        let to_aim = aim - rear;
        let alpha = wrap_angle(to_aim.heading() - yaw_rad);
        let distance = to_aim.norm().max(1.0);
        let delta = (2.0 * wheelbase * alpha.sin() / distance).atan();
        (
            (delta / max_angle).clamp(-1.0, 1.0),
            aim,
            rear_progress.index,
        )
    }

    /// How far beyond the rear axle pure pursuit aims at a speed, m.
    pub(super) fn lookahead_m(&self, speed_mps: f64) -> f64 {
        (self.params.wheelbase_m + 1.5).max(4.0) + 0.5 * speed_mps
    }

    /// The ego's box centre poses at the forecast's arc lengths: its own pose rolled out with
    /// the steering it drives by (pure pursuit on a kinematic single track, every 0.5 m at
    /// most), so the forecast sweeps where its body will go, corner cutting and a long
    /// vehicle's wider swing included, not the lane's centre-line.
    pub(super) fn pose_rollout(&self, obs: &Observation<'_>, rollout_s: &[f64]) -> Vec<Pose2> {
        let wheelbase = self.params.wheelbase_m;
        let mut position = obs.state.position_m;
        let mut yaw = obs.state.yaw_rad;
        let mut index = obs.progress.index;
        let mut s_before = obs.progress.s_m;
        // Not past the route's end: there the episode ends, and pure pursuit, its aim point
        // behind it, would roll the ego round in circles.
        let end_s = obs.route.length_m();
        rollout_s
            .iter()
            .take_while(|&&s| s <= end_s)
            .map(|&s| {
                let ds = (s - s_before).max(0.0);
                s_before = s;
                let speed = ds / FORECAST_STEP_S;
                let pieces = (ds / 0.5).ceil().max(1.0);
                let step = ds / pieces;
                for _ in 0..pieces as usize {
                    let (steer, _, rear_index) =
                        self.pursuit(obs.route, position, yaw, speed, index);
                    index = rear_index;
                    let angle = steer
                        * self.params.max_road_wheel_angle_rad
                        * self.profile.steer_factor_at(speed);
                    // The rear axle moves along the heading; the centre is half a wheelbase ahead.
                    let rear = position - Vec2::from_heading(yaw) * (wheelbase / 2.0)
                        + Vec2::from_heading(yaw) * step;
                    yaw += step * angle.tan() / wheelbase;
                    position = rear + Vec2::from_heading(yaw) * (wheelbase / 2.0);
                }
                Pose2 {
                    position,
                    yaw_rad: yaw,
                }
            })
            .collect()
    }
}
