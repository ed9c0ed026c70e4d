// Checked starts (docs/SERVICES.md): before a run starts, fleet_sim compares what every
// participant of the run announced (msg::ParticipantInfo) with the run's method and its own
// configuration. Pure functions over the samples, so that the rules are tested without DDS.
#pragma once

#include <string>

#include "couav/config/config.hpp"
#include "couav/msg/couav.h"

namespace couav::fleet_sim {

/// What is wrong with an announcement from the wire, naming the field ("" when nothing is):
/// the participant a name of the run-id alphabet, the role a known service, the state a
/// lifecycle state, the method and every key a name, every value under 255 bytes, and a
/// configured service's entries present. A malformed one is dropped and counted.
[[nodiscard]] std::string participant_info_problem(const msg::ParticipantInfo& info);

/// Why the announcing participant cannot take part in a run of `method` (canonical name)
/// whose configuration is `run_cfg` (fleet_sim's, with the run's seed), naming it and the
/// first difference: a station agent of another method, a state that is not active, or the
/// first key in schema order whose value differs (with both values); "" when it agrees.
[[nodiscard]] std::string disagreement(const msg::ParticipantInfo& info, const std::string& method,
                                       const config::Config& run_cfg);

}  // namespace couav::fleet_sim
