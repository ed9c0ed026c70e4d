// Tests of the classical planners (libs/planners): the route evaluator against the world's own
// execution, feasibility of GA and ALNS plans over many seeds, the two exact MILP formulations
// against each other, the MILP optimum against every method on small instances (with the
// heuristic's optimality gap), relative quality at the paper's scale, determinism and parameter
// checks. Iteration counts are caps, never clocks, so results do not depend on machine speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include "couav/planners/alns.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/planners/genetic.hpp"
#include "couav/planners/milp.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "couav/util/rng.hpp"
#include "couav/world/policy.hpp"

using couav::config::Config;
using couav::config::PlannerParams;
using couav::planners::AlnsGoal;
using couav::planners::AlnsPlanner;
using couav::planners::AlnsPolicy;
using couav::planners::GeneticPlanner;
using couav::planners::GeneticPolicy;
using couav::planners::MilpFormulation;
using couav::planners::MilpPlanner;
using couav::planners::MilpPolicy;
using couav::planners::MilpStatus;
using couav::planners::Plan;
using couav::planners::PlanFollowingPolicy;
using couav::planners::RouteEvaluator;
using couav::planners::RouteOutcome;
using couav::planners::RouteState;
using couav::world::InformationMode;
using couav::world::Policy;
using couav::world::UavPhase;
using couav::world::World;

namespace {

constexpr double kEnergyToleranceJ = 1e-6;
// Relative tolerance of objective comparisons: the world sums per task, the planners per route.
constexpr double kObjectiveTolerance = 1e-9;

bool at_least(double a, double b) {
  return a >= b - kObjectiveTolerance * std::max(1.0, std::abs(b));
}

// Follows a given plan (any plan, also one the mask will partly refuse).
class FixedPlanPolicy final : public PlanFollowingPolicy {
 public:
  explicit FixedPlanPolicy(Plan plan) : fixed_(std::move(plan)) {}
  [[nodiscard]] std::string name() const override { return "fixed"; }

 protected:
  Plan make_plan(const RouteEvaluator& /*evaluator*/, std::uint64_t /*seed*/) override {
    return fixed_;
  }

 private:
  Plan fixed_;
};

// Every task to a random UAV in a random order: far more than the batteries allow, so the
// world skips many planned tasks.
Plan overfull_plan(const RouteEvaluator& ev, std::uint64_t seed) {
  couav::util::Rng rng(seed, 99);
  std::vector<int> order(static_cast<std::size_t>(ev.num_tasks()));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  Plan plan;
  plan.routes.resize(static_cast<std::size_t>(ev.num_uavs()));
  for (int m : order) {
    plan.routes[rng.below(plan.routes.size())].push_back(m);
  }
  return plan;
}

PlannerParams quick_params() {
  PlannerParams p;
  p.heuristic_iterations = 60;
  p.ga_generations = 60;
  return p;
}

// Tasks claimed right now by a UAV flying to or collecting them (masked for everyone, global).
std::vector<std::uint8_t> claimed_tasks(const World& world) {
  std::vector<std::uint8_t> claimed(static_cast<std::size_t>(world.scenario().num_tasks()), 0);
  for (const auto& u : world.uavs()) {
    if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
      claimed[static_cast<std::size_t>(u.target_task)] = 1;
    }
  }
  return claimed;
}

