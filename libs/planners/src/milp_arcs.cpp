// The compact formulation of the MILP (docs/PLANNERS.md): the paper's SMD-MTSP with three-index
// arcs. Assignment (eqa, eqb), per-UAV arcs with flow conservation (eqg), decision steps that
// increase along a route (MTZ-style subtour elimination, eqh), and the energy, processing and
// storage budgets (eqc-eqf, lim1-lim4) as big-M rows written against the world's accounting.
// solve_arcs builds the model in that order — columns, per-UAV rows, per-task rows, per-arc
// rows — and reads the plan from CBC's solution.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/planners/milp.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "milp_model.hpp"

namespace couav::planners::milp {
namespace {

// The instance's data, in the world's units, from the evaluator's tables.
struct Instance {
  int uavs = 0;
  int tasks = 0;
  double battery_flight_j = 0.0;   // B_flight
  double battery_process_j = 0.0;  // B_process
  double storage_bytes = 0.0;      // S_i
  double horizon_s = 0.0;
  double dt_s = 0.0;
  int max_steps = 0;
  double hover_w = 0.0;
  double max_fraction = 1.0;
  // [a * T + m]: leg a -> m between tasks; [i * T + m]: depot of UAV i -> m, m -> depot of i.
  std::vector<double> leg_energy, leg_time, out_energy, out_time, home_energy, home_time;
  std::vector<double> collect_energy, collect_time, size, priority;
  std::vector<double> full_processing;  // [i * T + m]: F_im, the energy of processing all of m on i
  std::vector<double> full_time;        // [i * T + m]: processing time of all of m on i (no tau)
  bool exact_processing = true;

