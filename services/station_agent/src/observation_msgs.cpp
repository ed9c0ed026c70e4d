// The observation samples as the core's types (observation_msgs.hpp).
#include "couav/station_agent/observation_msgs.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "couav/common/uav_report.hpp"

namespace couav::station_agent {
namespace {

// std::invalid_argument naming the field unless a sample's phase and episode are ones a run
// has (0 train, 1 eval; an episode that fits an int).
template <class Sample>
void check_round_fields(const Sample& m, const char* field) {
  if (m.phase() > 1) {
    throw std::invalid_argument(std::string(field) + ".phase " + std::to_string(m.phase()) +
                                " is not a phase");
  }
  if (m.episode() > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument(std::string(field) + ".episode " + std::to_string(m.episode()) +
                                " is out of range");
  }
}

}  // namespace

ObservationData from_msg(const msg::Observation& m) {
  check_round_fields(m, "observation");
  ObservationData o;
  o.run_id = m.run_id();
  o.episode = static_cast<int>(m.episode());
  o.attempt = m.attempt();
  o.training = m.phase() == 0;
  o.step = m.step();
  o.time_s = m.time_s();
  o.station = m.station();
  o.scenario_seed = m.scenario_seed();
  o.num_tasks = m.num_tasks();
  for (std::size_t i = 0; i < m.uavs().size(); ++i) {
    o.uavs.push_back(common::from_msg(m.uavs()[i], "observation.uavs[" + std::to_string(i) + "]"));
  }
  o.knowledge.collected_since.assign(m.collected_since().begin(), m.collected_since().end());
  o.knowledge.claimed_since.assign(m.claimed_since().begin(), m.claimed_since().end());
  o.knowledge.last_heard_step.assign(m.last_heard_step().begin(), m.last_heard_step().end());
  if (m.heard_steps().size() != m.heard_uavs().size()) {
    throw std::invalid_argument("observation.heard_steps has " +
                                std::to_string(m.heard_steps().size()) + " entries, heard_uavs " +
                                std::to_string(m.heard_uavs().size()));
  }
  for (std::size_t i = 0; i < m.heard_uavs().size(); ++i) {
    o.heard.push_back(
        {m.heard_steps()[i],
         common::from_msg(m.heard_uavs()[i], "observation.heard_uavs[" + std::to_string(i) + "]")});
  }
  o.deciding_uavs.assign(m.deciding_uavs().begin(), m.deciding_uavs().end());
  const std::size_t row = static_cast<std::size_t>(std::max(m.num_tasks(), 0)) + 1;
  if (m.masks().size() != row * o.deciding_uavs.size()) {
    throw std::invalid_argument("observation.masks has " + std::to_string(m.masks().size()) +
                                " entries, expected deciding_uavs x (num_tasks + 1) = " +
                                std::to_string(row * o.deciding_uavs.size()));
  }
  for (std::size_t i = 0; i < o.deciding_uavs.size(); ++i) {
    o.masks.emplace_back(m.masks().begin() + static_cast<std::ptrdiff_t>(i * row),
                         m.masks().begin() + static_cast<std::ptrdiff_t>((i + 1) * row));
  }
  o.previous_rewards = m.uav_rewards();
  o.done = m.done();
  return o;
}

GlobalObservationData from_msg(const msg::GlobalObservation& m) {
  check_round_fields(m, "global_observation");
  GlobalObservationData g;
  g.run_id = m.run_id();
  g.episode = static_cast<int>(m.episode());
  g.attempt = m.attempt();
  g.training = m.phase() == 0;
  g.step = m.step();
  g.scenario_seed = m.scenario_seed();
  g.world_state.assign(m.world_state().begin(), m.world_state().end());
  g.previous_rewards = m.uav_rewards();
  g.done = m.done();
  return g;
}

}  // namespace couav::station_agent