// Plays `plan` in the world and checks, at every decision of every UAV, that the evaluator's
// state after the tasks that UAV has collected equals the world's, and that the evaluator's mask
// rule gives the world's mask for every task not taken by someone; at the end, that every UAV
// collected exactly the tasks RouteEvaluator::follow predicts, with its energies and fractions.
void check_plan_in_world(World& world, std::uint64_t seed, const Plan& plan) {
  world.reset(seed);
  const RouteEvaluator ev(world);
  std::vector<RouteOutcome> predicted;
  int predicted_skips = 0;
  for (int u = 0; u < ev.num_uavs(); ++u) {
    predicted.push_back(ev.follow(u, plan.routes[static_cast<std::size_t>(u)]));
    predicted_skips += predicted.back().skipped;
  }
  FixedPlanPolicy policy(plan);
  policy.begin_round(world, seed);
  std::vector<RouteState> tracked;
  std::vector<int> advanced(static_cast<std::size_t>(ev.num_uavs()), 0);
  for (int u = 0; u < ev.num_uavs(); ++u) tracked.push_back(ev.start(u));
  std::vector<couav::world::Action> actions;
  while (!world.done()) {
    const auto claimed = claimed_tasks(world);
    for (const auto& obs : world.observations()) {
      for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
        const int u = obs.deciding_uavs[i];
        const auto& uav = world.uavs()[static_cast<std::size_t>(u)];
        RouteState& s = tracked[static_cast<std::size_t>(u)];
        int& done = advanced[static_cast<std::size_t>(u)];
        const auto& collected = predicted[static_cast<std::size_t>(u)].collected;
        ASSERT_LE(uav.tasks_collected, static_cast<int>(collected.size())) << "UAV " << u;
        for (; done < uav.tasks_collected; ++done) {
          ev.visit(u, s, collected[static_cast<std::size_t>(done)]);
        }
        ASSERT_EQ(s.step, world.step_index()) << "UAV " << u << " seed " << seed;
        ASSERT_NEAR(s.battery_flight_j, uav.battery_flight_j, kEnergyToleranceJ) << "UAV " << u;
        ASSERT_EQ(s.battery_process_j, uav.battery_process_j) << "UAV " << u;
        ASSERT_EQ(s.storage_free_bytes, uav.storage_free_bytes) << "UAV " << u;
        ASSERT_EQ(s.processing_time_left_s, uav.processing_time_left_s) << "UAV " << u;
        for (int m = 0; m < ev.num_tasks(); ++m) {
          if (world.collector_of(m) >= 0 || claimed[static_cast<std::size_t>(m)] != 0) continue;
          ASSERT_EQ(obs.masks[i][static_cast<std::size_t>(m)] != 0, ev.can_visit(u, s, m))
              << "UAV " << u << " task " << m << " step " << world.step_index() << " seed " << seed;
        }
      }
    }
    actions.clear();
    policy.act(world, actions);
    world.step(actions);
  }
  double planned = 0.0;
  for (int u = 0; u < ev.num_uavs(); ++u) {
    const RouteOutcome& out = predicted[static_cast<std::size_t>(u)];
    const auto& uav = world.uavs()[static_cast<std::size_t>(u)];
    std::set<int> got;
    for (int m = 0; m < ev.num_tasks(); ++m) {
      if (world.collector_of(m) == u) got.insert(m);
    }
    EXPECT_EQ(got, std::set<int>(out.collected.begin(), out.collected.end())) << "UAV " << u;
    for (std::size_t k = 0; k < out.collected.size(); ++k) {
      EXPECT_DOUBLE_EQ(world.processed_fraction(out.collected[k]), out.fractions[k]);
    }
    EXPECT_EQ(uav.phase, UavPhase::kLanded) << "UAV " << u;
    EXPECT_NEAR(uav.flight_energy_j, out.flight_energy_j, kEnergyToleranceJ) << "UAV " << u;
    EXPECT_NEAR(uav.processing_energy_j, out.processing_energy_j, kEnergyToleranceJ);
    planned += out.objective;
  }
  EXPECT_EQ(policy.skipped(), predicted_skips);
  EXPECT_NEAR(world.metrics().objective, planned, kObjectiveTolerance * std::abs(planned));
  // The reward too, though it is not a sum over routes (each collection is paid the global
  // collection rate at its end, in the world's (step, UAV) order).
  const double reward = ev.reward(plan);
  EXPECT_GT(std::abs(reward), 0.0);
  EXPECT_NEAR(world.metrics().total_reward, reward, kObjectiveTolerance * std::abs(reward))
      << "seed " << seed;
}

TEST(RouteEvaluator, ReproducesTheWorldsAccountingDecisionByDecision) {
  for (const int tasks : {110, 170}) {
    Config cfg;
    cfg.world.num_tasks = tasks;
    World world(cfg, {.information = InformationMode::kGlobal});
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      world.reset(seed);
      const RouteEvaluator ev(world);
      const std::vector<Plan> plans = {
          AlnsPlanner(quick_params()).plan(ev, seed),
          AlnsPlanner(quick_params(), AlnsGoal::kReward).plan(ev, seed),
          GeneticPlanner(quick_params()).plan(ev, seed), overfull_plan(ev, seed)};
      for (const Plan& plan : plans) {
        check_plan_in_world(world, seed, plan);
        if (::testing::Test::HasFatalFailure()) return;
      }
    }
  }
}

