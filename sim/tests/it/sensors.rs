//! Sensor geometry with exact expectations: flat-ground LiDAR rings, a box in known BEV cells
//! and image pixels, depth equal to the distance of the surface hit, semantic ids, road
//! classes from a road map, range limits, and identical output with any number of threads.

use mvdata_schemas::bev::BEV_CELLS;
use mvdata_schemas::carla::class;
use mvdata_sim::Pose2;
use mvdata_sim::geometry::Vec2;
use mvdata_sim::road_map::{Lane, LaneKind, RoadMap};
use mvdata_sim::sensors::bev;
use mvdata_sim::sensors::camera::{self, CameraConfig, CameraImage, SKY_DEPTH_M};
use mvdata_sim::sensors::lidar::{self, LidarConfig};
use mvdata_sim::sensors::primitives::{Prism, Surface};
use mvdata_sim::sensors::world::StaticWorld;

const MOUNT_LIDAR: [f64; 3] = [0.0, 0.0, 2.5];
const MOUNT_CAMERA: [f64; 3] = [-1.5, 0.0, 2.0];

/// The ego at (100, 50) heading north-east: every test also exercises the world transform.
fn ego() -> Pose2 {
    Pose2 {
        position: Vec2::new(100.0, 50.0),
        yaw_rad: std::f64::consts::FRAC_PI_4,
    }
}

/// An ego-frame point in the world.
fn world_point(x: f64, y: f64) -> Vec2 {
    let e = ego();
    let f = Vec2::from_heading(e.yaw_rad);
    e.position + f * x + Vec2::new(-f.y, f.x) * y
}

/// A 4 m x 2 m x 1.5 m car with its centre `x` m ahead of the ego, parallel to it.
fn car_ahead(x: f64) -> Prism {
    Prism::new(
        Pose2 {
            position: world_point(x, 0.0),
            yaw_rad: ego().yaw_rad,
        },
        4.0,
        2.0,
        (0.0, 1.5),
        class::VEHICLE,
        [200, 0, 0],
    )
}

#[test]
fn flat_ground_rays_land_on_their_rings_and_nothing_beyond_range() {
    let config = LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff();
    assert_eq!(config.columns(), 938);
    let points = lidar::scan(&config, &[], ego(), 0);
    let elevations = config.elevations_rad();
    let mut per_ring = std::collections::BTreeMap::<i64, usize>::new();
    let rings = ground_rings_m(2.5);
    for p in &points {
        assert!(
            p.z.abs() < 1e-4,
            "a flat world has only ground points: z = {}",
            p.z
        );
        let r = (p.x as f64).hypot(p.y as f64);
        assert!(
            (r * r + 2.5 * 2.5).sqrt() <= 85.0 + 1e-3,
            "beyond range: {r}"
        );
        // The ring's own radius (the point's, to within the point grid).
        let ring_r = (nearest_ring_m(&rings, (r * r + 6.25).sqrt()).powi(2) - 6.25).sqrt();
        *per_ring.entry((ring_r * 100.0).round() as i64).or_default() += 1;
        // CARLA's intensity model: exp(-0.004 / m x the distance from the sensor).
        let distance_m = (r * r + 2.5 * 2.5).sqrt();
        let expected = (-0.004 * distance_m).exp();
        assert!(
            (p.intensity as f64 - expected).abs() < 1e-5,
            "intensity {} at {distance_m} m, expected {expected}",
            p.intensity
        );
    }
    // Every downward channel whose ground ring lies within 85 m gives a full ring at exactly
    // mount height / tan(-elevation).
    let expected: Vec<f64> = elevations
        .iter()
        .filter(|e| **e < 0.0)
        .map(|e| 2.5 / (-e).tan())
        .filter(|r| (r * r + 6.25).sqrt() <= 85.0)
        .collect();
    assert_eq!(points.len(), expected.len() * config.columns());
    for r in &expected {
        assert_eq!(
            per_ring.get(&((r * 100.0).round() as i64)),
            Some(&config.columns()),
            "ring at {r} m"
        );
    }
    // The lowest channel (-30 deg) lands at 4.33 m.
    assert!((expected[0] - 2.5 / 30f64.to_radians().tan()).abs() < 1e-9);
    assert!((expected[0] - 4.330).abs() < 1e-3);
}

