#include "couav/fleet_sim/fleet_sim.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "couav/agents/training.hpp"
#include "couav/knowledge/decay.hpp"
#include "couav/methods/methods.hpp"

namespace couav::fleet_sim {

std::string to_string(Phase phase) { return phase == Phase::kTrain ? "train" : "eval"; }

namespace {

world::WorldOptions world_options(const methods::MethodInfo& info) {
  world::WorldOptions options;
  options.information = info.information;
  options.external_satellite = true;  // syncs cross the satellite_link service
  return options;
}

}  // namespace

FleetSim::FleetSim(const config::Config& cfg, RunSpec spec)
    : cfg_(cfg),
      spec_(std::move(spec)),
      world_(cfg, world_options(methods::method_info(spec_.method))) {
  const auto& info = methods::method_info(spec_.method);
  spec_.method = info.name;
  distributed_ = info.distributed;
  if (spec_.train_episodes < 0) throw std::invalid_argument("train_episodes must be >= 0");
  if (spec_.eval_episodes < 0) throw std::invalid_argument("eval_episodes must be >= 0");
  if (!info.learns) spec_.train_episodes = 0;
  participants_ = participants_of(spec_.method, cfg);
  submitted_.resize(participants_.size());
}

std::vector<int> FleetSim::participants_of(const std::string& method, const config::Config& cfg) {
  if (!methods::method_info(method).distributed) return {kCentral};
  std::vector<int> stations(static_cast<std::size_t>(cfg.world.num_stations));
  std::iota(stations.begin(), stations.end(), 0);
  return stations;
}

bool FleetSim::finished() const {
  if (!started_) return spec_.train_episodes + spec_.eval_episodes == 0;
  const bool last = phase_ == Phase::kEval
                        ? episode_ + 1 >= spec_.eval_episodes
                        : spec_.eval_episodes == 0 && episode_ + 1 >= spec_.train_episodes;
  return last && world_.done();
}

void FleetSim::begin_episode() {
  if (finished()) throw std::logic_error("FleetSim::begin_episode: the run is finished");
  if (started_ && !world_.done()) {
    throw std::logic_error("FleetSim::begin_episode: the episode is still running");
  }
  if (!started_) {
    started_ = true;
    phase_ = spec_.train_episodes > 0 ? Phase::kTrain : Phase::kEval;
    episode_ = 0;
  } else if (phase_ == Phase::kTrain && episode_ + 1 >= spec_.train_episodes) {
    phase_ = Phase::kEval;
    episode_ = 0;
  } else {
    ++episode_;
  }
  attempt_ = 0;
  start_attempt();
}

void FleetSim::resume_at(Phase phase, int episode, std::uint32_t attempt) {
  const int episodes = phase == Phase::kTrain ? spec_.train_episodes : spec_.eval_episodes;
  if (episode < 0 || episode >= episodes) {
    throw std::invalid_argument("resume: " + to_string(phase) + " episode " +
                                std::to_string(episode) + " is not one of the run's " +
                                std::to_string(episodes));
  }
  started_ = true;
  phase_ = phase;
  episode_ = episode;
  attempt_ = attempt;
  start_attempt();
}

void FleetSim::replay_episode() {
  if (!started_) throw std::logic_error("FleetSim::replay_episode: no episode has begun");
  ++attempt_;
  start_attempt();
}

void FleetSim::start_attempt() {
  scenario_seed_ =
      phase_ == Phase::kTrain
          ? agents::training_seed(spec_.seed, episode_)
          : agents::evaluation_seed(spec_.eval_seed != 0 ? spec_.eval_seed : spec_.seed, episode_);
  world_.reset(scenario_seed_);
  last_rewards_.assign(static_cast<std::size_t>(world_.scenario().num_uavs()), 0.0);
  for (auto& s : submitted_) s.reset();
  counters_ = RunCounters{};
}

std::vector<world::StationNews> FleetSim::uplinks() const {
  if (!world_.satellite_sync_due()) return {};
  return world_.satellite_news();
}

void FleetSim::deliver(std::span<const world::NewsDelivery> deliveries, int messages, double bytes,
                       double cost, int lost) {
  world_.receive_news(deliveries);
  world_.add_satellite_traffic(messages, bytes);
  counters_.link_messages += messages;
  counters_.link_bytes += bytes;
  counters_.link_cost += cost;
  counters_.link_lost += lost;
}

bool FleetSim::link_exchange_needed(bool link_idle) const {
  return !link_idle || step() == 0 || world_.satellite_sync_due();
}

StationView FleetSim::view(int station) const {
  if (station < 0 || station >= cfg_.world.num_stations) {
    throw std::invalid_argument("station " + std::to_string(station) + " out of range");
  }
  StationView v;
  v.station = station;
  v.observation = &world_.observations()[static_cast<std::size_t>(station)];
  for (const auto& u : v.observation->own_uavs) {
    v.previous_rewards.push_back(last_rewards_[static_cast<std::size_t>(u.id)]);
  }
  return v;
}

std::vector<int> FleetSim::deciding_of(int participant) const {
  std::vector<int> uavs;
  for (const auto& obs : world_.observations()) {
    if (participant == kCentral || obs.station == participant) {
      uavs.insert(uavs.end(), obs.deciding_uavs.begin(), obs.deciding_uavs.end());
    }
  }
  return uavs;
}

namespace {

std::size_t slot_of(const std::vector<int>& participants, int participant) {
  const auto it = std::find(participants.begin(), participants.end(), participant);
  if (it == participants.end()) {
    throw std::invalid_argument("station " + std::to_string(participant) +
                                " is not a participant of this run");
  }
  return static_cast<std::size_t>(it - participants.begin());
}

}  // namespace

void FleetSim::submit(int participant, std::span<const world::Action> actions) {
  const std::size_t slot = slot_of(participants_, participant);
  if (submitted_[slot]) {
    throw std::invalid_argument("station " + std::to_string(participant) +
                                " sent its actions twice for step " + std::to_string(step()));
  }
  std::vector<int> deciding = deciding_of(participant);
  std::vector<std::uint8_t> seen(deciding.size(), 0);
  for (std::size_t i = 0; i < actions.size(); ++i) {
    const auto it = std::find(deciding.begin(), deciding.end(), actions[i].uav);
    if (it == deciding.end()) {
      throw std::invalid_argument("actions[" + std::to_string(i) + "].uav " +
                                  std::to_string(actions[i].uav) + " is not a deciding UAV of " +
                                  (participant == kCentral
                                       ? std::string("the central agent")
                                       : "station " + std::to_string(participant)) +
                                  " at step " + std::to_string(step()));
    }
    auto& once = seen[static_cast<std::size_t>(it - deciding.begin())];
    if (once++ != 0) {
      throw std::invalid_argument("actions[" + std::to_string(i) + "].uav " +
                                  std::to_string(actions[i].uav) + " has two actions");
    }
    if (actions[i].choice < 0 || actions[i].choice > world_.return_action()) {
      throw std::invalid_argument("actions[" + std::to_string(i) + "].choice " +
                                  std::to_string(actions[i].choice) + " out of range [0, " +
                                  std::to_string(world_.return_action()) + "]");
    }
  }
  if (actions.size() != deciding.size()) {
    throw std::invalid_argument("actions: " + std::to_string(actions.size()) + " given, " +
                                std::to_string(deciding.size()) + " UAVs decide at step " +
                                std::to_string(step()));
  }
  // The world's own rule (masks, one claim per task and decision domain), with what the other
  // participants already submitted this step: advance() must not find a bad action, since
  // World::step would then refuse the whole step and fail the run.
  std::vector<world::Action> step_so_far;
  for (const auto& other : submitted_) {
    if (other) step_so_far.insert(step_so_far.end(), other->begin(), other->end());
  }
  step_so_far.insert(step_so_far.end(), actions.begin(), actions.end());
  world_.check_actions(step_so_far);
  submitted_[slot] = std::vector<world::Action>(actions.begin(), actions.end());
}

bool FleetSim::has_submitted(int participant) const {
  return submitted_[slot_of(participants_, participant)].has_value();
}

void FleetSim::miss(int participant) {
  const std::size_t slot = slot_of(participants_, participant);
  if (submitted_[slot]) return;
  std::vector<world::Action> home;
  for (int uav : deciding_of(participant)) home.push_back({uav, world_.return_action()});
  ++counters_.missed_steps;
  counters_.missed_decisions += static_cast<int>(home.size());
  submitted_[slot] = std::move(home);
}

world::StepResult FleetSim::advance() {
  std::vector<world::Action> actions;
  for (std::size_t i = 0; i < submitted_.size(); ++i) {
    if (!submitted_[i]) {
      throw std::logic_error("FleetSim::advance: no actions from station " +
                             std::to_string(participants_[i]));
    }
    actions.insert(actions.end(), submitted_[i]->begin(), submitted_[i]->end());
  }
  // World::step validates masks; the order of actions within a step does not matter to it.
  world::StepResult result = world_.step(actions);
  count_contacts();
  last_rewards_ = result.uav_rewards;
  for (auto& s : submitted_) s.reset();
  return result;
}

void FleetSim::count_contacts() {
  // After World::step: which pairs of stations had UAVs within U2U range in this step.
  const int g = cfg_.world.num_stations;
  auto& without = counters_.steps_without_contact;
  if (without.empty()) without.assign(static_cast<std::size_t>(g), 0);
  const int step = world_.step_index();
  for (int s = 0; s < g; ++s) {
    bool any = false;
    for (int h = 0; h < g; ++h) {
      if (h == s) continue;
      const bool contact = world_.stations_in_contact(s, h);
      counters_.pair_contacts += contact ? 1 : 0;
      ++counters_.pair_steps;
      any = any || contact;
    }
    if (!any) ++without[static_cast<std::size_t>(s)];
  }
  if (step % cfg_.sharing.sync_interval_steps == 0) {
    for (int& n : without) {
      counters_.decay_gap_sum += std::exp(-cfg_.sharing.decay_lambda * n);
      ++counters_.decay_intervals;
      n = 0;
    }
  }
}

std::vector<std::pair<std::string, double>> FleetSim::episode_metrics() const {
  std::vector<std::pair<std::string, double>> out;
  const auto names = world::metric_names();
  const auto values = world::metric_values(world_.metrics());
  for (std::size_t i = 0; i < names.size(); ++i) out.emplace_back(names[i], values[i]);
  out.emplace_back("missed_steps", counters_.missed_steps);
  out.emplace_back("missed_decisions", counters_.missed_decisions);
  out.emplace_back("late_decisions", counters_.late_decisions);
  out.emplace_back("overrun_steps", counters_.overrun_steps);
  out.emplace_back("late_link_responses", counters_.late_link_responses);
  out.emplace_back("satellite_cost", counters_.link_cost);
  out.emplace_back("satellite_lost", counters_.link_lost);
  const double p = counters_.pair_steps > 0 ? static_cast<double>(counters_.pair_contacts) /
                                                  static_cast<double>(counters_.pair_steps)
                                            : 0.0;
  out.emplace_back("contact_probability", p);
  out.emplace_back("decay_gap_measured", counters_.decay_intervals > 0
                                             ? counters_.decay_gap_sum / counters_.decay_intervals
                                             : 0.0);
  out.emplace_back(
      "decay_gap_expected",
      knowledge::expected_decay_gap(cfg_.world.num_stations, p, cfg_.sharing.sync_interval_steps,
                                    1.0, cfg_.sharing.decay_lambda));
  return out;
}

}  // namespace couav::fleet_sim
