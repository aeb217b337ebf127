//! The expert drives each vehicle as that vehicle: physics-level facts, on synthetic roads
//! (no SUMO), with the real expert, fixed controller and dynamics.

use mvdata_schemas::{VehicleProfile, catalogue};
use mvdata_sim::driver::{Driver, Observation};
use mvdata_sim::dynamics::{Control, Vehicle};
use mvdata_sim::expert::{Expert, ExpertRules};
use mvdata_sim::geometry::{Vec2, arc_lengths, signed_offset_from_polyline};
use mvdata_sim::road_map::SignalRef;
use mvdata_sim::route::{EgoRoute, RoadOption, RoutePoint};
use mvdata_sim::route_tracker::RouteTracker;
use mvdata_sim::scene::{LightState, RouteSignalState};

const DT_S: f64 = 0.05;

fn profile(id: &str) -> VehicleProfile {
    catalogue().iter().find(|p| p.id == id).unwrap().clone()
}

/// A route through the given points (1 m apart), 50 km/h, no junctions.
fn route_through(points: &[Vec2]) -> EgoRoute {
    let s = arc_lengths(points);
    let n = points.len();
    let points = (0..n)
        .map(|i| {
            let (a, b) = (points[i.saturating_sub(1)], points[(i + 1).min(n - 1)]);
            RoutePoint {
                position: points[i],
                yaw_rad: (b - a).heading(),
                s_m: s[i],
                lane_id: "synthetic_0".into(),
                lane_width_m: 3.5,
                speed_limit_mps: 50.0 / 3.6,
                option: RoadOption::LaneFollow,
                in_junction: false,
            }
        })
        .collect();
    EgoRoute {
        edges: vec!["synthetic".into()],
        points,
        signals: Vec::new(),
        left_turns: 0,
        right_turns: 0,
    }
}

/// One step of `expert` at time 0, with `nearby` around it and no signal ahead.
fn drive_once(
    expert: &mut Expert,
    route: &EgoRoute,
    state: &mvdata_sim::dynamics::VehicleState,
    progress: mvdata_sim::route_tracker::RouteProgress,
    nearby: &[mvdata_sim::NearbyActor],
) -> (Control, mvdata_sim::driver::Plan) {
    expert
        .drive(&Observation {
            step: 0,
            time_s: 0.0,
            lights: None,
            state,
            route,
            progress,
            nearby,
            signals: &[],
        })
        .unwrap()
}

fn straight(length_m: usize) -> EgoRoute {
    let points: Vec<Vec2> = (0..=length_m).map(|i| Vec2::new(i as f64, 0.0)).collect();
    route_through(&points)
}

/// 60 m east, a left quarter circle of `radius_m` around (60, radius), 60 m north.
fn left_turn(radius_m: f64) -> (EgoRoute, Vec2) {
    let centre = Vec2::new(60.0, radius_m);
    let mut points: Vec<Vec2> = (0..60).map(|i| Vec2::new(i as f64, 0.0)).collect();
    let arc_m = radius_m * std::f64::consts::FRAC_PI_2;
    let steps = arc_m.round() as usize;
    for k in 0..steps {
        let angle =
            -std::f64::consts::FRAC_PI_2 + k as f64 / steps as f64 * std::f64::consts::FRAC_PI_2;
        points.push(centre + Vec2::new(angle.cos(), angle.sin()) * radius_m);
    }
    for i in 0..=60 {
        points.push(Vec2::new(60.0 + radius_m, radius_m + i as f64));
    }
    (route_through(&points), centre)
}

/// One step of the drive.
struct Step {
    s_m: f64,
    position: Vec2,
    yaw_rad: f64,
    speed_mps: f64,
    control: Control,
}

/// The expert drives `profile` along `route` from `speed_mps` for `seconds` or to the route's
/// end, with the signals given (their state fixed).
fn drive(
    profile: &VehicleProfile,
    route: &EgoRoute,
    speed_mps: f64,
    signals: &[RouteSignalState],
    seconds: f64,
) -> Vec<Step> {
    let start = &route.points[0];
    let mut vehicle = Vehicle::new(profile, start.position, start.yaw_rad);
    vehicle.set_speed(speed_mps);
    let mut expert = Expert::new(profile, route, ExpertRules::default());
    let mut tracker = RouteTracker::new();
    let mut steps = Vec::new();
    for _ in 0..(seconds / DT_S) as usize {
        let state = vehicle.state();
        let position = state.position_m;
        let progress = tracker.update(route, position);
        if progress.s_m > route.length_m() - 2.0 {
            break;
        }
        let (control, _plan) = expert
            .drive(&Observation {
                step: 0,
                time_s: 0.0,
                lights: None,
                state: &state,
                route,
                progress,
                nearby: &[],
                signals,
            })
            .unwrap();
        steps.push(Step {
            s_m: progress.s_m,
            position,
            yaw_rad: state.yaw_rad,
            speed_mps: state.speed_mps(),
            control,
        });
        vehicle.step(control, DT_S);
    }
    steps
}

