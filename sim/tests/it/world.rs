//! What the sensors see of the world's contents: pedestrians and vehicles in their shapes
//! (camera classes and LiDAR points), street furniture along the sidewalks in CARLA's classes,
//! and an episode's look drawn from its seed.

use mvdata_schemas::carla::class;
use mvdata_sim::Pose2;
use mvdata_sim::geometry::Vec2;
use mvdata_sim::road_map::{Lane, RoadMap};
use mvdata_sim::scene::{ActorKind, LightState, NearbyActor};
use mvdata_sim::sensors::camera::{self, CameraConfig, CameraImage};
use mvdata_sim::sensors::lidar::{self, LidarConfig};
use mvdata_sim::sensors::primitives::Surface;
use mvdata_sim::sensors::world::StaticWorld;

const MOUNT_LIDAR: [f64; 3] = [0.0, 0.0, 2.5];
const MOUNT_CAMERA: [f64; 3] = [-1.5, 0.0, 2.0];

fn ego() -> Pose2 {
    Pose2 {
        position: Vec2::new(100.0, 50.0),
        yaw_rad: 0.3,
    }
}

/// An ego-frame point in the world.
fn world_point(x: f64, y: f64) -> Vec2 {
    let e = ego();
    let f = Vec2::from_heading(e.yaw_rad);
    e.position + f * x + Vec2::new(-f.y, f.x) * y
}

fn actor(kind: ActorKind, id: &str, x: f64, y: f64, size: (f64, f64, f64)) -> NearbyActor {
    NearbyActor {
        kind,
        id: id.into(),
        type_id: "t".into(),
        lane_id: "l_0".into(),
        pose: Pose2 {
            position: world_point(x, y),
            yaw_rad: ego().yaw_rad,
        },
        speed_mps: 0.0,
        accel_mps2: 0.0,
        length_m: size.0,
        width_m: size.1,
        height_m: size.2,
        braking: false,
        blinker_left: false,
        blinker_right: false,
    }
}

fn no_lights(_: &str, _: usize) -> LightState {
    LightState::Off
}

#[test]
fn a_pedestrian_is_class_4_in_the_camera_and_hit_by_the_lidar() {
    let world = StaticWorld::empty();
    let walker = actor(
        ActorKind::Pedestrian,
        "ped.3",
        9.0,
        0.0,
        (0.215, 0.478, 1.72),
    );
    let prisms = world.frame_prisms(std::slice::from_ref(&walker), &no_lights, ego().position);
    // A body and a head, both pedestrian.
    assert_eq!(prisms.len(), 2);
    assert!(prisms.iter().all(|p| p.class == class::PEDESTRIAN));
    let top = prisms.iter().map(|p| p.z1_m).fold(0.0, f64::max);
    assert!((top - 1.72).abs() < 1e-9);

    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let mut image = CameraImage::new(config.width, config.height);
    camera::render(&config, &world, &prisms, ego(), &mut image);
    let (u, v) = config.project([9.0, 0.0, 1.0]).unwrap();
    let i = v as usize * image.width + u as usize;
    assert_eq!(image.semantic[i], class::PEDESTRIAN);
    assert!(
        (image.depth_m[i] - 10.5 + 0.1075).abs() < 0.02,
        "depth {}",
        image.depth_m[i]
    );
    // Its head, 1.65 m up.
    let (u, v) = config.project([9.0, 0.0, 1.65]).unwrap();
    assert_eq!(
        image.semantic[v as usize * image.width + u as usize],
        class::PEDESTRIAN
    );

    let points = lidar::scan(
        &LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff(),
        &prisms,
        ego(),
        0,
    );
    let on_walker = points
        .iter()
        .filter(|p| (p.x - 9.0).abs() < 0.2 && p.y.abs() < 0.3 && p.z > 0.05)
        .count();
    assert!(
        on_walker >= 20,
        "{on_walker} LiDAR points on the pedestrian"
    );
}

