// The ALNS driver (AlnsPlanner::plan, alns.hpp): construction by greedy insertion and local
// search, then iterations of destroy and repair whose operators are drawn by adaptive weights,
// each candidate accepted by simulated annealing; a new best plan gets the full local search.
// The repairs (insertion) and the local search's moves within a route are here too: the driver
// calls them every iteration, so they are inlined into it as they were before the split. The
// plan and its moves are in alns_solution.hpp; the destroys and the moves between routes, entered
// once per iteration, in alns_operators.hpp.
#include "couav/planners/alns.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "alns_operators.hpp"
#include "alns_solution.hpp"
#include "couav/util/rng.hpp"

namespace couav::planners {
namespace {

using alns::Insertion;
using alns::kDestroys;
using alns::kImprovement;
using alns::kInfeasible;
using alns::RouteMoves;
using alns::Solution;

constexpr std::uint64_t kAlnsStream = 0x414C4E53;  // "ALNS"
// Adaptive operator weights (Ropke & Pisinger 2006): scores for a new best, an improvement of
// the current plan, an accepted plan; reaction factor; weights are updated every segment.
constexpr double kScoreBest = 33.0;
constexpr double kScoreBetter = 9.0;
constexpr double kScoreAccepted = 13.0;
constexpr double kReaction = 0.1;
constexpr int kSegment = 25;
constexpr double kMinWeight = 0.05;
// Simulated-annealing acceptance: a plan worse by this share of the objective is accepted with
// probability 1/2 at the start, and by the end share at the end (geometric cooling).
constexpr double kStartWorseShare = 0.01;
constexpr double kEndWorseShare = 0.0002;

// --- Repair: insertion of unrouted tasks ------------------------------------------------------

enum class Repair : std::uint8_t { kGreedy, kNoisyGreedy, kRegret, kGain };
constexpr std::array<Repair, 4> kRepairs = {Repair::kGreedy, Repair::kNoisyGreedy, Repair::kRegret,
                                            Repair::kGain};

// Inserts unrouted tasks while some insertion improves the objective. Greedy takes the best
// value-per-joule insertion over all tasks and routes (the classic ratio rule for orienteering),
// with or without noise on the scores; regret takes the task that would lose most if its best
// route were taken by others (regret-2); gain takes the largest objective gain, whatever it costs
// (better when the battery left is not the binding resource).
// Best insertions are cached per (task, route) and refreshed only for the route that changed.
class Inserter {
 public:
  explicit Inserter(int tasks, int uavs)
      : uavs_(uavs), cache_(static_cast<std::size_t>(tasks * uavs)) {}

  void run(Solution& sol, Repair repair, util::Rng& rng) {
    util::Rng* noise = repair == Repair::kNoisyGreedy ? &rng : nullptr;
    by_gain_ = repair == Repair::kGain;
    unrouted_.clear();
    for (int m = 0; m < sol.num_tasks(); ++m) {
      if (sol.route_of(m) < 0) unrouted_.push_back(m);
    }
    for (int u = 0; u < uavs_; ++u) refresh(sol, u, noise);
    while (!unrouted_.empty()) {
      std::size_t pick = unrouted_.size();
      int pick_uav = -1;
      double pick_key = kInfeasible;
      for (std::size_t i = 0; i < unrouted_.size(); ++i) {
        const int m = unrouted_[i];
        int best_uav = -1;
        double best = kInfeasible;
        double second = kInfeasible;
        for (int u = 0; u < uavs_; ++u) {
          const double s = at(m, u).score;
          if (s > best) {
            second = best;
            best = s;
            best_uav = u;
          } else if (s > second) {
            second = s;
          }
        }
        if (best_uav < 0) continue;
        double key = best;
        if (repair == Repair::kRegret) {
          // Regret-2; a task with a single feasible route has the largest regret.
          key = second == kInfeasible ? 1e6 + best : best - second;
        }
        if (key > pick_key) {
          pick_key = key;
          pick = i;
          pick_uav = best_uav;
        }
      }
      if (pick_uav < 0) break;
      const int task = unrouted_[pick];
      sol.insert(task, pick_uav, at(task, pick_uav).position);
      unrouted_.erase(unrouted_.begin() + static_cast<std::ptrdiff_t>(pick));
      refresh(sol, pick_uav, noise);
    }
  }

 private:
  Insertion& at(int task, int u) { return cache_[static_cast<std::size_t>(task * uavs_ + u)]; }

  void refresh(Solution& sol, int u, util::Rng* noise) {
    for (int m : unrouted_) at(m, u) = sol.best_insertion(m, u, noise, by_gain_);
  }