#[test]
fn the_same_throttle_accelerates_different_profiles_differently() {
    let speed_after = |id: &str, seconds: f64| {
        let p = profile(id);
        let mut v = Vehicle::new(&p, Vec2::new(0.0, 0.0), 0.0);
        let half = Control {
            throttle: 0.5,
            steer: 0.0,
            brake: 0.0,
        };
        for _ in 0..(seconds / DT_S) as usize {
            v.step(half, DT_S);
        }
        v.state().speed_mps()
    };
    let mkz = speed_after("vehicle.lincoln.mkz_2017", 3.0);
    let prius = speed_after("vehicle.toyota.prius", 3.0);
    let fire = speed_after("vehicle.carlamotors.firetruck", 3.0);
    let cola = speed_after("vehicle.carlamotors.carlacola", 3.0);
    println!(
        "after 3 s at half throttle: MKZ {mkz:.1}, Prius {prius:.1}, firetruck {fire:.1}, Carlacola {cola:.1} m/s"
    );
    // Half throttle for 3 s: the MKZ (179 W/kg) far ahead of the trucks and the Prius (2 m/s²
    // of drive force at its peak torque).
    assert!(
        mkz > 1.5 * prius && mkz > 1.5 * fire && mkz > 1.5 * cola,
        "{mkz} {prius} {fire} {cola}"
    );
    assert!(mkz > 8.0 && fire > 1.0, "{mkz} {fire}");
}

/// A vehicle standing at the stop line (its front bumper inside the stop margin, as after a
/// wait that something else held it in) stays there when the light turns yellow and then red:
/// standing, it can always stop, so it never commits to pass. (It used to commit on the yellow,
/// because it was inside the margin, and then drive through the red: Ingolstadt's gneJ21.)
#[test]
fn a_vehicle_standing_at_the_line_waits_through_yellow_and_red() {
    let route = straight(120);
    let p = profile("vehicle.audi.tt");
    let stop_s_m = 60.0;
    let start_s = stop_s_m - 0.9 - p.extent.length_m / 2.0;
    let mut vehicle = Vehicle::new(&p, Vec2::new(start_s, 0.0), 0.0);
    let mut expert = Expert::new(&p, &route, ExpertRules::default());
    let mut tracker = RouteTracker::new();
    let mut top_speed_mps: f64 = 0.0;
    let mut front_s_m = 0.0;
    for step in 0..(15.0 / DT_S) as usize {
        let time_s = step as f64 * DT_S;
        let light = if time_s < 3.0 {
            LightState::Yellow
        } else {
            LightState::Red
        };
        let signals = [RouteSignalState {
            signal: SignalRef {
                tls_id: "synthetic".into(),
                link_index: 0,
            },
            stop_s_m,
            state: light,
        }];
        let state = vehicle.state();
        let progress = tracker.update(&route, state.position_m);
        let (control, plan) = expert
            .drive(&Observation {
                step: step as u64,
                time_s,
                lights: None,
                state: &state,
                route: &route,
                progress,
                nearby: &[],
                signals: &signals,
            })
            .unwrap();
        assert!(
            plan.light_hazard,
            "at {time_s:.2} s the {light:?} light is no hazard"
        );
        top_speed_mps = top_speed_mps.max(state.speed_mps());
        front_s_m = progress.s_m + p.extent.length_m / 2.0;
        vehicle.step(control, DT_S);
    }
    assert!(top_speed_mps < 0.2, "it moved off at {top_speed_mps} m/s");
    assert!(
        front_s_m < stop_s_m,
        "its front is at {front_s_m} m, past the line at {stop_s_m} m"
    );
}

#[test]
fn weaker_brakes_start_braking_earlier_for_the_same_stop_line() {
    let route = straight(400);
    let red = [RouteSignalState {
        signal: SignalRef {
            tls_id: "synthetic".into(),
            link_index: 0,
        },
        stop_s_m: 250.0,
        state: LightState::Red,
    }];
    let strong = profile("vehicle.lincoln.mkz_2017");
    // The same car with a third of its brake torque.
    let mut weak = strong.clone();
    weak.max_brake_torque_front_nm /= 3.0;
    weak.max_brake_torque_rear_nm /= 3.0;
    let brake_onset = |p: &VehicleProfile| {
        let steps = drive(p, &route, 10.0, &red, 60.0);
        let onset = steps
            .iter()
            .find(|s| s.control.brake > 0.05 && s.s_m > 20.0)
            .expect("it brakes for the red light")
            .s_m;
        let last = steps.last().unwrap();
        // It stops, with the front bumper before the stop line.
        let front_s = last.s_m + p.extent.length_m / 2.0;
        assert!(last.speed_mps < 0.1, "{}: {}", p.id, last.speed_mps);
        assert!(
            front_s < 250.0 && front_s > 240.0,
            "{}: front at {front_s}",
            p.id
        );
        (onset, steps)
    };
    let (strong_onset, strong_steps) = brake_onset(&strong);
    let (weak_onset, weak_steps) = brake_onset(&weak);
    println!("brake onset: strong brakes at {strong_onset:.1} m, weak at {weak_onset:.1} m");
    // From the 50 km/h limit at 40 % of its brakes (3.9 m/s²) the MKZ needs about 25 m; with a
    // third of the brakes (1.3 m/s²), about 74 m.
    assert!(
        weak_onset + 15.0 < strong_onset,
        "weak brakes from {weak_onset} m, strong from {strong_onset} m"
    );
    // And it decelerates more gently all the way.
    let peak_decel = |steps: &[Step]| {
        steps
            .windows(21)
            .map(|w| (w[0].speed_mps - w[20].speed_mps) / 1.0)
            .fold(0.0, f64::max)
    };
    let (a_strong, a_weak) = (peak_decel(&strong_steps), peak_decel(&weak_steps));
    println!("peak 1 s deceleration: strong {a_strong:.2} m/s², weak {a_weak:.2} m/s²");
    assert!(a_weak < 0.6 * a_strong, "{a_weak} vs {a_strong}");
}