TEST(RouteEvaluator, OverfullPlansAreRepairedByTheMask) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(std::uint64_t{5});
  const RouteEvaluator ev(world);
  const Plan plan = overfull_plan(ev, 5);
  const Plan kept = ev.repaired(plan);
  int planned = 0;
  int collected = 0;
  for (std::size_t u = 0; u < plan.routes.size(); ++u) {
    planned += static_cast<int>(plan.routes[u].size());
    collected += static_cast<int>(kept.routes[u].size());
    EXPECT_EQ(ev.follow(static_cast<int>(u), kept.routes[u]).skipped, 0);
  }
  EXPECT_EQ(planned, cfg.world.num_tasks);
  EXPECT_LT(collected, planned) << "the batteries cannot hold every task";
  EXPECT_GT(collected, 0);
  EXPECT_DOUBLE_EQ(ev.objective(kept), ev.objective(plan));
}

// Round invariants for a planner: nobody ever runs a battery negative or overflows storage,
// every UAV lands at its station, no planned task is masked, and the world scores the plan as
// planned.
void check_feasible_rounds(PlanFollowingPolicy& policy, int tasks, int seeds) {
  Config cfg;
  cfg.world.num_tasks = tasks;
  World world(cfg, {.information = policy.information()});
  std::vector<couav::world::Action> actions;
  for (int seed = 1; seed <= seeds; ++seed) {
    world.reset(static_cast<std::uint64_t>(seed));
    policy.begin_round(world, static_cast<std::uint64_t>(seed));
    while (!world.done()) {
      actions.clear();
      policy.act(world, actions);
      world.step(actions);
      for (const auto& uav : world.uavs()) {
        ASSERT_GE(uav.battery_flight_j, 0.0) << policy.name() << " seed " << seed;
        ASSERT_GE(uav.battery_process_j, -1e-9) << policy.name() << " seed " << seed;
        ASSERT_GE(uav.storage_free_bytes, -1e-9) << policy.name() << " seed " << seed;
      }
    }
    const auto& scenario = world.scenario();
    for (const auto& uav : world.uavs()) {
      EXPECT_EQ(uav.phase, UavPhase::kLanded) << policy.name() << " seed " << seed;
      EXPECT_EQ(uav.position, scenario.stations[static_cast<std::size_t>(uav.station)].position);
    }
    EXPECT_EQ(policy.skipped(), 0) << policy.name() << " seed " << seed;
    const double objective = world.metrics().objective;
    EXPECT_NEAR(objective, policy.planned_objective(), kObjectiveTolerance * objective)
        << policy.name() << " seed " << seed;
  }
}

// The plans' feasibility comes from the evaluator, not from the search effort, so the sweep
// uses short searches (60 iterations / generations) to cover many seeds quickly.
TEST(Planners, GeneticPlansAreFeasibleOverManySeeds) {
  GeneticPolicy ga(quick_params());
  check_feasible_rounds(ga, 110, 30);
  check_feasible_rounds(ga, 170, 30);
}

TEST(Planners, AlnsPlansAreFeasibleOverManySeeds) {
  AlnsPolicy alns(quick_params());
  check_feasible_rounds(alns, 110, 30);
  check_feasible_rounds(alns, 170, 30);
}

// Small instances: one UAV per station (4 UAVs), a few tasks.
Config small_instance(int tasks, double battery_flight_j) {
  Config cfg;
  cfg.world.uavs_per_station = 1;
  cfg.world.num_tasks = tasks;
  cfg.uav.battery_flight_j = battery_flight_j;
  return cfg;
}

