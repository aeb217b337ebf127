//! What road users look like to the sensors: low-polygon templates of prisms scaled to each
//! one's extent. A vehicle is its wheels, a body, a cabin or glasshouse (a truck: a cab and a
//! cargo box) and its lamps; cars, vans, trucks and buses have their own template. A pedestrian
//! is a body and a head. Every camera, depth and LiDAR ray sees these prisms; the boxes of
//! collisions, the BEV label and `/scene/actors` stay the road user's extent.

use crate::Pose2;
use crate::geometry::Vec2;
use crate::scene::{ActorKind, NearbyActor};

use super::primitives::Prism;
use mvdata_schemas::carla::class;

/// The template a vehicle is drawn with, from its extent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyStyle {
    Car,
    /// Vans, minibuses and tall SUVs: a glasshouse over most of the length.
    Van,
    /// A cab in front of a cargo box.
    Truck,
    Bus,
}

/// Vehicles this long or longer are buses (and trucks where they are tall and wide), m.
const BUS_MIN_LENGTH_M: f64 = 9.5;
/// A vehicle at least this tall, and this long or this wide, is a truck, m.
const TRUCK_MIN_HEIGHT_M: f64 = 2.3;
const TRUCK_MIN_LENGTH_M: f64 = 7.5;
const TRUCK_MIN_WIDTH_M: f64 = 2.5;
/// A vehicle at least this tall is a van, m.
const VAN_MIN_HEIGHT_M: f64 = 1.95;
/// Largest wheel diameter, m, and its share of the height for small vehicles.
const WHEEL_MAX_DIAMETER_M: f64 = 0.75;
const WHEEL_HEIGHT_SHARE: f64 = 0.42;
/// The lamps: set into the front and rear faces, standing out by 1 cm so they, not the body,
/// are what a ray from ahead or behind meets.
const LAMP_DEPTH_M: f64 = 0.04;
const LAMP_PROUD_M: f64 = 0.01;
const LAMP_WIDTH_SHARE: f64 = 0.85;
const TYRE_COLOR: [u8; 3] = [25, 25, 25];
const HEAD_LAMP_COLOR: [u8; 3] = [250, 240, 205];
const TAIL_LAMP_COLOR: [u8; 3] = [140, 15, 15];
const BRAKE_LAMP_COLOR: [u8; 3] = [255, 45, 40];
/// A pedestrian's head: its side and its share of the height.
const HEAD_SIDE_M: f64 = 0.22;
const HEAD_HEIGHT_SHARE: f64 = 0.13;
const SKIN_COLORS: [[u8; 3]; 4] = [
    [235, 200, 170],
    [200, 150, 110],
    [150, 100, 70],
    [95, 65, 45],
];

impl BodyStyle {
    /// The template of a vehicle `length_m` x `width_m` x `height_m`.
    pub fn of_extent(length_m: f64, width_m: f64, height_m: f64) -> BodyStyle {
        if length_m >= BUS_MIN_LENGTH_M && !(width_m >= TRUCK_MIN_WIDTH_M && height_m < 2.8) {
            BodyStyle::Bus
        } else if height_m >= TRUCK_MIN_HEIGHT_M
            && (length_m >= TRUCK_MIN_LENGTH_M || width_m >= TRUCK_MIN_WIDTH_M)
        {
            BodyStyle::Truck
        } else if height_m >= VAN_MIN_HEIGHT_M {
            BodyStyle::Van
        } else {
            BodyStyle::Car
        }
    }
}

/// One block of a template: along the length from `x0` to `x1` (shares of the length, rear
/// -0.5 to front 0.5), a share of the width, from `z0` to `z1` (shares of the height).
struct Block {
    x: (f64, f64),
    width_share: f64,
    z: (f64, f64),
    glass: bool,
}

const fn block(x: (f64, f64), width_share: f64, z: (f64, f64), glass: bool) -> Block {
    Block {
        x,
        width_share,
        z,
        glass,
    }
}

/// The body blocks of each template (the wheels and lamps are added to every one).
fn blocks(style: BodyStyle) -> &'static [Block] {
    const CAR: [Block; 2] = [
        block((-0.5, 0.5), 1.0, (0.22, 0.58), false),
        block((-0.34, 0.16), 0.86, (0.58, 1.0), true),
    ];
    const VAN: [Block; 2] = [
        block((-0.5, 0.5), 1.0, (0.18, 0.5), false),
        block((-0.5, 0.32), 0.96, (0.5, 1.0), true),
    ];
    const TRUCK: [Block; 3] = [
        block((0.27, 0.5), 1.0, (0.15, 0.5), false),
        block((0.27, 0.47), 0.94, (0.5, 0.82), true),
        block((-0.5, 0.25), 1.0, (0.22, 1.0), false),
    ];
    const BUS: [Block; 2] = [
        block((-0.5, 0.5), 1.0, (0.1, 0.55), false),
        block((-0.49, 0.49), 0.98, (0.55, 1.0), true),
    ];
    match style {
        BodyStyle::Car => &CAR,
        BodyStyle::Van => &VAN,
        BodyStyle::Truck => &TRUCK,
        BodyStyle::Bus => &BUS,
    }
}