#[test]
fn a_box_lands_in_the_expected_bev_cells() {
    let config = LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff();
    let points = lidar::scan(&config, &[car_ahead(10.0)], ego(), 0);
    let grid = bev::histogram(&points);
    let above = &grid[BEV_CELLS * BEV_CELLS..];
    // It spans x from 8 to 12 m (rows 80..=96; the roof is seen from above) and y from -1 to
    // 1 m (columns 124..=132).
    let (rear_row, _) = bev::cell_of(8.0, 0.0).unwrap();
    assert_eq!(rear_row, 96);
    let mut hit_cells = 0;
    for row in 0..BEV_CELLS {
        for col in 0..BEV_CELLS {
            if above[row * BEV_CELLS + col] > 0 {
                assert!(
                    (80..=96).contains(&row) && (124..=132).contains(&col),
                    "cell {row},{col}"
                );
                hit_cells += 1;
            }
        }
    }
    assert!(hit_cells >= 8, "{hit_cells}");
    // The rear face is seen across its width.
    for col in 125..=130 {
        assert!(
            above[rear_row * BEV_CELLS + col] > 0,
            "rear face missing at column {col}"
        );
    }
    // Points on the face are at x = 8 exactly.
    let on_face: Vec<_> = points.iter().filter(|p| p.z > 0.2).collect();
    assert!(
        on_face
            .iter()
            .all(|p| (p.x - 8.0).abs() < 1e-3 || (p.z - 1.5).abs() < 1e-3)
    );
    // The box shadows the ground behind it: a ray grazing its roof edge (1.5 m at 12 m, from
    // 2.5 m) meets the ground at 30 m, so no ground points lie between 12 and 30 m ahead.
    assert!(
        !points
            .iter()
            .any(|p| p.z < 0.2 && p.x > 12.1 && p.x < 29.9 && p.y.abs() < 0.5)
    );
    assert!(
        points
            .iter()
            .any(|p| p.z < 0.2 && p.x > 30.0 && p.y.abs() < 0.5)
    );
}

fn render(world: &StaticWorld, prisms: &[Prism]) -> CameraImage {
    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let mut image = CameraImage::new(config.width, config.height);
    camera::render(&config, world, prisms, ego(), &mut image);
    image
}

#[test]
fn camera_pixels_have_the_right_class_and_depth() {
    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let image = render(&StaticWorld::empty(), &[car_ahead(10.0)]);
    let at = |u: f64, v: f64| {
        let i = v.floor() as usize * image.width + u.floor() as usize;
        (
            image.semantic[i],
            image.depth_m[i],
            [image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]],
        )
    };
    // The middle of the car's rear face: 8 m ahead of the box centre, 9.5 m from the camera.
    let (u, v) = config.project([8.0, 0.3, 0.75]).unwrap();
    let (c, d, rgb) = at(u, v);
    assert_eq!(c, class::VEHICLE);
    assert!((d - 9.5).abs() < 1e-3, "depth {d}");
    assert!(rgb[0] > 100 && rgb[1] == 0, "{rgb:?}");
    // Just above the car's roof edge: the sky (level camera, nothing else in the world).
    let (c, d, _) = at(u, config.project([8.0, 0.0, 1.6]).unwrap().1 - 80.0);
    assert_eq!((c, d), (class::SKY, SKY_DEPTH_M));
    // Ground 10 m in front of the camera and 2 m to the left.
    let (u, v) = config.project([8.5, 2.0, 0.0]).unwrap();
    let (c, d, _) = at(u, v);
    assert_eq!(c, class::GROUND);
    assert!((d - 10.0).abs() < 0.1, "ground depth {d}");
    // The top row is sky, the bottom row ground everywhere.
    assert!(
        image.semantic[..image.width]
            .iter()
            .all(|c| *c == class::SKY)
    );
    assert!(
        image.semantic[(image.height - 1) * image.width..]
            .iter()
            .all(|c| *c == class::GROUND)
    );
}

