// Benchmarks of the world: one greedy round end to end, the world's steps alone (actions
// replayed), one feasibility mask, and scenario generation, at 16 UAVs and 170 tasks. Each is
// timed in pairs against the fixed reference kernel of bench/support/pairs.hpp, and counted
// under callgrind for the regression gate (docs/PERFORMANCE.md).
#include <memory>
#include <vector>

#include "couav/planners/baselines.hpp"
#include "couav/world/policy.hpp"
#include "support/pairs.hpp"

namespace {

using couav::bench::Kernel;
using couav::bench::Meter;
using couav::world::Action;
using couav::world::World;

couav::config::Config config_with(int tasks) {
  couav::config::Config cfg;
  cfg.world.num_tasks = tasks;
  return cfg;
}

// One greedy round (reset, decisions, every step) of the scenarios of seeds 0..15 in turn (the
// turn goes on from call to call, so every batch size covers them alike).
Kernel greedy_round(int tasks) {
  auto greedy = std::make_shared<couav::planners::GreedyPolicy>();
  auto world = std::make_shared<World>(
      config_with(tasks), couav::world::WorldOptions{.information = greedy->information()});
  return {"GreedyRound/" + std::to_string(tasks),
          "one round, " + std::to_string(tasks) + " tasks: reset, greedy decisions, all steps",
          [greedy, world, next = std::make_shared<std::uint64_t>(0)](Meter& meter, int n) {
            meter.start();
            for (int i = 0; i < n; ++i) couav::world::run_round(*world, *greedy, (*next)++ % 16);
            meter.stop();
          },
          2};
}

// The world alone: a greedy round's actions are recorded once, then replayed step by step
// (actions, dynamics, encounter detection, knowledge, masks of the next step); reset not timed.
Kernel world_round() {
  const auto cfg = config_with(170);
  couav::planners::GreedyPolicy greedy;
  auto world =
      std::make_shared<World>(cfg, couav::world::WorldOptions{.information = greedy.information()});
  const auto scenario = couav::world::generate_scenario(cfg, 3);
  world->reset(scenario);
  auto script = std::make_shared<std::vector<std::vector<Action>>>();
  while (!world->done()) {
    script->emplace_back();
    greedy.act(*world, script->back());
    world->step(script->back());
  }
  return {"WorldRound/170",
          "the world's " + std::to_string(script->size()) +
              " steps of one recorded greedy round at 170 tasks (per step: divide)",
          [world, script, scenario](Meter& meter, int n) {
            for (int i = 0; i < n; ++i) {
              world->reset(scenario);
              meter.start();
              for (const auto& actions : *script) world->step(actions);
              meter.stop();
            }
          },
          2};
}

// One UAV's mask over 170 tasks, mid-round (20 greedy steps in: UAVs spread over the area).
Kernel feasibility_mask() {
  const auto cfg = config_with(170);
  couav::planners::GreedyPolicy greedy;
  auto world =
      std::make_shared<World>(cfg, couav::world::WorldOptions{.information = greedy.information()});
  world->reset(couav::world::generate_scenario(cfg, 3));
  std::vector<Action> actions;
  for (int i = 0; i < 20 && !world->done(); ++i) {
    actions.clear();
    greedy.act(*world, actions);
    world->step(actions);
  }
  auto mask = std::make_shared<std::vector<std::uint8_t>>();
  return {"FeasibilityMask", "one UAV's mask over 170 tasks, mid-round (UAVs 0..15 in turn)",
          couav::bench::whole([world, mask, uav = 0]() mutable {
            world->feasibility_mask(uav, *mask);
            asm volatile("" : : "r"(mask->data()) : "memory");
            uav = (uav + 1) % 16;
          }),
          160};
}

Kernel scenario_generation() {
  auto cfg = std::make_shared<couav::config::Config>(config_with(170));
  return {"ScenarioGeneration", "a 170-task scenario (seeds 0..15 in turn)",
          couav::bench::whole([cfg, seed = std::uint64_t{0}]() mutable {
            auto scenario = couav::world::generate_scenario(*cfg, seed++ % 16);
            asm volatile("" : : "r"(scenario.tasks.data()) : "memory");
          }),
          16};
}

}  // namespace

int main(int argc, char** argv) {
  return couav::bench::main(argc, argv,
                            {greedy_round(110), greedy_round(170), world_round(),
                             feasibility_mask(), scenario_generation()},
                            601);  // a minute a run: the VM's slow spells last up to ~20 s
}
