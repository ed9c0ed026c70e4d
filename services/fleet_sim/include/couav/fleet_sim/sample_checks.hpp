// What fleet_sim accepts of the Actions and LinkResponse samples it reads: where a sample stands
// against the run's clock (for this step, a late answer to an earlier one, or neither), and the
// checks of a LinkResponse's counts and deliveries made before any of it is used. Each problem
// is "field: why", naming the field, never quoting the wire's text.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/msg/couav.h"
#include "couav/world/world.hpp"

namespace couav::fleet_sim {

/// Where a sample stamped (run_id, phase, episode, attempt, step) stands against the run's clock
/// (an earlier attempt of the episode is late: docs/RELIABILITY.md).
struct Arrival {
  enum class Kind {
    kCurrent,  // of the step in progress
    kLate,     // a real participant's answer to an earlier step of this run or of the last run:
               // normal in lockstep after a deadline or a stop, dropped without a count
    kStray,    // of no step this run has played or plays now: dropped and counted (`why`)
  };
  Kind kind = Kind::kCurrent;
  std::string why;
};

/// `field` is the sample's name in the messages ("actions", "link_response").
Arrival arrival_of(std::string_view field, const std::string& run_id, std::uint8_t phase,
                   std::uint32_t episode, std::uint32_t attempt, std::int32_t step,
                   const FleetSim& sim, const std::string& previous_run);

template <class Sample>
Arrival arrival_of(std::string_view field, const Sample& m, const FleetSim& sim,
                   const std::string& previous_run) {
  return arrival_of(field, m.run_id(), m.phase(), m.episode(), m.attempt(), m.step(), sim,
                    previous_run);
}

/// What is wrong with an Actions sample's compute time (finite, 0 to an hour), "" if nothing.
std::string compute_problem(double compute_us);

/// The sample's decisions as the world's actions (FleetSim::submit checks each).
std::vector<world::Action> actions_of(const msg::Actions& actions);

/// A LinkResponse for the step in progress, checked: counts that fit an int, bytes and cost
/// finite and >= 0, every delivery for this step, every UAV report's phase one. The deliveries'
/// stations, tasks and reports are checked by World::receive_news, which changes nothing when it
/// throws.
struct CheckedResponse {
  std::string problem;  // "" when the rest is usable
  std::vector<world::NewsDelivery> deliveries;
  int messages = 0;
  int lost = 0;
  double bytes = 0.0;
  double cost = 0.0;
};
CheckedResponse check_link_response(const msg::LinkResponse& response, int step);

}  // namespace couav::fleet_sim
