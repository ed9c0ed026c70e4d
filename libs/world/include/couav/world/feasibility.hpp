// The one rule for "can this UAV still collect this task" (§IV, lim1-lim3 taken as a mask,
// docs/WORLD.md): the world's feasibility masks and the planners' route evaluator both call it,
// and the MILP's constraints are written against the same slack. Inline: it runs |Tk| times per
// decision.
#pragma once

#include "couav/model/formulation.hpp"
#include "couav/world/costs.hpp"
#include "couav/world/scenario.hpp"

namespace couav::world {

/// Slack of every energy, time and bytes comparison of the world (floating-point sums of
/// per-step chunks must not flip a decision).
inline constexpr double kFeasibilitySlack = 1e-9;

/// What a UAV has left when it decides.
struct Budgets {
  double battery_flight_j = 0.0;
  double battery_process_j = 0.0;
  double processing_time_left_s = 0.0;
  double storage_free_bytes = 0.0;
};

/// The parts of the rule that do not depend on the task, worked out once per decision.
struct DecisionBounds {
  double hover_energy_j = 0.0;  // one step of hovering after the collection: P_hover dt
  double energy_limit_j = 0.0;  // the flight battery, plus the slack, less a caller's margin
  double time_limit_s = 0.0;    // the time left to the horizon, plus the slack
  double dt_s = 0.0;
};

/// `flight_margin_j`: how much stricter than the world a caller wants to be on the battery
/// (the route evaluator's 1 µJ against per-step rounding; the world itself 0).
[[nodiscard]] inline DecisionBounds decision_bounds(const CostModel& costs, const Budgets& left,
                                                    double time_left_s, double dt_s,
                                                    double flight_margin_j = 0.0) {
  return {costs.hover_power_w() * dt_s, left.battery_flight_j + kFeasibilitySlack - flight_margin_j,
          time_left_s + kFeasibilitySlack, dt_s};
}

/// Whether `uav` can fly `go_m` to `task`, collect it, hover one step and fly `back_m` home
/// within its flight battery and before the horizon, with what it does not process onboard
/// fitting its storage (Eq. lim3). The caller has checked what is not physics: the task not
/// collected, not claimed, not the one just collected. Distances are the caller's (the world
/// computes them, the route evaluator caches them); the expressions and their order are this
/// function's alone.
[[nodiscard]] inline bool can_collect(const CostModel& costs, const Scenario& scenario, int uav,
                                      int task, double go_m, double back_m, const Budgets& left,
                                      const DecisionBounds& bounds) {
  const double energy = costs.flight_energy_j(go_m + back_m) + costs.collection_energy_j(task) +
                        bounds.hover_energy_j;
  if (energy > bounds.energy_limit_j) return false;
  const double duration =
      costs.flight_time_s(go_m + back_m) + costs.collection_time_s(task) + bounds.dt_s;
  if (duration > bounds.time_limit_s) return false;
  const double size = scenario.tasks[static_cast<std::size_t>(task)].size_bytes;
  if (size > left.storage_free_bytes) {
    // Only what is not processed onboard stays in storage (Eq. lim3).
    const double p =
        costs.affordable_fraction(task, uav, left.battery_process_j, left.processing_time_left_s);
    if (model::stored_bytes(size, p) > left.storage_free_bytes + kFeasibilitySlack) return false;
  }
  return true;
}

}  // namespace couav::world