#[test]
fn road_lines_and_sidewalks_come_from_the_road_map() {
    // One straight 2-lane road along the ego's heading (x from -50 to 150 ahead), markings as
    // RoadMap::snapshot would make them.
    let lane = |index: usize, y: f64| Lane {
        id: format!("e_{index}"),
        edge_id: "e".into(),
        index,
        internal: false,
        shape: vec![world_point(-50.0, y), world_point(150.0, y)],
        width_m: 3.2,
        length_m: 200.0,
        speed_limit_mps: 13.89,
        allowed: vec![],
        disallowed: vec![],
        links: vec![],
    };
    let lanes = vec![lane(0, 0.0), lane(1, 3.2)];
    use mvdata_sim::road_map::{LaneMarking, MarkingColor, MarkingKind};
    let markings = vec![
        LaneMarking {
            points: vec![world_point(-50.0, -1.6), world_point(150.0, -1.6)],
            kind: MarkingKind::Solid,
            color: MarkingColor::White,
        },
        LaneMarking {
            points: vec![world_point(-50.0, 1.6), world_point(150.0, 1.6)],
            kind: MarkingKind::Dashed,
            color: MarkingColor::White,
        },
    ];
    let map = RoadMap {
        boundary_min: Vec2::new(0.0, 0.0),
        boundary_max: Vec2::new(300.0, 300.0),
        lanes,
        junctions: vec![],
        markings,
        stop_lines: vec![],
        traffic_lights: vec![],
        edge_junctions: Default::default(),
    };
    let world = StaticWorld::build(&map, 1);
    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let image = render(&world, &[]);
    let class_at = |x: f64, y: f64| {
        let (u, v) = config.project([x, y, 0.0]).unwrap();
        image.semantic[v.floor() as usize * image.width + u.floor() as usize]
    };
    assert_eq!(class_at(6.0, 0.5), class::ROAD);
    assert_eq!(class_at(6.0, -1.6), class::ROAD_LINE);
    assert_eq!(class_at(6.0, -3.0), class::SIDEWALK);
    assert_eq!(class_at(6.0, -6.0), class::GROUND);
    // The dashed line: on for 3 m, off for 6 m from its start at x = -50.
    assert_eq!(class_at(5.5, 1.6), class::ROAD_LINE, "dash from 4 to 7 m");
    assert_eq!(class_at(10.0, 1.6), class::ROAD, "gap from 7 to 13 m");
    // No building stands on the road or sidewalk.
    for b in &world.buildings {
        assert!(world.ground.surface(b.pose.position) == Surface::Ground);
    }
}

/// Every vehicle class SUMO knows (what libsumo lists as disallowed on a lane open to none).
const SUMO_CLASSES: [&str; 26] = [
    "private",
    "emergency",
    "authority",
    "army",
    "vip",
    "pedestrian",
    "passenger",
    "hov",
    "taxi",
    "bus",
    "coach",
    "delivery",
    "truck",
    "trailer",
    "motorcycle",
    "moped",
    "bicycle",
    "evehicle",
    "tram",
    "rail_urban",
    "rail",
    "rail_electric",
    "rail_fast",
    "ship",
    "custom1",
    "custom2",
];

