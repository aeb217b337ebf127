//! Benchmark (not a test): time per SUMO step with 150 background vehicles, bare versus with
//! the per-step work of an episode (ego move, background upkeep, nearby-vehicle readout within
//! the LiDAR range, route signal states); and the traffic density the ego sees (the mean number
//! of vehicles and of pedestrians within 100 m of it, over the steps, the mean of ten seeds'
//! traffic). Run:
//! `cargo run --release -p mvdata-traffic --example bench_step`; with `--bare`, only the bare
//! step (best of 3), to measure it next to another benchmark; with `--density [RADIUS ...]`,
//! only the density on the default town; with `--net FILE [RADIUS ...]`, only the density, on
//! that net with 80 background vehicles (the command's default).

use std::path::{Path, PathBuf};
use std::time::Instant;

use mvdata_sim::scene::EgoShape;
use mvdata_traffic::{SceneConfig, Town, TownSpec, TrafficScene};

const STEPS: usize = 2000;
const BACKGROUND: usize = 150;
/// Background vehicles on a net given with `--net` (mvcollect's default).
const NET_BACKGROUND: usize = 80;
const READOUT_RADIUS_M: f64 = 85.0;
/// The radius of the density figure, m.
const DENSITY_RADIUS_M: f64 = 100.0;
/// The seeds the density is the mean of: the scene's own and the nine after it. One seed's
/// traffic puts 20 % more or fewer road users round the ego than another's, so one seed alone
/// cannot tell a 10 % change in the density.
const DENSITY_SEEDS: std::ops::RangeInclusive<u64> = SEED..=SEED + 9;
/// The scene's seed.
const SEED: u64 = 42;

/// The scene with traffic over the whole town (`radius_m` 0) or around the ego, on the default
/// town or on `net` (with its own fleet size).
fn config_around(net: Option<&Path>, radius_m: f64, seed: u64) -> SceneConfig {
    let base = config(seed);
    let (net_file, background_vehicles) = match net {
        Some(net) => (net.to_owned(), NET_BACKGROUND),
        None => (base.net_file.clone(), base.background_vehicles),
    };
    SceneConfig {
        net_file,
        background_vehicles,
        traffic_radius_m: radius_m,
        ..base
    }
}

fn config(seed: u64) -> SceneConfig {
    let cache = std::env::temp_dir().join("mvdata-bench-towns");
    SceneConfig {
        net_file: Town::Generated(TownSpec::default())
            .net_file(&cache)
            .unwrap(),
        seed,
        background_vehicles: BACKGROUND,
        pedestrians: 60,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        route_length_m: STEPS as f64 * 0.05 * 8.0 + 20.0,
        ego: EgoShape {
            length_m: 4.9,
            width_m: 2.1,
            height_m: 1.5,
            vclass: mvdata_sim::VehicleClass::Passenger,
        },
    }
}

/// Seconds per step of SUMO's bare step on the scene (the ego stays where it was inserted;
/// the fleet is kept at its size, as in an episode) and the mean number of vehicles SUMO had.
fn bare() -> (f64, f64) {
    let mut scene = TrafficScene::start(&config(SEED)).unwrap();
    let (mut in_step, mut vehicles) = (0.0, 0usize);
    for _ in 0..STEPS {
        in_step += scene.bare_step().unwrap();
        vehicles += scene.background_driving().unwrap();
    }
    scene.close().unwrap();
    (in_step / STEPS as f64, vehicles as f64 / STEPS as f64)
}

/// The mean number of vehicles and of pedestrians within `DENSITY_RADIUS_M` of the ego as it
/// moves along its route, over every 5th step (a recorded frame's rate), with `seed`'s traffic.
fn density(net: Option<&Path>, radius_m: f64, seed: u64) -> (f64, f64) {
    let mut scene = TrafficScene::start(&config_around(net, radius_m, seed)).unwrap();
    let start_s = scene.route.points[0].s_m + 2.5;
    let (mut vehicles, mut pedestrians, mut frames) = (0usize, 0usize, 0usize);
    for step in 1..=STEPS {
        let pose = scene.pose_on_route(start_s + step as f64 * 0.4);
        scene.step_timed(pose, 8.0).unwrap();
        if step % 5 == 0 {
            vehicles += scene
                .nearby_vehicles(pose.position, DENSITY_RADIUS_M)
                .unwrap()
                .len();
            pedestrians += scene
                .nearby_pedestrians(pose.position, DENSITY_RADIUS_M)
                .unwrap()
                .len();
            frames += 1;
        }
    }
    scene.close().unwrap();
    (
        vehicles as f64 / frames as f64,
        pedestrians as f64 / frames as f64,
    )
}

/// Per step: (whole loop, time inside SUMO's step alone, mean vehicles read). The rest of the
/// loop is what the episode adds around the step: ego move, background upkeep, nearby-vehicle
/// readout and the route's signal states.
fn full(all_vehicles: bool, radius_m: f64) -> (f64, f64, f64) {
    let mut scene = TrafficScene::start(&config_around(None, radius_m, SEED)).unwrap();
    let start_s = scene.route.points[0].s_m + 2.5;
    let mut read = 0usize;
    let radius = if all_vehicles {
        1.0e6
    } else {
        READOUT_RADIUS_M
    };
    let mut in_step = 0.0;
    let t = Instant::now();
    for step in 1..=STEPS {
        let pose = scene.pose_on_route(start_s + step as f64 * 0.4);
        in_step += scene.step_timed(pose, 8.0).unwrap();
        read += scene.nearby_vehicles(pose.position, radius).unwrap().len();
        std::hint::black_box(scene.route_signal_states().unwrap());
    }
    let per_step = t.elapsed().as_secs_f64() / STEPS as f64;
    scene.close().unwrap();
    (per_step, in_step / STEPS as f64, read as f64 / STEPS as f64)
}