  int uavs_;
  bool by_gain_ = false;
  std::vector<Insertion> cache_;
  std::vector<int> unrouted_;
};

// --- Local search ------------------------------------------------------------------------------

class LocalSearch {
 public:
  // Intra-route moves on route u until none improves: 2-opt (segment reversal) and or-opt
  // (moving one task elsewhere in its route).
  bool improve_route(Solution& sol, int u) {
    bool any = false;
    bool improved = true;
    while (improved) {
      improved = two_opt(sol, u) || or_opt(sol, u);
      any = any || improved;
    }
    return any;
  }

  // Every move until none improves: intra-route moves, relocate and swap between routes,
  // replace a collected task by an unvisited one, insert unvisited tasks.
  void run(Solution& sol, Inserter& inserter, util::Rng& rng) {
    bool improved = true;
    while (improved) {
      improved = false;
      for (int u = 0; u < sol.num_uavs(); ++u) improved = improve_route(sol, u) || improved;
      improved = between_.relocate(sol) || improved;
      improved = between_.swap(sol) || improved;
      improved = between_.replace(sol) || improved;
      const double before = sol.objective();
      inserter.run(sol, Repair::kGreedy, rng);
      improved = improved || sol.objective() > before + kImprovement;
    }
  }

 private:
  bool two_opt(Solution& sol, int u) {
    const std::vector<int> tasks = sol.route(u).tasks;
    const std::size_t n = tasks.size();
    for (std::size_t i = 0; i + 1 < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        tail_.assign(tasks.begin() + static_cast<std::ptrdiff_t>(i), tasks.end());
        std::reverse(tail_.begin(), tail_.begin() + static_cast<std::ptrdiff_t>(j - i + 1));
        if (sol.evaluate(u, i, tail_).objective > sol.route(u).objective + kImprovement) {
          sol.set_tail(u, i, tail_);
          return true;
        }
      }
    }
    return false;
  }

  bool or_opt(Solution& sol, int u) {
    const std::vector<int> tasks = sol.route(u).tasks;
    const std::size_t n = tasks.size();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        moved_ = tasks;
        moved_.erase(moved_.begin() + static_cast<std::ptrdiff_t>(i));
        moved_.insert(moved_.begin() + static_cast<std::ptrdiff_t>(j), tasks[i]);
        const std::size_t keep = std::min(i, j);
        tail_.assign(moved_.begin() + static_cast<std::ptrdiff_t>(keep), moved_.end());
        if (sol.evaluate(u, keep, tail_).objective > sol.route(u).objective + kImprovement) {
          sol.set_tail(u, keep, tail_);
          return true;
        }
      }
    }
    return false;
  }

  RouteMoves between_;  // relocate, swap, replace (alns_route_moves.cpp)
  std::vector<int> tail_;
  std::vector<int> moved_;
};

// --- The driver ------------------------------------------------------------------------------

// Adaptive weights of N operators (Ropke & Pisinger 2006): each operator's scores of the segment
// are averaged over its uses and blended into its weight at the end of the segment.
template <std::size_t N>
class AdaptiveWeights {
 public:
  AdaptiveWeights() { weight_.fill(1.0); }

  // Roulette-wheel choice among the weights.
  std::size_t pick(util::Rng& rng) const { return rng.categorical(weight_); }

  void record(std::size_t k, double score) {
    score_[k] += score;
    ++uses_[k];
  }

  void end_segment() {
    for (std::size_t k = 0; k < weight_.size(); ++k) {
      if (uses_[k] > 0) {
        weight_[k] =
            std::max(kMinWeight, (1.0 - kReaction) * weight_[k] + kReaction * score_[k] / uses_[k]);
      }
    }
    score_.fill(0.0);
    uses_.fill(0);
  }

 private:
  std::array<double, N> weight_{};
  std::array<double, N> score_{};
  std::array<int, N> uses_{};
};

// The temperature of the acceptance, cooling geometrically from start to end over the iterations.
class Annealing {
 public:
  Annealing(double value, int iterations) : iterations_(iterations) {
    const double scale = std::max(1.0, std::abs(value));
    start_ = kStartWorseShare * scale / std::log(2.0);
    end_ = kEndWorseShare * scale / std::log(2.0);
  }

  [[nodiscard]] double temperature(int it) const {
    const double progress = iterations_ > 1 ? static_cast<double>(it) / (iterations_ - 1) : 1.0;
    return start_ * std::pow(end_ / start_, progress);
  }

 private:
  int iterations_;
  double start_ = 0.0;
  double end_ = 0.0;
};

// The value the search maximises: the §IV objective, or the evaluator's reward of the plan.
struct PlanValue {
  const RouteEvaluator& evaluator;
  AlnsGoal goal;
  double operator()(const Solution& s) const {
    return goal == AlnsGoal::kObjective ? s.objective() : evaluator.reward(s.plan());
  }
};

