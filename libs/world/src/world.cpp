// The dynamics of a round (World::Impl, world_impl.hpp): reset, the claims and U2U encounters,
// the feasibility masks and observations, the actions, and the flight, collection and onboard
// processing of every UAV step by step. step_once() and everything it calls per step live here,
// in one translation unit, so that they are inlined into each other.
#include "couav/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "couav/model/formulation.hpp"
#include "couav/world/feasibility.hpp"
#include "world_impl.hpp"

namespace couav::world {

std::string to_string(UavPhase phase) {
  switch (phase) {
    case UavPhase::kAtDepot: return "at_depot";
    case UavPhase::kIdle: return "idle";
    case UavPhase::kFlyingToTask: return "flying";
    case UavPhase::kCollecting: return "collecting";
    case UavPhase::kReturning: return "returning";
    case UavPhase::kLanded: return "landed";
  }
  return "unknown";
}

std::string to_string(InformationMode mode) {
  switch (mode) {
    case InformationMode::kOwn: return "own";
    case InformationMode::kShared: return "shared";
    case InformationMode::kGlobal: return "global";
  }
  return "unknown";
}

inline void World::Impl::reset(Scenario s) {
  scenario = std::move(s);
  costs = std::make_unique<CostModel>(cfg, scenario);
  const int n = scenario.num_uavs();
  const auto tasks = static_cast<std::size_t>(num_tasks());
  uavs.assign(static_cast<std::size_t>(n), UavState{});
  for (int u = 0; u < n; ++u) {
    UavState& uav = uavs[static_cast<std::size_t>(u)];
    uav.id = u;
    uav.station = scenario.station_of(u);
    uav.position = scenario.stations[static_cast<std::size_t>(uav.station)].position;
    uav.battery_flight_j = cfg.uav.battery_flight_j;
    uav.battery_process_j = cfg.uav.battery_process_j;
    uav.processing_time_left_s = horizon();
    uav.storage_free_bytes = cfg.uav.storage_bytes;
  }
  collector.assign(tasks, -1);
  collecting_by.assign(tasks, -1);
  fraction.assign(tasks, 0.0);
  claim_bits.assign(tasks, 0);
  // Unheard reports still name their UAV, so that a report from the wire is checked against it.
  std::vector<HeardUav> unheard(static_cast<std::size_t>(n));
  for (int u = 0; u < n; ++u) {
    unheard[static_cast<std::size_t>(u)].state = reported(uavs[static_cast<std::size_t>(u)]);
  }
  knowledge.assign(
      static_cast<std::size_t>(num_stations()),
      StationKnowledge{std::vector<int>(tasks, -1), std::vector<int>(tasks, -1),
                       std::vector<int>(static_cast<std::size_t>(num_stations()), -1), unheard});
  in_range.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  step = 0;
  time = 0.0;
  tasks_collected = 0;
  total_reward = 0.0;
  duplicate_visits = 0;
  encounters = 0;
  satellite_messages = 0;
  satellite_bytes = 0.0;
  decisions = 0;
  step_rewards.assign(static_cast<std::size_t>(num_stations()), 0.0);
  uav_step_rewards.assign(static_cast<std::size_t>(n), 0.0);
  observations.assign(static_cast<std::size_t>(num_stations()), StationObservation{});
  if (options.information == InformationMode::kGlobal && !options.external_satellite) {
    share_globally();
  }
  build_observations();
}

// --- Claims and encounters ---------------------------------------------------------------

// claim_bits[m]: bit g set when a UAV of station g flies to or collects task m.
inline void World::Impl::update_claims() {
  std::fill(claim_bits.begin(), claim_bits.end(), 0);
  for (const UavState& u : uavs) {
    if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
      claim_bits[static_cast<std::size_t>(u.target_task)] |= 1U << static_cast<unsigned>(u.station);
    }
  }
}