#[test]
fn a_longer_wheelbase_takes_a_wider_path_through_a_turn() {
    let (route, centre) = left_turn(12.0);
    let short = profile("vehicle.lincoln.mkz_2017");
    // The same car stretched to a 4.5 m wheelbase (and a body 1.6 m longer).
    let mut long = short.clone();
    long.wheelbase_m = 4.5;
    long.extent.length_m += 1.6;
    // Through the middle of the quarter circle (between 20 and 70 degrees of it): the radius of
    // the front axle's path (its widest) and of the rear axle's (its tightest), about the turn's
    // centre.
    let axle_radii = |p: &VehicleProfile| {
        let steps = drive(p, &route, 5.0, &[], 40.0);
        assert!(
            steps.last().unwrap().s_m > route.length_m() - 5.0,
            "{} did not get through the turn",
            p.id
        );
        let (mut front, mut rear) = (0.0_f64, f64::INFINITY);
        for s in &steps {
            let heading = Vec2::from_heading(s.yaw_rad) * (p.wheelbase_m / 2.0);
            let (f, r) = (s.position + heading, s.position - heading);
            let in_middle = |q: Vec2| {
                let angle = (q.y - centre.y).atan2(q.x - centre.x).to_degrees();
                (-70.0..=-20.0).contains(&angle)
            };
            if in_middle(f) {
                front = front.max(f.distance(centre));
            }
            if in_middle(r) {
                rear = rear.min(r.distance(centre));
            }
        }
        (front, rear)
    };
    let ((front_short, rear_short), (front_long, rear_long)) =
        (axle_radii(&short), axle_radii(&long));
    println!(
        "axle radii: short {rear_short:.2}..{front_short:.2} m, long {rear_long:.2}..{front_long:.2} m"
    );
    // The longer vehicle's front swings wider and its rear axle tracks further inside: it
    // sweeps a wider path.
    assert!(
        front_long > front_short + 0.2,
        "front axle: short {front_short} m, long {front_long} m"
    );
    assert!(
        rear_long < rear_short,
        "rear axle: short {rear_short} m, long {rear_long} m"
    );
    assert!(
        front_long - rear_long > front_short - rear_short + 0.3,
        "swept: short {rear_short}..{front_short} m, long {rear_long}..{front_long} m"
    );
    // Both stay within the 3.5 m lane around the 12 m lane centre.
    for r in [front_short, rear_short, front_long, rear_long] {
        assert!(r > 12.0 - 1.75 && r < 12.0 + 1.75, "{r}");
    }
}

/// The expert follows each road's own limit: a 300 m road at 80 km/h, then 30 km/h. It
/// reaches the higher limit without passing it, and is down to the lower one where it starts
/// (having braked before it, not after).
#[test]
fn each_road_limit_is_followed() {
    let mut route = straight(500);
    for p in &mut route.points {
        p.speed_limit_mps = if p.s_m < 300.0 { 80.0 } else { 30.0 } / 3.6;
    }
    let steps = drive(&profile("vehicle.lincoln.mkz_2017"), &route, 0.0, &[], 80.0);
    let fast = steps.iter().filter(|s| s.s_m < 300.0);
    let top_fast = fast.map(|s| s.speed_mps).fold(0.0, f64::max);
    let top_slow = steps
        .iter()
        .filter(|s| s.s_m >= 300.0)
        .map(|s| s.speed_mps)
        .fold(0.0, f64::max);
    println!(
        "top speed {:.1} km/h on the 80 road, {:.1} on the 30",
        top_fast * 3.6,
        top_slow * 3.6
    );
    assert!(
        top_fast * 3.6 > 75.0 && top_fast * 3.6 < 81.0,
        "{}",
        top_fast * 3.6
    );
    assert!(top_slow * 3.6 < 31.0, "{}", top_slow * 3.6);
}

/// The body of a vehicle of profile `p` in `state`.
fn body(
    p: &VehicleProfile,
    state: &mvdata_sim::dynamics::VehicleState,
) -> mvdata_sim::boxes::OrientedBox {
    mvdata_sim::boxes::OrientedBox::new(
        mvdata_sim::Pose2 {
            position: state.position_m,
            yaw_rad: state.yaw_rad,
        },
        p.extent.length_m,
        p.extent.width_m,
    )
}

/// A lane of a synthetic road map: 3.5 m wide, 50 km/h, open to every class.
fn lane(
    id: &str,
    edge_id: &str,
    index: usize,
    internal: bool,
    shape: Vec<Vec2>,
    links: Vec<mvdata_sim::road_map::LaneLink>,
) -> mvdata_sim::road_map::Lane {
    mvdata_sim::road_map::Lane {
        id: id.into(),
        edge_id: edge_id.into(),
        index,
        internal,
        length_m: mvdata_sim::geometry::polyline_length(&shape),
        shape,
        width_m: 3.5,
        speed_limit_mps: 13.9,
        allowed: Vec::new(),
        disallowed: Vec::new(),
        links,
    }
}

/// Another car, 4.5 m x 1.8 m, in `lane_id` at `pose`, at a steady `speed_mps`.
fn car(lane_id: &str, pose: mvdata_sim::Pose2, speed_mps: f64) -> mvdata_sim::NearbyActor {
    mvdata_sim::NearbyActor {
        kind: mvdata_sim::ActorKind::Vehicle,
        id: "other".into(),
        type_id: "car".into(),
        lane_id: lane_id.into(),
        pose,
        speed_mps,
        accel_mps2: 0.0,
        length_m: 4.5,
        width_m: 1.8,
        height_m: 1.5,
        braking: false,
        blinker_left: false,
        blinker_right: false,
    }
}

