// Implementation of the libsumo shim; see shim.h.
#include "mvdata-traffic/cpp/shim.h"
#include "mvdata-traffic/src/ffi.rs.h"

#include <libsumo/libsumo.h>

#include <cmath>
#include <string>
#include <vector>

namespace mvshim {
namespace {
std::string s(rust::Str v) { return std::string(v); }

rust::Vec<rust::String> strings(const std::vector<std::string>& in) {
    rust::Vec<rust::String> out;
    out.reserve(in.size());
    for (const auto& x : in) out.push_back(rust::String(x));
    return out;
}

std::vector<std::string> strings(const rust::Vec<rust::String>& in) {
    std::vector<std::string> out;
    out.reserve(in.size());
    for (const auto& x : in) out.emplace_back(std::string(x));
    return out;
}

rust::Vec<XY> points(const libsumo::TraCIPositionVector& shape) {
    rust::Vec<XY> out;
    out.reserve(shape.value.size());
    for (const auto& p : shape.value) out.push_back(XY{p.x, p.y});
    return out;
}
}  // namespace

void sim_load(const rust::Vec<rust::String>& args) { libsumo::Simulation::load(strings(args)); }
void sim_close() { libsumo::Simulation::close(); }
void sim_step() { libsumo::Simulation::step(); }
double sim_time() { return libsumo::Simulation::getTime(); }
rust::Vec<XY> sim_net_boundary() { return points(libsumo::Simulation::getNetBoundary()); }
rust::Vec<rust::String> sim_pending_ids() { return strings(libsumo::Simulation::getPendingVehicles()); }
rust::Vec<rust::String> sim_find_route(rust::Str from_edge, rust::Str to_edge, rust::Str vtype) {
    return strings(libsumo::Simulation::findRoute(s(from_edge), s(to_edge), s(vtype)).edges);
}

void route_add(rust::Str id, const rust::Vec<rust::String>& edges) {
    libsumo::Route::add(s(id), strings(edges));
}

void vtype_copy(rust::Str from, rust::Str to) { libsumo::VehicleType::copy(s(from), s(to)); }
void vtype_set_shape(rust::Str id, double length, double width, double height, double min_gap) {
    const std::string t = s(id);
    libsumo::VehicleType::setLength(t, length);
    libsumo::VehicleType::setWidth(t, width);
    libsumo::VehicleType::setHeight(t, height);
    libsumo::VehicleType::setMinGap(t, min_gap);
}
void vtype_set_width(rust::Str id, double width) { libsumo::VehicleType::setWidth(s(id), width); }
void vtype_set_vclass(rust::Str id, rust::Str vclass) {
    libsumo::VehicleType::setVehicleClass(s(id), s(vclass));
}
void vtype_set_color(rust::Str id, uint8_t r, uint8_t g, uint8_t b) {
    libsumo::VehicleType::setColor(s(id), libsumo::TraCIColor(r, g, b, 255));
}

void vehicle_add(rust::Str id, rust::Str route, rust::Str vtype, rust::Str depart_lane,
                 rust::Str depart_pos, rust::Str depart_speed) {
    libsumo::Vehicle::add(s(id), s(route), s(vtype), "now", s(depart_lane), s(depart_pos),
                          s(depart_speed));
}
rust::Vec<rust::String> vehicle_ids() { return strings(libsumo::Vehicle::getIDList()); }
int32_t vehicle_count() { return libsumo::Vehicle::getIDCount(); }
void vehicle_move_to_xy(rust::Str id, rust::Str edge, int32_t lane, double x, double y,
                        double angle_deg, int32_t keep_route, double match_threshold) {
    libsumo::Vehicle::moveToXY(s(id), s(edge), lane, x, y, angle_deg, keep_route, match_threshold);
}
void vehicle_set_speed_mode(rust::Str id, int32_t mode) { libsumo::Vehicle::setSpeedMode(s(id), mode); }
void vehicle_set_lane_change_mode(rust::Str id, int32_t mode) {
    libsumo::Vehicle::setLaneChangeMode(s(id), mode);
}
void vehicle_set_speed(rust::Str id, double speed) { libsumo::Vehicle::setSpeed(s(id), speed); }
void vehicle_remove(rust::Str id) { libsumo::Vehicle::remove(s(id)); }

rust::Vec<StandingVehicle> vehicles_standing() {
    rust::Vec<StandingVehicle> out;
    for (const auto& id : libsumo::Vehicle::getIDList()) {
        if (libsumo::Vehicle::getSpeed(id) >= 0.1) continue;
        const auto leader = libsumo::Vehicle::getLeader(id, 100.0);
        // Inside a junction it is past its light (the next one ahead is not what holds it).
        const bool in_junction = libsumo::Vehicle::getLaneID(id).rfind(":", 0) == 0;
        const auto lights = libsumo::Vehicle::getNextTLS(id);
        const char light = in_junction || lights.empty() ? 'G' : lights.front().state;
        out.push_back(StandingVehicle{
            rust::String(id), rust::String(leader.second <= 100.0 ? leader.first : std::string()),
            light == 'G' || light == 'g' || light == 'o' || light == 'O'});
    }
    return out;
}

namespace {
VehicleReadout readout(const std::string& id, const libsumo::TraCIPosition& front) {
    VehicleReadout r;
    r.id = rust::String(id);
    r.type_id = rust::String(libsumo::Vehicle::getTypeID(id));
    r.lane_id = rust::String(libsumo::Vehicle::getLaneID(id));
    r.front_x = front.x;
    r.front_y = front.y;
    r.angle_deg = libsumo::Vehicle::getAngle(id);
    r.speed_mps = libsumo::Vehicle::getSpeed(id);
    r.accel_mps2 = libsumo::Vehicle::getAcceleration(id);
    r.signals = libsumo::Vehicle::getSignals(id);
    r.length_m = libsumo::Vehicle::getLength(id);
    r.width_m = libsumo::Vehicle::getWidth(id);
    r.height_m = libsumo::Vehicle::getHeight(id);
    return r;
}
}  // namespace

VehicleReadout vehicle_readout(rust::Str id) {
    const std::string v = s(id);
    return readout(v, libsumo::Vehicle::getPosition(v));
}

XY vehicle_front(rust::Str id) {
    const auto p = libsumo::Vehicle::getPosition(s(id));
    return XY{p.x, p.y};
}

rust::Vec<VehicleReadout> vehicles_near(double x, double y, double radius) {
    rust::Vec<VehicleReadout> out;
    for (const auto& id : libsumo::Vehicle::getIDList()) {
        const auto front = libsumo::Vehicle::getPosition(id);
        // The front bumper lies within half a length of the centre: widen by a generous margin
        // (20 m covers any road vehicle); the caller filters by the exact centre distance.
        if (std::hypot(front.x - x, front.y - y) <= radius + 20.0) out.push_back(readout(id, front));
    }
    return out;
}

void vehicle_change_lane(rust::Str id, int32_t lane_index, double duration) {
    libsumo::Vehicle::changeLane(s(id), lane_index, duration);
}
void vehicle_slow_down(rust::Str id, double speed, double duration) {
    libsumo::Vehicle::slowDown(s(id), speed, duration);
}

rust::Vec<rust::String> sim_find_walk(rust::Str from_edge, rust::Str to_edge) {
    std::vector<std::string> edges;
    for (const auto& stage : libsumo::Simulation::findIntermodalRoute(s(from_edge), s(to_edge))) {
        if (stage.type != libsumo::STAGE_WALKING) return rust::Vec<rust::String>();
        for (const auto& e : stage.edges) {
            if (edges.empty() || edges.back() != e) edges.push_back(e);
        }
    }
    return strings(edges);
}

void person_add_walk(rust::Str id, rust::Str vtype, const rust::Vec<rust::String>& edges,
                     double depart_pos, double arrival_pos) {
    const std::string p = s(id);
    const auto route = strings(edges);
    libsumo::Person::add(p, route.front(), depart_pos, libsumo::DEPARTFLAG_NOW, s(vtype));
    libsumo::Person::appendWalkingStage(p, route, arrival_pos);
}

rust::Vec<rust::String> person_ids() { return strings(libsumo::Person::getIDList()); }
void person_remove(rust::Str id) { libsumo::Person::remove(s(id)); }

rust::Vec<PersonAt> persons_standing(rust::Str prefix) {
    const std::string p = s(prefix);
    rust::Vec<PersonAt> out;
    for (const auto& id : libsumo::Person::getIDList()) {
        if (id.rfind(p, 0) != 0 || libsumo::Person::getSpeed(id) >= 0.1) continue;
        const auto at = libsumo::Person::getPosition(id);
        out.push_back(PersonAt{rust::String(id), XY{at.x, at.y}});
    }
    return out;
}

rust::Vec<VehicleReadout> persons_near(double x, double y, double radius) {
    rust::Vec<VehicleReadout> out;
    for (const auto& id : libsumo::Person::getIDList()) {
        const auto p = libsumo::Person::getPosition(id);
        if (std::hypot(p.x - x, p.y - y) > radius + 1.0) continue;
        VehicleReadout r;
        r.id = rust::String(id);
        r.type_id = rust::String(libsumo::Person::getTypeID(id));
        r.lane_id = rust::String(libsumo::Person::getLaneID(id));
        r.front_x = p.x;
        r.front_y = p.y;
        r.angle_deg = libsumo::Person::getAngle(id);
        r.speed_mps = libsumo::Person::getSpeed(id);
        r.accel_mps2 = 0.0;
        r.signals = 0;
        r.length_m = libsumo::Person::getLength(id);
        r.width_m = libsumo::Person::getWidth(id);
        r.height_m = libsumo::Person::getHeight(id);
        out.push_back(r);
    }
    return out;
}

rust::Vec<rust::String> lane_ids() { return strings(libsumo::Lane::getIDList()); }
rust::Vec<XY> lane_shape(rust::Str id) { return points(libsumo::Lane::getShape(s(id))); }
double lane_width(rust::Str id) { return libsumo::Lane::getWidth(s(id)); }
double lane_length(rust::Str id) { return libsumo::Lane::getLength(s(id)); }
double lane_max_speed(rust::Str id) { return libsumo::Lane::getMaxSpeed(s(id)); }
rust::String lane_edge(rust::Str id) { return rust::String(libsumo::Lane::getEdgeID(s(id))); }
rust::Vec<rust::String> lane_allowed(rust::Str id) { return strings(libsumo::Lane::getAllowed(s(id))); }
rust::Vec<rust::String> lane_disallowed(rust::Str id) { return strings(libsumo::Lane::getDisallowed(s(id))); }
rust::Vec<LinkInfo> lane_links(rust::Str id) {
    rust::Vec<LinkInfo> out;
    for (const auto& c : libsumo::Lane::getLinks(s(id))) {
        out.push_back(LinkInfo{rust::String(c.approachedLane), rust::String(c.approachedInternal),
                               rust::String(c.direction), rust::String(c.state)});
    }
    return out;
}

rust::Vec<rust::String> edge_ids() { return strings(libsumo::Edge::getIDList()); }
int32_t edge_lane_count(rust::Str id) { return libsumo::Edge::getLaneNumber(s(id)); }
rust::String edge_from_junction(rust::Str id) { return rust::String(libsumo::Edge::getFromJunction(s(id))); }
rust::String edge_to_junction(rust::Str id) { return rust::String(libsumo::Edge::getToJunction(s(id))); }

rust::Vec<rust::String> junction_ids() { return strings(libsumo::Junction::getIDList()); }
rust::Vec<XY> junction_shape(rust::Str id) { return points(libsumo::Junction::getShape(s(id))); }

rust::Vec<rust::String> tls_ids() { return strings(libsumo::TrafficLight::getIDList()); }
rust::String tls_state(rust::Str id) {
    return rust::String(libsumo::TrafficLight::getRedYellowGreenState(s(id)));
}
void tls_set_state(rust::Str id, rust::Str state) {
    libsumo::TrafficLight::setRedYellowGreenState(s(id), s(state));
}
rust::Vec<TlsLink> tls_links(rust::Str id) {
    rust::Vec<TlsLink> out;
    const auto links = libsumo::TrafficLight::getControlledLinks(s(id));
    for (size_t index = 0; index < links.size(); ++index) {
        for (const auto& l : links[index]) {
            out.push_back(TlsLink{static_cast<int32_t>(index), rust::String(l.fromLane),
                                  rust::String(l.viaLane), rust::String(l.toLane)});
        }
    }
    return out;
}
rust::Vec<TlsPhase> tls_phases(rust::Str id) {
    const std::string t = s(id);
    const std::string program = libsumo::TrafficLight::getProgram(t);
    rust::Vec<TlsPhase> out;
    for (const auto& logic : libsumo::TrafficLight::getAllProgramLogics(t)) {
        if (logic.programID != program) continue;
        for (const auto& phase : logic.phases) {
            out.push_back(TlsPhase{phase->duration, rust::String(phase->state)});
        }
    }
    return out;
}
}  // namespace mvshim
