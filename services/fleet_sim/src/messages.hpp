// The fleet simulator's conversions between the world's types and the DDS samples it writes
// (UavReport, News) and the News the satellite link delivers back. Private to the node.
#pragma once

#include "couav/msg/couav.h"
#include "couav/world/world.hpp"

namespace couav::fleet_sim {

msg::UavReport to_msg(const world::UavState& u);
msg::News to_msg(const world::StationNews& n);
world::StationNews from_msg(const msg::News& m);

}  // namespace couav::fleet_sim