inline bool World::Impl::claimed_by_domain(int task, int station) const {
  const unsigned bits = claim_bits[static_cast<std::size_t>(task)];
  if (options.information == InformationMode::kGlobal) return bits != 0;
  return ((bits >> static_cast<unsigned>(station)) & 1U) != 0;
}

// Station `to` receives what station `from` knows: its collections (own and learned), the
// current claims of its own UAVs and their reported states.
inline void World::Impl::merge(int from, int to) {
  if (from == to) return;
  StationKnowledge& dst = knowledge[static_cast<std::size_t>(to)];
  const StationKnowledge& src = knowledge[static_cast<std::size_t>(from)];
  for (std::size_t m = 0; m < dst.collected_since.size(); ++m) {
    if (src.collected_since[m] >= 0 && dst.collected_since[m] < 0) dst.collected_since[m] = step;
  }
  for (const UavState& u : uavs) {
    if (u.station != from) continue;
    if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
      dst.claimed_since[static_cast<std::size_t>(u.target_task)] = step;
    }
    dst.uavs[static_cast<std::size_t>(u.id)] = {step, reported(u)};
  }
  dst.last_heard_step[static_cast<std::size_t>(from)] = step;
}

inline void World::Impl::detect_encounters() {
  const int n = scenario.num_uavs();
  const double range2 = encounter_range_m * encounter_range_m;
  for (int i = 0; i < n; ++i) {
    const UavState& a = uavs[static_cast<std::size_t>(i)];
    for (int j = i + 1; j < n; ++j) {
      const UavState& b = uavs[static_cast<std::size_t>(j)];
      auto& was = in_range[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                           static_cast<std::size_t>(j)];
      const bool now = range2 > 0.0 && a.station != b.station && is_airborne(a.phase) &&
                       is_airborne(b.phase) && (a.position - b.position).squaredNorm() <= range2;
      if (now && !was) ++encounters;
      was = now ? 1 : 0;
      if (now && options.information == InformationMode::kShared) {
        merge(a.station, b.station);
        merge(b.station, a.station);
      }
    }
  }
}

// --- Feasibility masks ---------------------------------------------------------------------

inline void World::Impl::fill_mask(const UavState& uav, std::vector<std::uint8_t>& mask) const {
  const int tasks = num_tasks();
  mask.assign(static_cast<std::size_t>(tasks) + 1U, 0);
  mask[static_cast<std::size_t>(tasks)] = 1;  // return is always feasible
  const StationKnowledge& known = knowledge[static_cast<std::size_t>(uav.station)];
  const DecisionPoint from{uav.station, uav.phase == UavPhase::kAtDepot ? -1 : uav.last_task};
  const double time_left = horizon() - time;
  const Budgets left{uav.battery_flight_j, uav.battery_process_j, uav.processing_time_left_s,
                     uav.storage_free_bytes};
  const DecisionBounds bounds = decision_bounds(*costs, left, time_left, cfg.world.dt_s);
  for (int m = 0; m < tasks; ++m) {
    const auto mi = static_cast<std::size_t>(m);
    // Cheapest tests first: this runs |Tk| times per decision.
    if (known.collected_since[mi] >= 0 || m == uav.last_task) continue;
    if (claimed_by_domain(m, uav.station)) continue;
    if (!can_collect(*costs, scenario, uav.id, m, costs->leg_distance_m(from, m),
                     costs->return_distance_m(m, uav.station), left, bounds)) {
      continue;
    }
    mask[mi] = 1;
  }
}

