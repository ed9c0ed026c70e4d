// What satellite_link checks of a LinkRequest before anything of it is used: the run id, phase
// and step, and every uplink (a configured station, sent by the request's step, about configured
// tasks, with a byte count), so that a bad request is refused whole and the round's state is
// left as it was. Used by the node and the fuzz target link_request.
#pragma once

#include <string>

#include "couav/config/config.hpp"
#include "couav/msg/couav.h"

namespace couav::satellite_link {

/// What is wrong with the request ("" when nothing), naming the field.
std::string request_problem(const msg::LinkRequest& request, const config::Config& cfg);

}  // namespace couav::satellite_link
