// The plan that ALNS searches over (private to couav::planners): every UAV's route with the
// world's state before each of its tasks (RouteEvaluator), and the moves the operators make on
// it — evaluate a changed tail, replace a tail, remove and insert tasks, and the slack pruning
// that skips changes the world's mask would reject anyway. The driver with its repairs and
// intra-route moves (alns.cpp), the destroys (alns_destroy.cpp) and the moves between routes
// (alns_route_moves.cpp) all use it.
//
// The member functions are written inside the class on purpose: they are the search's inner
// loop, and every source that calls them must be able to inline them (the build has no LTO;
// bench/callgrind_gate.py counts the instructions of AlnsPlan).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "couav/planners/plan_policy.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "couav/util/rng.hpp"

namespace couav::planners::alns {

inline constexpr double kInfeasible = -std::numeric_limits<double>::infinity();
// Smallest objective change counted as an improvement (objective values are O(1..1000)).
inline constexpr double kImprovement = 1e-9;
// Floor of the energy in value-per-joule scores, so that an insertion that costs (almost) no
// extra flight energy, or saves some through a shorter hover, still ranks by its value.
inline constexpr double kMinEnergyJ = 100.0;
// Tolerance of the slack pruning below (J), far above rounding and far below any real change.
inline constexpr double kPruneToleranceJ = 1e-6;
// Noise on insertion scores of the noisy greedy repair: a factor in [1 - eta, 1 + eta].
inline constexpr double kInsertionNoise = 0.2;

// One UAV's route with the world's state before each of its tasks.
struct Route {
  std::vector<int> tasks;
  std::vector<RouteState> states;  // states[k]: at the decision before tasks[k]; back(): after
  double objective = 0.0;          // this UAV's share of the §IV objective
  double flight_j = 0.0;           // its whole flight energy, return included
  // The world's last mask check of the route (before its last task) reads
  //   legs + collections + return + hovers before the last task + one step of hover <= B_flight.
  // A change that adds flight energy dE to the legs and collections can at most remove all
  // those hovers, so it can only pass that check if dE <= slack_j, the check's margin plus the
  // hovers. Changes beyond it are pruned without evaluating the route.
  double slack_j = 0.0;
};

struct TailResult {
  double objective = kInfeasible;
  double flight_j = 0.0;
  [[nodiscard]] bool feasible() const { return objective != kInfeasible; }
};

struct Insertion {
  double gain = kInfeasible;   // objective change
  double score = kInfeasible;  // gain per joule of extra flight energy (ratio insertion)
  int position = -1;
};

// A plan with every route as the world executes it, and the search moves over it.
class Solution {
 public:
  explicit Solution(const RouteEvaluator& evaluator)
      : ev_(&evaluator),
        routes_(static_cast<std::size_t>(evaluator.num_uavs())),
        route_of_(static_cast<std::size_t>(evaluator.num_tasks()), -1) {
    for (int u = 0; u < num_uavs(); ++u) {
      Route& r = route(u);
      r.states.assign(1, ev_->start(u));
      r.objective = ev_->objective(u, r.states[0]);
      r.flight_j = 0.0;
      update_slack(u);
    }
  }

  [[nodiscard]] int num_uavs() const { return ev_->num_uavs(); }
  [[nodiscard]] int num_tasks() const { return ev_->num_tasks(); }
  [[nodiscard]] const RouteEvaluator& evaluator() const { return *ev_; }
  [[nodiscard]] Route& route(int u) { return routes_[static_cast<std::size_t>(u)]; }
  [[nodiscard]] const Route& route(int u) const { return routes_[static_cast<std::size_t>(u)]; }
  [[nodiscard]] int route_of(int task) const { return route_of_[static_cast<std::size_t>(task)]; }
  [[nodiscard]] double objective() const {
    double total = 0.0;
    for (const Route& r : routes_) total += r.objective;
    return total;
  }
  [[nodiscard]] int routed() const {
    int n = 0;
    for (const Route& r : routes_) n += static_cast<int>(r.tasks.size());
    return n;
  }
  [[nodiscard]] Plan plan() const {
    Plan p;
    for (const Route& r : routes_) p.routes.push_back(r.tasks);
    return p;
  }

  // Route u if its tasks from position `keep` on were `tail`; infeasible if the mask would
  // forbid any of them (strict: a move that needs a skip is not taken).
  [[nodiscard]] TailResult evaluate(int u, std::size_t keep, std::span<const int> tail) const {
    const Route& r = route(u);
    RouteState s = r.states[keep];
    for (int task : tail) {
      if (!ev_->try_visit(u, s, task)) return {};
    }
    return {ev_->objective(u, s), s.flight_energy_j + ev_->return_energy_j(u, s)};
  }

  // Replaces route u from position `keep` on by `tail` as the world executes it: tasks the mask
  // forbids are dropped (unrouted).
  void set_tail(int u, std::size_t keep, std::span<const int> tail) {
    Route& r = route(u);
    scratch_.assign(tail.begin(), tail.end());  // `tail` may alias r.tasks
    for (std::size_t k = keep; k < r.tasks.size(); ++k) {
      // A task a swap has just moved to another route keeps that route.
      int& owner = route_of_[static_cast<std::size_t>(r.tasks[k])];
      if (owner == u) owner = -1;
    }
    r.tasks.resize(keep);
    r.states.resize(keep + 1);
    RouteState s = r.states[keep];
    for (int task : scratch_) {
      if (!ev_->try_visit(u, s, task)) continue;
      r.tasks.push_back(task);
      r.states.push_back(s);
      route_of_[static_cast<std::size_t>(task)] = u;
    }
    r.objective = ev_->objective(u, s);
    r.flight_j = s.flight_energy_j + ev_->return_energy_j(u, s);
    update_slack(u);
  }

