#include "couav/planners/milp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

// COIN-OR headers come from PkgConfig::CBC, an imported target, so they are system headers and
// their warnings stay out of the build.
#include <CbcModel.hpp>
#include <CbcSolver.hpp>
#include <OsiClpSolverInterface.hpp>

#include "couav/world/feasibility.hpp"

namespace couav::planners {

std::string to_string(MilpStatus status) {
  switch (status) {
    case MilpStatus::kOptimal: return "optimal";
    case MilpStatus::kTimeLimit: return "time_limit";
    case MilpStatus::kNoSolution: return "no_solution";
  }
  return "unknown";
}

namespace {

// The world's slack on its comparisons (world.cpp kSlack): the model is as lenient as the
// world, never stricter, so every plan the world accepts is feasible for the model.
constexpr double kWorldSlack = world::kFeasibilitySlack;
constexpr double kBinaryThreshold = 0.5;

struct Term {
  int column;
  double coefficient;
};

// A MILP in the form  min c'x  s.t.  lo <= A x <= hi,  l <= x <= u,  some x integer.
class LinearModel {
 public:
  int add_column(double lower, double upper, double cost, bool integer) {
    lower_.push_back(lower);
    upper_.push_back(upper);
    cost_.push_back(cost);
    integer_.push_back(integer);
    return static_cast<int>(cost_.size()) - 1;
  }
  int add_binary(double cost) { return add_column(0.0, 1.0, cost, true); }
  void fix_upper(int column, double upper) { upper_[static_cast<std::size_t>(column)] = upper; }
  void add_row(double lower, const std::vector<Term>& terms, double upper) {
    const auto row = static_cast<int>(row_lower_.size());
    for (const Term& t : terms) {
      if (t.coefficient != 0.0) triplets_.push_back({row, t.column, t.coefficient});
    }
    row_lower_.push_back(lower);
    row_upper_.push_back(upper);
  }
  void add_le(const std::vector<Term>& terms, double upper) { add_row(-kInf, terms, upper); }
  void add_ge(const std::vector<Term>& terms, double lower) { add_row(lower, terms, kInf); }
  void add_eq(const std::vector<Term>& terms, double value) { add_row(value, terms, value); }

  [[nodiscard]] int columns() const { return static_cast<int>(cost_.size()); }
  [[nodiscard]] int rows() const { return static_cast<int>(row_lower_.size()); }

  struct Solution {
    bool has_solution = false;
    bool optimal = false;
    bool time_limit = false;
    double objective = 0.0;  // of the minimisation
    double bound = 0.0;
    int nodes = 0;
    std::vector<double> values;
  };

