// The observation samples as the station agent's core takes them: every field of a sample
// converted, and checked where the core cannot check it (a UAV phase that is one, a round's phase
// 0 or 1, an episode that fits an int, masks of the sizes the sample states); each throws
// std::invalid_argument naming the field. Used by the node and the fuzz target station_samples.
#pragma once

#include "couav/msg/couav.h"
#include "couav/station_agent/station_agent.hpp"

namespace couav::station_agent {

ObservationData from_msg(const msg::Observation& m);
GlobalObservationData from_msg(const msg::GlobalObservation& m);

}  // namespace couav::station_agent
