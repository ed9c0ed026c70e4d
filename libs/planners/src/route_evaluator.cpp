#include "couav/planners/route_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "couav/model/formulation.hpp"
#include "couav/world/feasibility.hpp"

namespace couav::planners {
namespace {

// The world's slack on energy, time and bytes comparisons.
constexpr double kWorldSlack = world::kFeasibilitySlack;
// The evaluator's extra strictness on the flight battery. The world spends flight energy in
// per-step chunks, the evaluator per leg; the two differ by rounding only (~1e-10 J).
constexpr double kFlightMarginJ = 1e-6;

}  // namespace

RouteEvaluator::RouteEvaluator(const world::World& world)
    : scenario_(&world.scenario()),
      costs_(&world.costs()),
      config_(&world.config()),
      num_uavs_(world.scenario().num_uavs()),
      num_tasks_(world.scenario().num_tasks()),
      num_stations_(static_cast<int>(world.scenario().stations.size())),
      dt_s_(world.config().world.dt_s),
      horizon_s_(world.horizon_s()),
      hover_power_w_(world.costs().hover_power_w()) {
  if (world.step_index() != 0) {
    throw std::invalid_argument("RouteEvaluator: the world must be at step 0 of a round, is at " +
                                std::to_string(world.step_index()));
  }
  const auto uavs = world.uavs();
  initial_.assign(uavs.begin(), uavs.end());
  for (const auto& uav : initial_) station_of_.push_back(uav.station);
  // The world's clock is a running sum of dt (world.cpp step_once); reproduce its rounding.
  const int max_steps = world.config().world.max_steps;
  step_time_s_.reserve(static_cast<std::size_t>(max_steps) + 2);
  double clock = 0.0;
  for (int k = 0; k <= max_steps + 1; ++k) {
    step_time_s_.push_back(clock);
    clock += dt_s_;
  }
  const auto n = static_cast<std::size_t>(num_tasks_);
  task_leg_m_.resize(n * n, 0.0);
  depot_leg_m_.resize(static_cast<std::size_t>(num_stations_) * n);
  return_m_.resize(n * static_cast<std::size_t>(num_stations_));
  for (int to = 0; to < num_tasks_; ++to) {
    for (int from = 0; from < num_tasks_; ++from) {
      if (from == to) continue;
      task_leg_m_[static_cast<std::size_t>(from) * n + static_cast<std::size_t>(to)] =
          costs_->leg_distance_m({0, from}, to);
    }
    for (int g = 0; g < num_stations_; ++g) {
      depot_leg_m_[static_cast<std::size_t>(g) * n + static_cast<std::size_t>(to)] =
          costs_->leg_distance_m({g, -1}, to);
      return_m_[static_cast<std::size_t>(to * num_stations_ + g)] =
          costs_->return_distance_m(to, g);
    }
  }
}

RouteState RouteEvaluator::start(int uav) const {
  const world::UavState& u = initial_[static_cast<std::size_t>(uav)];
  RouteState s;
  s.battery_flight_j = u.battery_flight_j;
  s.battery_process_j = u.battery_process_j;
  s.processing_time_left_s = u.processing_time_left_s;
  s.storage_free_bytes = u.storage_free_bytes;
  return s;
}

bool RouteEvaluator::can_visit(int uav, const RouteState& state, int task) const {
  // The world's rule (world::can_collect), from the evaluator's cached distances.
  if (task == state.at_task) return false;
  const world::Budgets left{state.battery_flight_j, state.battery_process_j,
                            state.processing_time_left_s, state.storage_free_bytes};
  const double time_left_s = horizon_s_ - step_time_s_[static_cast<std::size_t>(state.step)];
  return world::can_collect(
      *costs_, *scenario_, uav, task, leg_m(uav, state.at_task, task), return_m(uav, task), left,
      world::decision_bounds(*costs_, left, time_left_s, dt_s_, kFlightMarginJ));
}

double RouteEvaluator::visit(int uav, RouteState& state, int task) const {
  const double go = leg_m(uav, state.at_task, task);
  const double collect_s = costs_->collection_time_s(task);
  // The collection ends mid-step; the world's next decision is the first step boundary at or
  // after it (a remainder within its slack counts as done, world.cpp advance()).
  const double finish_s =
      step_time_s_[static_cast<std::size_t>(state.step)] + costs_->flight_time_s(go) + collect_s;
  const double due_s = finish_s - kWorldSlack;
  const std::size_t last = step_time_s_.size() - 1;
  const auto earliest = static_cast<std::size_t>(state.step + 1);
  // A first guess from the division, corrected against the world's accumulated clock.
  std::size_t next =
      std::clamp(static_cast<std::size_t>(std::max(0.0, std::ceil(due_s / dt_s_))), earliest, last);
  while (next > earliest && step_time_s_[next - 1] >= due_s) --next;
  while (next < last && step_time_s_[next] < due_s) ++next;
  const double hover_s = std::max(0.0, step_time_s_[next] - finish_s);
  // Eq. (lim1): cruise energy of the leg plus the collection energy E_Tk^CT, plus the hover
  // until the decision (the world's idle phase).
  const double hover = hover_power_w_ * hover_s;
  const double flight = costs_->flight_energy_j(go) + costs_->collection_energy_j(task) + hover;
  state.battery_flight_j -= flight;
  state.flight_energy_j += flight;
  state.hover_energy_j += hover;
  // Onboard processing when the collection ends (world.cpp finish_collection; Eqs. lim2, D_m,
  // lim3).
  const double p =
      costs_->affordable_fraction(task, uav, state.battery_process_j, state.processing_time_left_s);
  const double energy = p * costs_->full_processing_energy_j(task, uav);
  state.battery_process_j -= energy;
  state.processing_energy_j += energy;
  state.processing_time_left_s -= costs_->processing_time_s(task, uav, p);
  const world::Task& t = scenario_->tasks[static_cast<std::size_t>(task)];
  state.storage_free_bytes -= model::stored_bytes(t.size_bytes, p);
  // v_m = Pr_m (1 + p^tau); pow(p, 1) is exactly p, so the shortcut for the default tau = 1
  // gives the world's value to the bit, without a pow per visit.
  const double tau = config_->objective.value_exponent;
  state.value += tau == 1.0 ? t.priority * (1.0 + p) : model::task_value(t.priority, p, tau);
  state.step = static_cast<int>(next);
  state.at_task = task;
  ++state.collected;
  return p;
}

double RouteEvaluator::return_energy_j(int uav, const RouteState& state) const {
  if (state.at_task < 0) return 0.0;
  return costs_->flight_energy_j(return_m(uav, state.at_task));
}

double RouteEvaluator::objective(int uav, const RouteState& state) const {
  const auto& o = config_->objective;
  return model::objective(state.value, state.flight_energy_j + return_energy_j(uav, state),
                          state.processing_energy_j, o.alpha, o.beta);
}

RouteOutcome RouteEvaluator::follow(int uav, std::span<const int> route) const {
  RouteOutcome out;
  RouteState s = start(uav);
  for (int task : route) {
    if (!can_visit(uav, s, task)) {
      ++out.skipped;
      continue;
    }
    out.fractions.push_back(visit(uav, s, task));
    out.collected.push_back(task);
  }
  out.last = s;
  out.flight_energy_j = s.flight_energy_j + return_energy_j(uav, s);
  out.processing_energy_j = s.processing_energy_j;
  out.value = s.value;
  out.objective = objective(uav, s);
  return out;
}

double RouteEvaluator::objective(const Plan& plan) const {
  double total = 0.0;
  for (std::size_t u = 0; u < plan.routes.size(); ++u) {
    total += follow(static_cast<int>(u), plan.routes[u]).objective;
  }
  return total;
}

double RouteEvaluator::reward(const Plan& plan) const {
  // Eq. (reward) pays each collection C_t (the global collection rate just after it) times its
  // own term, so the plan's reward depends on the order in which collections end across UAVs.
  // The world steps UAV after UAV through each step, and a UAV ends at most one collection per
  // step (it then hovers to the next boundary): collections are ordered by (step, UAV).
  struct Collection {
    int step = 0;
    int uav = 0;
    double term = 0.0;  // Eq. (reward) without its C_t factor
  };
  std::vector<Collection> collections;
  const auto& r = config_->reward;
  for (std::size_t u = 0; u < plan.routes.size(); ++u) {
    const int uav = static_cast<int>(u);
    RouteState s = start(uav);
    for (int task : plan.routes[u]) {
      if (!can_visit(uav, s, task)) continue;  // the world skips it
      const double p = visit(uav, s, task);
      const double energy = p * costs_->full_processing_energy_j(task, uav);  // as the world
      const double priority = scenario_->tasks[static_cast<std::size_t>(task)].priority;
      collections.push_back(
          {s.step - 1, uav,
           model::reward_term(1.0, p, priority, energy, r.mu, r.omega, r.epsilon, r.phi)});
    }
  }
  std::sort(collections.begin(), collections.end(), [](const Collection& a, const Collection& b) {
    return a.step != b.step ? a.step < b.step : a.uav < b.uav;
  });
  double total = 0.0;
  for (std::size_t k = 0; k < collections.size(); ++k) {
    const double collection_rate = static_cast<double>(k + 1) / num_tasks_;
    total += collection_rate * collections[k].term;
  }
  return total;
}

Plan RouteEvaluator::repaired(const Plan& plan) const {
  Plan out;
  out.routes.resize(static_cast<std::size_t>(num_uavs_));
  for (std::size_t u = 0; u < plan.routes.size() && u < out.routes.size(); ++u) {
    out.routes[u] = follow(static_cast<int>(u), plan.routes[u]).collected;
  }
  return out;
}

}  // namespace couav::planners
