// The Start RPC's request as the run it asks for: the method by its canonical name, the
// episode counts, and the seeds (the request's, else the configuration's). The run id is left
// to the node, which numbers the runs it names. Private to the fleet_sim node.
#pragma once

#include "couav/config/config.hpp"
#include "couav/control/control.pb.h"
#include "couav/fleet_sim/fleet_sim.hpp"

namespace couav::fleet_sim {

/// std::invalid_argument naming the field when the request is out of range or does not fit
/// `cfg` (the services' configuration: a run cannot change the scale alone).
RunSpec run_spec_of(const control::StartRequest& request, const config::Config& cfg);

}  // namespace couav::fleet_sim
