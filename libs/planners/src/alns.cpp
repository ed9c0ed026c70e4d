#include "couav/planners/alns.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/util/rng.hpp"

namespace couav::planners {
namespace {

constexpr std::uint64_t kAlnsStream = 0x414C4E53;  // "ALNS"
constexpr double kInfeasible = -std::numeric_limits<double>::infinity();
// Smallest objective change counted as an improvement (objective values are O(1..1000)).
constexpr double kImprovement = 1e-9;
// Floor of the energy in value-per-joule scores, so that an insertion that costs (almost) no
// extra flight energy, or saves some through a shorter hover, still ranks by its value.
constexpr double kMinEnergyJ = 100.0;
// Tolerance of the slack pruning below (J), far above rounding and far below any real change.
constexpr double kPruneToleranceJ = 1e-6;
// Randomisation of the worst and related removals (Ropke & Pisinger 2006: p = 3 and 6).
constexpr double kWorstRandomness = 3.0;
constexpr double kRelatedRandomness = 6.0;
// Noise on insertion scores of the noisy greedy repair: a factor in [1 - eta, 1 + eta].
constexpr double kInsertionNoise = 0.2;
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
      improved = relocate(sol) || improved;
      improved = swap(sol) || improved;
      improved = replace(sol) || improved;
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

  // Moves one task to its best place in another route.
  bool relocate(Solution& sol) {
    bool any = false;
    for (int from = 0; from < sol.num_uavs(); ++from) {
      std::size_t i = 0;
      while (i < sol.route(from).tasks.size()) {
        const Route& r = sol.route(from);
        const int task = r.tasks[i];
        tail_.assign(r.tasks.begin() + static_cast<std::ptrdiff_t>(i) + 1, r.tasks.end());
        const TailResult without = sol.evaluate(from, i, tail_);
        if (!without.feasible()) {
          ++i;
          continue;
        }
        const double loss = r.objective - without.objective;
        int best_to = -1;
        Insertion best;
        for (int to = 0; to < sol.num_uavs(); ++to) {
          if (to == from) continue;
          const Insertion ins = sol.best_insertion(task, to, nullptr);
          if (ins.gain - loss > kImprovement && ins.gain > best.gain) {
            best = ins;
            best_to = to;
          }
        }
        if (best_to < 0) {
          ++i;
          continue;
        }
        sol.set_tail(from, i, tail_);  // position i now holds the next task
        sol.insert(task, best_to, best.position);
        any = true;
      }
    }
    return any;
  }

  // Exchanges two tasks of different routes, each taking the other's place.
  bool swap(Solution& sol) {
    bool any = false;
    for (int a = 0; a < sol.num_uavs(); ++a) {
      for (int b = a + 1; b < sol.num_uavs(); ++b) {
        for (std::size_t i = 0; i < sol.route(a).tasks.size(); ++i) {
          for (std::size_t j = 0; j < sol.route(b).tasks.size(); ++j) {
            const Route& ra = sol.route(a);
            const Route& rb = sol.route(b);
            if (sol.beyond_slack(a, sol.replacement_energy_j(a, i, rb.tasks[j])) ||
                sol.beyond_slack(b, sol.replacement_energy_j(b, j, ra.tasks[i]))) {
              continue;
            }
            tail_.assign(ra.tasks.begin() + static_cast<std::ptrdiff_t>(i), ra.tasks.end());
            tail_[0] = rb.tasks[j];
            const TailResult ta = sol.evaluate(a, i, tail_);
            if (!ta.feasible()) continue;
            other_.assign(rb.tasks.begin() + static_cast<std::ptrdiff_t>(j), rb.tasks.end());
            other_[0] = ra.tasks[i];
            const TailResult tb = sol.evaluate(b, j, other_);
            if (!tb.feasible()) continue;
            if (ta.objective + tb.objective > ra.objective + rb.objective + kImprovement) {
              sol.set_tail(a, i, tail_);
              sol.set_tail(b, j, other_);
              any = true;
            }
          }
        }
      }
    }
    return any;
  }