  // Extra leg and collection energy if `task` is inserted before position `pos` of route u
  // (at the end: before the return).
  [[nodiscard]] double insertion_energy_j(int u, std::size_t pos, int task) const {
    const Route& r = route(u);
    const int before = pos == 0 ? -1 : r.tasks[pos - 1];
    double added = ev_->leg_m(u, before, task);
    if (pos == r.tasks.size()) {
      added += ev_->return_m(u, task) - (before < 0 ? 0.0 : ev_->return_m(u, before));
    } else {
      added += ev_->leg_m(u, task, r.tasks[pos]) - ev_->leg_m(u, before, r.tasks[pos]);
    }
    const auto& costs = ev_->costs();
    return costs.flight_energy_j(added) + costs.collection_energy_j(task);
  }

  // Extra leg and collection energy if the task at position `pos` of route u is replaced by
  // `task`.
  [[nodiscard]] double replacement_energy_j(int u, std::size_t pos, int task) const {
    const Route& r = route(u);
    const int before = pos == 0 ? -1 : r.tasks[pos - 1];
    const int old = r.tasks[pos];
    double added = ev_->leg_m(u, before, task) - ev_->leg_m(u, before, old);
    if (pos + 1 == r.tasks.size()) {
      added += ev_->return_m(u, task) - ev_->return_m(u, old);
    } else {
      added += ev_->leg_m(u, task, r.tasks[pos + 1]) - ev_->leg_m(u, old, r.tasks[pos + 1]);
    }
    const auto& costs = ev_->costs();
    return costs.flight_energy_j(added) + costs.collection_energy_j(task) -
           costs.collection_energy_j(old);
  }

  [[nodiscard]] bool beyond_slack(int u, double added_j) const {
    return added_j > route(u).slack_j + kPruneToleranceJ;
  }

  // Removes the tasks flagged in `remove` from every route.
  void remove(const std::vector<std::uint8_t>& remove) {
    for (int u = 0; u < num_uavs(); ++u) {
      const Route& r = route(u);
      std::size_t first = r.tasks.size();
      for (std::size_t k = 0; k < r.tasks.size(); ++k) {
        if (remove[static_cast<std::size_t>(r.tasks[k])] != 0) {
          first = k;
          break;
        }
      }
      if (first == r.tasks.size()) continue;
      tail_.clear();
      for (std::size_t k = first; k < r.tasks.size(); ++k) {
        if (remove[static_cast<std::size_t>(r.tasks[k])] == 0) tail_.push_back(r.tasks[k]);
      }
      set_tail(u, first, tail_);
    }
  }

  // Best place for unrouted `task` in route u: by value per joule, or by objective gain alone.
  [[nodiscard]] Insertion best_insertion(int task, int u, util::Rng* noise, bool by_gain = false) {
    const Route& r = route(u);
    Insertion best;
    for (std::size_t pos = 0; pos <= r.tasks.size(); ++pos) {
      if (beyond_slack(u, insertion_energy_j(u, pos, task))) continue;
      tail_.clear();
      tail_.push_back(task);
      tail_.insert(tail_.end(), r.tasks.begin() + static_cast<std::ptrdiff_t>(pos), r.tasks.end());
      const TailResult t = evaluate(u, pos, tail_);
      if (!t.feasible()) continue;
      const double gain = t.objective - r.objective;
      if (gain <= kImprovement) continue;
      double score = by_gain ? gain : gain / std::max(t.flight_j - r.flight_j, kMinEnergyJ);
      if (noise != nullptr) score *= 1.0 + kInsertionNoise * (2.0 * noise->uniform() - 1.0);
      if (score > best.score) best = {gain, score, static_cast<int>(pos)};
    }
    return best;
  }

  void insert(int task, int u, int position) {
    const Route& r = route(u);
    const auto pos = static_cast<std::size_t>(position);
    tail_.clear();
    tail_.push_back(task);
    tail_.insert(tail_.end(), r.tasks.begin() + static_cast<std::ptrdiff_t>(pos), r.tasks.end());
    set_tail(u, pos, tail_);
  }

 private:
  void update_slack(int u) {
    Route& r = route(u);
    const auto& costs = ev_->costs();
    const double one_step_hover = costs.hover_power_w() * ev_->config().world.dt_s;
    if (r.tasks.empty()) {
      r.slack_j = r.states[0].battery_flight_j - one_step_hover;
      return;
    }
    const std::size_t last = r.tasks.size() - 1;
    const RouteState& before = r.states[last];
    const int task = r.tasks[last];
    const double need =
        costs.flight_energy_j(ev_->leg_m(u, before.at_task, task) + ev_->return_m(u, task)) +
        costs.collection_energy_j(task) + one_step_hover;
    r.slack_j = before.battery_flight_j - need + before.hover_energy_j;
  }

  const RouteEvaluator* ev_;
  std::vector<Route> routes_;
  std::vector<int> route_of_;
  std::vector<int> scratch_;
  std::vector<int> tail_;
};

}  // namespace couav::planners::alns
