#include "couav/common/uav_report.hpp"

#include <cstdint>
#include <stdexcept>

namespace couav::common {

msg::UavReport to_msg(const world::UavState& u) {
  msg::UavReport r;
  r.id(u.id);
  r.station(u.station);
  r.phase(static_cast<std::uint8_t>(u.phase));
  r.position_x(u.position.x());
  r.position_y(u.position.y());
  r.position_z(u.position.z());
  r.last_task(u.last_task);
  r.target_task(u.target_task);
  r.leg_start_x(u.leg_start.x());
  r.leg_start_y(u.leg_start.y());
  r.leg_start_z(u.leg_start.z());
  r.leg_length_m(u.leg_length_m);
  r.remaining(u.remaining);
  r.battery_flight_j(u.battery_flight_j);
  r.battery_process_j(u.battery_process_j);
  r.processing_time_left_s(u.processing_time_left_s);
  r.storage_free_bytes(u.storage_free_bytes);
  r.flight_energy_j(u.flight_energy_j);
  r.processing_energy_j(u.processing_energy_j);
  r.airborne_time_s(u.airborne_time_s);
  r.takeoff_time_s(u.takeoff_time_s);
  r.landing_time_s(u.landing_time_s);
  r.tasks_collected(u.tasks_collected);
  return r;
}

world::UavState from_msg(const msg::UavReport& r, const std::string& field) {
  world::UavState u;
  u.id = r.id();
  u.station = r.station();
  if (r.phase() > static_cast<std::uint8_t>(world::UavPhase::kLanded)) {
    throw std::invalid_argument(field + ".phase " + std::to_string(r.phase()) +
                                " is not a UAV phase");
  }
  u.phase = static_cast<world::UavPhase>(r.phase());
  u.position = {r.position_x(), r.position_y(), r.position_z()};
  u.last_task = r.last_task();
  u.target_task = r.target_task();
  u.leg_start = {r.leg_start_x(), r.leg_start_y(), r.leg_start_z()};
  u.leg_length_m = r.leg_length_m();
  u.remaining = r.remaining();
  u.battery_flight_j = r.battery_flight_j();
  u.battery_process_j = r.battery_process_j();
  u.processing_time_left_s = r.processing_time_left_s();
  u.storage_free_bytes = r.storage_free_bytes();
  u.flight_energy_j = r.flight_energy_j();
  u.processing_energy_j = r.processing_energy_j();
  u.airborne_time_s = r.airborne_time_s();
  u.takeoff_time_s = r.takeoff_time_s();
  u.landing_time_s = r.landing_time_s();
  u.tasks_collected = r.tasks_collected();
  return u;
}

}  // namespace couav::common