  // Replaces a collected task by an unvisited one at the same place (a swap with the pool).
  bool replace(Solution& sol) {
    bool any = false;
    for (int u = 0; u < sol.num_uavs(); ++u) {
      for (std::size_t i = 0; i < sol.route(u).tasks.size(); ++i) {
        int best_task = -1;
        double best = sol.route(u).objective + kImprovement;
        for (int m = 0; m < sol.num_tasks(); ++m) {
          if (sol.route_of(m) >= 0) continue;
          if (sol.beyond_slack(u, sol.replacement_energy_j(u, i, m))) continue;
          const Route& r = sol.route(u);
          tail_.assign(r.tasks.begin() + static_cast<std::ptrdiff_t>(i), r.tasks.end());
          tail_[0] = m;
          const double objective = sol.evaluate(u, i, tail_).objective;
          if (objective > best) {
            best = objective;
            best_task = m;
          }
        }
        if (best_task < 0) continue;
        const Route& r = sol.route(u);
        tail_.assign(r.tasks.begin() + static_cast<std::ptrdiff_t>(i), r.tasks.end());
        tail_[0] = best_task;
        sol.set_tail(u, i, tail_);
        any = true;
      }
    }
    return any;
  }

  std::vector<int> tail_;
  std::vector<int> other_;
  std::vector<int> moved_;
};

// --- Destroy: removal of collected tasks -------------------------------------------------------

enum class Destroy : std::uint8_t { kRandom, kWorst, kRelated, kRoute };
constexpr std::array<Destroy, 4> kDestroys = {Destroy::kRandom, Destroy::kWorst, Destroy::kRelated,
                                              Destroy::kRoute};

// Draws an index in [0, n) biased towards 0: floor(y^p n), y uniform (Ropke & Pisinger 2006).
std::size_t biased_index(std::size_t n, double randomness, util::Rng& rng) {
  const auto k =
      static_cast<std::size_t>(std::pow(rng.uniform(), randomness) * static_cast<double>(n));
  return std::min(k, n - 1);
}

void destroy(Solution& sol, Destroy op, int count, util::Rng& rng,
             std::vector<std::uint8_t>& flagged) {
  flagged.assign(static_cast<std::size_t>(sol.num_tasks()), 0);
  std::vector<int> routed;
  for (int u = 0; u < sol.num_uavs(); ++u) {
    for (int m : sol.route(u).tasks) routed.push_back(m);
  }
  if (routed.empty()) return;
  const auto quota =
      static_cast<std::size_t>(std::min<int>(count, static_cast<int>(routed.size())));
  switch (op) {
    case Destroy::kRandom: {
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = k + rng.below(routed.size() - k);
        std::swap(routed[k], routed[pick]);
        flagged[static_cast<std::size_t>(routed[k])] = 1;
      }
      break;
    }
    case Destroy::kWorst: {
      // Tasks that bring the least objective per joule their visit costs go first.
      std::vector<std::pair<double, int>> ranked;
      std::vector<int> tail;
      for (int u = 0; u < sol.num_uavs(); ++u) {
        const Route& r = sol.route(u);
        for (std::size_t i = 0; i < r.tasks.size(); ++i) {
          tail.assign(r.tasks.begin() + static_cast<std::ptrdiff_t>(i) + 1, r.tasks.end());
          const TailResult without = sol.evaluate(u, i, tail);
          const double worth = without.feasible()
                                   ? (r.objective - without.objective) /
                                         std::max(r.flight_j - without.flight_j, kMinEnergyJ)
                                   : std::numeric_limits<double>::max();
          ranked.emplace_back(worth, r.tasks[i]);
        }
      }
      std::stable_sort(ranked.begin(), ranked.end());
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = biased_index(ranked.size(), kWorstRandomness, rng);
        flagged[static_cast<std::size_t>(ranked[pick].second)] = 1;
        ranked.erase(ranked.begin() + static_cast<std::ptrdiff_t>(pick));
      }
      break;
    }
    case Destroy::kRelated: {
      // Shaw removal: tasks near a random seed task, so its neighbourhood can be re-planned.
      const int seed = routed[rng.below(routed.size())];
      const auto& tasks = sol.evaluator().scenario().tasks;
      const auto& centre = tasks[static_cast<std::size_t>(seed)].position;
      std::vector<std::pair<double, int>> ranked;
      for (int m : routed) {
        ranked.emplace_back((tasks[static_cast<std::size_t>(m)].position - centre).squaredNorm(),
                            m);
      }
      std::stable_sort(ranked.begin(), ranked.end());
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = biased_index(ranked.size(), kRelatedRandomness, rng);
        flagged[static_cast<std::size_t>(ranked[pick].second)] = 1;
        ranked.erase(ranked.begin() + static_cast<std::ptrdiff_t>(pick));
      }
      break;
    }
    case Destroy::kRoute: {
      // Empties one UAV's route, and then routes at random until the quota is met.
      std::vector<int> order(static_cast<std::size_t>(sol.num_uavs()));
      std::iota(order.begin(), order.end(), 0);
      for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
      std::size_t removed = 0;
      for (int u : order) {
        if (removed >= quota) break;
        for (int m : sol.route(u).tasks) flagged[static_cast<std::size_t>(m)] = 1;
        removed += sol.route(u).tasks.size();
      }
      break;
    }
  }
  sol.remove(flagged);
}

