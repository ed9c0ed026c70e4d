// What the MILP's sources share (private to couav::planners): the linear model that both
// formulations fill and that CBC solves (LinearModel, solved in milp.cpp, the only source that
// includes COIN-OR), the world's slack the rows are written against, and the two formulations of
// docs/PLANNERS.md — the compact arcs (milp_arcs.cpp) and the set packing over enumerated routes
// (milp_routes.cpp). MilpPlanner::solve (milp.cpp) checks the instance and picks one.
#pragma once

#include <limits>
#include <vector>

#include "couav/planners/milp.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "couav/world/feasibility.hpp"

namespace couav::planners::milp {

// The world's slack on its comparisons (world::kFeasibilitySlack): the model is as lenient as
// the world, never stricter, so every plan the world accepts is feasible for the model.
inline constexpr double kWorldSlack = world::kFeasibilitySlack;
inline constexpr double kBinaryThreshold = 0.5;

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

  // Solves with CBC's standard driver within `time_limit_s` (milp.cpp).
  [[nodiscard]] Solution solve(double time_limit_s) const;

 private:
  static constexpr double kInf = std::numeric_limits<double>::max();  // COIN_DBL_MAX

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

// The compact formulation: the paper's SMD-MTSP with three-index arcs (milp_arcs.cpp).
MilpResult solve_arcs(const RouteEvaluator& ev, double time_limit_s);
// The extended formulation: set packing over every feasible route (milp_routes.cpp).
MilpResult solve_routes(const RouteEvaluator& ev, double time_limit_s);

}  // namespace couav::planners::milp