#[test]
fn lanes_are_painted_by_what_they_are_for() {
    // An OpenStreetMap-style street along the ego's heading: a sidewalk (lane 0), a bike lane
    // (1) and two road lanes (2, 3); beside it a tram track on its own edge, and a footway
    // crossing the street inside a junction.
    let lane = |edge: &str, index: usize, y: f64, only: &[&str]| Lane {
        id: format!("{edge}_{index}"),
        edge_id: edge.into(),
        index,
        internal: edge.starts_with(':'),
        shape: vec![world_point(-50.0, y), world_point(150.0, y)],
        width_m: 3.0,
        length_m: 200.0,
        speed_limit_mps: 13.89,
        allowed: only.iter().map(|c| c.to_string()).collect(),
        disallowed: if only.is_empty() {
            vec![]
        } else {
            SUMO_CLASSES
                .iter()
                .filter(|c| !only.contains(c))
                .map(|c| c.to_string())
                .collect()
        },
        links: vec![],
    };
    let mut crossing = lane(":j_c0", 0, 0.0, &["pedestrian"]);
    crossing.shape = vec![world_point(60.0, -3.0), world_point(60.0, 12.0)];
    let lanes = vec![
        lane("street", 0, -4.5, &["pedestrian"]),
        lane("street", 1, -1.5, &["bicycle"]),
        lane("street", 2, 1.5, &[]),
        lane("street", 3, 4.5, &[]),
        lane("track", 0, 12.0, &["tram"]),
        crossing,
    ];
    assert_eq!(
        lanes.iter().map(|l| l.kind()).collect::<Vec<_>>(),
        [
            LaneKind::Sidewalk,
            LaneKind::Bike,
            LaneKind::Road,
            LaneKind::Road,
            LaneKind::Rail,
            LaneKind::Sidewalk
        ]
    );
    assert!(lanes[5].is_crossing() && !lanes[0].is_crossing());
    let map = RoadMap {
        boundary_min: Vec2::new(-300.0, -300.0),
        boundary_max: Vec2::new(300.0, 300.0),
        lanes,
        junctions: vec![],
        markings: vec![],
        stop_lines: vec![],
        traffic_lights: vec![],
        edge_junctions: Default::default(),
    };
    let world = StaticWorld::build(&map, 1);
    let at = |x: f64, y: f64| world.ground.surface(world_point(x, y));
    assert_eq!(at(20.0, -4.5), Surface::Sidewalk, "the net's sidewalk");
    assert_eq!(at(20.0, -1.5), Surface::BikeLane);
    assert_eq!(
        Surface::BikeLane.class(),
        class::ROAD,
        "CARLA's bike lanes are road"
    );
    assert_eq!(at(20.0, 1.5), Surface::Road);
    assert_eq!(at(20.0, 4.5), Surface::Road);
    assert_eq!(at(20.0, 12.0), Surface::Rail);
    assert_eq!(Surface::Rail.class(), class::RAIL_TRACK);
    // The street has its own sidewalk, so none is drawn beyond it; the track gets none.
    assert_eq!(at(20.0, -7.5), Surface::Ground);
    assert_eq!(at(20.0, 14.5), Surface::Ground);
    // The crossing is not painted as a sidewalk over the road: it is road in zebra stripes,
    // 0.5 m on and 0.5 m off along the walk (over the road only: bike lane and tram track
    // stay as they are).
    let along: Vec<Surface> = (0..58).map(|i| at(60.0, 0.1 + i as f64 * 0.1)).collect();
    assert!(
        along
            .iter()
            .all(|s| matches!(s, Surface::Road | Surface::Crosswalk))
    );
    let striped = along.iter().filter(|&&s| s == Surface::Crosswalk).count();
    assert!(
        (23..=35).contains(&striped),
        "{striped} of 58 cells striped"
    );
    assert_eq!(Surface::Crosswalk.class(), class::ROAD_LINE);
    assert_eq!(at(60.0, 12.0), Surface::Rail);
}

#[test]
fn sensors_give_identical_bytes_with_any_number_of_threads() {
    let prisms: Vec<Prism> = (0..40)
        .map(|i| {
            let mut p = car_ahead(6.0 + i as f64 * 1.7);
            p.pose.position =
                p.pose.position + Vec2::new((i % 7) as f64 * 3.0 - 9.0, (i % 5) as f64 * 4.0 - 8.0);
            p.pose.yaw_rad += i as f64 * 0.3;
            p
        })
        .collect();
    let config = LidarConfig {
        dropoff_general_rate: 0.2,
        dropoff_zero_intensity: 0.0,
        ..LidarConfig::transfuser(MOUNT_LIDAR)
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (
                lidar::scan(&config, &prisms, ego(), 7),
                render(&StaticWorld::empty(), &prisms),
            )
        })
    };
    let (points_1, image_1) = run(1);
    let (points_3, image_3) = run(3);
    assert_eq!(points_1, points_3);
    assert_eq!(image_1, image_3);
    // The drop-off is seeded: another seed drops other points, about 20 % of them.
    let full = lidar::scan(&config.without_dropoff(), &prisms, ego(), 7).len() as f64;
    assert!(((1.0 - points_1.len() as f64 / full) - 0.2).abs() < 0.01);
    assert_ne!(lidar::scan(&config, &prisms, ego(), 8), points_1);
}