/// Where the axles are, shares of the length from the centre.
fn axles(style: BodyStyle) -> [f64; 2] {
    match style {
        BodyStyle::Car | BodyStyle::Van => [-0.32, 0.33],
        BodyStyle::Truck => [-0.3, 0.36],
        BodyStyle::Bus => [-0.3, 0.36],
    }
}

/// A prism of a vehicle at `pose`, centred `along_m` ahead of its centre.
fn part(
    pose: Pose2,
    along_m: f64,
    size_m: (f64, f64),
    z_m: (f64, f64),
    class_id: u8,
    color: [u8; 3],
) -> Prism {
    let centre = Pose2 {
        position: pose.position + Vec2::from_heading(pose.yaw_rad) * along_m,
        yaw_rad: pose.yaw_rad,
    };
    Prism::new(centre, size_m.0, size_m.1, z_m, class_id, color)
}

/// The glass of a cabin: the body colour darkened and cooled.
fn glass_of(color: [u8; 3]) -> [u8; 3] {
    [color[0] / 4 + 20, color[1] / 4 + 30, color[2] / 4 + 45]
}

/// Appends the prisms of a vehicle `length_m` x `width_m` x `height_m` at `pose`.
pub fn push_vehicle(
    out: &mut Vec<Prism>,
    pose: Pose2,
    size_m: (f64, f64, f64),
    color: [u8; 3],
    braking: bool,
) {
    let (length, width, height) = size_m;
    let style = BodyStyle::of_extent(length, width, height);
    let wheel = (WHEEL_HEIGHT_SHARE * height).min(WHEEL_MAX_DIAMETER_M);
    for axle in axles(style) {
        out.push(part(
            pose,
            axle * length,
            (wheel, width),
            (0.0, wheel),
            class::VEHICLE,
            TYRE_COLOR,
        ));
    }
    for b in blocks(style) {
        out.push(part(
            pose,
            (b.x.0 + b.x.1) / 2.0 * length,
            ((b.x.1 - b.x.0) * length, b.width_share * width),
            (b.z.0 * height, b.z.1 * height),
            class::VEHICLE,
            if b.glass { glass_of(color) } else { color },
        ));
    }
    // Lamps at the height of the lower body's upper half.
    let body = &blocks(style)[0];
    let lamp_z = (
        (body.z.0 + body.z.1) / 2.0 * height,
        body.z.1 * height - 0.05,
    );
    let lamp_along = length / 2.0 - LAMP_DEPTH_M / 2.0 + LAMP_PROUD_M;
    let lamp_size = (LAMP_DEPTH_M, LAMP_WIDTH_SHARE * width);
    let tail = if braking {
        BRAKE_LAMP_COLOR
    } else {
        TAIL_LAMP_COLOR
    };
    out.push(part(
        pose,
        lamp_along,
        lamp_size,
        lamp_z,
        class::VEHICLE,
        HEAD_LAMP_COLOR,
    ));
    out.push(part(
        pose,
        -lamp_along,
        lamp_size,
        lamp_z,
        class::VEHICLE,
        tail,
    ));
}

/// Appends the prisms of a pedestrian: its body (the footprint SUMO gives it) and its head.
pub fn push_pedestrian(out: &mut Vec<Prism>, pose: Pose2, size_m: (f64, f64, f64), hash: u32) {
    let (length, width, height) = size_m;
    let neck = height * (1.0 - HEAD_HEIGHT_SHARE);
    let clothes = [
        (hash & 0x7f) as u8 + 40,
        ((hash >> 8) & 0x7f) as u8 + 40,
        ((hash >> 16) & 0x7f) as u8 + 40,
    ];
    out.push(Prism::new(
        pose,
        length,
        width,
        (0.0, neck),
        class::PEDESTRIAN,
        clothes,
    ));
    out.push(Prism::new(
        pose,
        HEAD_SIDE_M.min(length.max(0.15)),
        HEAD_SIDE_M,
        (neck, height),
        class::PEDESTRIAN,
        SKIN_COLORS[(hash >> 24) as usize % SKIN_COLORS.len()],
    ));
}

/// A stable hash of an id (FNV-1a).
pub fn id_hash(id: &str) -> u32 {
    let mut h: u32 = 2_166_136_261;
    for b in id.bytes() {
        h = (h ^ b as u32).wrapping_mul(16_777_619);
    }
    h
}

