// The strong classical reference (docs/PLANNERS.md): a multi-depot team-orienteering heuristic with
// global information. Greedy ratio insertion builds a first plan; local search (2-opt, relocate,
// swap, replace, insert-unvisited) improves it; adaptive large neighbourhood search (ALNS,
// Ropke & Pisinger 2006) then destroys and repairs it under an iteration cap and an optional
// time limit. Every move is scored by the RouteEvaluator, so every plan is feasible in the world.
#pragma once

#include <cstdint>
#include <optional>

#include "couav/config/config.hpp"
#include "couav/planners/plan_policy.hpp"

namespace couav::planners {

/// What the search maximises. kObjective: the §IV objective (the paper's formulation), on which
/// every move is scored. kReward: the learners' Eq. (reward) summed over stations; the moves are
/// still proposed and repaired on the §IV objective (it is a sum over routes, cheap to update
/// move by move), but the acceptance and the best plan are judged on the plan's reward
/// (RouteEvaluator::reward), with the same iteration budget.
enum class AlnsGoal : std::uint8_t { kObjective, kReward };

struct AlnsStatistics {
  double construction_objective = 0.0;  // after greedy insertion
  double local_search_objective = 0.0;  // after the first local search
  double best_objective = 0.0;          // the plan returned
  double best_value = 0.0;              // the goal's value of the plan returned
  int iterations = 0;                   // ALNS iterations run (the cap, unless the clock stopped)
  int improvements = 0;                 // iterations that found a new best plan
  double seconds = 0.0;
};

class AlnsPlanner {
 public:
  /// Throws std::invalid_argument naming the planners.* key if the parameters are inconsistent.
  explicit AlnsPlanner(const config::PlannerParams& params, AlnsGoal goal = AlnsGoal::kObjective);
  /// The best plan found. With planners.heuristic_time_limit_s = 0 (the default) the same
  /// evaluator and seed give the same plan on any machine.
  [[nodiscard]] Plan plan(const RouteEvaluator& evaluator, std::uint64_t seed,
                          AlnsStatistics* statistics = nullptr) const;

 private:
  config::PlannerParams params_;
  AlnsGoal goal_;
};

/// The heuristic as a world::Policy. Parameters come from the world's config unless given.
class AlnsPolicy final : public PlanFollowingPolicy {
 public:
  explicit AlnsPolicy(AlnsGoal goal = AlnsGoal::kObjective) : goal_(goal) {}
  explicit AlnsPolicy(const config::PlannerParams& params, AlnsGoal goal = AlnsGoal::kObjective)
      : params_(params), goal_(goal) {}
  /// "ALNS" (the §IV objective) or "ALNS-reward"; method_info() reads either.
  [[nodiscard]] std::string name() const override {
    return goal_ == AlnsGoal::kReward ? "ALNS-reward" : "ALNS";
  }
  [[nodiscard]] const AlnsStatistics& statistics() const { return statistics_; }

 protected:
  Plan make_plan(const RouteEvaluator& evaluator, std::uint64_t seed) override;

 private:
  std::optional<config::PlannerParams> params_;
  AlnsGoal goal_;
  AlnsStatistics statistics_;
};

}  // namespace couav::planners