TEST(Milp, CompactAndRouteFormulationsAgreeOnTinyInstances) {
  struct Case {
    int tasks;
    double battery;
    std::uint64_t seed;
  };
  for (const Case c : {Case{6, 25e3, 1}, Case{6, 25e3, 2}, Case{6, 25e3, 3}, Case{4, 55e3, 1}}) {
    Config cfg = small_instance(c.tasks, c.battery);
    World world(cfg, {.information = InformationMode::kGlobal});
    world.reset(c.seed);
    const RouteEvaluator ev(world);
    const auto routes = MilpPlanner(cfg.planners, MilpFormulation::kRoutes).solve(ev);
    const auto arcs = MilpPlanner(cfg.planners, MilpFormulation::kArcs).solve(ev);
    ASSERT_EQ(routes.status, MilpStatus::kOptimal);
    ASSERT_EQ(arcs.status, MilpStatus::kOptimal) << "seed " << c.seed;
    EXPECT_TRUE(arcs.exact_processing);
    EXPECT_NEAR(arcs.objective, routes.objective, 1e-6 * routes.objective) << "seed " << c.seed;
    // Both plans score in the world what their MILP says.
    EXPECT_NEAR(ev.objective(routes.plan), routes.objective, 1e-9 * routes.objective);
    EXPECT_NEAR(ev.objective(arcs.plan), arcs.objective, 1e-6 * arcs.objective);
  }
}

struct MethodObjectives {
  double rnd, greedy, ga, alns, milp;
};

// Every method on one small instance, scored by the world; the MILP checked optimal.
MethodObjectives run_methods(const Config& cfg, std::uint64_t seed) {
  World world(cfg, {.information = InformationMode::kGlobal});
  couav::planners::RandomPolicy rnd;
  couav::planners::GreedyPolicy greedy;
  GeneticPolicy ga;
  AlnsPolicy alns;
  MilpPolicy milp;
  MethodObjectives o{};
  o.rnd = couav::world::run_round(world, rnd, seed).objective;
  o.greedy = couav::world::run_round(world, greedy, seed).objective;
  o.ga = couav::world::run_round(world, ga, seed).objective;
  o.alns = couav::world::run_round(world, alns, seed).objective;
  const double executed = couav::world::run_round(world, milp, seed).objective;
  EXPECT_EQ(milp.result().status, MilpStatus::kOptimal) << "seed " << seed;
  EXPECT_NEAR(executed, milp.result().objective, kObjectiveTolerance * executed)
      << "the MILP's plan scores in the world what the MILP says";
  o.milp = milp.result().bound;
  return o;
}

// The gap-table instances of docs/PLANNERS.md (bench/planners_gaps.cpp prints the table).
TEST(Milp, OptimumBoundsEveryMethodAndTheHeuristicIsWithinTwoPercent) {
  for (const double battery : {35e3, 55e3}) {
    const Config cfg = small_instance(12, battery);
    double gap_sum = 0.0;
    int instances = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const MethodObjectives o = run_methods(cfg, seed);
      for (const double method : {o.rnd, o.greedy, o.ga, o.alns}) {
        EXPECT_TRUE(at_least(o.milp, method))
            << "MILP " << o.milp << " below a method's " << method << ", seed " << seed;
      }
      gap_sum += 100.0 * (o.milp - o.alns) / o.milp;
      ++instances;
    }
    const double mean_gap = gap_sum / instances;
    RecordProperty(battery < 50e3 ? "alns_gap_selective_percent" : "alns_gap_default_percent",
                   std::to_string(mean_gap));
    EXPECT_LE(mean_gap, 2.0) << "B_flight " << battery;
  }
}

TEST(Planners, HeuristicBeatsGreedyAndGaWhichBeatsRandomAtTheDefaultScale) {
  Config cfg;  // 16 UAVs, 110 tasks
  World world(cfg, {.information = InformationMode::kGlobal});
  couav::planners::RandomPolicy rnd;
  couav::planners::GreedyPolicy greedy;
  GeneticPolicy ga;
  AlnsPolicy alns;
  double sum_rnd = 0.0;
  double sum_greedy = 0.0;
  double sum_ga = 0.0;
  double sum_alns = 0.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    sum_rnd += couav::world::run_round(world, rnd, seed).objective;
    sum_greedy += couav::world::run_round(world, greedy, seed).objective;
    sum_ga += couav::world::run_round(world, ga, seed).objective;
    sum_alns += couav::world::run_round(world, alns, seed).objective;
  }
  EXPECT_GT(sum_alns, sum_greedy);
  EXPECT_GT(sum_alns, sum_ga);
  EXPECT_GT(sum_ga, sum_rnd);
}