fn main() {
    if std::env::args().nth(1).as_deref() == Some("--bare") {
        let best = (0..3).map(|_| bare().0).fold(f64::INFINITY, f64::min);
        println!("bare SUMO step {:.4} ms", best * 1e3);
        return;
    }
    // Traffic around the ego at these radii besides the whole town (default: the default's),
    // on the default town or only the density on a net of the user's.
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let density_only = args.first().map(String::as_str) == Some("--density");
    if density_only {
        args.remove(0);
    }
    let net = (args.first().map(String::as_str) == Some("--net")).then(|| {
        let net = PathBuf::from(args.get(1).expect("--net FILE"));
        args.drain(..2);
        net
    });
    let radii: Vec<f64> = args
        .iter()
        .map(|a| a.parse().expect("a radius in metres"))
        .collect();
    let radii = if radii.is_empty() {
        vec![mvdata_traffic::around::GRID_TOWN_RADIUS_M]
    } else {
        radii
    };
    if net.is_some() || density_only {
        print_density(net.as_deref(), &radii);
        return;
    }
    // Alternate the variants and keep each one's best of five: the machine is shared.
    let (mut best_bare, mut bare_vehicles) = (f64::INFINITY, 0.0);
    let mut best_full = (f64::INFINITY, 0.0, 0.0);
    let mut best_all = (f64::INFINITY, 0.0, 0.0);
    let mut best_around = vec![(f64::INFINITY, 0.0, 0.0); radii.len()];
    for _ in 0..5 {
        let (per_step, vehicles) = bare();
        if per_step < best_bare {
            (best_bare, bare_vehicles) = (per_step, vehicles);
        }
        for (best, f) in [
            (&mut best_full, full(false, 0.0)),
            (&mut best_all, full(true, 0.0)),
        ] {
            if f.0 < best.0 {
                *best = f;
            }
        }
        for (best, &radius_m) in best_around.iter_mut().zip(&radii) {
            let f = full(false, radius_m);
            if f.0 < best.0 {
                *best = f;
            }
        }
    }
    let ms = |s: f64| s * 1e3;
    println!("SUMO step, {BACKGROUND} background vehicles, {STEPS} steps (best of 5)");
    println!("| variant | ms/step | vs bare step | added around the step (ms, vs bare) |");
    println!("| --- | --- | --- | --- |");
    println!(
        "| bare SUMO step (ego not moved; {bare_vehicles:.0} vehicles driving on average) | {:.3} | 1.00 | - |",
        ms(best_bare)
    );
    let mut rows = vec![
        (
            format!("episode step, readout within {READOUT_RADIUS_M} m"),
            best_full,
        ),
        (
            "episode step, readout of every vehicle".to_owned(),
            best_all,
        ),
    ];
    for (&radius_m, &best) in radii.iter().zip(&best_around) {
        rows.push((
            format!("episode step, traffic within {radius_m} m of the ego"),
            best,
        ));
    }
    for (name, (total, in_step, vehicles)) in rows {
        let added = total - in_step;
        println!(
            "| {name} ({vehicles:.0} vehicles read) | {:.3} | {:.2} | {:.3} ({:.0} %) |",
            ms(total),
            total / best_bare,
            ms(added),
            100.0 * added / best_bare
        );
    }
    print_density(None, &radii);
}

/// The density on the default town or `net`: each seed's town-wide and around-the-ego drives,
/// and their means.
fn print_density(net: Option<&Path>, radii: &[f64]) {
    let town: Vec<(f64, f64)> = DENSITY_SEEDS.map(|seed| density(net, 0.0, seed)).collect();
    let mean = |d: &[(f64, f64)]| {
        let n = d.len() as f64;
        (
            d.iter().map(|x| x.0).sum::<f64>() / n,
            d.iter().map(|x| x.1).sum::<f64>() / n,
        )
    };
    let (vehicles, pedestrians) = mean(&town);
    let seeds = format!("{}-{}", DENSITY_SEEDS.start(), DENSITY_SEEDS.end());
    println!(
        "| density within {DENSITY_RADIUS_M} m of the ego | {vehicles:.1} vehicles | {pedestrians:.1} pedestrians | mean of seeds {seeds} |"
    );
    for &radius_m in radii {
        let around: Vec<(f64, f64)> = DENSITY_SEEDS
            .map(|seed| density(net, radius_m, seed))
            .collect();
        let (vehicles, pedestrians) = mean(&around);
        // Each seed's change against its own town-wide drive: the spread one seed has.
        let change = |pick: fn(&(f64, f64)) -> f64| {
            // (Seeds with nobody within the density radius town-wide have no change.)
            let changes: Vec<f64> = around
                .iter()
                .zip(&town)
                .filter(|(_, t)| pick(t) > 0.0)
                .map(|(a, t)| 100.0 * (pick(a) / pick(t) - 1.0))
                .collect();
            if changes.is_empty() {
                return "-".to_owned();
            }
            let (lo, hi) = changes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
                    (lo.min(*c), hi.max(*c))
                });
            format!("{lo:+.0} to {hi:+.0} %")
        };
        println!(
            "| density within {DENSITY_RADIUS_M} m of the ego, traffic within {radius_m} m | {vehicles:.1} vehicles | {pedestrians:.1} pedestrians | mean of seeds {seeds}; one seed against its own town-wide drive: vehicles {}, pedestrians {} |",
            change(|x| x.0),
            change(|x| x.1)
        );
    }
}