void World::Impl::build_observations() {
  update_claims();
  for (int g = 0; g < num_stations(); ++g) {
    StationObservation& obs = observations[static_cast<std::size_t>(g)];
    obs.station = g;
    obs.step = step;
    obs.time_s = time;
    const auto first =
        static_cast<std::size_t>(g) * static_cast<std::size_t>(scenario.uavs_per_station);
    obs.own_uavs = std::span<const UavState>(uavs).subspan(
        first, static_cast<std::size_t>(scenario.uavs_per_station));
    obs.knowledge = &knowledge[static_cast<std::size_t>(g)];
    obs.deciding_uavs.clear();
    std::size_t k = 0;
    if (!done()) {
      for (const UavState& u : obs.own_uavs) {
        if (u.phase != UavPhase::kAtDepot && u.phase != UavPhase::kIdle) continue;
        obs.deciding_uavs.push_back(u.id);
        if (obs.masks.size() <= k) obs.masks.emplace_back();
        fill_mask(u, obs.masks[k]);
        ++k;
      }
    }
    obs.masks.resize(k);
  }
}

// --- Actions -------------------------------------------------------------------------------

inline const std::vector<std::uint8_t>& World::Impl::mask_of(int uav) const {
  const UavState& u = uavs[static_cast<std::size_t>(uav)];
  const StationObservation& obs = observations[static_cast<std::size_t>(u.station)];
  for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
    if (obs.deciding_uavs[i] == uav) return obs.masks[i];
  }
  throw std::invalid_argument("action for UAV " + std::to_string(uav) +
                              ", which is not deciding at step " + std::to_string(step));
}

// The rule of a step's actions (World::check_actions), checked before anything changes.
inline void World::Impl::check_actions(std::span<const Action> actions) const {
  for (std::size_t i = 0; i < actions.size(); ++i) {
    const Action& a = actions[i];
    if (a.uav < 0 || a.uav >= scenario.num_uavs()) {
      throw std::invalid_argument("action.uav " + std::to_string(a.uav) + " out of range");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (actions[j].uav == a.uav) {
        throw std::invalid_argument("two actions for UAV " + std::to_string(a.uav));
      }
    }
    const auto& mask = mask_of(a.uav);
    if (a.choice < 0 || a.choice > num_tasks()) {
      throw std::invalid_argument("action.choice " + std::to_string(a.choice) + " for UAV " +
                                  std::to_string(a.uav) + " out of range");
    }
    if (mask[static_cast<std::size_t>(a.choice)] == 0) {
      throw std::invalid_argument("action.choice " + std::to_string(a.choice) +
                                  " is masked for UAV " + std::to_string(a.uav));
    }
    if (a.choice == num_tasks()) continue;
    // Two UAVs of one decision domain (a station; every UAV in kGlobal mode) may not claim the
    // same task in the same step.
    const int station = uavs[static_cast<std::size_t>(a.uav)].station;
    for (std::size_t j = 0; j < i; ++j) {
      const Action& b = actions[j];
      if (b.choice == a.choice && (options.information == InformationMode::kGlobal ||
                                   uavs[static_cast<std::size_t>(b.uav)].station == station)) {
        throw std::invalid_argument("action.choice " + std::to_string(a.choice) + " given to UAV " +
                                    std::to_string(a.uav) + " and UAV " + std::to_string(b.uav) +
                                    " in one step");
      }
    }
  }
}

// One checked action (check_actions) applied.
inline void World::Impl::apply(const Action& action) {
  UavState& uav = uavs[static_cast<std::size_t>(action.uav)];
  ++decisions;
  if (action.choice == num_tasks()) {
    if (uav.phase == UavPhase::kAtDepot) {
      uav.phase = UavPhase::kLanded;  // stays home this round
    } else {
      uav.phase = UavPhase::kReturning;
      uav.target_task = -1;
      start_leg(uav, costs->return_distance_m(uav.last_task, uav.station));
    }
    return;
  }
  const DecisionPoint from{uav.station, uav.phase == UavPhase::kAtDepot ? -1 : uav.last_task};
  if (uav.phase == UavPhase::kAtDepot) uav.takeoff_time_s = time;
  uav.phase = UavPhase::kFlyingToTask;
  uav.target_task = action.choice;
  start_leg(uav, costs->leg_distance_m(from, action.choice));
}

inline void World::Impl::start_leg(UavState& uav, double length) {
  uav.leg_start = uav.position;
  uav.leg_length_m = length;
  uav.remaining = length;
}

