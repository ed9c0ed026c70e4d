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
    replica_options_ = {.information = info.information, .external_satellite = true};
    replica_ = std::make_unique<world::World>(cfg, replica_options_);
  }
}

StationAgent::~StationAgent() = default;

agents::Learner* StationAgent::learner() const { return learner_; }

namespace {

// Whether `next` is the round a run plays after `last`: the next training episode, the first
// evaluation episode after training, or the next evaluation episode.
bool follows(bool last_training, int last_episode, bool next_training, int next_episode) {
  if (last_training == next_training) return next_episode == last_episode + 1;
  return last_training && next_episode == 0;
}

std::string round_name(bool training, int episode) {
  return std::string(training ? "training" : "evaluation") + " episode " + std::to_string(episode);
}

}  // namespace

StationAgent::RoundStart StationAgent::check_round(std::string_view field, const RoundKey& key,
                                                   int step) const {
  const std::string name(field);
  if (round_ && *round_ == key) {
    if (step != last_step_ + 1) {
      throw std::invalid_argument(name + ".step " + std::to_string(step) +
                                  " does not follow step " + std::to_string(last_step_) +
                                  " of its episode");
    }
    return RoundStart::kContinues;
  }
  if (step != 0) {
    throw std::invalid_argument(name + ".step " + std::to_string(step) + " of " +
                                round_name(key.training, key.episode) +
                                ", which this agent has not seen begin at step 0");
  }
  // An episode played again after a fault: a later attempt of the last round begun (in
  // progress, or ended while fleet_sim was lost before it could keep its end).
  if (last_round_ && last_round_->same_episode(key) && key.attempt > last_round_->attempt) {
    if (learner_ != nullptr && !round_start_) {
      throw std::invalid_argument(name + ".attempt " + std::to_string(key.attempt) + ": " +
                                  round_name(key.training, key.episode) +
                                  " is played again, and this agent kept no state of its start");
    }
    return RoundStart::kReplays;
  }
  if (round_ && round_->run_id == key.run_id) {
    throw std::invalid_argument(name + ".episode: " + round_name(key.training, key.episode) +
                                " begins while " + round_name(round_->training, round_->episode) +
                                " of the run is in progress");
  }
  if (!last_round_ || last_round_->run_id != key.run_id) {
    // Its first round: a run begins at its episode 0 (training, or evaluation without it).
    if (key.episode == 0) return RoundStart::kBegins;
    throw std::invalid_argument(name + ".episode: " + round_name(key.training, key.episode) +
                                " of a run this agent has not seen begin (a run begins at "
                                "episode 0)");
  }
  // After a restart, any later round of the run (the record may be older than the run, say if
  // the agent was lost between a round's end and its record): the agent takes part again.
  const bool later = std::pair{key.training ? 0 : 1, key.episode} >
                     std::pair{last_round_->training ? 0 : 1, last_round_->episode};
  if (resumed_ && later) return RoundStart::kBegins;
  if (!follows(last_round_->training, last_round_->episode, key.training, key.episode)) {
    throw std::invalid_argument(
        name + ".episode: " + round_name(key.training, key.episode) + " does not follow " +
        round_name(last_round_->training, last_round_->episode) + " of the run");
  }
  return RoundStart::kBegins;
}

void StationAgent::enter_round(const RoundKey& key, RoundStart start) {
  resumed_ = false;
  if (learner_ != nullptr && start == RoundStart::kReplays) {
    learner_->rewind(*round_start_);
  } else if (learner_ != nullptr && keep_round_starts_) {
    // A round cut off (a Stop, a failed run) leaves decisions pending: dropped here, as the
    // round's begin_round would, so that the learner is between rounds for its checkpoint.
    learner_->begin_round(0);
    round_start_ = learner_->round_start();
  }
  if (start == RoundStart::kReplays && !round_) --episodes_seen_;  // it had ended
  round_ = key;
  last_round_ = key;
  last_step_ = -1;
  if (learner_ != nullptr) learner_->set_training(key.training && !evaluation_only_);
}

void StationAgent::keep_round_starts(bool on) {
  keep_round_starts_ = on;
  if (!on) round_start_.reset();
}

std::optional<StationAgent::Resume> StationAgent::last_round_ended() const {
  if (!last_round_ || round_) return std::nullopt;
  return Resume{last_round_->run_id, last_round_->training, last_round_->episode};
}

void StationAgent::resume_after(const Resume& last) {
  round_.reset();
  last_round_ = RoundKey{last.run_id, last.training, last.episode, 0};
  last_step_ = -1;
  resumed_ = true;
}

