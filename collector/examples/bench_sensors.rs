//! Benchmark (not a test): LiDAR rays per second per core, camera milliseconds per frame (both
//! views) per core, BEV milliseconds and the static world's build, on the default town with its
//! buildings, street furniture and parked cars, 150 vehicles and 60 pedestrians, every one in
//! its shape.
//! Run: `cargo run --release -p mvdata-collector --example bench_sensors`.
//! `-- --camera-only ROUNDS` times only the camera (the best of ROUNDS means of 20 frames, on
//! one core) and `-- --dump DIR` also writes the two views' last pictures to `DIR/front.bin`
//! and `DIR/augmented.bin` (RGB, then depth as little-endian `f32`, then the semantic ids;
//! `scripts/bench/compare_pictures.py` compares two such files).

use std::time::Instant;

use mvdata_sim::scene::EgoShape;
use mvdata_sim::sensors::rig::{RigConfig, SensorRig};
use mvdata_sim::sensors::world::StaticWorld;
use mvdata_sim::sensors::{bev, camera, lidar};
use mvdata_traffic::{SceneConfig, Town, TownSpec, TrafficScene};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value_of = |flag: &str| {
        args.iter().position(|a| a == flag).map(|i| {
            args.get(i + 1)
                .unwrap_or_else(|| panic!("{flag} needs a value"))
        })
    };
    let camera_rounds: Option<usize> = value_of("--camera-only").map(|n| {
        n.parse()
            .unwrap_or_else(|_| panic!("--camera-only {n}: not a count"))
    });
    let dump_dir = value_of("--dump").map(std::path::PathBuf::from);
    let cache = std::env::temp_dir().join("mvdata-bench-towns");
    let profile = mvdata_schemas::catalogue()[0].clone();
    let mut scene = TrafficScene::start(&SceneConfig {
        net_file: Town::Generated(TownSpec::default())
            .net_file(&cache)
            .unwrap(),
        seed: 42,
        background_vehicles: 150,
        pedestrians: 60,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        route_length_m: 400.0,
        ego: EgoShape {
            length_m: 4.9,
            width_m: 2.1,
            height_m: 1.5,
            vclass: mvdata_sim::VehicleClass::Passenger,
        },
    })
    .unwrap();
    // Let the fleet spread out and drive the ego 60 m into the town.
    for step in 1..=600 {
        let pose = scene.pose_on_route(2.5 + step as f64 * 0.1);
        scene.step(pose, 2.0).unwrap();
    }
    let ego = scene.pose_on_route(62.5);
    let vehicles = scene.nearby_actors(ego.position, 1.0e6).unwrap();
    let lights = scene.traffic_light_states().unwrap();
    // The world an episode builds once, before its first frame.
    let (world_s, world) = best_of(3, 1, || StaticWorld::build(&scene.road_map, 42));
    scene.close().unwrap();
    let rig = SensorRig {
        config: RigConfig::transfuser(&profile),
        world,
    };
    let light = |tls: &str, i: usize| {
        lights.get(tls).and_then(|s| s.chars().nth(i)).map_or(
            mvdata_sim::scene::LightState::Off,
            mvdata_sim::scene::LightState::from_sumo,
        )
    };
    let prisms = rig.world.frame_prisms(&vehicles, &light, ego.position);
    println!(
        "scene: {} road users, {} buildings, {} props, {} signal posts, {} prisms",
        vehicles.len(),
        rig.world.buildings.len(),
        rig.world.props.len(),
        rig.world.posts.len(),
        prisms.len()
    );

    let one_core = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = &rig.config;
    let rays = (c.lidar.columns() * c.lidar.channels) as f64;
    let (lidar_s, points) =
        one_core.install(|| best_of(5, 10, || lidar::scan(&c.lidar, &prisms, ego, 0)));
    // A frame's two views: the front camera and TransFuser++'s augmented one (shifted and
    // turned by the frame's draw), as the recorder draws them.
    let mut image = camera::CameraImage::new(c.camera.width, c.camera.height);
    let mut augmented = camera::CameraImage::new(c.camera.width, c.camera.height);
    let shift = camera::CameraShift::draw(42, 5);
    let mut views = || {
        camera::render(&c.camera, &rig.world, &prisms, ego, &mut image);
        camera::render_shifted(&c.camera, &rig.world, &prisms, ego, shift, &mut augmented);
    };
    if camera_rounds.is_some() || dump_dir.is_some() {
        let (camera_s, _) =
            one_core.install(|| best_of(camera_rounds.unwrap_or(1), 20, &mut views));
        println!("camera, both views, 1 core: {:.3} ms/frame", camera_s * 1e3);
        if let Some(dir) = dump_dir {
            std::fs::create_dir_all(&dir).unwrap();
            for (name, view) in [("front.bin", &image), ("augmented.bin", &augmented)] {
                let mut bytes = view.rgb.clone();
                bytes.extend(view.depth_m.iter().flat_map(|d| d.to_le_bytes()));
                bytes.extend(&view.semantic);
                std::fs::write(dir.join(name), bytes).unwrap();
            }
        }
        return;
    }
    let (camera_s, _) = one_core.install(|| best_of(5, 10, &mut views));
    let (bev_s, _) = best_of(5, 50, || bev::histogram(&points));
    let (two_lidar_s, _) = best_of(5, 10, || lidar::scan(&c.lidar, &prisms, ego, 0));
    let (two_camera_s, _) = best_of(5, 10, &mut views);

    println!(
        "| sensor | figure (1 core) | target | all cores ({}) |",
        rayon::current_num_threads()
    );
    println!("| --- | --- | --- | --- |");
    println!(
        "| LiDAR ({rays:.0} rays, {} points) | {:.1} Mrays/s | >= 20 Mrays/s | {:.1} Mrays/s |",
        points.len(),
        rays / lidar_s / 1e6,
        rays / two_lidar_s / 1e6
    );
    println!(
        "| camera {}x{} RGB+depth+semantic, front and augmented views | {:.2} ms/frame | <= 4 ms | {:.2} ms |",
        c.camera.width,
        c.camera.height,
        camera_s * 1e3,
        two_camera_s * 1e3
    );
    println!(
        "| BEV from {} points | {:.3} ms | <= 0.5 ms | - |",
        points.len(),
        bev_s * 1e3
    );
    println!(
        "| static world (ground map, buildings, props), once an episode | {:.1} ms | - | - |",
        world_s * 1e3
    );
}

/// Seconds per call: the best of `rounds` means over `calls` calls.
fn best_of<T>(rounds: usize, calls: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = f();
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..calls {
            last = std::hint::black_box(f());
        }
        best = best.min(t.elapsed().as_secs_f64() / calls as f64);
    }
    (best, last)
}
