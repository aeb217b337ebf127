//! Benchmark (not a test): the policy protocol's overhead per step, policy time excluded. One
//! observation of the real sizes (a camera JPEG of a rendered-like frame, the 2 x 256 x 256
//! LiDAR BEV, the physics and route arrays) goes to a policy that answers a fixed set of 8
//! waypoints through the `mvdata.policy` Python module; the round trip is timed on our side: encoding,
//! the pipes, the helper's decoding and encoding, our decoding and the checks.
//! Run: `cargo run --release -p mvdata-collector --example bench_policy [-- PYTHON [STEPS]]`.

use std::time::{Duration, Instant};

use mvdata_collector::policy::process::PolicyProcess;
use mvdata_collector::policy::protocol::{ObservationMessage, action_of};
use mvdata_collector::policy::worker::PolicySettings;
use mvdata_collector::record::jpeg::JpegEncoder;
use mvdata_schemas::{Array, PhysicsLayout};
use mvdata_sim::sensors::camera::CameraImage;

fn main() {
    let mut args = std::env::args().skip(1);
    let python = args.next().unwrap_or_else(|| ".venv/bin/python".into());
    let steps: usize = args.next().map_or(2000, |s| s.parse().expect("STEPS"));
    let command = format!(
        "'{python}' -c \"import numpy as np, mvdata.policy as p; w = np.stack([np.arange(1, 9) * 1.25, np.zeros(8)], 1).astype(np.float32); p.serve(lambda obs: {{'waypoints': w}})\""
    );
    let (layout, bounds) = mvdata_collector::evaluation::catalogue_bounds().unwrap();
    let settings = PolicySettings {
        command: command.clone(),
        policy_hz: 20,
        timeout_s: 10.0,
        startup_timeout_s: 60.0,
        layout,
        bounds,
        record: None,
        town_cache: std::env::temp_dir(),
        creep: true,
    };
    let mut process = PolicyProcess::start(
        &command,
        &settings.hello(),
        Duration::from_secs(60),
        "bench policy",
    )
    .expect("the benchmark policy starts");
    let observation = observation(layout);
    let kb = rmp_serde::to_vec_named(&observation).unwrap().len() as f64 / 1024.0;
    // Warm up, then time.
    for _ in 0..50 {
        process
            .request(&observation, "action", Duration::from_secs(10))
            .unwrap();
    }
    let started = Instant::now();
    for _ in 0..steps {
        let reply = process
            .request(&observation, "action", Duration::from_secs(10))
            .unwrap();
        action_of(&reply).unwrap();
    }
    let per_step_ms = started.elapsed().as_secs_f64() * 1e3 / steps as f64;
    process.close();
    println!(
        "| policy protocol round trip, observation of {kb:.0} KiB, {steps} steps | {per_step_ms:.3} ms/step |"
    );
}

/// An observation of the real sizes: the JPEG of a sky / buildings / road image like the
/// camera's, at its quality.
fn observation(layout: PhysicsLayout) -> ObservationMessage {
    let (w, h) = (1024, 256);
    let mut image = CameraImage::new(w, h);
    for v in 0..h {
        for u in 0..w {
            let px: [u8; 3] = if v < h / 2 {
                if (u / 97) % 3 == 0 && v > 40 + (u % 37) {
                    [150 - (u % 50) as u8, 90, 60 + (v % 40) as u8]
                } else {
                    [170 - (v / 2) as u8, 200 - (v / 2) as u8, 235]
                }
            } else if (u / 16) % 4 == 0 && v > 200 {
                [230, 230, 230]
            } else {
                [80 + (u % 7) as u8, 80, 85 + (v % 5) as u8]
            };
            image.rgb[3 * (v * w + u)..3 * (v * w + u) + 3].copy_from_slice(&px);
        }
    }
    let jpeg = JpegEncoder::new().unwrap().encode(&image).unwrap();
    let bev: Vec<u8> = (0..2 * 256 * 256)
        .map(|i: usize| ((i * 7919) % 13).min(5) as u8)
        .collect();
    let d = layout.len() as u32;
    ObservationMessage {
        kind: "observation".into(),
        rgb_jpeg: Some(jpeg),
        lidar_bev: Some(Array::u8(&[2, 256, 256], bev)),
        target_point: Array::f32(&[2], [20.0, 1.5]),
        command: 4,
        speed: 5.0,
        physics: Array::f32(&[d], (0..d).map(|i| i as f32 / d as f32)),
        physics_mask: Array::u8(&[d], vec![1; d as usize]),
        physics_raw: Array::f32(&[d], (0..d).map(|i| i as f32)),
        vehicle: "vehicle.lincoln.mkz_2017".into(),
        episode: "bench".into(),
        time_s: 12.5,
        step: 250,
        route: Array::f32(&[64, 2], (0..128).map(|i| i as f32 * 0.5)),
        light_state: 1,
        light_distance_m: 40.0,
        actors: Array::f32(&[32, 8], (0..256).map(|i| (i % 17) as f32)),
        actors_mask: Array::u8(&[32], vec![1; 32]),
        speed_limit_mps: 13.9,
    }
}