/// A stable body colour per vehicle id in a palette (`Look::vehicle_palette`).
pub fn vehicle_color(id: &str, palette: u32) -> [u8; 3] {
    let h = id_hash(id) ^ palette.wrapping_mul(0x9e37_79b9);
    [
        (h & 0xff) as u8 / 2 + 60,
        ((h >> 8) & 0xff) as u8 / 2 + 60,
        ((h >> 16) & 0xff) as u8 / 2 + 60,
    ]
}

/// Appends a road user as one box of its extent (far away), in its colour and class.
pub fn push_actor_box(out: &mut Vec<Prism>, actor: &NearbyActor, palette: u32) {
    let (class_id, color) = match actor.kind {
        ActorKind::Vehicle => (class::VEHICLE, vehicle_color(&actor.id, palette)),
        ActorKind::Pedestrian => (class::PEDESTRIAN, [90, 80, 110]),
    };
    out.push(Prism::new(
        actor.pose,
        actor.length_m,
        actor.width_m,
        (0.0, actor.height_m),
        class_id,
        color,
    ));
}

/// Appends the prisms of a road user, a vehicle in its colour in `palette`.
pub fn push_actor(out: &mut Vec<Prism>, actor: &NearbyActor, palette: u32) {
    let size = (actor.length_m, actor.width_m, actor.height_m);
    match actor.kind {
        ActorKind::Vehicle => push_vehicle(
            out,
            actor.pose,
            size,
            vehicle_color(&actor.id, palette),
            actor.braking,
        ),
        ActorKind::Pedestrian => push_pedestrian(out, actor.pose, size, id_hash(&actor.id)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_catalogue_has_cars_vans_and_trucks_and_a_long_vehicle_is_a_bus() {
        let style = |id: &str| {
            let p = mvdata_schemas::catalogue()
                .iter()
                .find(|p| p.id == id)
                .unwrap();
            let e = &p.extent;
            BodyStyle::of_extent(e.length_m, e.width_m, e.height_m)
        };
        assert_eq!(style("vehicle.tesla.model3"), BodyStyle::Car);
        assert_eq!(style("vehicle.micro.microlino"), BodyStyle::Car);
        assert_eq!(style("vehicle.mercedes.sprinter"), BodyStyle::Van);
        assert_eq!(style("vehicle.volkswagen.t2"), BodyStyle::Van);
        assert_eq!(style("vehicle.carlamotors.firetruck"), BodyStyle::Truck);
        assert_eq!(style("vehicle.carlamotors.carlacola"), BodyStyle::Truck);
        assert_eq!(BodyStyle::of_extent(12.0, 2.55, 3.1), BodyStyle::Bus);
    }

    #[test]
    fn a_template_stays_inside_the_extent_and_reaches_its_top_and_ends() {
        for (l, w, h) in [
            (4.8, 2.0, 1.5),
            (5.9, 2.0, 2.56),
            (8.5, 2.9, 3.8),
            (12.0, 2.55, 3.1),
        ] {
            let pose = Pose2 {
                position: Vec2::new(10.0, -3.0),
                yaw_rad: 0.7,
            };
            let mut prisms = Vec::new();
            push_vehicle(&mut prisms, pose, (l, w, h), [120, 80, 60], true);
            let forward = Vec2::from_heading(pose.yaw_rad);
            let along = |p: &Prism| {
                let rel = p.pose.position - pose.position;
                rel.x * forward.x + rel.y * forward.y
            };
            let top = prisms.iter().map(|p| p.z1_m).fold(0.0, f64::max);
            assert!((top - h).abs() < 1e-9, "{l} x {w} x {h}: top {top}");
            let front = prisms
                .iter()
                .map(|p| along(p) + p.half_length_m)
                .fold(f64::MIN, f64::max);
            let rear = prisms
                .iter()
                .map(|p| along(p) - p.half_length_m)
                .fold(f64::MAX, f64::min);
            // The lamps stand 1 cm out of the body.
            assert!(
                (front - (l / 2.0 + LAMP_PROUD_M)).abs() < 1e-9,
                "front {front}"
            );
            assert!(
                (rear + (l / 2.0 + LAMP_PROUD_M)).abs() < 1e-9,
                "rear {rear}"
            );
            for p in &prisms {
                assert!(p.half_width_m <= w / 2.0 + 1e-9);
                assert!(p.z0_m >= 0.0 && p.z1_m <= h + 1e-9 && p.z0_m < p.z1_m);
                assert_eq!(p.class, class::VEHICLE);
            }
            let braking = prisms
                .iter()
                .filter(|p| p.color == BRAKE_LAMP_COLOR)
                .count();
            assert_eq!(braking, 1);
        }
    }
}