/// A straight two-lane road (lanes 3.5 m apart) whose route changes from lane `L_0` (y = 0)
/// into `L_1` (y = 3.5) over 60..100 m of a 0..200 m lane-change edge, then runs on to 300 m.
fn lane_change_route() -> EgoRoute {
    let points: Vec<Vec2> = (0..=300)
        .map(|i| {
            let s = i as f64;
            let t = ((s - 60.0) / 40.0).clamp(0.0, 1.0);
            Vec2::new(s, 3.5 * t * t * (3.0 - 2.0 * t))
        })
        .collect();
    let mut route = route_through(&points);
    for p in &mut route.points {
        p.lane_id = if p.s_m < 80.0 { "L_0" } else { "L_1" }.into();
        if p.s_m < 200.0 {
            p.option = RoadOption::ChangeLaneLeft;
        }
    }
    route
}

/// The ego's largest lateral position while a vehicle rides 6 m behind it (centre to centre:
/// alongside its rear) in the lane it changes into, for `seconds`; then the other is gone and
/// the drive goes on to the end. Returns (largest y with the other there, final y).
fn lane_change_with_company(seconds: f64) -> (f64, f64) {
    let route = lane_change_route();
    let p = profile("vehicle.lincoln.mkz_2017");
    let start = &route.points[0];
    let mut vehicle = Vehicle::new(&p, start.position, start.yaw_rad);
    vehicle.set_speed(8.0);
    let mut expert = Expert::new(&p, &route, ExpertRules::default());
    let mut tracker = RouteTracker::new();
    let (mut y_with_company, mut y_last) = (0.0_f64, 0.0);
    for step in 0..(60.0 / DT_S) as usize {
        let state = vehicle.state();
        let position = state.position_m;
        let progress = tracker.update(&route, position);
        if progress.s_m > route.length_m() - 2.0 {
            break;
        }
        let accompanied = step as f64 * DT_S < seconds;
        let other = car(
            "L_1",
            mvdata_sim::Pose2 {
                position: Vec2::new(position.x - 6.0, 3.5),
                yaw_rad: 0.0,
            },
            state.speed_mps(),
        );
        let nearby = if accompanied { vec![other] } else { Vec::new() };
        let (control, _plan) = drive_once(&mut expert, &route, &state, progress, &nearby);
        if accompanied {
            y_with_company = y_with_company.max(position.y);
        }
        y_last = position.y;
        vehicle.step(control, DT_S);
    }
    (y_with_company, y_last)
}

/// A lane change waits for a gap in the lane it goes into: with a vehicle alongside there the
/// ego holds in its lane; once the gap is there it changes.
#[test]
fn a_lane_change_waits_for_a_gap() {
    let (_, alone_end) = lane_change_with_company(0.0);
    let (accompanied_max, accompanied_end) = lane_change_with_company(30.0);
    println!(
        "alone: ends at y {alone_end:.2}; accompanied for 30 s: at most y {accompanied_max:.2}, ends at y {accompanied_end:.2}"
    );
    assert!((alone_end - 3.5).abs() < 0.3, "{alone_end}");
    assert!(
        accompanied_max < 0.3,
        "it left its lane beside the other: y {accompanied_max}"
    );
    assert!((accompanied_end - 3.5).abs() < 0.3, "{accompanied_end}");
}

/// Whether the expert holds for a gap (a vehicle hazard) with the ego at `s_m` of the
/// lane-change route at 8 m/s, `y_m` to the left of its entry lane and `yaw_rad` off it, and a
/// car `behind_m` behind it (centre to centre) in the lane it changes into, at `other_mps`.
fn holds_for_a_car(s_m: f64, y_m: f64, yaw_rad: f64, behind_m: f64, other_mps: f64) -> bool {
    let route = lane_change_route();
    let p = profile("vehicle.lincoln.mkz_2017");
    let mut vehicle = Vehicle::new(&p, Vec2::new(s_m, y_m), yaw_rad);
    vehicle.set_speed(8.0);
    let state = vehicle.state();
    let progress = RouteTracker::new().update(&route, state.position_m);
    let other = car(
        "L_1",
        mvdata_sim::Pose2 {
            position: Vec2::new(s_m - behind_m, 3.5),
            yaw_rad: 0.0,
        },
        other_mps,
    );
    let mut expert = Expert::new(&p, &route, ExpertRules::default());
    let (_, plan) = drive_once(&mut expert, &route, &state, progress, &[other]);
    plan.vehicle_hazard
}

/// A lane change is committed (the gap no longer checked) when the ego's side has moved over
/// to its lane's boundary, not when a corner reaches over it because the ego is turning: out
/// of a junction onto a roundabout's ring, the change counted as begun while the car still
/// turned in, and the car coming behind in the target lane hit it.
#[test]
fn a_lane_change_is_committed_by_where_the_ego_is_not_by_its_turning_corner() {
    // In its lane and along it: it waits.
    assert!(holds_for_a_car(30.0, 0.0, 0.0, 6.0, 8.0));
    // Turned 0.5 rad toward the other lane (its front corner 2 m over, past the line at
    // 1.75 m), its centre still on its lane's: it still waits.
    assert!(holds_for_a_car(30.0, 0.0, 0.5, 6.0, 8.0));
    // Its centre 1 m over, its side past the line: committed, it goes on.
    assert!(!holds_for_a_car(30.0, 1.0, 0.1, 6.0, 8.0));
}

/// A car that stands behind in the target lane, 2.3 m clear of the ego's rear, is waiting
/// for the ego: the ego goes (it waited for it for two minutes on a roundabout's ring, while
/// the car waited for the ego). Moving, or standing right behind its rear, it still waits.
#[test]
fn a_lane_change_goes_ahead_of_a_car_that_stands_behind() {
    // 7 m centre to centre: the MKZ (4.9 m) and the other (4.5 m) are 2.3 m apart.
    let behind =
        |other_mps: f64, behind_m: f64| holds_for_a_car(30.0, 0.0, 0.0, behind_m, other_mps);
    assert!(!behind(0.0, 7.0));
    assert!(behind(2.0, 7.0));
    assert!(behind(0.0, 6.0));
}

