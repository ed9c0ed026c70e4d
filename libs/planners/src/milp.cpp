// The MILP's entry points (MilpPlanner, MilpPolicy, milp.hpp) and its solver: the linear model
// of either formulation (milp_model.hpp) handed to COIN-OR CBC, the only source that includes
// it. MilpPlanner::solve checks that the instance fits the model and picks the formulation.
#include "couav/planners/milp.hpp"

#include <cstddef>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

// COIN-OR headers come from PkgConfig::CBC, an imported target, so they are system headers and
// their warnings stay out of the build.
#include <CbcModel.hpp>
#include <CbcSolver.hpp>
#include <OsiClpSolverInterface.hpp>

#include "milp_model.hpp"

namespace couav::planners {

std::string to_string(MilpStatus status) {
  switch (status) {
    case MilpStatus::kOptimal: return "optimal";
    case MilpStatus::kTimeLimit: return "time_limit";
    case MilpStatus::kNoSolution: return "no_solution";
  }
  return "unknown";
}

namespace milp {
namespace {

int no_callback(CbcModel* /*model*/, int /*where*/) { return 0; }

}  // namespace

LinearModel::Solution LinearModel::solve(double time_limit_s) const {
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

}  // namespace milp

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
  return formulation_ == MilpFormulation::kRoutes
             ? milp::solve_routes(ev, params_.milp_time_limit_s)
             : milp::solve_arcs(ev, params_.milp_time_limit_s);
}

Plan MilpPolicy::make_plan(const RouteEvaluator& evaluator, std::uint64_t /*seed*/) {
  result_ =
      MilpPlanner(params_.value_or(evaluator.config().planners), formulation_).solve(evaluator);
  return result_.plan;
}

}  // namespace couav::planners
