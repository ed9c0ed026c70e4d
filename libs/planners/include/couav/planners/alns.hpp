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

struct AlnsStatistics {
  double construction_objective = 0.0;  // after greedy insertion
  double local_search_objective = 0.0;  // after the first local search
  double best_objective = 0.0;          // the plan returned
  int iterations = 0;                   // ALNS iterations run (the cap, unless the clock stopped)
  int improvements = 0;                 // iterations that found a new best plan
  double seconds = 0.0;
};

class AlnsPlanner {
 public:
  /// Throws std::invalid_argument naming the planners.* key if the parameters are inconsistent.
  explicit AlnsPlanner(const config::PlannerParams& params);
  /// The best plan found. With planners.heuristic_time_limit_s = 0 (the default) the same
  /// evaluator and seed give the same plan on any machine.
  [[nodiscard]] Plan plan(const RouteEvaluator& evaluator, std::uint64_t seed,
                          AlnsStatistics* statistics = nullptr) const;

 private:
  config::PlannerParams params_;
};

/// The heuristic as a world::Policy. Parameters come from the world's config unless given.
class AlnsPolicy final : public PlanFollowingPolicy {
 public:
  AlnsPolicy() = default;
  explicit AlnsPolicy(const config::PlannerParams& params) : params_(params) {}
  [[nodiscard]] std::string name() const override { return "ALNS"; }
  [[nodiscard]] const AlnsStatistics& statistics() const { return statistics_; }

 protected:
  Plan make_plan(const RouteEvaluator& evaluator, std::uint64_t seed) override;

 private:
  std::optional<config::PlannerParams> params_;
  AlnsStatistics statistics_;
};

}  // namespace couav::planners