  [[nodiscard]] std::size_t im(int i, int m) const {
    return static_cast<std::size_t>(i * tasks + m);
  }
  [[nodiscard]] std::size_t am(int a, int m) const {
    return static_cast<std::size_t>(a * tasks + m);
  }
};

Instance read_instance(const RouteEvaluator& ev) {
  const auto& costs = ev.costs();
  const auto& cfg = ev.config();
  Instance in;
  in.uavs = ev.num_uavs();
  in.tasks = ev.num_tasks();
  const RouteState first = ev.start(0);
  for (int i = 1; i < in.uavs; ++i) {
    const RouteState s = ev.start(i);
    if (s.battery_flight_j != first.battery_flight_j ||
        s.battery_process_j != first.battery_process_j ||
        s.storage_free_bytes != first.storage_free_bytes ||
        s.processing_time_left_s != first.processing_time_left_s) {
      throw std::invalid_argument("MILP: every UAV must start with the same budgets");
    }
  }
  in.battery_flight_j = first.battery_flight_j;
  in.battery_process_j = first.battery_process_j;
  in.storage_bytes = first.storage_free_bytes;
  in.horizon_s = first.processing_time_left_s;  // the world's horizon, max_steps * dt
  in.dt_s = cfg.world.dt_s;
  in.max_steps = cfg.world.max_steps;
  in.hover_w = costs.hover_power_w();
  in.max_fraction = cfg.compute.max_onboard_fraction;
  const auto T = static_cast<std::size_t>(in.tasks);
  const auto U = static_cast<std::size_t>(in.uavs);
  in.leg_energy.assign(T * T, 0.0);
  in.leg_time.assign(T * T, 0.0);
  for (int a = 0; a < in.tasks; ++a) {
    for (int m = 0; m < in.tasks; ++m) {
      if (a == m) continue;
      const double d = ev.leg_m(0, a, m);
      in.leg_energy[in.am(a, m)] = costs.flight_energy_j(d);
      in.leg_time[in.am(a, m)] = costs.flight_time_s(d);
    }
  }
  in.out_energy.resize(U * T);
  in.out_time.resize(U * T);
  in.home_energy.resize(U * T);
  in.home_time.resize(U * T);
  in.full_processing.resize(U * T);
  in.full_time.resize(U * T);
  double max_processing_time = 0.0;
  for (int i = 0; i < in.uavs; ++i) {
    for (int m = 0; m < in.tasks; ++m) {
      const double out = ev.leg_m(i, -1, m);
      const double home = ev.return_m(i, m);
      in.out_energy[in.im(i, m)] = costs.flight_energy_j(out);
      in.out_time[in.im(i, m)] = costs.flight_time_s(out);
      in.home_energy[in.im(i, m)] = costs.flight_energy_j(home);
      in.home_time[in.im(i, m)] = costs.flight_time_s(home);
      in.full_processing[in.im(i, m)] = costs.full_processing_energy_j(m, i);
      in.full_time[in.im(i, m)] = costs.full_load_flops(m) / costs.capacity_flops(i);
    }
  }
  for (int m = 0; m < in.tasks; ++m) {
    const auto& t = ev.scenario().tasks[static_cast<std::size_t>(m)];
    in.collect_energy.push_back(costs.collection_energy_j(m));
    in.collect_time.push_back(costs.collection_time_s(m));
    in.size.push_back(t.size_bytes);
    in.priority.push_back(t.priority);
  }
  // Processing time is P_compute-proportional to processing energy plus tau_m per task, so it can
  // bind only if the whole energy budget's time plus every task's overhead exceeds the horizon.
  max_processing_time =
      in.battery_process_j / cfg.compute.compute_power_w + in.tasks * cfg.compute.overhead_s;
  in.exact_processing = max_processing_time <= in.horizon_s;
  return in;
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

// The budgets and the big-M constants of the model.
struct Bounds {
  double b0 = 0.0;              // B_flight
  double bp = 0.0;              // B_process
  double one_step_hover = 0.0;  // the hover energy of one step, reserved by the mask
  // Big-M constants: each bounds how far its constraint's two sides can be apart when the arc
  // is not used.
  double big_time = 0.0;
  double big_energy = 0.0;
  double big_processing = 0.0;
};

Bounds bounds_of(const Instance& in) {
  Bounds b;
  b.b0 = in.battery_flight_j;
  b.bp = in.battery_process_j;
  b.one_step_hover = in.hover_w * in.dt_s;
  const double max_leg_energy = std::max(max_of(in.leg_energy), max_of(in.out_energy));
  const double max_leg_time = std::max(max_of(in.leg_time), max_of(in.out_time));
  const double max_collect_energy = max_of(in.collect_energy);
  const double max_collect_time = max_of(in.collect_time);
  b.big_time = in.horizon_s + max_leg_time + max_collect_time + max_of(in.home_time) + in.dt_s;
  b.big_energy =
      b.b0 + max_leg_energy + max_collect_energy + max_of(in.home_energy) + b.one_step_hover;
  b.big_processing = b.bp + max_of(in.full_processing);
  return b;
}

// The model's columns: [i * T + m] per UAV i and task m, at(i, a, m) per arc, [m] per task.
struct Columns {
  int tasks = 0;
  std::vector<int> x;      // UAV i collects task m (eqa)
  std::vector<int> s;      // i's route starts with m
  std::vector<int> l;      // i's route ends with m
  std::vector<int> p;      // onboard fraction of m on i
  std::vector<int> y;      // UAV i flies from task a to task m (x^i_mn of Eq. eqg); -1 if a == m
  std::vector<int> step;   // decision step after collecting m
  std::vector<int> hover;  // hover time before that decision
  std::vector<int> spent;  // flight energy spent by then
  std::vector<int> processed;  // processing energy spent by then
  std::vector<int> exhausted;  // processing budget used up at m (-1 unless exact_processing)

  [[nodiscard]] std::size_t at(int i, int a, int m) const {
    return static_cast<std::size_t>((i * tasks + a) * tasks + m);
  }
};

// CBC minimises: every objective coefficient below is that of -(sum v_m - alpha E_flight -
// beta E_process). The flight energy is linear in the arcs: legs, collections and hovers.
Columns add_columns(LinearModel& lp, const Instance& in, const config::ObjectiveParams& o,
                    const Bounds& b) {
  const int U = in.uavs;
  const int T = in.tasks;
  Columns c;
  c.tasks = T;
  c.x.resize(static_cast<std::size_t>(U * T));
  c.s.resize(c.x.size());
  c.l.resize(c.x.size());
  c.p.resize(c.x.size());
  for (int i = 0; i < U; ++i) {
    for (int m = 0; m < T; ++m) {
      const auto k = in.im(i, m);
      const auto mk = static_cast<std::size_t>(m);
      c.x[k] = lp.add_binary(-in.priority[mk] + o.alpha * in.collect_energy[mk]);
      c.s[k] = lp.add_binary(o.alpha * in.out_energy[k]);
      c.l[k] = lp.add_binary(o.alpha * in.home_energy[k]);
      // v_m = Pr_m (1 + p) and the processing energy p F_im.
      c.p[k] = lp.add_column(0.0, in.max_fraction,
                             -in.priority[mk] + o.beta * in.full_processing[k], false);
    }
  }
  c.y.assign(static_cast<std::size_t>(U * T * T), -1);
  for (int i = 0; i < U; ++i) {
    for (int a = 0; a < T; ++a) {
      for (int m = 0; m < T; ++m) {
        if (a != m) c.y[c.at(i, a, m)] = lp.add_binary(o.alpha * in.leg_energy[in.am(a, m)]);
      }
    }
  }
  const auto tasks = static_cast<std::size_t>(T);
  c.step.resize(tasks);
  c.hover.resize(tasks);
  c.spent.resize(tasks);
  c.processed.resize(tasks);
  c.exhausted.assign(tasks, -1);
  for (int m = 0; m < T; ++m) {
    const auto k = static_cast<std::size_t>(m);
    c.step[k] = lp.add_column(0.0, in.max_steps, 0.0, true);
    c.hover[k] = lp.add_column(0.0, in.dt_s, o.alpha * in.hover_w, false);
    c.spent[k] = lp.add_column(0.0, b.b0, 0.0, false);
    c.processed[k] = lp.add_column(0.0, b.bp + kWorldSlack, 0.0, false);
    if (in.exact_processing) c.exhausted[k] = lp.add_binary(0.0);
  }
  return c;
}

// The first leg of UAV i to task m (k = i * T + m), from the depot at t = 0.
void add_first_leg_rows(LinearModel& lp, const Instance& in, const Columns& c, const Bounds& b,
                        std::size_t k, std::size_t mk) {
  const double b0 = b.b0;
  const double one_step_hover = b.one_step_hover;
  const double big_time = b.big_time;
  const double big_energy = b.big_energy;
  const std::vector<int>& s = c.s;
  const std::vector<int>& step = c.step;
  const std::vector<int>& hover = c.hover;
  const std::vector<int>& spent = c.spent;
  // The first leg from the depot: its mask check is a constant (full budgets at t = 0).
  const double first_energy =
      in.out_energy[k] + in.collect_energy[mk] + in.home_energy[k] + one_step_hover;
  const double first_time = in.out_time[k] + in.collect_time[mk] + in.home_time[k] + in.dt_s;
  if (first_energy > b0 + kWorldSlack || first_time > in.horizon_s + kWorldSlack) {
    lp.fix_upper(s[k], 0.0);
  }
  // The decision after m is the first step boundary after the collection ends (world.cpp
  // advance()); the hover lasts until then (eqh: steps increase along a route, so no
  // subtour can close).
  const double leg_time = in.out_time[k] + in.collect_time[mk];
  lp.add_ge({{step[mk], in.dt_s}, {s[k], -big_time}}, leg_time - kWorldSlack - big_time);
  lp.add_ge({{hover[mk], 1.0}, {step[mk], -in.dt_s}, {s[k], -big_time}}, -leg_time - big_time);
  // (lim1) flight energy spent by that decision: leg, collection, hover.
  lp.add_ge({{spent[mk], 1.0}, {hover[mk], -in.hover_w}, {s[k], -big_energy}},
            in.out_energy[k] + in.collect_energy[mk] - big_energy);
}

// UAV i: flow conservation on its route (eqg), one route from and back to its depot, and its
// budgets (eqc-eqf, lim1-lim3).
void add_uav_rows(LinearModel& lp, const Instance& in, const Columns& c, const Bounds& b, int i) {
  const int T = in.tasks;
  const double b0 = b.b0;
  const double bp = b.bp;
  const double one_step_hover = b.one_step_hover;
  const std::vector<int>& x = c.x;
  const std::vector<int>& s = c.s;
  const std::vector<int>& l = c.l;
  const std::vector<int>& p = c.p;
  const std::vector<int>& y = c.y;
  const auto at = [&c](int uav, int from, int to) { return c.at(uav, from, to); };
  std::vector<Term> starts;
  std::vector<Term> balance;
  std::vector<Term> energy;  // (eqc)
  std::vector<Term> time;
  std::vector<Term> storage;  // (eqd, lim3)
  std::vector<Term> process;  // (eqf, lim2)
  std::vector<Term> process_time;
  for (int m = 0; m < T; ++m) {
    const auto k = in.im(i, m);
    const auto mk = static_cast<std::size_t>(m);
    starts.push_back({s[k], 1.0});
    balance.push_back({s[k], 1.0});
    balance.push_back({l[k], -1.0});
    // (eqg) flow conservation on UAV i's route.
    std::vector<Term> in_flow{{s[k], 1.0}, {x[k], -1.0}};
    std::vector<Term> out_flow{{l[k], 1.0}, {x[k], -1.0}};
    for (int a = 0; a < T; ++a) {
      if (a == m) continue;
      in_flow.push_back({y[at(i, a, m)], 1.0});
      out_flow.push_back({y[at(i, m, a)], 1.0});
      energy.push_back({y[at(i, a, m)], in.leg_energy[in.am(a, m)]});
      time.push_back({y[at(i, a, m)], in.leg_time[in.am(a, m)]});
    }
    lp.add_eq(in_flow, 0.0);
    lp.add_eq(out_flow, 0.0);
    // The route's legs and collections plus the one step of hover that the mask reserves
    // before the last task must fit the battery (the world's last check without the hovers,
    // which are >= 0: a relaxation here, made exact by the per-task chain below).
    energy.push_back({s[k], in.out_energy[k] + one_step_hover});
    energy.push_back({l[k], in.home_energy[k]});
    energy.push_back({x[k], in.collect_energy[mk]});
    time.push_back({s[k], in.out_time[k] + in.dt_s});
    time.push_back({l[k], in.home_time[k]});
    time.push_back({x[k], in.collect_time[mk]});
    storage.push_back({x[k], in.size[mk]});
    storage.push_back({p[k], -in.size[mk]});
    process.push_back({p[k], in.full_processing[k]});
    process_time.push_back({p[k], in.full_time[k]});
    lp.add_le({{p[k], 1.0}, {x[k], -in.max_fraction}}, 0.0);

    add_first_leg_rows(lp, in, c, b, k, mk);
  }
  lp.add_le(starts, 1.0);
  lp.add_eq(balance, 0.0);
  lp.add_le(energy, b0 + kWorldSlack);
  lp.add_le(time, in.horizon_s + kWorldSlack);
  lp.add_le(storage, in.storage_bytes + kWorldSlack);
  lp.add_le(process, bp + kWorldSlack);
  if (!in.exact_processing) lp.add_le(process_time, in.horizon_s);
}

// Task m: collected by at most one UAV (eqb, lim4), and its onboard processing.
void add_task_rows(LinearModel& lp, const Instance& in, const Columns& c, const Bounds& b, int m) {
  const int U = in.uavs;
  const double bp = b.bp;
  const double big_processing = b.big_processing;
  const std::vector<int>& x = c.x;
  const std::vector<int>& s = c.s;
  const std::vector<int>& p = c.p;
  const std::vector<int>& processed = c.processed;
  const std::vector<int>& exhausted = c.exhausted;
  const auto mk = static_cast<std::size_t>(m);
  // (eqb, lim4) each task collected by at most one UAV.
  std::vector<Term> assigned;
  std::vector<Term> first_lower{{processed[mk], 1.0}};
  std::vector<Term> first_upper{{processed[mk], 1.0}};
  for (int i = 0; i < U; ++i) {
    assigned.push_back({x[in.im(i, m)], 1.0});
    first_lower.push_back({p[in.im(i, m)], -in.full_processing[in.im(i, m)]});
    first_upper.push_back({p[in.im(i, m)], -in.full_processing[in.im(i, m)]});
  }
  lp.add_le(assigned, 1.0);
  // Processing energy spent by the decision after a route's first task is that task's.
  for (int i = 0; i < U; ++i) {
    first_lower.push_back({s[in.im(i, m)], -big_processing});
    first_upper.push_back({s[in.im(i, m)], big_processing});
  }
  lp.add_ge(first_lower, -big_processing);
  lp.add_le(first_upper, big_processing);
  if (in.exact_processing) {
    // The world processes when a collection ends the largest fraction the budget allows
    // (CostModel::affordable_fraction): p = max_fraction, or the budget is used up at m.
    for (int i = 0; i < U; ++i) {
      lp.add_ge({{p[in.im(i, m)], 1.0}, {x[in.im(i, m)], -in.max_fraction}, {exhausted[mk], 1.0}},
                0.0);
    }
    lp.add_ge({{processed[mk], 1.0}, {exhausted[mk], -bp}}, -kWorldSlack);
  }
}

// The arc a -> m: the chain of decision steps, energies and mask checks along it.
void add_arc_rows(LinearModel& lp, const Instance& in, const Columns& c, const Bounds& b, int a,
                  int m) {
  const int U = in.uavs;
  const double b0 = b.b0;
  const double one_step_hover = b.one_step_hover;
  const double big_time = b.big_time;
  const double big_energy = b.big_energy;
  const double big_processing = b.big_processing;
  const std::vector<int>& x = c.x;
  const std::vector<int>& p = c.p;
  const std::vector<int>& y = c.y;
  const std::vector<int>& step = c.step;
  const std::vector<int>& hover = c.hover;
  const std::vector<int>& spent = c.spent;
  const std::vector<int>& processed = c.processed;
  const auto at = [&c](int uav, int from, int to) { return c.at(uav, from, to); };
  const auto ak = static_cast<std::size_t>(a);
  const auto mk = static_cast<std::size_t>(m);
  std::vector<Term> arc;  // the arc a -> m is used by some UAV: sum_i y[i][a][m]
  arc.reserve(static_cast<std::size_t>(U));
  for (int i = 0; i < U; ++i) arc.push_back({y[at(i, a, m)], 1.0});
  const auto with = [&arc](std::vector<Term> terms, double big) {
    for (const Term& t : arc) terms.push_back({t.column, big});
    return terms;
  };
  if (a < m) {
    std::vector<Term> two_cycle = arc;
    for (int i = 0; i < U; ++i) two_cycle.push_back({y[at(i, m, a)], 1.0});
    lp.add_le(two_cycle, 1.0);
  }
  const double fly = in.leg_time[in.am(a, m)];
  const double leg_energy = in.leg_energy[in.am(a, m)];
  const double leg_time = fly + in.collect_time[mk];
  // Decision step and hover after m (eqh through the steps, MTZ-style).
  lp.add_ge(with({{step[mk], in.dt_s}, {step[ak], -in.dt_s}}, -big_time),
            leg_time - kWorldSlack - big_time);
  lp.add_ge(with({{hover[mk], 1.0}, {step[mk], -in.dt_s}, {step[ak], in.dt_s}}, -big_time),
            -leg_time - big_time);
  // (lim1) flight energy spent by the decision after m.
  lp.add_ge(with({{spent[mk], 1.0}, {spent[ak], -1.0}, {hover[mk], -in.hover_w}}, -big_energy),
            leg_energy + in.collect_energy[mk] - big_energy);
  // The world's mask check before m, taken at a: go, collect, hover one step and fly home
  // (to the depot of m's UAV) within the battery, and before the horizon.
  std::vector<Term> battery{{spent[ak], 1.0}};
  std::vector<Term> horizon{{step[ak], in.dt_s}};
  for (int i = 0; i < U; ++i) {
    battery.push_back({x[in.im(i, m)], in.home_energy[in.im(i, m)]});
    horizon.push_back({x[in.im(i, m)], in.home_time[in.im(i, m)]});
  }
  lp.add_le(with(battery, big_energy),
            b0 + kWorldSlack - leg_energy - in.collect_energy[mk] - one_step_hover + big_energy);
  lp.add_le(with(horizon, big_time), in.horizon_s + kWorldSlack - leg_time - in.dt_s + big_time);
  // Processing energy spent by the decision after m: a's plus m's (lim2).
  std::vector<Term> lower{{processed[mk], 1.0}, {processed[ak], -1.0}};
  std::vector<Term> upper{{processed[mk], 1.0}, {processed[ak], -1.0}};
  for (int i = 0; i < U; ++i) {
    lower.push_back({p[in.im(i, m)], -in.full_processing[in.im(i, m)]});
    upper.push_back({p[in.im(i, m)], -in.full_processing[in.im(i, m)]});
  }
  lp.add_ge(with(lower, -big_processing), -big_processing);
  lp.add_le(with(upper, big_processing), big_processing);
}

// Solves the model and reads the plan: each UAV's tasks in the order of their decision steps.
MilpResult solve_model(const LinearModel& lp, const Instance& in, const Columns& c,
                       double time_limit_s) {
  const int U = in.uavs;
  const int T = in.tasks;
  const std::vector<int>& x = c.x;
  const std::vector<int>& step = c.step;
  MilpResult result;
  result.formulation = MilpFormulation::kArcs;
  result.exact_processing = in.exact_processing;
  result.variables = lp.columns();
  result.constraints = lp.rows();
  const LinearModel::Solution solution = lp.solve(time_limit_s);
  result.nodes = solution.nodes;
  result.bound = -solution.bound;
  result.plan.routes.resize(static_cast<std::size_t>(U));
  if (!solution.has_solution) {
    result.status = MilpStatus::kNoSolution;
  } else {
    result.status = solution.optimal ? MilpStatus::kOptimal : MilpStatus::kTimeLimit;
    result.objective = -solution.objective;
    if (solution.optimal) result.bound = std::max(result.bound, result.objective);
    const auto value = [&](int column) {
      return solution.values[static_cast<std::size_t>(column)];
    };
    for (int i = 0; i < U; ++i) {
      std::vector<std::pair<double, int>> visits;
      for (int m = 0; m < T; ++m) {
        if (value(x[in.im(i, m)]) > kBinaryThreshold) {
          visits.emplace_back(value(step[static_cast<std::size_t>(m)]), m);
        }
      }
      std::sort(visits.begin(), visits.end());
      for (const auto& [when, m] : visits) {
        result.plan.routes[static_cast<std::size_t>(i)].push_back(m);
      }
    }
  }
  return result;
}

}  // namespace

MilpResult solve_arcs(const RouteEvaluator& ev, double time_limit_s) {
  const auto started = std::chrono::steady_clock::now();
  const Instance in = read_instance(ev);
  const Bounds b = bounds_of(in);
  LinearModel lp;
  const Columns c = add_columns(lp, in, ev.config().objective, b);
  // Per UAV: flow, one route from and back to its depot, budgets.
  for (int i = 0; i < in.uavs; ++i) add_uav_rows(lp, in, c, b, i);
  // Per task: assignment and processing.
  for (int m = 0; m < in.tasks; ++m) add_task_rows(lp, in, c, b, m);
  // Per arc between tasks: the chain of decision steps, energies and mask checks.
  for (int a = 0; a < in.tasks; ++a) {
    for (int m = 0; m < in.tasks; ++m) {
      if (a != m) add_arc_rows(lp, in, c, b, a, m);
    }
  }
  MilpResult result = solve_model(lp, in, c, time_limit_s);
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace couav::planners::milp
