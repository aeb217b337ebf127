//! The physics signature of driven episodes (`mvcollect evaluate --signature`): how each
//! vehicle's physics shows in its motion, and how well the vehicles' measured figures rank
//! with what their profiles predict (Spearman's rank correlation across vehicles).
//!
//! Measured per episode, from the 20 Hz ego state:
//! - launch acceleration: the highest 1 s mean forward acceleration with throttle and no brake
//!   from a speed below 8 m/s;
//! - braking deceleration: the highest 1 s mean deceleration with the brake applied;
//! - cornering speed: the mean speed while turning hard (yaw rate above 0.25 rad/s, above
//!   1 m/s), which in a grid town is the 90-degree turns at junctions;
//! - trip time: the simulated time of a completed route.
//!
//! Predicted per profile (before any controller; `capability.rs`): the launch at the throttle
//! cap (the dynamics model from rest at the fixed controller's 0.75, measured alike), the
//! first-gear launch capability (peak engine torque through first gear and the final ratio at
//! the wheel radius over the mass, capped at 1 g), brake capacity (the brakes' wheel force over
//! the mass), the lateral limit (tyres with lateral load transfer, or rollover) and the
//! power-to-mass ratio (for trip time). Braking while a vehicle hazard is forecast is left out:
//! braking measures planned stops.

use std::collections::{BTreeMap, VecDeque};
use std::io::Write;

use serde::Serialize;

use mvdata_schemas::VehicleProfile;

use crate::episode::{EpisodeSummary, StepView};
pub use mvdata_sim::capability::Capability;
use mvdata_sim::infractions::EpisodeEnd;

use mvdata_sim::capability::{LAUNCH_BELOW_MPS, WINDOW_STEPS};
/// A step turns hard above this yaw rate, rad/s.
const TURN_YAW_RATE_RAD_PER_S: f64 = 0.25;

/// Accumulates one episode's figures from its steps.
#[derive(Debug, Default)]
pub struct SignatureTrace {
    /// (speed, forward acceleration) of the steps of the current launch window.
    launch: VecDeque<(f64, f64)>,
    braking: VecDeque<f64>,
    launch_best_mps2: Option<f64>,
    braking_best_mps2: Option<f64>,
    turn_speed_sum_mps: f64,
    turn_steps: usize,
    /// The speed at every step (20 Hz), for the speed-over-time plot.
    speed_mps: Vec<f32>,
}

/// The mean of a full window, after pushing `value` (`None` resets the window).
fn push_window(window: &mut VecDeque<f64>, value: Option<f64>) -> Option<f64> {
    match value {
        None => {
            window.clear();
            None
        }
        Some(v) => {
            window.push_back(v);
            if window.len() > WINDOW_STEPS {
                window.pop_front();
            }
            (window.len() == WINDOW_STEPS).then(|| window.iter().sum::<f64>() / WINDOW_STEPS as f64)
        }
    }
}

fn max_opt(best: Option<f64>, value: Option<f64>) -> Option<f64> {
    match (best, value) {
        (Some(b), Some(v)) => Some(b.max(v)),
        (b, v) => b.or(v),
    }
}

impl SignatureTrace {
    /// Takes one step.
    pub fn on_step(&mut self, view: &StepView<'_>) {
        self.observe(
            view.state.speed_mps(),
            view.state.accel_body_mps2.x,
            view.state.yaw_rate_rad_per_s,
            view.control.throttle,
            view.control.brake,
            view.plan.vehicle_hazard,
        );
    }

    /// Takes one step's speed (m/s), forward acceleration (m/s²), yaw rate (rad/s), pedals and
    /// whether the expert saw a vehicle hazard (emergency stops are not ordinary braking).
    pub fn observe(
        &mut self,
        speed_mps: f64,
        accel_mps2: f64,
        yaw_rate_rad_per_s: f64,
        throttle: f64,
        brake: f64,
        hazard: bool,
    ) {
        // A launch window: 1 s of throttle without brake that began below the launch speed (a
        // vehicle that passes it within the second keeps its window, as in `capability.rs`).
        if throttle > 0.0 && brake == 0.0 {
            self.launch.push_back((speed_mps, accel_mps2));
            if self.launch.len() > WINDOW_STEPS {
                self.launch.pop_front();
            }
            if self.launch.len() == WINDOW_STEPS && self.launch[0].0 < LAUNCH_BELOW_MPS {
                let mean = self.launch.iter().map(|s| s.1).sum::<f64>() / WINDOW_STEPS as f64;
                self.launch_best_mps2 = max_opt(self.launch_best_mps2, Some(mean));
            }
        } else {
            self.launch.clear();
        }
        let braking = brake > 0.0 && speed_mps > 0.1 && !hazard;
        let mean = push_window(&mut self.braking, braking.then_some(-accel_mps2));
        self.braking_best_mps2 = max_opt(self.braking_best_mps2, mean);
        self.speed_mps.push(speed_mps as f32);
        if speed_mps > 1.0 && yaw_rate_rad_per_s.abs() > TURN_YAW_RATE_RAD_PER_S {
            self.turn_speed_sum_mps += speed_mps;
            self.turn_steps += 1;
        }
    }

