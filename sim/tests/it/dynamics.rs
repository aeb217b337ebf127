//! The dynamics make physical sense on catalogue vehicles: acceleration follows power and
//! mass, top speed is bounded by max rpm or drag, braking by brakes and tyres, and the
//! low-speed turning circle by wheelbase and steer angle.

use mvdata_schemas::{VehicleProfile, catalogue};
use mvdata_sim::dynamics::{Control, Vehicle};
use mvdata_sim::geometry::Vec2;

const DT: f64 = 0.05;
const FULL_THROTTLE: Control = Control {
    throttle: 1.0,
    steer: 0.0,
    brake: 0.0,
};

fn profile(id: &str) -> &'static VehicleProfile {
    catalogue().iter().find(|p| p.id == id).unwrap()
}

/// Seconds from rest to a speed at full throttle (None if not reached in 120 s).
fn time_to(p: &VehicleProfile, speed_mps: f64) -> Option<f64> {
    let mut v = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0);
    (1..=2400).find_map(|i| {
        v.step(FULL_THROTTLE, DT);
        (v.state().speed_mps() >= speed_mps).then_some(i as f64 * DT)
    })
}

#[test]
fn zero_to_hundred_follows_power_to_mass() {
    let t = |id| time_to(profile(id), 100.0 / 3.6).unwrap_or(f64::INFINITY);
    let quick = [t("vehicle.tesla.model3"), t("vehicle.ford.mustang")];
    let slow = [
        t("vehicle.carlamotors.carlacola"),
        t("vehicle.carlamotors.firetruck"),
    ];
    for q in quick {
        for s in slow {
            assert!(q * 2.0 < s, "quick {quick:?} vs slow {slow:?}");
        }
    }
    // The firetruck (18 W/kg) is the slowest vehicle that reaches 100 km/h at all.
    let firetruck = t("vehicle.carlamotors.firetruck");
    for p in catalogue() {
        let other = t(&p.id);
        if p.id != "vehicle.carlamotors.firetruck" && other.is_finite() {
            assert!(
                other < firetruck,
                "{} {other} s vs firetruck {firetruck} s",
                p.id
            );
        }
    }
    // The Prius (54 W/kg, 2.0 m/s² of drive force) is slower than the MKZ (179 W/kg).
    assert!(t("vehicle.toyota.prius") > 1.5 * t("vehicle.lincoln.mkz_2017"));
}

/// The quasi-static top speed in top gear (CARLA's gearbox shifts up at a third of max rpm,
/// so at full throttle a car ends in its top gear): the highest speed at which the top gear,
/// within max rpm, gives more force than drag and rolling resistance take.
fn predicted_top_speed(p: &VehicleProfile) -> f64 {
    let mut top_gear_only = p.clone();
    top_gear_only.gears = vec![*p.gears.last().unwrap()];
    let (mut lo, mut hi) = (1.0, 150.0);
    assert!(top_gear_only.can_hold_speed(lo), "{}", p.id);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if top_gear_only.can_hold_speed(mid) {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

#[test]
fn top_speed_is_bounded_by_max_rpm_in_top_gear_or_by_drag() {
    for p in catalogue() {
        let mut v = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0);
        for _ in 0..(240.0 / DT) as usize {
            v.step(FULL_THROTTLE, DT);
        }
        let top = v.state().speed_mps();
        let top_gear = p.gears.last().unwrap().ratio;
        let rpm_limited = p.max_rpm * std::f64::consts::TAU / 60.0 * p.wheel_radius_m
            / (top_gear * p.final_ratio);
        assert!(
            top <= rpm_limited * 1.01,
            "{}: {top} m/s above the max-rpm bound {rpm_limited}",
            p.id
        );
        let predicted = predicted_top_speed(p);
        assert!(
            (top - predicted).abs() < 0.03 * predicted,
            "{}: {top} m/s, quasi-static {predicted}",
            p.id
        );
    }
    // The Microlino is rev-limited (94 km/h), the MKZ drag-limited well above that.
    let micro = predicted_top_speed(profile("vehicle.micro.microlino")) * 3.6;
    assert!((90.0..100.0).contains(&micro), "{micro}");
}

fn braking_distance(p: &VehicleProfile, from_mps: f64) -> f64 {
    let mut v = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0);
    v.set_speed(from_mps);
    let x0 = v.state().position_m.x;
    for _ in 0..4000 {
        if v.state().speed_mps() <= 0.0 {
            break;
        }
        v.step(
            Control {
                throttle: 0.0,
                steer: 0.0,
                brake: 1.0,
            },
            DT,
        );
    }
    assert_eq!(v.state().speed_mps(), 0.0, "{} never stopped", p.id);
    v.state().position_m.x - x0
}