/// Pure pursuit aims no further than half the radius of a tight bend ahead (nor nearer than the
/// vehicle's turning radius): through a quarter circle of 6 m (a tight town corner, as SUMO's
/// kuehne has) and out of it a car's rear axle (the point pure pursuit steers) keeps within
/// 0.65 m of its lane's centre-line, where aiming the usual 6.4 m ahead cut the bend and
/// overshot its exit by 0.83-0.87 m, into the oncoming lane.
#[test]
fn a_vehicle_keeps_to_its_lane_through_a_tight_bend() {
    let (route, _) = left_turn(6.0);
    let line: Vec<Vec2> = route.points.iter().map(|p| p.position).collect();
    for id in [
        "vehicle.lincoln.mkz_2017",
        "vehicle.mini.cooper_s",
        "vehicle.audi.a2",
    ] {
        let p = profile(id);
        let steps = drive(&p, &route, 5.0, &[], 40.0);
        assert!(
            steps.last().unwrap().s_m > route.length_m() - 5.0,
            "{id} did not get through"
        );
        // From 10 m before the bend (it starts at 60 m) to the route's end.
        let worst_m = steps
            .iter()
            .filter(|s| s.s_m > 50.0)
            .map(|s| {
                let rear = s.position - Vec2::from_heading(s.yaw_rad) * (p.wheelbase_m / 2.0);
                signed_offset_from_polyline(&line, rear).unwrap().abs()
            })
            .fold(0.0, f64::max);
        println!("{id}: rear axle at most {worst_m:.2} m off the centre-line");
        assert!(
            worst_m < 0.65,
            "{id}: rear axle {worst_m} m off the centre-line"
        );
    }
}

/// A car stopped inside a tight left turn (radius `radius_m`) along the arc, its outer corners
/// `inside_m` inside the ego's box (1.1 x its width) on the centre-line: the route's own boxes
/// are clear of it, the body of a vehicle cutting the corner may not be. Whether the ego's body
/// touched it, and whether the ego finished the route.
fn clearance_from_car_inside_turn(id: &str, radius_m: f64, inside_m: f64) -> (bool, bool) {
    use mvdata_sim::boxes::OrientedBox;
    let (route, centre) = left_turn(radius_m);
    let p = profile(id);
    let angle = -std::f64::consts::FRAC_PI_4;
    // The car lies along the arc; its outer corners are its farthest points from the centre.
    let corner_radius = radius_m - 1.1 * p.extent.width_m / 2.0 - inside_m;
    let other_radius = (corner_radius.powi(2) - 2.25_f64.powi(2)).sqrt() - 0.9;
    let other_pose = mvdata_sim::Pose2 {
        position: centre + Vec2::new(angle.cos(), angle.sin()) * other_radius,
        yaw_rad: angle + std::f64::consts::FRAC_PI_2,
    };
    let other = car("other_0", other_pose, 0.0);
    let other_box = OrientedBox::new(other_pose, other.length_m, other.width_m);
    let start = &route.points[0];
    let mut vehicle = Vehicle::new(&p, start.position, start.yaw_rad);
    vehicle.set_speed(5.0);
    let mut expert = Expert::new(&p, &route, ExpertRules::default());
    let mut tracker = RouteTracker::new();
    let (mut touched, mut finished) = (false, false);
    for _ in 0..(60.0 / DT_S) as usize {
        let state = vehicle.state();
        let position = state.position_m;
        let progress = tracker.update(&route, position);
        if progress.s_m > route.length_m() - 2.0 {
            finished = true;
            break;
        }
        touched |= body(&p, &state).intersects(&other_box);
        let (control, _plan) = drive_once(
            &mut expert,
            &route,
            &state,
            progress,
            std::slice::from_ref(&other),
        );
        vehicle.step(control, DT_S);
    }
    (touched, finished)
}

/// The forecast sweeps where the body goes, not the lane's centre-line: a car stopped just
/// inside a tight turn, clear of the centre-line's boxes but in the corner the ego's body cuts,
/// is not hit.
#[test]
fn the_forecast_sees_a_car_inside_a_turn_the_body_would_cut() {
    for id in ["vehicle.lincoln.mkz_2017", "vehicle.carlamotors.firetruck"] {
        let (touched, finished) = clearance_from_car_inside_turn(id, 8.0, 0.1);
        println!("{id}: touched {touched}, finished {finished}");
        assert!(!touched, "{id} cut into the car inside the turn");
    }
}

/// A straight road east with two lanes 3.5 m apart: the ego's `r_0` along y = 0 and `r_1`
/// along y = -3.5, on its right.
fn two_lane_map() -> mvdata_sim::road_map::RoadMap {
    use mvdata_sim::road_map::{RoadMap, RoadParts};
    let straight = |index: usize, y: f64| {
        let shape = vec![Vec2::new(-100.0, y), Vec2::new(200.0, y)];
        lane(&format!("r_{index}"), "r", index, false, shape, Vec::new())
    };
    RoadMap::build(RoadParts {
        boundary_min: Vec2::new(-100.0, -10.0),
        boundary_max: Vec2::new(200.0, 10.0),
        lanes: vec![straight(0, 0.0), straight(1, -3.5)],
        ..RoadParts::default()
    })
}

