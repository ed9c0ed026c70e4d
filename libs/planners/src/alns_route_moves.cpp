// The local search's moves between routes and with the pool of unvisited tasks (RouteMoves,
// alns_operators.hpp): relocate a task to another route, swap two tasks of different routes,
// replace a collected task by an unvisited one. Each takes a move only when it raises the §IV
// objective, evaluated as the world executes the routes (Solution::evaluate).
#include <cstddef>
#include <vector>

#include "alns_operators.hpp"
#include "alns_solution.hpp"

namespace couav::planners::alns {

bool RouteMoves::relocate(Solution& sol) {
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

bool RouteMoves::swap(Solution& sol) {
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

bool RouteMoves::replace(Solution& sol) {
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

}  // namespace couav::planners::alns