// Roulette-wheel choice among adaptive weights.
template <std::size_t N>
std::size_t roulette(const std::array<double, N>& weights, util::Rng& rng) {
  return rng.categorical(weights);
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
  const auto value_of = [&](const Solution& s) {
    return goal_ == AlnsGoal::kObjective ? s.objective() : evaluator.reward(s.plan());
  };
  Solution best = current;
  double best_value = value_of(best);
  double current_value = best_value;

  const double scale = std::max(1.0, std::abs(best_value));
  const double start_temperature = kStartWorseShare * scale / std::log(2.0);
  const double end_temperature = kEndWorseShare * scale / std::log(2.0);
  std::array<double, kDestroys.size()> destroy_weight{};
  std::array<double, kRepairs.size()> repair_weight{};
  destroy_weight.fill(1.0);
  repair_weight.fill(1.0);
  std::array<double, kDestroys.size()> destroy_score{};
  std::array<double, kRepairs.size()> repair_score{};
  std::array<int, kDestroys.size()> destroy_uses{};
  std::array<int, kRepairs.size()> repair_uses{};
  std::vector<std::uint8_t> flagged;

  const int iterations = params_.heuristic_iterations;
  for (int it = 0; it < iterations; ++it) {
    if (params_.heuristic_time_limit_s > 0.0 &&
        std::chrono::duration<double>(Clock::now() - started).count() >=
            params_.heuristic_time_limit_s) {
      break;
    }
    const int routed = current.routed();
    const auto lo = static_cast<int>(std::ceil(params_.heuristic_destroy_min_fraction * routed));
    const auto hi = static_cast<int>(std::ceil(params_.heuristic_destroy_max_fraction * routed));
    const int count = std::max(
        1, lo + static_cast<int>(rng.below(static_cast<std::uint64_t>(std::max(0, hi - lo) + 1))));
    const std::size_t d = roulette(destroy_weight, rng);
    const std::size_t r = roulette(repair_weight, rng);

    Solution candidate = current;
    destroy(candidate, kDestroys[d], count, rng, flagged);
    inserter.run(candidate, kRepairs[r], rng);
    for (int u = 0; u < candidate.num_uavs(); ++u) search.improve_route(candidate, u);
    inserter.run(candidate, Repair::kGreedy, rng);

    double value = value_of(candidate);
    double score = 0.0;
    if (value > best_value + kImprovement) {
      if (goal_ == AlnsGoal::kObjective) {
        search.run(candidate, inserter, rng);  // never lowers the objective
        value = candidate.objective();
      } else {
        Solution searched = candidate;
        search.run(searched, inserter, rng);  // on the §IV objective: kept if the reward agrees
        if (const double v = value_of(searched); v >= value) {
          candidate = std::move(searched);
          value = v;
        }
      }
      best = candidate;
      best_value = value;
      current = candidate;
      current_value = value;
      score = kScoreBest;
      ++stats.improvements;
    } else {
      const double progress = iterations > 1 ? static_cast<double>(it) / (iterations - 1) : 1.0;
      const double temperature =
          start_temperature * std::pow(end_temperature / start_temperature, progress);
      const double delta = value - current_value;
      if (delta > kImprovement) {
        current = candidate;
        current_value = value;
        score = kScoreBetter;
      } else if (rng.uniform() < std::exp(delta / temperature)) {
        current = candidate;
        current_value = value;
        score = kScoreAccepted;
      }
    }
    destroy_score[d] += score;
    repair_score[r] += score;
    ++destroy_uses[d];
    ++repair_uses[r];
    if ((it + 1) % kSegment == 0) {
      for (std::size_t k = 0; k < destroy_weight.size(); ++k) {
        if (destroy_uses[k] > 0) {
          destroy_weight[k] =
              std::max(kMinWeight, (1.0 - kReaction) * destroy_weight[k] +
                                       kReaction * destroy_score[k] / destroy_uses[k]);
        }
      }
      for (std::size_t k = 0; k < repair_weight.size(); ++k) {
        if (repair_uses[k] > 0) {
          repair_weight[k] = std::max(kMinWeight, (1.0 - kReaction) * repair_weight[k] +
                                                      kReaction * repair_score[k] / repair_uses[k]);
        }
      }
      destroy_score.fill(0.0);
      repair_score.fill(0.0);
      destroy_uses.fill(0);
      repair_uses.fill(0);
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
