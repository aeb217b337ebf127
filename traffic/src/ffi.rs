//! The one FFI module of the workspace: the cxx bridge to the C++ shim over libsumo
//! (`cpp/shim.cpp`). Every extern item lives here; the safe API is `crate::sumo`.
//!
//! SAFETY: the bridge functions take and return owned or borrowed Rust/C++ values that cxx
//! marshals (no raw pointers cross). libsumo is a process-wide singleton and is not thread
//! safe; `crate::sumo::Sumo` guarantees that at most one simulation is loaded per process and
//! that calls are serialised (`&mut self`), and only it calls these functions.

#[cxx::bridge(namespace = "mvshim")]
#[allow(
    clippy::too_many_arguments,
    reason = "mirrors libsumo's moveToXY signature"
)]
pub(crate) mod bridge {
    /// A point of a shape, metres in SUMO's network frame.
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct XY {
        x: f64,
        y: f64,
    }

    /// What SUMO reports of one vehicle (front bumper position, SUMO angle convention).
    #[derive(Debug, Clone)]
    struct VehicleReadout {
        id: String,
        type_id: String,
        lane_id: String,
        front_x: f64,
        front_y: f64,
        angle_deg: f64,
        speed_mps: f64,
        accel_mps2: f64,
        signals: i32,
        length_m: f64,
        width_m: f64,
        height_m: f64,
    }

    /// One outgoing connection of a lane.
    #[derive(Debug, Clone)]
    struct LinkInfo {
        to_lane: String,
        via_lane: String,
        direction: String,
        state: String,
    }

    /// One controlled link of a traffic light, with its signal index.
    #[derive(Debug, Clone)]
    struct TlsLink {
        index: i32,
        from_lane: String,
        via_lane: String,
        to_lane: String,
    }

    /// A vehicle that stands (slower than 0.1 m/s), with its leader within 100 m (empty if
    /// none) and whether its next light lets it go (green, off, none ahead, or it is inside a
    /// junction, past its light).
    #[derive(Debug, Clone)]
    struct StandingVehicle {
        id: String,
        leader: String,
        light_lets_go: bool,
    }

    /// A person and where they are, m in SUMO's frame.
    #[derive(Debug, Clone)]
    struct PersonAt {
        id: String,
        at: XY,
    }

    /// One phase of a traffic light's program.
    struct TlsPhase {
        duration_s: f64,
        state: String,
    }

    unsafe extern "C++" {
        include!("mvdata-traffic/cpp/shim.h");

        fn sim_load(args: &Vec<String>) -> Result<()>;
        fn sim_close() -> Result<()>;
        fn sim_step() -> Result<()>;
        fn sim_time() -> Result<f64>;
        fn sim_net_boundary() -> Result<Vec<XY>>;
        fn sim_pending_ids() -> Result<Vec<String>>;
        fn sim_find_route(from_edge: &str, to_edge: &str, vtype: &str) -> Result<Vec<String>>;

        fn route_add(id: &str, edges: &Vec<String>) -> Result<()>;

        fn vtype_copy(from: &str, to: &str) -> Result<()>;
        fn vtype_set_shape(
            id: &str,
            length: f64,
            width: f64,
            height: f64,
            min_gap: f64,
        ) -> Result<()>;
        fn vtype_set_width(id: &str, width: f64) -> Result<()>;
        fn vtype_set_vclass(id: &str, vclass: &str) -> Result<()>;
        fn vtype_set_color(id: &str, r: u8, g: u8, b: u8) -> Result<()>;

        fn vehicle_add(
            id: &str,
            route: &str,
            vtype: &str,
            depart_lane: &str,
            depart_pos: &str,
            depart_speed: &str,
        ) -> Result<()>;
        fn vehicle_ids() -> Result<Vec<String>>;
        fn vehicle_count() -> Result<i32>;
        fn vehicle_move_to_xy(
            id: &str,
            edge: &str,
            lane: i32,
            x: f64,
            y: f64,
            angle_deg: f64,
            keep_route: i32,
            match_threshold: f64,
        ) -> Result<()>;
        fn vehicle_set_speed_mode(id: &str, mode: i32) -> Result<()>;
        fn vehicle_set_lane_change_mode(id: &str, mode: i32) -> Result<()>;
        fn vehicle_set_speed(id: &str, speed: f64) -> Result<()>;
        fn vehicle_remove(id: &str) -> Result<()>;
        fn vehicles_standing() -> Result<Vec<StandingVehicle>>;
        fn vehicle_change_lane(id: &str, lane_index: i32, duration: f64) -> Result<()>;
        fn vehicle_slow_down(id: &str, speed: f64, duration: f64) -> Result<()>;
        fn vehicle_readout(id: &str) -> Result<VehicleReadout>;
        fn vehicle_front(id: &str) -> Result<XY>;
        fn vehicles_near(x: f64, y: f64, radius: f64) -> Result<Vec<VehicleReadout>>;

        fn sim_find_walk(from_edge: &str, to_edge: &str) -> Result<Vec<String>>;
        fn person_add_walk(
            id: &str,
            vtype: &str,
            edges: &Vec<String>,
            depart_pos: f64,
            arrival_pos: f64,
        ) -> Result<()>;
        fn person_ids() -> Result<Vec<String>>;
        fn person_remove(id: &str) -> Result<()>;
        fn persons_standing(prefix: &str) -> Result<Vec<PersonAt>>;
        fn persons_near(x: f64, y: f64, radius: f64) -> Result<Vec<VehicleReadout>>;

        fn lane_ids() -> Result<Vec<String>>;
        fn lane_shape(id: &str) -> Result<Vec<XY>>;
        fn lane_width(id: &str) -> Result<f64>;
        fn lane_length(id: &str) -> Result<f64>;
        fn lane_max_speed(id: &str) -> Result<f64>;
        fn lane_edge(id: &str) -> Result<String>;
        fn lane_allowed(id: &str) -> Result<Vec<String>>;
        fn lane_disallowed(id: &str) -> Result<Vec<String>>;
        fn lane_links(id: &str) -> Result<Vec<LinkInfo>>;

        fn edge_ids() -> Result<Vec<String>>;
        fn edge_lane_count(id: &str) -> Result<i32>;
        fn edge_from_junction(id: &str) -> Result<String>;
        fn edge_to_junction(id: &str) -> Result<String>;

        fn junction_ids() -> Result<Vec<String>>;
        fn junction_shape(id: &str) -> Result<Vec<XY>>;

        fn tls_ids() -> Result<Vec<String>>;
        fn tls_state(id: &str) -> Result<String>;
        fn tls_set_state(id: &str, state: &str) -> Result<()>;
        fn tls_links(id: &str) -> Result<Vec<TlsLink>>;
        fn tls_phases(id: &str) -> Result<Vec<TlsPhase>>;
    }
}