    /// The episode's figures; `route_index` is the route's place in the plan.
    pub fn finish(self, summary: &EpisodeSummary, route_index: usize) -> EpisodeSignature {
        EpisodeSignature {
            vehicle: summary.vehicle.clone(),
            seed: summary.seed,
            route_index,
            launch_accel_mps2: self.launch_best_mps2,
            braking_decel_mps2: self.braking_best_mps2,
            corner_speed_mps: (self.turn_steps > 0)
                .then(|| self.turn_speed_sum_mps / self.turn_steps as f64),
            trip_time_s: (summary.end == Some(EpisodeEnd::Completed)).then_some(summary.time_s),
            clean: summary.scores.is_clean(),
            speed_mps: self.speed_mps,
        }
    }
}

/// One episode's measured figures (`None`: the episode had no such moment).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeSignature {
    pub vehicle: String,
    pub seed: u64,
    pub route_index: usize,
    pub launch_accel_mps2: Option<f64>,
    pub braking_decel_mps2: Option<f64>,
    pub corner_speed_mps: Option<f64>,
    pub trip_time_s: Option<f64>,
    pub clean: bool,
    /// The speed at every 20 Hz step (not in the JSON report).
    #[serde(skip)]
    pub speed_mps: Vec<f32>,
}

/// One vehicle's figures: medians over its episodes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleSignature {
    pub vehicle: String,
    pub episodes: usize,
    pub clean: usize,
    pub launch_accel_mps2: Option<f64>,
    pub braking_decel_mps2: Option<f64>,
    pub corner_speed_mps: Option<f64>,
    pub trip_time_s: Option<f64>,
    pub capability: Capability,
}

/// The report: per vehicle, and the rank correlations across vehicles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignatureReport {
    pub vehicles: Vec<VehicleSignature>,
    /// Launch acceleration against the launch at the throttle cap (`launch_at_cap_mps2`).
    pub rho_launch: Option<f64>,
    /// Launch acceleration against the first-gear launch capability (`launch_mps2`).
    pub rho_launch_first_gear: Option<f64>,
    /// Braking deceleration against brake capacity.
    pub rho_braking: Option<f64>,
    /// Cornering speed against the lateral limit.
    pub rho_cornering: Option<f64>,
    /// Trip time against power-to-mass (negative when stronger vehicles are faster).
    pub rho_trip_time: Option<f64>,
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    })
}

/// Ranks from 1, ties sharing their mean rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        i = j + 1;
    }
    ranks
}

/// Spearman's rank correlation of paired values (`None` below 3 pairs or without spread).
pub fn spearman(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 3 {
        return None;
    }
    let a = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let b = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    (va > 0.0 && vb > 0.0).then(|| cov / (va * vb).sqrt())
}

/// The report of episodes of the given profiles (in the profiles' order).
pub fn report(profiles: &[VehicleProfile], episodes: &[EpisodeSignature]) -> SignatureReport {
    let mut by_vehicle: BTreeMap<&str, Vec<&EpisodeSignature>> = BTreeMap::new();
    for e in episodes {
        by_vehicle.entry(&e.vehicle).or_default().push(e);
    }
    let vehicles: Vec<VehicleSignature> = profiles
        .iter()
        .filter_map(|p| {
            let eps = by_vehicle.get(p.id.as_str())?;
            let figure = |f: fn(&EpisodeSignature) -> Option<f64>| {
                median(eps.iter().filter_map(|e| f(e)).collect())
            };
            Some(VehicleSignature {
                vehicle: p.id.clone(),
                episodes: eps.len(),
                clean: eps.iter().filter(|e| e.clean).count(),
                launch_accel_mps2: figure(|e| e.launch_accel_mps2),
                braking_decel_mps2: figure(|e| e.braking_decel_mps2),
                corner_speed_mps: figure(|e| e.corner_speed_mps),
                trip_time_s: figure(|e| e.trip_time_s),
                capability: Capability::of(p),
            })
        })
        .collect();
    let rho = |measured: fn(&VehicleSignature) -> Option<f64>,
               predicted: fn(&Capability) -> f64| {
        let pairs: Vec<(f64, f64)> = vehicles
            .iter()
            .filter_map(|v| measured(v).map(|m| (m, predicted(&v.capability))))
            .collect();
        spearman(&pairs)
    };
    SignatureReport {
        rho_launch: rho(|v| v.launch_accel_mps2, |c| c.launch_at_cap_mps2),
        rho_launch_first_gear: rho(|v| v.launch_accel_mps2, |c| c.launch_mps2),
        rho_braking: rho(|v| v.braking_decel_mps2, |c| c.brake_mps2),
        rho_cornering: rho(|v| v.corner_speed_mps, |c| c.lateral_mps2),
        rho_trip_time: rho(|v| v.trip_time_s, |c| c.power_to_mass_w_per_kg),
        vehicles,
    }
}

