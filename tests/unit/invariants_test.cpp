// Invariants of the world over many random seeds, sizes, information modes and policies:
// no UAV ever has negative battery, every UAV ends the round at its station, storage is never
// exceeded, a task is collected at most once, and every metric stays within its range.
#include <gtest/gtest.h>

#include <memory>
#include <set>

#include "couav/planners/baselines.hpp"
#include "couav/world/policy.hpp"

using couav::world::InformationMode;
using couav::world::UavPhase;

namespace {

constexpr double kTolerance = 1e-6;

struct Case {
  int num_tasks;
  InformationMode mode;
  bool greedy;
};

void check_step_invariants(const couav::world::World& world, const couav::config::Config& cfg) {
  for (const auto& uav : world.uavs()) {
    ASSERT_GE(uav.battery_flight_j, -kTolerance)
        << "UAV " << uav.id << " step " << world.step_index();
    ASSERT_GE(uav.battery_process_j, -kTolerance) << "UAV " << uav.id;
    ASSERT_GE(uav.storage_free_bytes, -kTolerance) << "UAV " << uav.id;
    ASSERT_LE(uav.storage_free_bytes, cfg.uav.storage_bytes + kTolerance);
    ASSERT_GE(uav.processing_time_left_s, -kTolerance);
  }
}

void check_round(const Case& c, std::uint64_t seed) {
  couav::config::Config cfg;
  cfg.world.num_tasks = c.num_tasks;
  std::unique_ptr<couav::world::Policy> policy;
  if (c.greedy) {
    policy = std::make_unique<couav::planners::GreedyPolicy>(c.mode);
  } else {
    policy = std::make_unique<couav::planners::RandomPolicy>(c.mode);
  }
  couav::world::World world(cfg, {.information = c.mode});
  world.reset(seed);
  policy->begin_round(world, seed);
  std::vector<couav::world::Action> actions;
  while (!world.done()) {
    actions.clear();
    policy->act(world, actions);
    world.step(actions);
    check_step_invariants(world, cfg);
    if (::testing::Test::HasFatalFailure()) return;
  }
  const auto m = world.metrics();
  const auto& scenario = world.scenario();
  for (const auto& uav : world.uavs()) {
    EXPECT_EQ(uav.phase, UavPhase::kLanded) << "UAV " << uav.id << " seed " << seed;
    EXPECT_EQ(uav.position, scenario.stations[static_cast<std::size_t>(uav.station)].position)
        << "UAV " << uav.id << " seed " << seed;
  }
  int collected = 0;
  int by_uavs = 0;
  for (int t = 0; t < scenario.num_tasks(); ++t) collected += world.collector_of(t) >= 0 ? 1 : 0;
  for (const auto& uav : world.uavs()) by_uavs += uav.tasks_collected;
  EXPECT_EQ(collected, m.tasks_collected);
  EXPECT_EQ(by_uavs, m.tasks_collected) << "a task was counted twice";
  EXPECT_GE(m.collection_rate, 0.0);
  EXPECT_LE(m.collection_rate, 1.0);
  EXPECT_GE(m.completion_rate, 0.0);
  EXPECT_LE(m.completion_rate, m.collection_rate);
  EXPECT_GE(m.uav_utilisation, 0.0);
  EXPECT_LE(m.uav_utilisation, 1.0 + kTolerance);
  EXPECT_GE(m.processing_time_s, 0.0);
  EXPECT_LE(m.processing_time_s, world.horizon_s());
  EXPECT_GE(m.energy_per_uav_j, 0.0);
  EXPECT_LE(m.energy_per_uav_j, cfg.uav.battery_flight_j + cfg.uav.battery_process_j + kTolerance);
  EXPECT_GE(m.total_reward, 0.0);
  EXPECT_GE(m.duplicate_visits, 0);
  if (c.mode == InformationMode::kGlobal) {
    EXPECT_EQ(m.duplicate_visits, 0) << "centralised allocation never sends two UAVs";
  }
  EXPECT_LE(m.steps, cfg.world.max_steps);
}

class WorldInvariants : public ::testing::TestWithParam<Case> {};

TEST_P(WorldInvariants, HoldOverManySeeds) {
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    check_round(GetParam(), 1000 + seed);
    if (HasFatalFailure()) return;
  }
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(info.param.greedy ? "Greedy" : "Random") + "_" +
         couav::world::to_string(info.param.mode) + "_" + std::to_string(info.param.num_tasks);
}

INSTANTIATE_TEST_SUITE_P(SizesModesPolicies, WorldInvariants,
                         ::testing::Values(Case{110, InformationMode::kGlobal, false},
                                           Case{170, InformationMode::kGlobal, false},
                                           Case{110, InformationMode::kOwn, false},
                                           Case{170, InformationMode::kShared, false},
                                           Case{110, InformationMode::kGlobal, true},
                                           Case{150, InformationMode::kGlobal, true},
                                           Case{170, InformationMode::kGlobal, true},
                                           Case{170, InformationMode::kOwn, true},
                                           Case{110, InformationMode::kShared, true}),
                         case_name);

// The paper's regime: collection well under 100 % at 110 tasks, and every rate
// falls as |Tk| grows. Means over 20 seeded rounds of the greedy reference.
TEST(Calibration, GreedyRatesFallWithTaskCountAndStayBelowFull) {
  std::vector<double> collection;
  std::vector<double> completion;
  for (int tasks : {110, 150, 170}) {
    couav::config::Config cfg;
    cfg.world.num_tasks = tasks;
    couav::planners::GreedyPolicy greedy;
    couav::world::World world(cfg, {.information = greedy.information()});
    double c = 0.0;
    double k = 0.0;
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
      const auto m = couav::world::run_round(world, greedy, seed);
      c += m.collection_rate / 20.0;
      k += m.completion_rate / 20.0;
    }
    collection.push_back(c);
    completion.push_back(k);
  }
  EXPECT_LT(collection[0], 0.9);
  EXPECT_GT(collection[0], 0.4);
  EXPECT_GT(collection[0], collection[1]);
  EXPECT_GT(collection[1], collection[2]);
  EXPECT_GT(completion[0], completion[1]);
  EXPECT_GT(completion[1], completion[2]);
}

}  // namespace