#[test]
fn braking_distance_grows_with_mass_over_brake_torque() {
    let from = 50.0 / 3.6;
    for p in catalogue() {
        let d = braking_distance(p, from);
        let decel = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0)
            .params
            .max_brake_decel_mps2();
        let ideal = from * from / (2.0 * decel);
        // Drag and rolling resistance shorten it a little; discrete steps lengthen it a little.
        assert!(
            (d - ideal).abs() < 0.15 * ideal,
            "{}: {d} m vs {ideal} m",
            p.id
        );
    }
    let d = |id| braking_distance(profile(id), from);
    // The firetruck's brakes give about 1 m/s²: it needs several times a sedan's distance.
    assert!(d("vehicle.carlamotors.firetruck") > 5.0 * d("vehicle.lincoln.mkz_2017"));
    assert!(d("vehicle.nissan.patrol_2021") > 1.5 * d("vehicle.lincoln.mkz_2017"));
}

#[test]
fn low_speed_turning_radius_matches_wheelbase_and_steer_angle() {
    for p in catalogue() {
        let mut v = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0);
        v.set_speed(2.0);
        let (mut min, mut max) = ([f64::MAX; 2], [f64::MIN; 2]);
        for i in 0..1600 {
            let speed = v.state().speed_mps();
            let throttle = if speed < 2.0 { 0.3 } else { 0.0 };
            v.step(
                Control {
                    throttle,
                    steer: 1.0,
                    brake: 0.0,
                },
                DT,
            );
            if i > 200 {
                // The rear axle's centre runs on a circle of radius wheelbase / tan(delta).
                let s = v.state();
                let back = v.params.cg_to_rear_m - v.params.cg_offset_m.x;
                let rear = [
                    s.position_m.x - back * s.yaw_rad.cos(),
                    s.position_m.y - back * s.yaw_rad.sin(),
                ];
                for k in 0..2 {
                    min[k] = f64::min(min[k], rear[k]);
                    max[k] = f64::max(max[k], rear[k]);
                }
            }
        }
        let radius = 0.25 * ((max[0] - min[0]) + (max[1] - min[1]));
        let speed = v.state().speed_mps();
        let expected = p.wheelbase_m / v.max_steer_angle_at(speed).tan();
        assert!(
            (radius - expected).abs() < 0.1 * expected,
            "{}: {radius} m vs {expected} m",
            p.id
        );
    }
    // A 35 deg lock: the firetruck's circle is about 4.5 times the Microlino's.
    let lock = |id| profile(id).wheelbase_m;
    assert!(lock("vehicle.carlamotors.firetruck") > 3.0 * lock("vehicle.micro.microlino"));
}

#[test]
fn same_inputs_same_states_and_bad_inputs_are_safe() {
    let p = profile("vehicle.audi.tt");
    let run = |control: Control| {
        let mut v = Vehicle::new(p, Vec2::new(10.0, -3.0), 0.7);
        for i in 0..400 {
            let steer = (i as f64 * 0.05).sin() * control.steer;
            v.step(Control { steer, ..control }, DT);
        }
        v.state()
    };
    let a = run(Control {
        throttle: 0.6,
        steer: 0.8,
        brake: 0.0,
    });
    assert_eq!(
        a,
        run(Control {
            throttle: 0.6,
            steer: 0.8,
            brake: 0.0
        })
    );
    let bad = run(Control {
        throttle: f64::NAN,
        steer: f64::INFINITY,
        brake: -3.0,
    });
    assert!(bad.position_m.x.is_finite() && bad.position_m.y.is_finite());
    assert_eq!(
        bad.speed_mps(),
        0.0,
        "NaN throttle and negative brake do nothing"
    );
}

#[test]
fn gearbox_shifts_up_through_the_gears() {
    let p = profile("vehicle.mercedes.coupe");
    let mut v = Vehicle::new(p, Vec2::new(0.0, 0.0), 0.0);
    let mut gears = vec![v.state().gear];
    for _ in 0..1200 {
        v.step(FULL_THROTTLE, DT);
        let g = v.state().gear;
        assert!(v.state().engine_rpm <= p.max_rpm);
        if gears.last() != Some(&g) {
            gears.push(g);
        }
    }
    assert_eq!(
        gears,
        (1..=9).collect::<Vec<_>>(),
        "nine gears in order, no hunting"
    );
}