/// The MKZ driving east along the middle of `r_0` from x = -40 at 8 m/s, for 20 s, past a car
/// that stands in `r_1` at `other_pose`: whether its body touched the car, how far it got
/// (its centre's x) and whether a plan named the car as its blocker.
fn drive_past_a_standing_car(other_pose: mvdata_sim::Pose2) -> (bool, f64, bool) {
    use mvdata_sim::boxes::OrientedBox;
    let p = profile("vehicle.lincoln.mkz_2017");
    let points: Vec<Vec2> = (-60..=190).map(|i| Vec2::new(i as f64, 0.0)).collect();
    let mut route = route_through(&points);
    for point in &mut route.points {
        point.lane_id = "r_0".into();
    }
    let map = two_lane_map();
    let mut expert = Expert::on_road_map(&p, &route, &map, ExpertRules::default());
    let other = car("r_1", other_pose, 0.0);
    let other_box = OrientedBox::new(other_pose, other.length_m, other.width_m);
    let mut vehicle = Vehicle::new(&p, Vec2::new(-40.0, 0.0), 0.0);
    vehicle.set_speed(8.0);
    let mut tracker = RouteTracker::new();
    let (mut touched, mut blocked) = (false, false);
    for _ in 0..(20.0 / DT_S) as usize {
        let state = vehicle.state();
        let progress = tracker.update(&route, state.position_m);
        touched |= body(&p, &state).intersects(&other_box);
        let (control, plan) = drive_once(
            &mut expert,
            &route,
            &state,
            progress,
            std::slice::from_ref(&other),
        );
        blocked |= plan.blocker.as_deref() == Some("other");
        vehicle.step(control, DT_S);
    }
    (touched, vehicle.state().position_m.x, blocked)
}

/// A car standing at an angle to its lane, as one stopped in the middle of a lane change, is
/// forecast where it stands: its rear corner 1.03 m from the middle of the ego's lane reaches
/// into the MKZ's path (half its width is 1.05 m), and the ego stops short of it. (Forecast
/// along its lane's heading, its box kept 1.34 m off: the ego drove into the corner; a cut-in
/// car stopped so in SUMO's traffic was hit by the MKZ and the Wrangler, seed 0, 2026-12-25.)
/// The same car standing along its lane, clear of the path, is passed.
#[test]
fn a_car_standing_across_its_lane_is_forecast_as_it_stands() {
    let across = mvdata_sim::Pose2 {
        position: Vec2::new(10.0, -2.3),
        yaw_rad: -0.17,
    };
    let (touched, reached_x, blocked) = drive_past_a_standing_car(across);
    println!("across its lane: touched {touched}, reached x {reached_x:.1}, blocked {blocked}");
    assert!(!touched, "drove into the corner of the car across its lane");
    assert!(
        blocked,
        "the car across its lane was never the plan's blocker"
    );
    assert!(
        reached_x < 10.0,
        "passed the car across its lane: x {reached_x}"
    );
    let along = mvdata_sim::Pose2 {
        position: Vec2::new(10.0, -3.5),
        yaw_rad: 0.0,
    };
    let (touched, reached_x, blocked) = drive_past_a_standing_car(along);
    println!("along its lane: touched {touched}, reached x {reached_x:.1}, blocked {blocked}");
    assert!(
        !touched && !blocked,
        "stopped for or touched a car in the next lane"
    );
    assert!(
        reached_x > 60.0,
        "did not drive past the car along its lane: x {reached_x}"
    );
}

/// A pedestrian (SUMO's 0.215 m x 0.478 m x 1.72 m) at `position` walking along `yaw_rad`.
fn pedestrian(position: Vec2, yaw_rad: f64, speed_mps: f64) -> mvdata_sim::NearbyActor {
    mvdata_sim::NearbyActor {
        kind: mvdata_sim::ActorKind::Pedestrian,
        id: "ped.0".into(),
        type_id: "DEFAULT_PEDTYPE".into(),
        lane_id: ":J_c0_0".into(),
        pose: mvdata_sim::Pose2 { position, yaw_rad },
        speed_mps,
        accel_mps2: 0.0,
        length_m: 0.215,
        width_m: 0.478,
        height_m: 1.72,
        braking: false,
        blinker_left: false,
        blinker_right: false,
    }
}

/// What happened as the expert drove `id` from 8 m/s down a straight road while a pedestrian
/// walked at 1.3 m/s from `from` along `yaw_rad`, from when the ego's front came within 3 s
/// of `from.x`.
struct PedestrianPass {
    touched: bool,
    /// Whether the ego's body came within [`PEDESTRIAN_CLEARANCE_M`] of the pedestrian's.
    came_close: bool,
    /// The ego's lowest speed, m/s, and its front's farthest x while the pedestrian was in its
    /// path (within half the ego's width and 0.5 m of the lane's centre), m.
    min_speed_mps: f64,
    front_x_while_in_path_m: f64,
    /// When the ego reached 150 m, s.
    reached_150_m_s: Option<f64>,
    /// Steps at which the plan stopped for a walker, and those at which it named them as its
    /// blocker.
    walker_hazard_steps: usize,
    named_walker_steps: usize,
}

/// The least gap the expert leaves to a pedestrian, m.
const PEDESTRIAN_CLEARANCE_M: f64 = 0.3;