/// The pixels of a lit green lamp (class traffic light, green well above red and blue) in the
/// camera of an ego at `ego`: how many, and in how many image columns.
fn green_lamp_pixels(world: &StaticWorld, ego: Pose2) -> (usize, usize) {
    use mvdata_sim::scene::LightState;
    let prisms = world.frame_prisms(&[], &|_, _| LightState::Green, ego.position);
    let config = CameraConfig::transfuser(MOUNT_CAMERA);
    let mut image = CameraImage::new(config.width, config.height);
    camera::render(&config, world, &prisms, ego, &mut image);
    let lit: Vec<usize> = (0..image.width * image.height)
        .filter(|&i| {
            let [r, g, b] = [image.rgb[3 * i], image.rgb[3 * i + 1], image.rgb[3 * i + 2]];
            image.semantic[i] == class::TRAFFIC_LIGHT && g > 2 * r.max(b) && g > 60
        })
        .collect();
    let columns: std::collections::BTreeSet<usize> = lit.iter().map(|i| i % image.width).collect();
    (lit.len(), columns.len())
}

/// A lamp shows its colour only to the traffic it is for: seen 20 m from its approach it is
/// lit; from behind it is its dark housing; from the cross street (the side) at most one
/// pixel column, the lens's edge standing 1 cm out of the housing. (Every face used to be lit,
/// so the cross street's red showed next to the ego's green.)
#[test]
fn a_lamp_is_lit_only_toward_its_approach() {
    use mvdata_sim::sensors::world::SignalPost;
    let facing_yaw_rad = 0.3;
    let post = Vec2::new(50.0, 20.0);
    let mut world = StaticWorld::empty();
    world.posts.push(SignalPost {
        tls_id: "tls".into(),
        link_index: 0,
        position: post,
        facing_yaw_rad,
    });
    // An ego 20 m from the lamp in the direction `yaw` from it, looking at it.
    let from = |yaw: f64| Pose2 {
        position: post + Vec2::from_heading(facing_yaw_rad + yaw) * 20.0,
        yaw_rad: facing_yaw_rad + yaw + std::f64::consts::PI,
    };
    let (approach, approach_columns) = green_lamp_pixels(&world, from(0.0));
    let (behind, _) = green_lamp_pixels(&world, from(std::f64::consts::PI));
    let (side, side_columns) = green_lamp_pixels(&world, from(std::f64::consts::FRAC_PI_2));
    let (slant, _) = green_lamp_pixels(&world, from(0.6));
    println!(
        "green pixels: approach {approach} in {approach_columns} columns, 0.6 rad off {slant}, side {side} in {side_columns}, behind {behind}"
    );
    assert!(approach >= 50 && approach_columns >= 4, "{approach}");
    assert!(slant > 0 && slant < approach, "{slant}");
    assert_eq!(behind, 0);
    assert!(side_columns <= 1, "side {side} in {side_columns} columns");
}

/// The ground points of a flat world by ring distance from the sensor (m, rounded to cm):
/// how many each ring has.
fn ring_counts(
    points: &[lidar::LidarPoint],
    mount_z_m: f64,
) -> std::collections::BTreeMap<i64, usize> {
    let rings = ground_rings_m(mount_z_m);
    let mut counts = std::collections::BTreeMap::new();
    for p in points {
        let r = (p.x as f64).hypot(p.y as f64);
        let ring = nearest_ring_m(&rings, (r * r + mount_z_m * mount_z_m).sqrt());
        *counts.entry((ring * 100.0).round() as i64).or_default() += 1;
    }
    counts
}

/// The slant distances of the TransFuser++ LiDAR's downward channels to flat ground, m.
fn ground_rings_m(mount_z_m: f64) -> Vec<f64> {
    LidarConfig::transfuser(MOUNT_LIDAR)
        .elevations_rad()
        .iter()
        .filter(|e| **e < 0.0)
        .map(|e| mount_z_m / (-e).sin())
        .collect()
}

/// The ring a point's slant distance belongs to: the nearest, which must be within the point
/// grid's rounding (x and y each within half a grid step, so the distance within 1 mm).
fn nearest_ring_m(rings: &[f64], distance_m: f64) -> f64 {
    let ring = rings
        .iter()
        .copied()
        .min_by(|a, b| (a - distance_m).abs().total_cmp(&(b - distance_m).abs()))
        .unwrap();
    assert!(
        (ring - distance_m).abs() < 1e-3,
        "{distance_m} m is on no ring"
    );
    ring
}

