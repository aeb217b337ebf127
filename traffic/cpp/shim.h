// C++ shim over libsumo's static class API: free functions with plain argument and result
// types for the cxx bridge in src/ffi.rs. libsumo's exceptions propagate as cxx::Exception.
#pragma once
#include "rust/cxx.h"
#include <cstdint>

namespace mvshim {
struct XY;
struct VehicleReadout;
struct LinkInfo;
struct TlsLink;
struct TlsPhase;
struct StandingVehicle;
struct PersonAt;

void sim_load(const rust::Vec<rust::String>& args);
void sim_close();
void sim_step();
double sim_time();
rust::Vec<XY> sim_net_boundary();
rust::Vec<rust::String> sim_pending_ids();
rust::Vec<rust::String> sim_find_route(rust::Str from_edge, rust::Str to_edge, rust::Str vtype);

void route_add(rust::Str id, const rust::Vec<rust::String>& edges);

void vtype_copy(rust::Str from, rust::Str to);
void vtype_set_shape(rust::Str id, double length, double width, double height, double min_gap);
void vtype_set_width(rust::Str id, double width);
void vtype_set_vclass(rust::Str id, rust::Str vclass);
void vtype_set_color(rust::Str id, uint8_t r, uint8_t g, uint8_t b);

void vehicle_add(rust::Str id, rust::Str route, rust::Str vtype, rust::Str depart_lane,
                 rust::Str depart_pos, rust::Str depart_speed);
rust::Vec<rust::String> vehicle_ids();
int32_t vehicle_count();
void vehicle_move_to_xy(rust::Str id, rust::Str edge, int32_t lane, double x, double y,
                        double angle_deg, int32_t keep_route, double match_threshold);
void vehicle_set_speed_mode(rust::Str id, int32_t mode);
void vehicle_set_lane_change_mode(rust::Str id, int32_t mode);
void vehicle_set_speed(rust::Str id, double speed);
void vehicle_remove(rust::Str id);
rust::Vec<StandingVehicle> vehicles_standing();
void vehicle_change_lane(rust::Str id, int32_t lane_index, double duration);
void vehicle_slow_down(rust::Str id, double speed, double duration);
VehicleReadout vehicle_readout(rust::Str id);
XY vehicle_front(rust::Str id);
rust::Vec<VehicleReadout> vehicles_near(double x, double y, double radius);

rust::Vec<rust::String> sim_find_walk(rust::Str from_edge, rust::Str to_edge);
void person_add_walk(rust::Str id, rust::Str vtype, const rust::Vec<rust::String>& edges,
                     double depart_pos, double arrival_pos);
rust::Vec<rust::String> person_ids();
void person_remove(rust::Str id);
rust::Vec<PersonAt> persons_standing(rust::Str prefix);
rust::Vec<VehicleReadout> persons_near(double x, double y, double radius);

rust::Vec<rust::String> lane_ids();
rust::Vec<XY> lane_shape(rust::Str id);
double lane_width(rust::Str id);
double lane_length(rust::Str id);
double lane_max_speed(rust::Str id);
rust::String lane_edge(rust::Str id);
rust::Vec<rust::String> lane_allowed(rust::Str id);
rust::Vec<rust::String> lane_disallowed(rust::Str id);
rust::Vec<LinkInfo> lane_links(rust::Str id);

rust::Vec<rust::String> edge_ids();
int32_t edge_lane_count(rust::Str id);
rust::String edge_from_junction(rust::Str id);
rust::String edge_to_junction(rust::Str id);

rust::Vec<rust::String> junction_ids();
rust::Vec<XY> junction_shape(rust::Str id);

rust::Vec<rust::String> tls_ids();
rust::String tls_state(rust::Str id);
void tls_set_state(rust::Str id, rust::Str state);
rust::Vec<TlsLink> tls_links(rust::Str id);
rust::Vec<TlsPhase> tls_phases(rust::Str id);
}  // namespace mvshim
