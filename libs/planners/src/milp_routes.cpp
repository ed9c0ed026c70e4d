// The extended formulation of the MILP (docs/PLANNERS.md): every route the world accepts is
// enumerated per UAV by labelling with dominance and scored by the exact RouteEvaluator (so
// eqc-eqh hold inside each column), and a set-packing model picks at most one route per UAV and
// covers each task at most once (eqa, eqb, lim4).
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "couav/planners/milp.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "milp_model.hpp"

namespace couav::planners::milp {
namespace {

// A partial route in the labelling: the world's state at the decision after its last task.
struct Label {
  std::uint64_t tasks = 0;  // the set visited, one bit per task
  RouteState state;
  std::vector<int> route;
};

// Objective so far, without the flight home (which depends on the last task only).
double partial_objective(const RouteState& s, const config::ObjectiveParams& o) {
  return s.value - o.alpha * s.flight_energy_j - o.beta * s.processing_energy_j;
}

// Label a dominates b (same task set, same last task): every extension of b is feasible for a
// and scores at least as much for a. Flight battery, processing budgets and storage left are
// each at least b's and a decides no later (the hover after a task depends only on the leg and
// collection times modulo dt, since decisions are at step boundaries). More processing budget is
// worth more when Pr_m >= beta F_im for every task (`processing_monotone`), true by far for the
// defaults; otherwise the processing budgets must be equal.
bool dominates(const Label& a, const Label& b, const config::ObjectiveParams& o,
               bool processing_monotone) {
  const RouteState& x = a.state;
  const RouteState& y = b.state;
  const bool processing = processing_monotone
                              ? x.battery_process_j >= y.battery_process_j &&
                                    x.processing_time_left_s >= y.processing_time_left_s
                              : x.battery_process_j == y.battery_process_j &&
                                    x.processing_time_left_s == y.processing_time_left_s;
  return processing && x.step <= y.step && x.battery_flight_j >= y.battery_flight_j &&
         x.storage_free_bytes >= y.storage_free_bytes &&
         partial_objective(x, o) >= partial_objective(y, o);
}

struct Column {
  int uav = 0;
  std::uint64_t tasks = 0;
  double objective = 0.0;
  std::vector<int> route;
};

// Every route the world accepts (each task feasible when its turn comes), by labelling with
// dominance, keeping per task set the best route: the columns of the set-packing model.
std::vector<Column> enumerate_routes(const RouteEvaluator& ev, int uav, std::size_t label_limit,
                                     std::size_t& labels_made) {
  const auto& o = ev.config().objective;
  const int T = ev.num_tasks();
  bool processing_monotone = true;
  for (int m = 0; m < T; ++m) {
    const double priority = ev.scenario().tasks[static_cast<std::size_t>(m)].priority;
    processing_monotone =
        processing_monotone && priority >= o.beta * ev.costs().full_processing_energy_j(m, uav);
  }
  std::unordered_map<std::uint64_t, Column> best;  // by task set
  std::vector<Label> level{Label{0, ev.start(uav), {}}};
  while (!level.empty()) {
    // Buckets by (task set, last task); each keeps its non-dominated labels.
    std::unordered_map<std::uint64_t, std::vector<Label>> buckets;
    for (const Label& from : level) {
      for (int m = 0; m < T; ++m) {
        const std::uint64_t bit = std::uint64_t{1} << static_cast<unsigned>(m);
        if ((from.tasks & bit) != 0) continue;
        Label next{from.tasks | bit, from.state, {}};
        if (!ev.try_visit(uav, next.state, m)) continue;
        auto& bucket =
            buckets[next.tasks * static_cast<std::uint64_t>(T) + static_cast<std::uint64_t>(m)];
        const bool dominated = std::any_of(bucket.begin(), bucket.end(), [&](const Label& other) {
          return dominates(other, next, o, processing_monotone);
        });
        if (dominated) continue;
        std::erase_if(bucket, [&](const Label& other) {
          return dominates(next, other, o, processing_monotone);
        });
        next.route = from.route;
        next.route.push_back(m);
        bucket.push_back(std::move(next));
        if (++labels_made > label_limit) {
          throw std::invalid_argument("MILP: more than " + std::to_string(label_limit) +
                                      " partial routes; the instance is too large");
        }
      }
    }
    level.clear();
    for (auto& [key, bucket] : buckets) {
      for (Label& label : bucket) level.push_back(std::move(label));
    }
    // A fixed order (unordered_map iteration order is not portable), so ties between equally
    // good routes of one task set always go to the same route.
    std::sort(level.begin(), level.end(),
              [](const Label& a, const Label& b) { return a.route < b.route; });
    for (const Label& label : level) {
      const double objective = ev.objective(uav, label.state);
      auto [it, fresh] = best.try_emplace(label.tasks, Column{uav, label.tasks, objective, {}});
      if (fresh || objective > it->second.objective) {
        it->second.objective = objective;
        it->second.route = label.route;
      }
    }
  }
  std::vector<Column> columns;
  for (auto& [tasks, column] : best) {
    // A route that scores no more than one of its subsets' routes (one task fewer) is never
    // needed: that route packs with everything this one packs with.
    bool dominated = column.objective <= 0.0;
    for (int m = 0; m < T && !dominated; ++m) {
      const std::uint64_t bit = std::uint64_t{1} << static_cast<unsigned>(m);
      if ((tasks & bit) == 0) continue;
      const auto sub = best.find(tasks & ~bit);
      dominated = sub != best.end() && sub->second.objective >= column.objective;
    }
    if (!dominated) columns.push_back(std::move(column));
  }
  std::sort(columns.begin(), columns.end(),
            [](const Column& a, const Column& b) { return a.tasks < b.tasks; });
  return columns;
}

}  // namespace

MilpResult solve_routes(const RouteEvaluator& ev, double time_limit_s) {
  const auto started = std::chrono::steady_clock::now();
  constexpr std::size_t kLabelLimit = 20'000'000;
  std::size_t labels = 0;
  std::vector<Column> columns;
  for (int u = 0; u < ev.num_uavs(); ++u) {
    auto more = enumerate_routes(ev, u, kLabelLimit, labels);
    columns.insert(columns.end(), std::make_move_iterator(more.begin()),
                   std::make_move_iterator(more.end()));
  }
  LinearModel lp;
  std::vector<int> lambda;
  lambda.reserve(columns.size());
  for (const Column& c : columns) lambda.push_back(lp.add_binary(-c.objective));
  // (eqc-eqh hold inside every column.) At most one route per UAV...
  for (int u = 0; u < ev.num_uavs(); ++u) {
    std::vector<Term> routes;
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (columns[k].uav == u) routes.push_back({lambda[k], 1.0});
    }
    if (!routes.empty()) lp.add_le(routes, 1.0);
  }
  // ...and every task in at most one chosen route (eqb, lim4).
  for (int m = 0; m < ev.num_tasks(); ++m) {
    const std::uint64_t bit = std::uint64_t{1} << static_cast<unsigned>(m);
    std::vector<Term> covering;
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if ((columns[k].tasks & bit) != 0) covering.push_back({lambda[k], 1.0});
    }
    if (!covering.empty()) lp.add_le(covering, 1.0);
  }
  MilpResult result;
  result.formulation = MilpFormulation::kRoutes;
  result.exact_processing = true;  // each column is scored by the exact RouteEvaluator
  result.variables = lp.columns();
  result.constraints = lp.rows();
  result.plan.routes.resize(static_cast<std::size_t>(ev.num_uavs()));
  if (columns.empty()) {
    result.status = MilpStatus::kOptimal;  // no route gains anything: everyone stays home
  } else {
    const LinearModel::Solution solution = lp.solve(time_limit_s);
    result.nodes = solution.nodes;
    result.bound = -solution.bound;
    if (!solution.has_solution) {
      result.status = MilpStatus::kNoSolution;
    } else {
      result.status = solution.optimal ? MilpStatus::kOptimal : MilpStatus::kTimeLimit;
      result.objective = -solution.objective;
      for (std::size_t k = 0; k < columns.size(); ++k) {
        if (solution.values[static_cast<std::size_t>(lambda[k])] > kBinaryThreshold) {
          result.plan.routes[static_cast<std::size_t>(columns[k].uav)] = columns[k].route;
        }
      }
    }
  }
  if (result.status == MilpStatus::kOptimal) {
    result.bound = std::max(result.bound, result.objective);
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace couav::planners::milp