  Solution solve(double time_limit_s) const {
    // Column-major copy of the triplets.
    const auto n = static_cast<std::size_t>(columns());
    std::vector<int> count(n, 0);
    for (const Triplet& t : triplets_) ++count[static_cast<std::size_t>(t.column)];
    std::vector<CoinBigIndex> start(n + 1, 0);
    for (std::size_t j = 0; j < n; ++j) start[j + 1] = start[j] + count[j];
    std::vector<int> index(triplets_.size());
    std::vector<double> value(triplets_.size());
    std::vector<CoinBigIndex> fill(start.begin(), start.end() - 1);
    for (const Triplet& t : triplets_) {
      const auto at = static_cast<std::size_t>(fill[static_cast<std::size_t>(t.column)]++);
      index[at] = t.row;
      value[at] = t.coefficient;
    }
    OsiClpSolverInterface solver;
    solver.messageHandler()->setLogLevel(0);
    solver.loadProblem(columns(), rows(), start.data(), index.data(), value.data(), lower_.data(),
                       upper_.data(), cost_.data(), row_lower_.data(), row_upper_.data());
    for (std::size_t j = 0; j < n; ++j) {
      if (integer_[j]) solver.setInteger(static_cast<int>(j));
    }
    CbcModel model(solver);
    CbcSolverUsefulData data;
    data.noPrinting_ = true;
    data.useSignalHandler_ = false;
    CbcMain0(model, data);
    // CBC's standard driver: presolve, cuts, primal heuristics, branch and bound; one thread,
    // so the result does not depend on scheduling. The proven gap is closed to zero.
    const std::string seconds = std::to_string(time_limit_s);
    const char* argv[] = {"couav-milp",    "-log",      "0",    "-sec",
                          seconds.c_str(), "-ratioGap", "0",    "-allowableGap",
                          "1e-9",          "-solve",    "-quit"};
    CbcMain1(static_cast<int>(std::size(argv)), argv, model, no_callback, data);
    Solution out;
    out.nodes = model.getNodeCount();
    out.bound = model.getBestPossibleObjValue();
    out.time_limit = model.isSecondsLimitReached();
    if (model.bestSolution() != nullptr) {
      out.has_solution = true;
      out.optimal = model.isProvenOptimal();
      out.objective = model.getObjValue();
      out.values.assign(model.bestSolution(), model.bestSolution() + model.getNumCols());
    }
    return out;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::max();  // COIN_DBL_MAX
  static int no_callback(CbcModel* /*model*/, int /*where*/) { return 0; }

  struct Triplet {
    int row;
    int column;
    double coefficient;
  };
  std::vector<double> lower_;
  std::vector<double> upper_;
  std::vector<double> cost_;
  std::vector<bool> integer_;
  std::vector<double> row_lower_;
  std::vector<double> row_upper_;
  std::vector<Triplet> triplets_;
};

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

// The compact formulation: the paper's SMD-MTSP with three-index arcs (docs/PLANNERS.md).
MilpResult solve_arcs(const RouteEvaluator& ev, double time_limit_s) {
  const auto started = std::chrono::steady_clock::now();
  const Instance in = read_instance(ev);
  const int U = in.uavs;
  const int T = in.tasks;
  const auto& o = ev.config().objective;
  const double b0 = in.battery_flight_j;
  const double bp = in.battery_process_j;
  const double one_step_hover = in.hover_w * in.dt_s;

  // Big-M constants: each bounds how far its constraint's two sides can be apart when the arc
  // is not used.
  const double max_leg_energy = std::max(max_of(in.leg_energy), max_of(in.out_energy));
  const double max_leg_time = std::max(max_of(in.leg_time), max_of(in.out_time));
  const double max_collect_energy = max_of(in.collect_energy);
  const double max_collect_time = max_of(in.collect_time);
  const double big_time =
      in.horizon_s + max_leg_time + max_collect_time + max_of(in.home_time) + in.dt_s;
  const double big_energy =
      b0 + max_leg_energy + max_collect_energy + max_of(in.home_energy) + one_step_hover;
  const double big_processing = bp + max_of(in.full_processing);

  LinearModel lp;
  // CBC minimises: every objective coefficient below is that of -(sum v_m - alpha E_flight -
  // beta E_process). The flight energy is linear in the arcs: legs, collections and hovers.
  const auto at = [T](int i, int a, int m) {
    return static_cast<std::size_t>((i * T + a) * T + m);
  };
  std::vector<int> x(static_cast<std::size_t>(U * T));  // UAV i collects task m (eqa)
  std::vector<int> s(x.size());                         // i's route starts with m
  std::vector<int> l(x.size());                         // i's route ends with m
  std::vector<int> p(x.size());                         // onboard fraction of m on i
  for (int i = 0; i < U; ++i) {
    for (int m = 0; m < T; ++m) {
      const auto k = in.im(i, m);
      const auto mk = static_cast<std::size_t>(m);
      x[k] = lp.add_binary(-in.priority[mk] + o.alpha * in.collect_energy[mk]);
      s[k] = lp.add_binary(o.alpha * in.out_energy[k]);
      l[k] = lp.add_binary(o.alpha * in.home_energy[k]);
      // v_m = Pr_m (1 + p) and the processing energy p F_im.
      p[k] = lp.add_column(0.0, in.max_fraction, -in.priority[mk] + o.beta * in.full_processing[k],
                           false);
    }
  }
  // y[i][a][m]: UAV i flies from task a to task m (x^i_mn of Eq. eqg).
  std::vector<int> y(static_cast<std::size_t>(U * T * T), -1);
  for (int i = 0; i < U; ++i) {
    for (int a = 0; a < T; ++a) {
      for (int m = 0; m < T; ++m) {
        if (a != m) y[at(i, a, m)] = lp.add_binary(o.alpha * in.leg_energy[in.am(a, m)]);
      }
    }
  }
  std::vector<int> step(static_cast<std::size_t>(T));  // decision step after collecting m
  std::vector<int> hover(step.size());                 // hover time before that decision
  std::vector<int> spent(step.size());                 // flight energy spent by then
  std::vector<int> processed(step.size());             // processing energy spent by then
  std::vector<int> exhausted(step.size(), -1);         // processing budget used up at m
  for (int m = 0; m < T; ++m) {
    const auto k = static_cast<std::size_t>(m);
    step[k] = lp.add_column(0.0, in.max_steps, 0.0, true);
    hover[k] = lp.add_column(0.0, in.dt_s, o.alpha * in.hover_w, false);
    spent[k] = lp.add_column(0.0, b0, 0.0, false);
    processed[k] = lp.add_column(0.0, bp + kWorldSlack, 0.0, false);
    if (in.exact_processing) exhausted[k] = lp.add_binary(0.0);
  }

  // --- Per UAV: flow, one route from and back to its depot, budgets --------------------------
  for (int i = 0; i < U; ++i) {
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
    lp.add_le(starts, 1.0);
    lp.add_eq(balance, 0.0);
    lp.add_le(energy, b0 + kWorldSlack);
    lp.add_le(time, in.horizon_s + kWorldSlack);
    lp.add_le(storage, in.storage_bytes + kWorldSlack);
    lp.add_le(process, bp + kWorldSlack);
    if (!in.exact_processing) lp.add_le(process_time, in.horizon_s);
  }

  // --- Per task: assignment and processing --------------------------------------------------
  for (int m = 0; m < T; ++m) {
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

  // --- Per arc between tasks: the chain of decision steps, energies and mask checks ----------
  for (int a = 0; a < T; ++a) {
    const auto ak = static_cast<std::size_t>(a);
    for (int m = 0; m < T; ++m) {
      if (a == m) continue;
      const auto mk = static_cast<std::size_t>(m);
      std::vector<Term> arc;  // the arc a -> m is used by some UAV: sum_i y[i][a][m]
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
      lp.add_le(with(battery, big_energy), b0 + kWorldSlack - leg_energy - in.collect_energy[mk] -
                                               one_step_hover + big_energy);
      lp.add_le(with(horizon, big_time),
                in.horizon_s + kWorldSlack - leg_time - in.dt_s + big_time);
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
  }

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
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

// --- The extended formulation: set packing over every feasible route ------------------------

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
  if (result.status == MilpStatus::kOptimal)
    result.bound = std::max(result.bound, result.objective);
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace

std::string to_string(MilpFormulation formulation) {
  return formulation == MilpFormulation::kRoutes ? "routes" : "arcs";
}

MilpResult MilpPlanner::solve(const RouteEvaluator& ev) const {
  if (ev.num_tasks() > params_.milp_max_tasks) {
    throw std::invalid_argument("MILP: " + std::to_string(ev.num_tasks()) +
                                " tasks exceed planners.milp_max_tasks (" +
                                std::to_string(params_.milp_max_tasks) + ")");
  }
  if (ev.num_tasks() > 63) throw std::invalid_argument("MILP: at most 63 tasks");
  if (ev.config().objective.value_exponent != 1.0) {
    throw std::invalid_argument(
        "MILP: objective.value_exponent must be 1 (v_m = Pr_m (1 + p_m) linear in p)");
  }
  return formulation_ == MilpFormulation::kRoutes ? solve_routes(ev, params_.milp_time_limit_s)
                                                  : solve_arcs(ev, params_.milp_time_limit_s);
}

Plan MilpPolicy::make_plan(const RouteEvaluator& evaluator, std::uint64_t /*seed*/) {
  result_ =
      MilpPlanner(params_.value_or(evaluator.config().planners), formulation_).solve(evaluator);
  return result_.plan;
}

}  // namespace couav::planners
