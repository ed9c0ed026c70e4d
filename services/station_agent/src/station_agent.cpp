#include "couav/station_agent/station_agent.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "couav/methods/methods.hpp"

namespace couav::station_agent {

StationAgent::StationAgent(const config::Config& cfg, const std::string& method, int station,
                           std::uint64_t seed)
    : cfg_(cfg), station_(station) {
  const auto& info = methods::method_info(method);
  method_ = info.name;
  if (info.distributed && station == kCentral) {
    throw std::invalid_argument("method " + method_ +
                                " is distributed: give the station (--station 0..3)");
  }
  if (!info.distributed && station != kCentral) {
    throw std::invalid_argument("method " + method_ + " is centralised: run it as --central");
  }
  policy_ = methods::make_policy(method_, cfg, seed, station);
  learner_ = methods::as_learner(*policy_);
  if (!info.distributed) {
    replica_ = std::make_unique<world::World>(
        cfg, world::WorldOptions{.information = info.information, .external_satellite = true});
  }
}

StationAgent::~StationAgent() = default;

agents::Learner* StationAgent::learner() const { return learner_; }

void StationAgent::begin_round_if_new(int episode, bool training, int step,
                                      std::uint64_t scenario_seed) {
  const std::pair<int, bool> key{episode, training};
  if (round_ && *round_ == key) {
    if (step <= last_step_) {
      throw std::invalid_argument("step " + std::to_string(step) + " after step " +
                                  std::to_string(last_step_) + " of the same episode");
    }
    return;
  }
  if (step != 0) {
    throw std::invalid_argument("step " + std::to_string(step) + " of episode " +
                                std::to_string(episode) + " seen before its step 0");
  }
  round_ = key;
  last_step_ = -1;
  if (learner_ != nullptr) learner_->set_training(training && !evaluation_only_);
  if (replica_) {
    replica_->reset(scenario_seed);
  } else {
    scenario_ = world::generate_scenario(cfg_, scenario_seed);
    costs_ = std::make_unique<world::CostModel>(cfg_, *scenario_);
    learner_->begin_round(scenario_->num_uavs());
  }
}

namespace {

bool finite_state(const world::UavState& u) {
  for (const double v :
       {u.position.x(), u.position.y(), u.position.z(), u.leg_start.x(), u.leg_start.y(),
        u.leg_start.z(), u.leg_length_m, u.remaining, u.battery_flight_j, u.battery_process_j,
        u.processing_time_left_s, u.storage_free_bytes, u.flight_energy_j, u.processing_energy_j,
        u.airborne_time_s, u.takeoff_time_s, u.landing_time_s}) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// std::invalid_argument naming the field unless the observation's task count, UAVs and
// rewards are those of `station` in `scenario`.
void check_uavs(const ObservationData& obs, const world::Scenario& scenario, int station) {
  const auto tasks = static_cast<std::size_t>(scenario.num_tasks());
  if (obs.num_tasks != scenario.num_tasks()) {
    throw std::invalid_argument("observation.num_tasks " + std::to_string(obs.num_tasks) +
                                " but the scenario of seed " + std::to_string(obs.scenario_seed) +
                                " has " + std::to_string(tasks));
  }
  if (obs.uavs.size() != static_cast<std::size_t>(scenario.uavs_per_station) ||
      obs.previous_rewards.size() != obs.uavs.size()) {
    throw std::invalid_argument(
        "observation.uavs / previous_rewards: " + std::to_string(obs.uavs.size()) + " / " +
        std::to_string(obs.previous_rewards.size()) + " entries, " +
        std::to_string(scenario.uavs_per_station) + " expected");
  }
  for (std::size_t i = 0; i < obs.uavs.size(); ++i) {
    // The encoder finds a UAV by its offset from the station's first UAV, and the rewards are
    // stored by id: a wrong id would index past the arrays.
    const int expected = station * scenario.uavs_per_station + static_cast<int>(i);
    const world::UavState& u = obs.uavs[i];
    const std::string field = "observation.uavs[" + std::to_string(i) + "]";
    if (u.id != expected || u.station != station) {
      throw std::invalid_argument(
          field + ".id " + std::to_string(u.id) + " / station " + std::to_string(u.station) +
          ": expected UAV " + std::to_string(expected) + " of station " + std::to_string(station));
    }
    if (!finite_state(u)) throw std::invalid_argument(field + ": a value is not finite");
    if (!std::isfinite(obs.previous_rewards[i])) {
      throw std::invalid_argument("observation.uav_rewards[" + std::to_string(i) +
                                  "] is not finite");
    }
  }
}

// std::invalid_argument naming the field unless the observation's knowledge, masks and
// deciding UAVs fit `scenario` and `station`.
void check_decisions(const ObservationData& obs, const world::Scenario& scenario, int station) {
  const auto tasks = static_cast<std::size_t>(scenario.num_tasks());
  if (obs.knowledge.collected_since.size() != tasks ||
      obs.knowledge.claimed_since.size() != tasks ||
      obs.knowledge.last_heard_step.size() != scenario.stations.size()) {
    throw std::invalid_argument(
        "observation.collected_since / claimed_since / last_heard_step "
        "do not match the scenario's tasks and stations");
  }
  if (obs.masks.size() != obs.deciding_uavs.size()) {
    throw std::invalid_argument("observation.masks: one per deciding UAV expected");
  }
  for (std::size_t i = 0; i < obs.masks.size(); ++i) {
    if (obs.masks[i].size() != tasks + 1) {
      throw std::invalid_argument("observation.masks[" + std::to_string(i) + "] has " +
                                  std::to_string(obs.masks[i].size()) + " entries, " +
                                  std::to_string(tasks + 1) + " expected");
    }
  }
  for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
    const int uav = obs.deciding_uavs[i];
    if (uav < 0 || uav >= scenario.num_uavs() || scenario.station_of(uav) != station) {
      throw std::invalid_argument("observation.deciding_uavs[" + std::to_string(i) + "] " +
                                  std::to_string(uav) + " is not a UAV of station " +
                                  std::to_string(station));
    }
  }
}

// The rewards of the step just played, as the learner takes them: per UAV, and summed for the
// station (the other stations' entries stay 0).
world::StepResult previous_step(const ObservationData& obs, const world::Scenario& scenario,
                                int station) {
  world::StepResult result;
  result.uav_rewards.assign(static_cast<std::size_t>(scenario.num_uavs()), 0.0);
  result.rewards.assign(scenario.stations.size(), 0.0);
  for (std::size_t i = 0; i < obs.uavs.size(); ++i) {
    result.uav_rewards[static_cast<std::size_t>(obs.uavs[i].id)] = obs.previous_rewards[i];
    result.rewards[static_cast<std::size_t>(station)] += obs.previous_rewards[i];
  }
  result.done = obs.done;
  return result;
}

}  // namespace

std::vector<world::Action> StationAgent::on_observation(const ObservationData& obs) {
  if (replica_) throw std::logic_error("the central agent takes global observations");
  if (obs.station != station_) {
    throw std::invalid_argument("observation.station " + std::to_string(obs.station) +
                                " is not this agent's station " + std::to_string(station_));
  }
  begin_round_if_new(obs.episode, obs.training, obs.step, obs.scenario_seed);
  const world::Scenario& scenario = *scenario_;
  check_uavs(obs, scenario, station_);
  check_decisions(obs, scenario, station_);
  if (obs.step > 0) learner_->after_step(previous_step(obs, scenario, station_));
  last_step_ = obs.step;
  std::vector<world::Action> actions;
  if (obs.done) {
    ++episodes_seen_;
    round_.reset();
    return actions;
  }
  world::StationObservation view;
  view.station = obs.station;
  view.step = obs.step;
  view.time_s = obs.time_s;
  view.own_uavs = obs.uavs;
  view.knowledge = &obs.knowledge;
  view.deciding_uavs = obs.deciding_uavs;
  view.masks = obs.masks;
  learner_->act(scenario, *costs_, std::span<const world::StationObservation>(&view, 1), actions);
  return actions;
}

std::vector<world::Action> StationAgent::on_global_observation(const GlobalObservationData& obs) {
  if (!replica_) throw std::logic_error("a station agent takes its own observations");
  begin_round_if_new(obs.episode, obs.training, obs.step, obs.scenario_seed);
  replica_->load_state(obs.world_state, "global_observation.world_state");
  if (obs.step == 0) policy_->begin_round(*replica_, obs.scenario_seed);
  const auto uavs = static_cast<std::size_t>(replica_->scenario().num_uavs());
  if (obs.previous_rewards.size() != uavs) {
    throw std::invalid_argument("global_observation.previous_rewards has " +
                                std::to_string(obs.previous_rewards.size()) + " entries, " +
                                std::to_string(uavs) + " expected");
  }
  if (obs.step > 0) {
    world::StepResult result;
    result.uav_rewards = obs.previous_rewards;
    result.rewards.assign(replica_->scenario().stations.size(), 0.0);
    for (std::size_t u = 0; u < uavs; ++u) {
      result.rewards[static_cast<std::size_t>(
          replica_->scenario().station_of(static_cast<int>(u)))] += obs.previous_rewards[u];
    }
    result.done = obs.done;
    policy_->after_step(*replica_, result);
  }
  last_step_ = obs.step;
  std::vector<world::Action> actions;
  if (obs.done) {
    ++episodes_seen_;
    round_.reset();
    return actions;
  }
  policy_->act(*replica_, actions);
  return actions;
}

}  // namespace couav::station_agent