fn pass_a_pedestrian(id: &str, from: Vec2, yaw_rad: f64) -> PedestrianPass {
    use mvdata_sim::boxes::OrientedBox;
    let route = straight(300);
    let p = profile(id);
    let mut vehicle = Vehicle::new(&p, route.points[0].position, 0.0);
    vehicle.set_speed(8.0);
    let mut expert = Expert::new(&p, &route, ExpertRules::default());
    let mut tracker = RouteTracker::new();
    let mut out = PedestrianPass {
        touched: false,
        came_close: false,
        min_speed_mps: f64::MAX,
        front_x_while_in_path_m: f64::MIN,
        reached_150_m_s: None,
        walker_hazard_steps: 0,
        named_walker_steps: 0,
    };
    let mut walked_s: Option<f64> = None;
    for step in 0..(90.0 / DT_S) as usize {
        let time_s = step as f64 * DT_S;
        let state = vehicle.state();
        // It starts walking when the ego's front is 3 s short of its path's x, as a
        // leaderboard scenario's trigger (a slow truck meets it as a fast car does).
        let front_x = state.position_m.x + p.extent.length_m / 2.0;
        if walked_s.is_none() && front_x >= from.x - 3.0 * state.speed_mps() {
            walked_s = Some(time_s);
        }
        let walked_m = walked_s.map_or(0.0, |t0| 1.3 * (time_s - t0));
        let walker = pedestrian(
            from + Vec2::from_heading(yaw_rad) * walked_m,
            yaw_rad,
            if walked_s.is_some() { 1.3 } else { 0.0 },
        );
        let progress = tracker.update(&route, state.position_m);
        if progress.s_m >= 150.0 {
            out.reached_150_m_s = Some(time_s);
            break;
        }
        let body = body(&p, &state);
        out.touched |= body.intersects(&OrientedBox::new(
            walker.pose,
            walker.length_m,
            walker.width_m,
        ));
        out.came_close |= body.intersects(&OrientedBox::new(
            walker.pose,
            walker.length_m + 2.0 * PEDESTRIAN_CLEARANCE_M,
            walker.width_m + 2.0 * PEDESTRIAN_CLEARANCE_M,
        ));
        out.min_speed_mps = out.min_speed_mps.min(state.speed_mps());
        if walker.pose.position.y.abs() < p.extent.width_m / 2.0 + 0.5 {
            out.front_x_while_in_path_m = out
                .front_x_while_in_path_m
                .max(state.position_m.x + p.extent.length_m / 2.0);
        }
        let (control, plan) = expert
            .drive(&Observation {
                step: step as u64,
                time_s,
                lights: None,
                state: &state,
                route: &route,
                progress,
                nearby: std::slice::from_ref(&walker),
                signals: &[],
            })
            .unwrap();
        if plan.walker_hazard {
            out.walker_hazard_steps += 1;
            out.named_walker_steps += usize::from(plan.blocker.as_deref() == Some("ped.0"));
        }
        vehicle.step(control, DT_S);
    }
    out
}

/// The expert yields to a pedestrian who steps out to cross its road 3 s ahead of it: it
/// slows short of where they walk, lets them cross its path, and drives on. A pedestrian
/// walking along the sidewalk beside the road (2.5 m outside the lane) slows it not at all.
#[test]
fn the_expert_yields_to_a_crossing_pedestrian() {
    for id in ["vehicle.lincoln.mkz_2017", "vehicle.carlamotors.firetruck"] {
        // From the kerb, 1.25 m right of the lane, walking left across the road.
        let crossing = pass_a_pedestrian(id, Vec2::new(60.0, -3.0), std::f64::consts::FRAC_PI_2);
        println!(
            "{id}: crossing: min speed {:.2} m/s, front at {:.1} m while in its path, 150 m at {:?} s",
            crossing.min_speed_mps, crossing.front_x_while_in_path_m, crossing.reached_150_m_s
        );
        assert!(!crossing.touched, "{id} hit the crossing pedestrian");
        assert!(
            !crossing.came_close,
            "{id} came within {PEDESTRIAN_CLEARANCE_M} m of the crossing pedestrian"
        );
        // The plan names the pedestrian it stops for (why the ego stands, in the summary).
        assert!(
            crossing.walker_hazard_steps > 0,
            "{id} never stopped for them"
        );
        assert_eq!(crossing.named_walker_steps, crossing.walker_hazard_steps);
        assert!(
            crossing.front_x_while_in_path_m < 60.0,
            "{id}'s front reached {:.1} m while the pedestrian crossed its path at 60 m",
            crossing.front_x_while_in_path_m
        );
        // Alone on the road (the pedestrian a kilometre away), for comparison.
        let alone = pass_a_pedestrian(id, Vec2::new(0.0, -1000.0), 0.0);
        // It slowed for them: it reached 150 m later than alone.
        let alone_s = alone.reached_150_m_s.unwrap();
        assert!(
            crossing.reached_150_m_s.is_some_and(|t| t > alone_s + 0.5),
            "{id} did not slow: 150 m at {:?} s, alone at {alone_s:.2} s",
            crossing.reached_150_m_s
        );
        let after_s = crossing.reached_150_m_s.expect("it never drove on");
        // The pedestrian is out of its path 3.6 s after stepping out.
        assert!(
            after_s < alone_s + 15.0,
            "{id} reached 150 m only at {after_s:.1} s"
        );

        let along = pass_a_pedestrian(id, Vec2::new(50.0, -4.3), 0.0);
        println!(
            "{id}: along the sidewalk: min speed {:.2} m/s",
            along.min_speed_mps
        );
        assert!(!along.touched);
        assert_eq!(
            along.reached_150_m_s, alone.reached_150_m_s,
            "{id} was slowed by a pedestrian on the sidewalk"
        );
    }
}