// --- Dynamics ------------------------------------------------------------------------------

inline Vec3 World::Impl::leg_end(const UavState& uav) const {
  if (uav.phase == UavPhase::kReturning) {
    return scenario.stations[static_cast<std::size_t>(uav.station)].position;
  }
  return cruise_point(uav.target_task);
}

// Position along the current leg, interpolated on the chord by the fraction flown.
inline void World::Impl::update_leg_position(UavState& uav) const {
  const double flown = uav.leg_length_m <= 0.0 ? 1.0 : 1.0 - uav.remaining / uav.leg_length_m;
  uav.position = uav.leg_start + flown * (leg_end(uav) - uav.leg_start);
}

inline void World::Impl::spend_flight(UavState& uav, double energy, double seconds) {
  uav.battery_flight_j -= energy;
  uav.flight_energy_j += energy;
  uav.airborne_time_s += seconds;
}

inline void World::Impl::arrive(UavState& uav) {
  const int m = uav.target_task;
  const auto mi = static_cast<std::size_t>(m);
  uav.position = cruise_point(m);
  uav.last_task = m;
  if (collector[mi] >= 0 || collecting_by[mi] >= 0) {
    // Someone else got here first: a wasted trip. The ground node tells the UAV.
    ++duplicate_visits;
    StationKnowledge& known = knowledge[static_cast<std::size_t>(uav.station)];
    if (known.collected_since[mi] < 0) known.collected_since[mi] = step;
    uav.target_task = -1;
    uav.phase = UavPhase::kIdle;
    return;
  }
  collecting_by[mi] = uav.id;
  uav.phase = UavPhase::kCollecting;
  uav.remaining = costs->collection_time_s(m);
}

inline void World::Impl::finish_collection(UavState& uav) {
  const int m = uav.target_task;
  const auto mi = static_cast<std::size_t>(m);
  const Task& task = scenario.tasks[mi];
  collecting_by[mi] = -1;
  collector[mi] = uav.id;
  ++tasks_collected;
  ++uav.tasks_collected;
  // Onboard processing runs in the background with what energy and time remain (lim2, D_m).
  const double p =
      costs->affordable_fraction(m, uav.id, uav.battery_process_j, uav.processing_time_left_s);
  const double energy = p * costs->full_processing_energy_j(m, uav.id);
  uav.battery_process_j -= energy;
  uav.processing_energy_j += energy;
  uav.processing_time_left_s -= costs->processing_time_s(m, uav.id, p);
  uav.storage_free_bytes -= model::stored_bytes(task.size_bytes, p);
  fraction[mi] = p;
  knowledge[static_cast<std::size_t>(uav.station)].collected_since[mi] = step;
  const double collection_rate = static_cast<double>(tasks_collected) / num_tasks();
  const auto& r = cfg.reward;
  const double reward = model::reward_term(collection_rate, p, task.priority, energy, r.mu, r.omega,
                                           r.epsilon, r.phi);
  step_rewards[static_cast<std::size_t>(uav.station)] += reward;
  uav_step_rewards[static_cast<std::size_t>(uav.id)] += reward;
  uav.target_task = -1;
  uav.phase = UavPhase::kIdle;
}