/// CARLA's drop-off, with the leaderboard's values by default: 45 % of the rays dropped at
/// random, and of the points fainter than intensity 0.8 (farther than 55.8 m) a share that
/// grows to 40 % at zero intensity. Near rings keep 55 % of their points, the farthest about
/// 55 % x (1 - 0.4 x (1 - 0.71 / 0.8)) = 52.5 %.
#[test]
fn the_lidar_drops_points_as_carlas_leaderboard_lidar_does() {
    let config = LidarConfig::transfuser(MOUNT_LIDAR);
    assert_eq!(
        (
            config.dropoff_general_rate,
            config.dropoff_intensity_limit,
            config.dropoff_zero_intensity,
            config.noise_stddev_m
        ),
        (0.45, 0.8, 0.4, 0.0)
    );
    // The keep rule itself: above the limit always, at zero intensity 60 % of draws.
    assert!(config.keeps(0.81, 0.999));
    assert!(config.keeps(0.0, 0.59) && !config.keeps(0.0, 0.61));
    assert!(config.keeps(0.4, 0.79) && !config.keeps(0.4, 0.81));
    let all = ring_counts(&lidar::scan(&config.without_dropoff(), &[], ego(), 3), 2.5);
    // Many sweeps, for shares to within a percent.
    let mut kept: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    let sweeps = 20;
    for seed in 0..sweeps {
        for (ring, n) in ring_counts(&lidar::scan(&config, &[], ego(), seed), 2.5) {
            *kept.entry(ring).or_default() += n;
        }
    }
    let share = |ring: &i64| {
        kept.get(ring).copied().unwrap_or(0) as f64 / (all[ring] * sweeps as usize) as f64
    };
    for ring in all.keys() {
        let distance_m = *ring as f64 / 100.0;
        let intensity = (-0.004 * distance_m).exp();
        let expected = 0.55
            * if intensity > 0.8 {
                1.0
            } else {
                1.0 - 0.4 * (1.0 - intensity / 0.8)
            };
        let got = share(ring);
        assert!(
            (got - expected).abs() < 0.015,
            "ring at {distance_m} m: kept {got:.3}, CARLA keeps {expected:.3}"
        );
    }
    // The intensity drop-off alone: rings nearer than 55.8 m keep every point, the farthest
    // (69.4 m, intensity 0.757) 97.8 % of them.
    let intensity_only = LidarConfig {
        dropoff_general_rate: 0.0,
        ..config
    };
    let mut kept: std::collections::BTreeMap<i64, usize> = std::collections::BTreeMap::new();
    for seed in 0..sweeps {
        for (ring, n) in ring_counts(&lidar::scan(&intensity_only, &[], ego(), seed), 2.5) {
            *kept.entry(ring).or_default() += n;
        }
    }
    for (ring, n) in &all {
        let distance_m = *ring as f64 / 100.0;
        let got = kept.get(ring).copied().unwrap_or(0) as f64 / (n * sweeps as usize) as f64;
        if distance_m < 55.0 {
            assert_eq!(got, 1.0, "ring at {distance_m} m");
        }
    }
    let farthest = all.keys().next_back().unwrap();
    let got = kept[farthest] as f64 / (all[farthest] * sweeps as usize) as f64;
    let distance_m = *farthest as f64 / 100.0;
    let expected = 1.0 - 0.4 * (1.0 - (-0.004 * distance_m).exp() / 0.8);
    println!("farthest ring {distance_m} m: kept {got:.4}, CARLA keeps {expected:.4}");
    assert!(distance_m > 65.0 && (got - expected).abs() < 0.005 && got < 0.99);
}

/// A wall 40 m wide and 30 m high whose face is 20 m ahead of the ego, square to it.
fn wall_20_m_ahead() -> Prism {
    Prism::new(
        Pose2 {
            position: world_point(20.5, 0.0),
            yaw_rad: ego().yaw_rad,
        },
        1.0,
        40.0,
        (0.0, 30.0),
        class::BUILDING,
        [100, 100, 100],
    )
}