/// A standing ego, 4 m short of a pedestrian: one who has crossed its path and walks on away
/// from it (1.7 m beside the centre-line of a car 1.9 m wide) is let go, as drivers let go
/// of people stepping off the far side, while the same person walking back toward its path
/// holds it. (SUMO's Ingolstadt: at a busy crossing the ego waited out whole greens for people
/// already leaving its path.) A person standing still there is passed at a crawl, with the
/// smaller berth; one standing nearer than that holds it.
#[test]
fn a_pedestrian_walking_out_of_the_path_is_let_go() {
    let route = straight(100);
    let p = profile("vehicle.lincoln.mkz_2017");
    let front_x = 20.0 + p.extent.length_m / 2.0;
    let at = Vec2::new(front_x + 4.0, p.extent.width_m / 2.0 + 0.75);
    let plan = |walker: mvdata_sim::NearbyActor| {
        let vehicle = Vehicle::new(&p, Vec2::new(20.0, 0.0), 0.0);
        let state = vehicle.state();
        let mut expert = Expert::new(&p, &route, ExpertRules::default());
        let progress = RouteTracker::new().update(&route, state.position_m);
        drive_once(&mut expert, &route, &state, progress, &[walker]).1
    };
    let hazard = |walker| plan(walker).walker_hazard;
    let left = std::f64::consts::FRAC_PI_2;
    assert!(!hazard(pedestrian(at, left, 1.3)), "walking away held it");
    assert!(
        hazard(pedestrian(at, -left, 1.3)),
        "walking back did not hold it"
    );
    // Standing there: passed, at 2 m/s at most (a walker moving away is not slowed for).
    let standing = plan(pedestrian(at, left, 0.0));
    assert!(!standing.walker_hazard, "standing there held it");
    assert!(
        standing.target_speed_mps <= 2.0,
        "{}",
        standing.target_speed_mps
    );
    assert!(plan(pedestrian(at, left, 1.3)).target_speed_mps > 2.0);
    // Still inside the body's side and its margin: held, whichever way they walk, or standing.
    let inside = Vec2::new(at.x, p.extent.width_m / 2.0 + 0.3);
    assert!(
        hazard(pedestrian(inside, left, 1.3)),
        "inside the margin, let go"
    );
    assert!(
        hazard(pedestrian(inside, left, 0.0)),
        "standing inside the smaller berth, let go"
    );
}

/// A junction at the origin: the ego's road runs east along y = 0, and an oncoming car's left
/// turn, from the westbound lane (y = 3.5) into the road south, is a quarter circle of radius
/// 8 m about (5, -4.5) that crosses the ego's lane at x = -1.6.
fn oncoming_left_turn_map() -> mvdata_sim::road_map::RoadMap {
    use mvdata_sim::road_map::{LaneLink, RoadMap, RoadParts, Turn};
    let lane = |id: &str, internal: bool, shape: Vec<Vec2>, to: Option<&str>| {
        let links = to
            .map(|to| LaneLink {
                to_lane: to.into(),
                via_lane: String::new(),
                turn: Turn::Left,
                signal: None,
                longest_red_s: 0.0,
            })
            .into_iter()
            .collect();
        lane(id, id.trim_end_matches("_0"), 0, internal, shape, links)
    };
    let centre = Vec2::new(5.0, -4.5);
    let arc: Vec<Vec2> = (0..=16)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 * (1.0 + k as f64 / 16.0);
            centre + Vec2::new(a.cos(), a.sin()) * 8.0
        })
        .collect();
    RoadMap::build(RoadParts {
        boundary_min: Vec2::new(-60.0, -60.0),
        boundary_max: Vec2::new(60.0, 10.0),
        lanes: vec![
            lane(
                "east_0",
                false,
                vec![Vec2::new(-60.0, 0.0), Vec2::new(60.0, 0.0)],
                None,
            ),
            lane(":j_0_0", true, arc, Some("south_0")),
            lane(
                "south_0",
                false,
                vec![Vec2::new(-3.0, -4.5), Vec2::new(-3.0, -60.0)],
                None,
            ),
        ],
        ..RoadParts::default()
    })
}

/// Whether the expert, standing with its front 2 m before the turning car's path, holds for a
/// car entering its left turn across that path at 6 m/s, still heading west (its heading, rolled
/// straight on, passes 3.5 m beside the ego): with the road map it forecasts the car round its
/// turn, without one straight on.
fn holds_for_an_oncoming_left_turner(with_map: bool) -> bool {
    let p = profile("vehicle.lincoln.mkz_2017");
    let points: Vec<Vec2> = (-60..=60).map(|i| Vec2::new(i as f64, 0.0)).collect();
    let mut route = route_through(&points);
    for point in &mut route.points {
        point.in_junction = point.position.x.abs() < 6.0;
    }
    let map = oncoming_left_turn_map();
    let mut expert = if with_map {
        Expert::on_road_map(&p, &route, &map, ExpertRules::default())
    } else {
        Expert::new(&p, &route, ExpertRules::default())
    };
    let front_x = -1.6 - 2.0;
    let vehicle = Vehicle::new(&p, Vec2::new(front_x - p.extent.length_m / 2.0, 0.0), 0.0);
    let state = vehicle.state();
    let progress = RouteTracker::new().update(&route, state.position_m);
    let other = car(
        ":j_0_0",
        mvdata_sim::Pose2 {
            position: Vec2::new(5.0, 3.5),
            yaw_rad: std::f64::consts::PI,
        },
        6.0,
    );
    let (_, plan) = drive_once(&mut expert, &route, &state, progress, &[other]);
    plan.vehicle_hazard && plan.blocker.as_deref() == Some("other")
}

/// Other vehicles are forecast along their lanes: a car turning left through the junction
/// across the ego's path is forecast round its turn, and the ego waits for it (straight on
/// along its heading, the car would pass beside the ego).
#[test]
fn an_oncoming_car_turning_across_the_path_is_forecast_round_its_turn() {
    assert!(!holds_for_an_oncoming_left_turner(false));
    assert!(holds_for_an_oncoming_left_turner(true));
}