inline void World::Impl::advance(UavState& uav) {
  double budget = cfg.world.dt_s;
  const double speed = costs->cruise_speed_mps();
  while (budget > 0.0) {
    switch (uav.phase) {
      case UavPhase::kAtDepot:
      case UavPhase::kLanded: return;
      case UavPhase::kIdle: {
        // Hover until the next decision point (the mask reserved this energy).
        spend_flight(uav, costs->hover_power_w() * budget, budget);
        budget = 0.0;
        break;
      }
      case UavPhase::kFlyingToTask:
      case UavPhase::kReturning: {
        const double needed = uav.remaining / speed;
        const double t = std::min(needed, budget);
        spend_flight(uav, costs->flight_energy_j(t * speed), t);
        budget -= t;
        if (needed <= t) {
          uav.remaining = 0.0;
          if (uav.phase == UavPhase::kReturning) {
            uav.position = scenario.stations[static_cast<std::size_t>(uav.station)].position;
            uav.phase = UavPhase::kLanded;
            uav.landing_time_s = time + (cfg.world.dt_s - budget);
            return;
          }
          arrive(uav);
        } else {
          uav.remaining -= t * speed;
          update_leg_position(uav);
        }
        break;
      }
      case UavPhase::kCollecting: {
        const int m = uav.target_task;
        const double total = costs->collection_time_s(m);
        const double t = std::min(uav.remaining, budget);
        const double power = total > 0.0 ? costs->collection_energy_j(m) / total : 0.0;
        spend_flight(uav, power * t, t);
        budget -= t;
        uav.remaining -= t;
        if (uav.remaining <= kSlack) {
          uav.remaining = 0.0;
          finish_collection(uav);
        }
        break;
      }
    }
  }
}

inline StepResult World::Impl::step_once(std::span<const Action> actions) {
  if (done()) throw std::logic_error("World::step called after the round is done");
  // All or nothing: every action is checked before the first is applied.
  check_actions(actions);
  std::size_t expected = 0;
  for (const auto& obs : observations) expected += obs.deciding_uavs.size();
  if (actions.size() != expected) {
    throw std::invalid_argument("expected " + std::to_string(expected) + " actions, got " +
                                std::to_string(actions.size()));
  }
  for (const Action& a : actions) apply(a);
  std::fill(step_rewards.begin(), step_rewards.end(), 0.0);
  std::fill(uav_step_rewards.begin(), uav_step_rewards.end(), 0.0);
  for (UavState& uav : uavs) advance(uav);
  time += cfg.world.dt_s;
  detect_encounters();
  ++step;
  if (sync_due() && !options.external_satellite) share_globally();
  StepResult result;
  result.rewards = step_rewards;
  result.uav_rewards = uav_step_rewards;
  for (double r : step_rewards) total_reward += r;
  build_observations();
  result.done = done();
  return result;
}

// --- World ---------------------------------------------------------------------------------

World::World(const config::Config& cfg, WorldOptions options)
    : impl_(std::make_unique<Impl>(cfg, options)) {
  if (impl_->cfg.sharing.sync_interval_steps < 1) {
    throw std::invalid_argument("sharing.sync_interval_steps must be >= 1");
  }
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::reset(std::uint64_t seed) { impl_->reset(generate_scenario(impl_->cfg, seed)); }
void World::reset(Scenario scenario) { impl_->reset(std::move(scenario)); }
StepResult World::step(std::span<const Action> actions) { return impl_->step_once(actions); }
void World::check_actions(std::span<const Action> actions) const { impl_->check_actions(actions); }
const std::vector<StationObservation>& World::observations() const { return impl_->observations; }
bool World::done() const { return impl_->done(); }
int World::step_index() const { return impl_->step; }
double World::time_s() const { return impl_->time; }
const Scenario& World::scenario() const { return impl_->scenario; }
const CostModel& World::costs() const { return *impl_->costs; }
const config::Config& World::config() const { return impl_->cfg; }
const WorldOptions& World::options() const { return impl_->options; }
std::span<const UavState> World::uavs() const { return impl_->uavs; }
int World::collector_of(int task) const { return impl_->collector[static_cast<std::size_t>(task)]; }
double World::processed_fraction(int task) const {
  return impl_->fraction[static_cast<std::size_t>(task)];
}
double World::horizon_s() const { return impl_->horizon(); }
double World::encounter_range_m() const { return impl_->encounter_range_m; }
void World::feasibility_mask(int uav, std::vector<std::uint8_t>& mask) const {
  impl_->fill_mask(impl_->uavs.at(static_cast<std::size_t>(uav)), mask);
}

}  // namespace couav::world