/// Points are on the 2^-10 m grid (exact in f32): a wall's face 20 m ahead, seen from an ego
/// heading north-east (every point goes through the world transform), is at exactly 20 m.
#[test]
fn points_lie_on_the_point_grid_and_a_wall_on_its_plane() {
    let config = LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff();
    let wall = wall_20_m_ahead();
    let points = lidar::scan(&config, std::slice::from_ref(&wall), ego(), 5);
    let on_grid = |v: f32| {
        let k = f64::from(v) / lidar::POINT_GRID_M;
        k == k.round()
    };
    assert!(points.len() > 5000, "{}", points.len());
    assert!(
        points
            .iter()
            .all(|p| on_grid(p.x) && on_grid(p.y) && on_grid(p.z))
    );
    let on_wall: Vec<_> = points.iter().filter(|p| p.x > 19.0 && p.z > 0.01).collect();
    assert!(on_wall.len() > 1000, "{}", on_wall.len());
    assert!(
        on_wall.iter().all(|p| p.x == 20.0),
        "{:?}",
        on_wall.iter().find(|p| p.x != 20.0)
    );
    assert_eq!(lidar::on_point_grid(1.0 / 3.0), 341.0 / 1024.0);
    assert_eq!(lidar::on_point_grid(-2.0004), -2.0);
}

/// Range noise moves each point along its ray by a seeded Gaussian of the set deviation.
#[test]
fn range_noise_moves_points_along_their_rays() {
    let exact = LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff();
    let noisy = LidarConfig {
        noise_stddev_m: 0.1,
        ..exact
    };
    // Against a wall 20 m ahead, the rays that hit it, with and without noise.
    let wall = wall_20_m_ahead();
    let a = lidar::scan(&exact, std::slice::from_ref(&wall), ego(), 5);
    let b = lidar::scan(&noisy, std::slice::from_ref(&wall), ego(), 5);
    assert_eq!(a.len(), b.len());
    let mut errors = Vec::new();
    for (p, q) in a.iter().zip(&b) {
        let (rp, rq) = (
            (p.x as f64).hypot(p.y as f64).hypot(p.z as f64 - 2.5),
            (q.x as f64).hypot(q.y as f64).hypot(q.z as f64 - 2.5),
        );
        // Along the ray: the direction from the sensor is unchanged.
        let dot = (p.x as f64 * q.x as f64
            + p.y as f64 * q.y as f64
            + (p.z as f64 - 2.5) * (q.z as f64 - 2.5))
            / (rp * rq);
        assert!(dot > 1.0 - 1e-6, "{p:?} {q:?}");
        errors.push(rq - rp);
    }
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    println!("{n} points, range error mean {mean:.4} m, sd {sd:.4} m");
    assert!(
        n > 5000.0 && mean.abs() < 0.005 && (sd - 0.1).abs() < 0.005,
        "{mean} {sd}"
    );
    assert_eq!(
        lidar::scan(&noisy, std::slice::from_ref(&wall), ego(), 5),
        b
    );
}

/// Rays hit the ego's own box, as CARLA's do (its LiDAR ignores only the sensor): an MKZ-sized
/// box under a LiDAR 1 m above its roof gives points on its roof ahead and behind the sensor,
/// none with the body left out.
#[test]
fn rays_hit_the_egos_own_body_as_carlas_do() {
    let (length_m, width_m, height_m) = (4.9, 2.1, 1.5);
    let base = LidarConfig::transfuser(MOUNT_LIDAR).without_dropoff();
    let with_body = LidarConfig {
        own_body_m: Some([length_m, width_m, height_m]),
        ..base
    };
    let on_body = |points: &[lidar::LidarPoint]| {
        points
            .iter()
            .filter(|p| {
                (p.x as f64).abs() <= length_m / 2.0 + 1e-3
                    && (p.y as f64).abs() <= width_m / 2.0 + 1e-3
                    && (p.z as f64 - height_m).abs() < 1e-3
            })
            .count()
    };
    let hit = lidar::scan(&with_body, &[], ego(), 0);
    let passed = lidar::scan(&base, &[], ego(), 0);
    println!("{} points on the roof", on_body(&hit));
    assert!(on_body(&hit) > 100, "{}", on_body(&hit));
    assert_eq!(on_body(&passed), 0);
    // The roof hides the ground straight ahead that the lowest ring (4.33 m) reached.
    let ground_ahead = |points: &[lidar::LidarPoint]| {
        points
            .iter()
            .filter(|p| p.z.abs() < 1e-3 && p.x > 4.0 && p.x < 4.5 && p.y.abs() < 0.5)
            .count()
    };
    assert!(ground_ahead(&passed) > 0);
    assert_eq!(ground_ahead(&hit), 0);
}