// The reward-optimising ALNS, with the same iteration budget, earns more reward than the §IV
// ALNS, whose plans it starts from, and its reported value is the world's reward.
TEST(Planners, RewardGoalAlnsEarnsMoreRewardThanTheObjectiveOne) {
  Config cfg;  // 16 UAVs, 110 tasks
  World world(cfg, {.information = InformationMode::kGlobal});
  AlnsPolicy objective;
  AlnsPolicy reward(AlnsGoal::kReward);
  EXPECT_EQ(reward.name(), "ALNS-reward");
  double sum_objective = 0.0;
  double sum_reward = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    sum_objective += couav::world::run_round(world, objective, seed).total_reward;
    const double earned = couav::world::run_round(world, reward, seed).total_reward;
    EXPECT_NEAR(reward.statistics().best_value, earned, 1e-9 * std::abs(earned));
    sum_reward += earned;
  }
  EXPECT_GT(sum_reward, sum_objective);
}

TEST(Planners, SameSeedSamePlan) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(std::uint64_t{3});
  const RouteEvaluator ev(world);
  const PlannerParams p = quick_params();
  EXPECT_EQ(AlnsPlanner(p).plan(ev, 7).routes, AlnsPlanner(p).plan(ev, 7).routes);
  EXPECT_EQ(GeneticPlanner(p).plan(ev, 7).routes, GeneticPlanner(p).plan(ev, 7).routes);
  EXPECT_NE(GeneticPlanner(p).plan(ev, 7).routes, GeneticPlanner(p).plan(ev, 8).routes);
}

TEST(Planners, IterationCapBindsUnlessTheClockStopsFirst) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(std::uint64_t{2});
  const RouteEvaluator ev(world);
  PlannerParams p = quick_params();
  couav::planners::AlnsStatistics stats;
  (void)AlnsPlanner(p).plan(ev, 1, &stats);
  EXPECT_EQ(stats.iterations, p.heuristic_iterations);
  EXPECT_GE(stats.best_objective, stats.local_search_objective);
  EXPECT_GE(stats.local_search_objective, stats.construction_objective);
  p.heuristic_time_limit_s = 1e-9;  // spent before the first iteration
  (void)AlnsPlanner(p).plan(ev, 1, &stats);
  EXPECT_EQ(stats.iterations, 0);
  EXPECT_DOUBLE_EQ(stats.best_objective, stats.local_search_objective);
}

TEST(Planners, InconsistentParametersAreRejectedByName) {
  PlannerParams p;
  p.ga_tournament_size = p.ga_population + 1;
  EXPECT_THROW(
      {
        try {
          GeneticPlanner{p};
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("planners.ga_tournament_size"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  p = PlannerParams{};
  p.ga_elites = p.ga_population;
  EXPECT_THROW(GeneticPlanner{p}, std::invalid_argument);
  p = PlannerParams{};
  p.heuristic_destroy_min_fraction = 0.5;
  p.heuristic_destroy_max_fraction = 0.2;
  EXPECT_THROW(AlnsPlanner{p}, std::invalid_argument);

  Config cfg;  // 110 tasks: beyond planners.milp_max_tasks
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(std::uint64_t{1});
  EXPECT_THROW((void)MilpPlanner(cfg.planners).solve(RouteEvaluator(world)), std::invalid_argument);
  Config nonlinear = small_instance(5, 55e3);
  nonlinear.objective.value_exponent = 2.0;
  World small(nonlinear, {.information = InformationMode::kGlobal});
  small.reset(std::uint64_t{1});
  EXPECT_THROW((void)MilpPlanner(nonlinear.planners).solve(RouteEvaluator(small)),
               std::invalid_argument);
}

TEST(Planners, EveryPlannerSpeaksThePolicyInterfaceWithGlobalInformation) {
  std::vector<std::unique_ptr<Policy>> policies;
  policies.push_back(std::make_unique<GeneticPolicy>(quick_params()));
  policies.push_back(std::make_unique<AlnsPolicy>(quick_params()));
  policies.push_back(std::make_unique<MilpPolicy>());
  const Config cfg = small_instance(8, 55e3);
  World world(cfg, {.information = InformationMode::kGlobal});
  for (auto& policy : policies) {
    EXPECT_EQ(policy->information(), InformationMode::kGlobal) << policy->name();
    const auto m = couav::world::run_round(world, *policy, 4);
    EXPECT_GT(m.tasks_collected, 0) << policy->name();
    EXPECT_TRUE(world.done());
  }
}

}  // namespace