#[test]
fn a_vehicle_has_wheels_a_cabin_and_lamps_seen_by_camera_and_lidar() {
    let world = StaticWorld::empty();
    let car = NearbyActor {
        braking: true,
        ..actor(ActorKind::Vehicle, "bg.7", 12.0, 0.0, (4.8, 2.0, 1.5))
    };
    let prisms = world.frame_prisms(std::slice::from_ref(&car), &no_lights, ego().position);
    assert!(prisms.len() >= 6, "{} prisms", prisms.len());
    assert!(prisms.iter().all(|p| p.class == class::VEHICLE));
    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let mut image = CameraImage::new(config.width, config.height);
    camera::render(&config, &world, &prisms, ego(), &mut image);
    let pixel = |x: f64, y: f64, z: f64| {
        let (u, v) = config.project([x, y, z]).unwrap();
        let i = v as usize * image.width + u as usize;
        (
            image.semantic[i],
            [image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]],
        )
    };
    // The rear face: the lit brake lamps across it at 0.6 m, the body below them.
    let (c, lamp) = pixel(9.6, 0.0, 0.7);
    assert_eq!(c, class::VEHICLE);
    assert!(
        lamp[0] > 120 && lamp[0] > 4 * lamp[1],
        "brake lamps {lamp:?}"
    );
    // Beside the cabin at 1.4 m up (the glasshouse is 86 % of the width): the ray passes
    // it and goes on to the ground beyond; at the body's height, the body.
    let (c, _) = pixel(9.6, 0.95, 1.4);
    assert_eq!(c, class::GROUND);
    let (c, _) = pixel(9.6, 0.95, 0.5);
    assert_eq!(c, class::VEHICLE);
    // Under the body between the axles, the LiDAR sees through to the ground (a box would not).
    let points = lidar::scan(
        &LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff(),
        &prisms,
        ego(),
        0,
    );
    let hits: Vec<_> = points
        .iter()
        .filter(|p| (p.x - 12.0).abs() < 2.5 && p.y.abs() < 1.05 && p.z > 0.05)
        .collect();
    assert!(hits.len() > 50, "{} points on the car", hits.len());
    assert!(hits.iter().all(|p| p.z <= 1.5 + 1e-3));
}

#[test]
fn props_stand_on_the_sidewalks_in_carlas_classes() {
    // A 400 m two-lane street (one lane each way), its sidewalks drawn by the world.
    let lane = |id: &str, from: Vec2, to: Vec2| Lane {
        id: format!("{id}_0"),
        edge_id: id.into(),
        index: 0,
        internal: false,
        shape: vec![from, to],
        width_m: 3.5,
        length_m: from.distance(to),
        speed_limit_mps: 13.89,
        allowed: vec![],
        disallowed: vec![],
        links: vec![],
    };
    let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(400.0, 0.0));
    let up = Vec2::new(0.0, 3.5 / 2.0);
    let map = RoadMap {
        boundary_min: Vec2::new(-10.0, -60.0),
        boundary_max: Vec2::new(410.0, 60.0),
        lanes: vec![lane("east", a - up, b - up), lane("west", b + up, a + up)],
        junctions: vec![],
        markings: vec![],
        stop_lines: vec![],
        traffic_lights: vec![],
        edge_junctions: Default::default(),
    };
    let world = StaticWorld::build(&map, 5);
    assert_eq!(StaticWorld::build(&map, 5).props, world.props);
    let classes: std::collections::BTreeSet<u8> = world.props.iter().map(|p| p.class).collect();
    for c in [class::VEGETATION, class::POLE, class::STATIC] {
        assert!(classes.contains(&c), "no prop of class {c}: {classes:?}");
    }
    // Along both kerbs, many of them, none on the carriageway (|y| <= 3.5 m) or far from it.
    assert!(world.props.len() > 40, "{} props", world.props.len());
    for p in &world.props {
        // Every prop is aligned with its kerb: its half width is across the street.
        let y = p.pose.position.y.abs();
        assert!(
            y - p.half_width_m > 3.5 && y + p.half_width_m < 3.5 + 2.5,
            "{p:?}"
        );
        assert_ne!(world.ground.surface(p.pose.position), Surface::Road);
    }
    // Another seed, another street.
    assert_ne!(StaticWorld::build(&map, 6).props, world.props);
}

#[test]
fn an_episodes_look_is_drawn_from_its_seed() {
    use mvdata_sim::sensors::look::Look;
    let map = RoadMap {
        boundary_min: Vec2::new(0.0, 0.0),
        boundary_max: Vec2::new(10.0, 10.0),
        lanes: vec![],
        junctions: vec![],
        markings: vec![],
        stop_lines: vec![],
        traffic_lights: vec![],
        edge_junctions: Default::default(),
    };
    let world = |seed| StaticWorld::build(&map, seed);
    assert_eq!(world(3).look, Look::draw(3));
    assert_ne!(world(3).look, world(4).look);
    assert_eq!(StaticWorld::empty().look, Look::default());
}