// How many routed tasks a destroy removes: drawn in [ceil(min r), ceil(max r)] of the r routed
// tasks (the planners.heuristic_destroy_*_fraction), and at least one.
int destroy_count(const config::PlannerParams& params, int routed, util::Rng& rng) {
  const auto lo = static_cast<int>(std::ceil(params.heuristic_destroy_min_fraction * routed));
  const auto hi = static_cast<int>(std::ceil(params.heuristic_destroy_max_fraction * routed));
  return std::max(
      1, lo + static_cast<int>(rng.below(static_cast<std::uint64_t>(std::max(0, hi - lo) + 1))));
}

// The full local search of a new best candidate; returns its value. On the §IV objective it never
// lowers the value; for the reward, the searched plan is kept only if the reward agrees.
double polish(Solution& candidate, double value, const PlanValue& value_of, LocalSearch& search,
              Inserter& inserter, util::Rng& rng) {
  if (value_of.goal == AlnsGoal::kObjective) {
    search.run(candidate, inserter, rng);  // never lowers the objective
    return candidate.objective();
  }
  Solution searched = candidate;
  search.run(searched, inserter, rng);  // on the §IV objective: kept if the reward agrees
  if (const double v = value_of(searched); v >= value) {
    candidate = std::move(searched);
    return v;
  }
  return value;
}

}  // namespace

AlnsPlanner::AlnsPlanner(const config::PlannerParams& params, AlnsGoal goal)
    : params_(params), goal_(goal) {
  if (params_.heuristic_destroy_min_fraction > params_.heuristic_destroy_max_fraction) {
    throw std::invalid_argument("planners.heuristic_destroy_min_fraction (" +
                                std::to_string(params_.heuristic_destroy_min_fraction) +
                                ") exceeds planners.heuristic_destroy_max_fraction (" +
                                std::to_string(params_.heuristic_destroy_max_fraction) + ")");
  }
}

Plan AlnsPlanner::plan(const RouteEvaluator& evaluator, std::uint64_t seed,
                       AlnsStatistics* statistics) const {
  using Clock = std::chrono::steady_clock;
  const auto started = Clock::now();
  util::Rng rng(seed, kAlnsStream);
  Inserter inserter(evaluator.num_tasks(), evaluator.num_uavs());
  LocalSearch search;
  AlnsStatistics stats;

  Solution current(evaluator);
  inserter.run(current, Repair::kGreedy, rng);
  stats.construction_objective = current.objective();
  search.run(current, inserter, rng);
  stats.local_search_objective = current.objective();
  const PlanValue value_of{evaluator, goal_};
  Solution best = current;
  double best_value = value_of(best);
  double current_value = best_value;

  const int iterations = params_.heuristic_iterations;
  const Annealing annealing(best_value, iterations);
  AdaptiveWeights<kDestroys.size()> destroys;
  AdaptiveWeights<kRepairs.size()> repairs;
  std::vector<std::uint8_t> flagged;
  for (int it = 0; it < iterations; ++it) {
    if (params_.heuristic_time_limit_s > 0.0 &&
        std::chrono::duration<double>(Clock::now() - started).count() >=
            params_.heuristic_time_limit_s) {
      break;
    }
    const int count = destroy_count(params_, current.routed(), rng);
    const std::size_t d = destroys.pick(rng);
    const std::size_t r = repairs.pick(rng);

    Solution candidate = current;
    destroy(candidate, kDestroys[d], count, rng, flagged);
    inserter.run(candidate, kRepairs[r], rng);
    for (int u = 0; u < candidate.num_uavs(); ++u) search.improve_route(candidate, u);
    inserter.run(candidate, Repair::kGreedy, rng);

    double value = value_of(candidate);
    double score = 0.0;
    if (value > best_value + kImprovement) {
      value = polish(candidate, value, value_of, search, inserter, rng);
      best = candidate;
      best_value = value;
      current = candidate;
      current_value = value;
      score = kScoreBest;
      ++stats.improvements;
    } else if (const double delta = value - current_value; delta > kImprovement) {
      current = candidate;
      current_value = value;
      score = kScoreBetter;
    } else if (rng.uniform() < std::exp(delta / annealing.temperature(it))) {
      current = candidate;
      current_value = value;
      score = kScoreAccepted;
    }
    destroys.record(d, score);
    repairs.record(r, score);
    if ((it + 1) % kSegment == 0) {
      destroys.end_segment();
      repairs.end_segment();
    }
    ++stats.iterations;
  }
  stats.best_objective = best.objective();
  stats.best_value = best_value;
  stats.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  if (statistics != nullptr) *statistics = stats;
  return best.plan();
}

Plan AlnsPolicy::make_plan(const RouteEvaluator& evaluator, std::uint64_t seed) {
  return AlnsPlanner(params_.value_or(evaluator.config().planners), goal_)
      .plan(evaluator, seed, &statistics_);
}

}  // namespace couav::planners
