// The planners' model of one round: for a UAV and an ordered list of tasks it reproduces the
// world's accounting exactly (libs/world/src/world.cpp): decisions at step boundaries only, legs
// and collections from world::CostModel, hover until the next step after a collection, the
// feasibility rule of the world's action mask before every task, and onboard processing as the
// world does it when a collection ends. A plan the evaluator accepts is therefore executed by the
// world exactly as planned, with the evaluator's energies (tests/unit/planners_test.cpp).
#pragma once

#include <span>
#include <vector>

#include "couav/world/world.hpp"

namespace couav::planners {

/// Per UAV, the tasks it collects in visiting order. Tasks appear in at most one route.
struct Plan {
  std::vector<std::vector<int>> routes;
};

/// A UAV at one of its decisions along a route: what the world tracks for it at that moment.
struct RouteState {
  int step = 0;      // the decision's step index; its time is the world's time at that step
  int at_task = -1;  // the task it hovers at, -1 while on the ground at its depot
  double battery_flight_j = 0.0;
  double battery_process_j = 0.0;
  double processing_time_left_s = 0.0;
  double storage_free_bytes = 0.0;
  double flight_energy_j = 0.0;      // spent so far: legs, collections, hover (lim1)
  double hover_energy_j = 0.0;       // the part of it spent hovering until decisions
  double processing_energy_j = 0.0;  // spent so far (lim2)
  double value = 0.0;                // sum of v_m = Pr_m (1 + p_m^tau) of the tasks collected
  int collected = 0;
};

/// What the world does with one UAV's route.
struct RouteOutcome {
  std::vector<int> collected;     // tasks collected, in order (the route minus skipped tasks)
  std::vector<double> fractions;  // onboard fraction p of each collected task (CR_m)
  RouteState last;                // at the decision after the last collection (before returning)
  double flight_energy_j = 0.0;   // the whole round, return flight included
  double processing_energy_j = 0.0;
  double value = 0.0;
  double objective = 0.0;  // this UAV's share of the §IV objective
  int skipped = 0;         // planned tasks the mask forbade when their turn came
};

class RouteEvaluator {
 public:
  /// Reads the scenario, cost tables and the UAVs' budgets of `world`, which must be at the start
  /// of a round (step 0, every UAV at its depot). The evaluator keeps no reference to `world`
  /// beyond its CostModel, which lives as long as the world's round.
  explicit RouteEvaluator(const world::World& world);

  [[nodiscard]] int num_uavs() const { return num_uavs_; }
  [[nodiscard]] int num_tasks() const { return num_tasks_; }
  [[nodiscard]] int station_of(int uav) const { return station_of_[static_cast<std::size_t>(uav)]; }
  [[nodiscard]] const world::Scenario& scenario() const { return *scenario_; }
  [[nodiscard]] const world::CostModel& costs() const { return *costs_; }
  [[nodiscard]] const config::Config& config() const { return *config_; }

  /// The UAV at its depot at t = 0 with full budgets.
  [[nodiscard]] RouteState start(int uav) const;
  /// The world's mask rule for `task` at this decision (world::can_collect, the one rule): go,
  /// collect, hover one step and fly home within the flight battery and before the horizon, and
  /// keep what processing leaves within storage. Stricter than the world by a margin far below
  /// any real difference (1 µJ), so that floating-point rounding in the world's step-wise
  /// accounting can never mask a planned task.
  [[nodiscard]] bool can_visit(int uav, const RouteState& state, int task) const;
  /// Flies to `task`, collects it, processes onboard what the budgets allow and hovers until the
  /// next step boundary, as the world does. Call only after can_visit. Returns the onboard
  /// fraction p processed (CR_m).
  double visit(int uav, RouteState& state, int task) const;
  /// can_visit, then visit; false (state unchanged) if the mask forbids the task.
  bool try_visit(int uav, RouteState& state, int task) const {
    if (!can_visit(uav, state, task)) return false;
    visit(uav, state, task);
    return true;
  }
  /// Flight energy of the flight home from this decision (0 on the ground).
  [[nodiscard]] double return_energy_j(int uav, const RouteState& state) const;
  /// This UAV's share of the §IV objective if it flies home now:
  /// sum v_m - alpha E_flight - beta E_process (RoundMetrics::objective is the sum over UAVs).
  [[nodiscard]] double objective(int uav, const RouteState& state) const;

  /// The world executing `route` with a policy that follows it: each planned task in turn, skipped
  /// if masked, home when the route is exhausted.
  [[nodiscard]] RouteOutcome follow(int uav, std::span<const int> route) const;
  /// Sum of the routes' objectives: the world's RoundMetrics::objective after following the plan.
  [[nodiscard]] double objective(const Plan& plan) const;
  /// The world's total reward (RoundMetrics::total_reward, Eq. (reward) summed over stations)
  /// after following the plan. Not a sum over routes: each collection is paid the global
  /// collection rate at its end.
  [[nodiscard]] double reward(const Plan& plan) const;
  /// The plan with the tasks the world would skip removed (so every task in it is collected).
  [[nodiscard]] Plan repaired(const Plan& plan) const;

  // Leg tables, identical to world::CostModel's values (copied from it once per round).
  [[nodiscard]] double leg_m(int uav, int from_task, int to_task) const {
    return from_task < 0
               ? depot_leg_m_[static_cast<std::size_t>(station_of(uav) * num_tasks_ + to_task)]
               : task_leg_m_[static_cast<std::size_t>(from_task * num_tasks_ + to_task)];
  }
  [[nodiscard]] double return_m(int uav, int task) const {
    return return_m_[static_cast<std::size_t>(task * num_stations_ + station_of(uav))];
  }

 private:
  const world::Scenario* scenario_;
  const world::CostModel* costs_;
  const config::Config* config_;
  int num_uavs_ = 0;
  int num_tasks_ = 0;
  int num_stations_ = 0;
  double dt_s_ = 0.0;
  double horizon_s_ = 0.0;
  double hover_power_w_ = 0.0;
  std::vector<int> station_of_;
  std::vector<world::UavState> initial_;  // the UAVs at t = 0
  std::vector<double> step_time_s_;       // the world's clock at each step (accumulated as it does)
  std::vector<double> task_leg_m_;        // [from * |Tk| + to]
  std::vector<double> depot_leg_m_;       // [station * |Tk| + to]
  std::vector<double> return_m_;          // [task * stations + station]
};

}  // namespace couav::planners