namespace {

// std::invalid_argument naming the field unless the observation's task count, UAVs and
// rewards are those of `station` in `scenario` (each UAV by world::uav_state_problem).
void check_uavs(const ObservationData& obs, const world::Scenario& scenario,
                const config::Config& cfg, int station) {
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
  if (!std::isfinite(obs.time_s) || obs.time_s < 0.0 || obs.time_s > world::kMaxStateMagnitude) {
    throw std::invalid_argument("observation.time_s is not a time (finite, >= 0)");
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
    // Its tasks index the task tables, and an extreme value would overflow the encoder's
    // features (found by the station_samples fuzz target: 1e300 made the actor's logits NaN,
    // and the learner failed the run as diverged).
    if (const std::string problem = world::uav_state_problem(u, cfg, scenario.num_tasks());
        !problem.empty()) {
      throw std::invalid_argument(field + ": a UAV " += problem);
    }
    if (!std::isfinite(obs.previous_rewards[i]) ||
        std::abs(obs.previous_rewards[i]) > world::kMaxStateMagnitude) {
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
  // Steps at which the station learned a fact, -1 for none: never after the observation's.
  for (const auto& [name, steps] : {std::pair{"collected_since", &obs.knowledge.collected_since},
                                    std::pair{"claimed_since", &obs.knowledge.claimed_since},
                                    std::pair{"last_heard_step", &obs.knowledge.last_heard_step}}) {
    for (std::size_t i = 0; i < steps->size(); ++i) {
      const int at = (*steps)[i];
      if (at < -1 || at > obs.step) {
        throw std::invalid_argument("observation." + std::string(name) + "[" + std::to_string(i) +
                                    "] " + std::to_string(at) + " is not a step in [-1, " +
                                    std::to_string(obs.step) + "]");
      }
    }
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

// The station's knowledge of other stations' UAVs, per UAV of the fleet, from the heard ones of
// `obs`; std::invalid_argument naming the report unless each is of a distinct UAV of another
// station, heard by the observation's step, in a state the world can hold.
std::vector<world::HeardUav> heard_uavs(const ObservationData& obs, const world::Scenario& scenario,
                                        const config::Config& cfg, int station) {
  std::vector<world::HeardUav> all(static_cast<std::size_t>(scenario.num_uavs()));
  for (std::size_t i = 0; i < obs.heard.size(); ++i) {
    const world::HeardUav& h = obs.heard[i];
    const std::string field = "observation.heard_uavs[" + std::to_string(i) + "]";
    const int id = h.state.id;
    if (id < 0 || id >= scenario.num_uavs() || scenario.station_of(id) == station ||
        h.state.station != scenario.station_of(id)) {
      throw std::invalid_argument(field + " (UAV " + std::to_string(id) + " of station " +
                                  std::to_string(h.state.station) +
                                  ") is not a UAV of another station");
    }
    if (h.heard_step < 0 || h.heard_step > obs.step) {
      throw std::invalid_argument(field + " heard at step " + std::to_string(h.heard_step) +
                                  ", not in [0, " + std::to_string(obs.step) + "]");
    }
    if (all[static_cast<std::size_t>(id)].heard_step >= 0) {
      throw std::invalid_argument(field + " reports UAV " + std::to_string(id) + " twice");
    }
    if (const std::string problem = world::uav_state_problem(h.state, cfg, scenario.num_tasks());
        !problem.empty()) {
      throw std::invalid_argument(field + " is a UAV " += problem);
    }
    all[static_cast<std::size_t>(id)] = {h.heard_step, world::reported(h.state)};
  }
  return all;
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
  const RoundKey key{obs.run_id, obs.training, obs.episode, obs.attempt};
  const RoundStart start = check_round("observation", key, obs.step);
  const bool begins = start != RoundStart::kContinues;
  // The first observation of a round is checked against the round's scenario before the agent
  // keeps anything of it: a malformed one must not end the round in progress.
  std::optional<world::Scenario> next;
  if (begins) next = world::generate_scenario(cfg_, obs.scenario_seed);
  const world::Scenario& checked = begins ? *next : *scenario_;
  check_uavs(obs, checked, cfg_, station_);
  check_decisions(obs, checked, station_);
  world::StationKnowledge known = obs.knowledge;
  known.uavs = heard_uavs(obs, checked, cfg_, station_);
  if (begins) {
    enter_round(key, start);
    scenario_ = std::move(next);
    costs_ = std::make_unique<world::CostModel>(cfg_, *scenario_);
    learner_->begin_round(scenario_->num_uavs());
  }
  const world::Scenario& scenario = *scenario_;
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
  view.knowledge = &known;
  view.deciding_uavs = obs.deciding_uavs;
  view.masks = obs.masks;
  learner_->act(scenario, *costs_, std::span<const world::StationObservation>(&view, 1), actions);
  return actions;
}

std::vector<world::Action> StationAgent::on_global_observation(const GlobalObservationData& obs) {
  if (!replica_) throw std::logic_error("a station agent takes its own observations");
  const RoundKey key{obs.run_id, obs.training, obs.episode, obs.attempt};
  const RoundStart start = check_round("global_observation", key, obs.step);
  const bool begins = start != RoundStart::kContinues;
  // A new round's world is made apart and becomes the replica once its state is loaded.
  std::unique_ptr<world::World> next;
  if (begins) {
    next = std::make_unique<world::World>(cfg_, replica_options_);
    next->reset(obs.scenario_seed);
  }
  world::World& world = begins ? *next : *replica_;
  const auto uavs = static_cast<std::size_t>(world.scenario().num_uavs());
  if (obs.previous_rewards.size() != uavs) {
    throw std::invalid_argument("global_observation.previous_rewards has " +
                                std::to_string(obs.previous_rewards.size()) + " entries, " +
                                std::to_string(uavs) + " expected");
  }
  for (std::size_t u = 0; u < uavs; ++u) {
    if (!std::isfinite(obs.previous_rewards[u]) ||
        std::abs(obs.previous_rewards[u]) > world::kMaxStateMagnitude) {
      throw std::invalid_argument("global_observation.previous_rewards[" + std::to_string(u) +
                                  "] is not finite");
    }
  }
  // All or nothing. Within a round a state of another step may have been loaded when this
  // throws: nothing reads the replica before the next observation loads its own state whole.
  world.load_state(obs.world_state, "global_observation.world_state");
  if (world.step_index() != obs.step) {
    throw std::invalid_argument("global_observation.world_state is of step " +
                                std::to_string(world.step_index()) + ", the observation of step " +
                                std::to_string(obs.step));
  }
  if (begins) {
    enter_round(key, start);
    *replica_ = std::move(*next);
    policy_->begin_round(*replica_, obs.scenario_seed);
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
