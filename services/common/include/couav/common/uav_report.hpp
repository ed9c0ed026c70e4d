// A UAV's state as the DDS UavReport carries it, both ways: fleet_sim writes its stations' UAVs
// in observations and their reports in satellite news, the station agent reads observations,
// and fleet_sim reads back the news the satellite link delivers.
#pragma once

#include <string>

#include "couav/msg/couav.h"
#include "couav/world/world.hpp"

namespace couav::common {

msg::UavReport to_msg(const world::UavState& u);
/// Every field converted; a phase that is not a UavPhase throws std::invalid_argument naming
/// `field`. The state's other rules are world::uav_state_problem's, checked by the reader.
world::UavState from_msg(const msg::UavReport& r, const std::string& field);

}  // namespace couav::common