/// Writes the report as a Markdown table and the correlations below it.
pub fn write_table(out: &mut impl Write, report: &SignatureReport) -> std::io::Result<()> {
    let f = |v: Option<f64>, digits: usize| v.map_or("-".to_owned(), |x| format!("{x:.digits$}"));
    writeln!(
        out,
        "| vehicle | episodes | clean | launch m/s² (at the throttle cap; first gear) | braking m/s² (capacity) | corner speed m/s (lateral limit m/s²) | trip s (W/kg) |\n| --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for v in &report.vehicles {
        let c = &v.capability;
        writeln!(
            out,
            "| {} | {} | {} | {} ({:.1}; {:.1}) | {} ({:.1}) | {} ({:.1}) | {} ({:.0}) |",
            v.vehicle,
            v.episodes,
            v.clean,
            f(v.launch_accel_mps2, 2),
            c.launch_at_cap_mps2,
            c.launch_mps2,
            f(v.braking_decel_mps2, 2),
            c.brake_mps2,
            f(v.corner_speed_mps, 2),
            c.lateral_mps2,
            f(v.trip_time_s, 1),
            c.power_to_mass_w_per_kg,
        )?;
    }
    writeln!(
        out,
        "\nrank correlation (Spearman) across vehicles, measured vs predicted:\n\
         launch {} (vs first gear {}) | braking {} | cornering {} | trip time vs W/kg {}",
        f(report.rho_launch, 2),
        f(report.rho_launch_first_gear, 2),
        f(report.rho_braking, 2),
        f(report.rho_cornering, 2),
        f(report.rho_trip_time, 2),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_reversed_and_tied_data() {
        let up = [(1.0, 10.0), (2.0, 20.0), (3.0, 25.0), (4.0, 100.0)];
        assert!((spearman(&up).unwrap() - 1.0).abs() < 1e-12);
        let down: Vec<_> = up.iter().map(|&(a, b)| (a, -b)).collect();
        assert!((spearman(&down).unwrap() + 1.0).abs() < 1e-12);
        // Ties share their mean rank: ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4).
        let tied = [(1.0, 1.0), (2.0, 2.0), (2.0, 3.0), (3.0, 4.0)];
        let rho = spearman(&tied).unwrap();
        assert!((rho - 0.9486832980505138).abs() < 1e-9, "{rho}");
        assert_eq!(spearman(&up[..2]), None);
        assert_eq!(spearman(&[(1.0, 1.0), (1.0, 2.0), (1.0, 3.0)]), None);
        assert_eq!(ranks(&[3.0, 1.0, 3.0]), vec![2.5, 1.0, 2.5]);
    }

    #[test]
    fn the_trace_takes_the_best_full_second_of_launch_and_braking() {
        let mut t = SignatureTrace::default();
        // 0.5 s of a strong launch (too short to count), a pause, then 2 s at 2 m/s².
        for _ in 0..10 {
            t.observe(1.0, 5.0, 0.0, 1.0, 0.0, false);
        }
        t.observe(2.0, 0.0, 0.0, 0.0, 0.0, false);
        for _ in 0..40 {
            t.observe(3.0, 2.0, 0.0, 0.6, 0.0, false);
        }
        // An emergency stop at 8 m/s² (not ordinary braking), then 1 s at 4 m/s², then turning
        // at 5 m/s.
        for _ in 0..20 {
            t.observe(8.0, -8.0, 0.0, 0.0, 1.0, true);
        }
        for _ in 0..20 {
            t.observe(6.0, -4.0, 0.0, 0.0, 0.8, false);
        }
        for _ in 0..10 {
            t.observe(5.0, 0.0, 0.4, 0.2, 0.0, false);
        }
        assert_eq!(t.launch_best_mps2, Some(2.0));
        assert_eq!(t.braking_best_mps2, Some(4.0));
        assert_eq!(t.turn_steps, 10);
        assert!((t.turn_speed_sum_mps / t.turn_steps as f64 - 5.0).abs() < 1e-12);
    }
}
