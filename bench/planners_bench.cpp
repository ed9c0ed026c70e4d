// Benchmarks of the classical planners at the paper's largest scale (16 UAVs, 170 tasks): one
// round's plan by the ALNS heuristic and by the GA with the default parameters (the cost of
// PlanFollowingPolicy::begin_round: evaluator tables plus the search), one route evaluation, and
// the exact MILP on a small instance. Each is timed in pairs against the fixed reference kernel
// of bench/support/pairs.hpp and counted under callgrind for the regression gate.
#include <memory>
#include <vector>

#include "couav/planners/alns.hpp"
#include "couav/planners/genetic.hpp"
#include "couav/planners/milp.hpp"
#include "couav/planners/route_evaluator.hpp"
#include "couav/world/policy.hpp"
#include "support/pairs.hpp"

namespace {

using couav::bench::Kernel;
using couav::bench::Meter;
using couav::world::InformationMode;
using couav::world::World;

couav::config::Config config_with(int tasks) {
  couav::config::Config cfg;
  cfg.world.num_tasks = tasks;
  return cfg;
}

// Plans rounds of 8 fixed scenarios in turn, the turn going on from call to call (world reset
// not timed).
template <class PolicyType>
Kernel plan_rounds(const std::string& name, int tasks, int counted) {
  const auto cfg = config_with(tasks);
  auto world = std::make_shared<World>(
      cfg, couav::world::WorldOptions{.information = InformationMode::kGlobal});
  auto scenarios = std::make_shared<std::vector<couav::world::Scenario>>();
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    scenarios->push_back(couav::world::generate_scenario(cfg, seed));
  }
  auto policy = std::make_shared<PolicyType>();
  return {name + "/" + std::to_string(tasks),
          "one round's plan, 16 UAVs, " + std::to_string(tasks) + " tasks (scenarios 1-8)",
          [world, scenarios, policy, next = std::make_shared<std::size_t>(0)](Meter& meter, int n) {
            for (int k = 0; k < n; ++k) {
              const auto s = (*next)++ % scenarios->size();
              world->reset((*scenarios)[s]);
              meter.start();
              policy->begin_round(*world, s + 1);
              meter.stop();
            }
          },
          counted};
}

// One UAV's route of the ALNS plan followed from the depot (the evaluator's inner loop).
Kernel route_evaluation() {
  const auto cfg = config_with(170);
  auto world = std::make_shared<World>(
      cfg, couav::world::WorldOptions{.information = InformationMode::kGlobal});
  world->reset(std::uint64_t{3});
  auto ev = std::make_shared<couav::planners::RouteEvaluator>(*world);
  auto plan = std::make_shared<couav::planners::Plan>(
      couav::planners::AlnsPlanner(cfg.planners).plan(*ev, 3));
  return {"RouteEvaluation", "one UAV's ALNS route (170 tasks, seed 3), UAVs 0..15 in turn",
          couav::bench::whole([world, ev, plan, uav = 0]() mutable {
            couav::planners::RouteState s = ev->start(uav);
            for (int task : plan->routes[static_cast<std::size_t>(uav)])
              ev->try_visit(uav, s, task);
            const double objective = ev->objective(uav, s);
            asm volatile("" : : "r"(&objective) : "memory");
            uav = (uav + 1) % ev->num_uavs();
          }),
          160};
}

// The exact MILP (route formulation) on the gap-table instances: 4 UAVs, 12 tasks, seeds 1-10.
Kernel milp_small(int battery_j) {
  auto cfg = config_with(12);
  cfg.world.uavs_per_station = 1;
  cfg.uav.battery_flight_j = battery_j;
  auto world = std::make_shared<World>(
      cfg, couav::world::WorldOptions{.information = InformationMode::kGlobal});
  return {
      "MilpSmall/" + std::to_string(battery_j),
      "exact MILP, 12 tasks, 4 UAVs, B_flight = " + std::to_string(battery_j) + " J (seeds 1-10)",
      [world, cfg, next = std::make_shared<std::uint64_t>(0)](Meter& meter, int n) {
        for (int k = 0; k < n; ++k) {
          world->reset((*next)++ % 10 + 1);
          meter.start();
          const couav::planners::RouteEvaluator ev(*world);
          const double objective = couav::planners::MilpPlanner(cfg.planners).solve(ev).objective;
          asm volatile("" : : "r"(&objective) : "memory");
          meter.stop();
        }
      },
      2, 10};  // a batch is the ten seeds: their solve times differ several-fold
}

}  // namespace

int main(int argc, char** argv) {
  using couav::planners::AlnsPolicy;
  using couav::planners::GeneticPolicy;
  return couav::bench::main(
      argc, argv,
      {plan_rounds<AlnsPolicy>("AlnsPlan", 110, 1), plan_rounds<AlnsPolicy>("AlnsPlan", 170, 1),
       plan_rounds<GeneticPolicy>("GeneticPlan", 110, 1),
       plan_rounds<GeneticPolicy>("GeneticPlan", 170, 1), route_evaluation(), milp_small(35000),
       milp_small(55000)},
      31);  // a pair of the 170-task plans takes about 0.3 s
}
