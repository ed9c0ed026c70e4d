// Tests of the scenario generator, the cost tables and the world's dynamics on small,
// hand-built scenarios whose numbers can be followed by hand.
#include "couav/world/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "couav/model/power.hpp"
#include "couav/model/task_energy.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/world/policy.hpp"

using couav::config::Config;
using couav::world::Action;
using couav::world::InformationMode;
using couav::world::Scenario;
using couav::world::UavPhase;
using couav::world::Vec3;
using couav::world::World;

namespace {

// One UAV per station, fixed compute capacity, tasks at the given ground positions.
Scenario hand_scenario(const Config& cfg, const std::vector<std::pair<Vec3, int>>& tasks) {
  Scenario s = couav::world::generate_scenario(cfg, 1);
  s.tasks.clear();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    couav::world::Task t;
    t.id = static_cast<int>(i);
    t.position = tasks[i].first;
    t.type = tasks[i].second;
    const auto k = static_cast<std::size_t>(t.type);
    t.size_bytes = cfg.tasks.size_min_bytes[k];
    t.priority = cfg.tasks.priority[k];
    t.log_load = std::log(cfg.compute.flops_per_byte[k] * t.size_bytes);
    s.tasks.push_back(t);
  }
  std::fill(s.uav_capacity_cycles_per_s.begin(), s.uav_capacity_cycles_per_s.end(), 15e9);
  return s;
}

Config one_uav_per_station() {
  Config cfg;
  cfg.world.uavs_per_station = 1;
  return cfg;
}

// Actions that send every deciding UAV home.
std::vector<Action> all_return(const World& world) {
  std::vector<Action> actions;
  for (const auto& obs : world.observations()) {
    for (int uav : obs.deciding_uavs) actions.push_back({uav, world.return_action()});
  }
  return actions;
}

double mean_nearest_neighbour(const Scenario& s) {
  double total = 0.0;
  for (const auto& a : s.tasks) {
    double best = std::numeric_limits<double>::max();
    for (const auto& b : s.tasks) {
      if (a.id != b.id) best = std::min(best, (a.position - b.position).norm());
    }
    total += best;
  }
  return total / static_cast<double>(s.tasks.size());
}

}  // namespace

TEST(Scenario, SameSeedSameScenarioDifferentSeedDifferent) {
  const Config cfg;
  const Scenario a = couav::world::generate_scenario(cfg, 42);
  const Scenario b = couav::world::generate_scenario(cfg, 42);
  const Scenario c = couav::world::generate_scenario(cfg, 43);
  ASSERT_EQ(a.tasks.size(), 110U);
  int differing = 0;
  for (std::size_t i = 0; i < a.tasks.size(); ++i) {
    EXPECT_EQ(a.tasks[i].position, b.tasks[i].position);
    EXPECT_EQ(a.tasks[i].size_bytes, b.tasks[i].size_bytes);
    EXPECT_EQ(a.tasks[i].type, b.tasks[i].type);
    differing += a.tasks[i].position != c.tasks[i].position ? 1 : 0;
  }
  EXPECT_EQ(a.uav_capacity_cycles_per_s, b.uav_capacity_cycles_per_s);
  EXPECT_NE(a.uav_capacity_cycles_per_s, c.uav_capacity_cycles_per_s);
  EXPECT_GT(differing, 100);
}

TEST(Scenario, StationsAtCornersAndValuesWithinTableI) {
  Config cfg;
  cfg.world.num_tasks = 600;
  const Scenario s = couav::world::generate_scenario(cfg, 7);
  ASSERT_EQ(s.stations.size(), 4U);
  EXPECT_EQ(s.stations[0].position, Vec3(0, 0, 0));
  EXPECT_EQ(s.stations[1].position, Vec3(1500, 0, 0));
  EXPECT_EQ(s.stations[2].position, Vec3(0, 1500, 0));
  EXPECT_EQ(s.stations[3].position, Vec3(1500, 1500, 0));
  EXPECT_EQ(s.num_uavs(), 16);
  EXPECT_EQ(s.station_of(0), 0);
  EXPECT_EQ(s.station_of(15), 3);
  for (double c : s.uav_capacity_cycles_per_s) {
    EXPECT_GE(c, 10e9);
    EXPECT_LE(c, 20e9);
  }
  std::array<int, 3> per_type{};
  for (const auto& t : s.tasks) {
    const auto k = static_cast<std::size_t>(t.type);
    ++per_type[k];
    EXPECT_GE(t.size_bytes, cfg.tasks.size_min_bytes[k]);
    EXPECT_LE(t.size_bytes, cfg.tasks.size_max_bytes[k]);
    EXPECT_EQ(t.priority, cfg.tasks.priority[k]);
    EXPECT_GE(t.position.x(), 0.0);
    EXPECT_LE(t.position.x(), 1500.0);
    EXPECT_GE(t.position.y(), 0.0);
    EXPECT_LE(t.position.y(), 1500.0);
    EXPECT_EQ(t.position.z(), 0.0);
  }
  // Equal mix: 200 expected per type; a 4-sigma band is about +-46.
  for (int n : per_type) EXPECT_NEAR(n, 200, 50);
}

TEST(Scenario, ClusteredTasksLieCloserTogetherThanUniform) {
  Config uniform;
  uniform.world.density = couav::config::Density::kUniform;
  Config clustered;
  clustered.world.density = couav::config::Density::kClustered;
  double nn_uniform = 0.0;
  double nn_clustered = 0.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Scenario u = couav::world::generate_scenario(uniform, seed);
    const Scenario c = couav::world::generate_scenario(clustered, seed);
    EXPECT_FALSE(u.clustered);
    EXPECT_TRUE(c.clustered);
    nn_uniform += mean_nearest_neighbour(u);
    nn_clustered += mean_nearest_neighbour(c);
  }
  // Uniform: about 0.5 * 1500 / sqrt(110) = 71.5 m; clusters of sigma 150 m are much denser.
  EXPECT_NEAR(nn_uniform / 10, 71.5, 15.0);
  EXPECT_LT(nn_clustered, 0.8 * nn_uniform);
}

TEST(Scenario, VaryingDensityMixesBothLayouts) {
  const Config cfg;  // kVarying, clustered_share 0.5
  int clustered = 0;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    clustered += couav::world::generate_scenario(cfg, seed).clustered ? 1 : 0;
  }
  EXPECT_GT(clustered, 30);
  EXPECT_LT(clustered, 70);
}

TEST(CostModel, DepotLegIsHorizontalPlusClimbAndCurvedLegIsLonger) {
  const Config cfg = one_uav_per_station();
  // Task 0 UAV video at (300, 400); task 1 sensor at (600, 800).
  const Scenario s = hand_scenario(cfg, {{Vec3(300, 400, 0), 0}, {Vec3(600, 800, 0), 2}});
  const couav::world::CostModel costs(cfg, s);
  // d_U2t from station 0 (0,0,0) to (300,400,100): 500 horizontal + 100 vertical.
  EXPECT_DOUBLE_EQ(costs.leg_distance_m({0, -1}, 0), 600.0);
  // Return from task 1 to station 3 at (1500,1500): hypot(900, 700) = 1140.18 + 100.
  EXPECT_NEAR(costs.return_distance_m(1, 3), std::hypot(900.0, 700.0) + 100.0, 1e-9);
  // Video (ln(3e5 * 100e6) = 31.03) to sensor (ln(1e3 * 1e6) = 20.72): theta = 9.3 -> capped
  // at pi; the chord of 500 m becomes a half circle: 500 * pi / 2 = 785.398 m.
  EXPECT_NEAR(costs.leg_distance_m({0, 0}, 1), 500.0 * M_PI / 2.0, 1e-9);
  // Sensor to video: ln ratio negative, theta = 0, straight chord.
  EXPECT_NEAR(costs.leg_distance_m({0, 1}, 0), 500.0, 1e-9);
  // Flight energy of 600 m at cruise: 600 * P_cruise(12) / 12.
  EXPECT_NEAR(costs.flight_energy_j(600.0),
              600.0 * couav::model::cruise_power_w(cfg.uav, 12.0) / 12.0, 1e-9);
}

TEST(CostModel, AffordableFractionIsLimitedByEnergyAndTime) {
  const Config cfg = one_uav_per_station();
  const Scenario s = hand_scenario(cfg, {{Vec3(300, 400, 0), 0}});
  const couav::world::CostModel costs(cfg, s);
  // 100 MB of UAV video: C = 3e5 * 1e8 = 3e13 FLOP; f_total = 15e9 * 4 = 6e10 FLOP/s, so the
  // full job takes 500 s and 6.4 W * 500 s = 3200 J.
  EXPECT_NEAR(costs.full_load_flops(0), 3e13, 1.0);
  EXPECT_NEAR(costs.full_processing_energy_j(0, 0), 3200.0, 1e-6);
  EXPECT_NEAR(costs.affordable_fraction(0, 0, 1600.0, 1e9), 0.5, 1e-12);
  // Time-limited: (250.5 s - 0.5 s overhead) * 6e10 / 3e13 = 0.5.
  EXPECT_NEAR(costs.affordable_fraction(0, 0, 1e9, 250.5), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(costs.affordable_fraction(0, 0, 1e9, 1e9), 1.0);
  EXPECT_DOUBLE_EQ(costs.affordable_fraction(0, 0, 0.0, 1e9), 0.0);
  // D_m for half the task: 1.5e13 / 6e10 + 0.5 = 250.5 s.
  EXPECT_NEAR(costs.processing_time_s(0, 0, 0.5), 250.5, 1e-9);
}

TEST(World, FlightCollectionAndReturnFollowTheModel) {
  const Config cfg = one_uav_per_station();
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(hand_scenario(cfg, {{Vec3(300, 400, 0), 1}}));  // an edge video task
  ASSERT_EQ(world.observations()[0].deciding_uavs, std::vector<int>{0});
  ASSERT_EQ(world.observations()[0].masks[0][0], 1);
  std::vector<Action> actions = {{0, 0}, {1, 1}, {2, 1}, {3, 1}};  // others stay home
  world.step(actions);
  // 600 m at 12 m/s = 50 s = 5 steps of 10 s.
  const double p_cruise = couav::model::cruise_power_w(cfg.uav, 12.0);
  for (int i = 1; i < 5; ++i) world.step({});
  const auto& uav = world.uavs()[0];
  EXPECT_EQ(uav.phase, UavPhase::kCollecting);
  EXPECT_NEAR(uav.flight_energy_j, 600.0 * p_cruise / 12.0, 1e-6);
  EXPECT_EQ(world.uavs()[1].phase, UavPhase::kLanded);
  const auto collection = couav::model::edge_video_collection(cfg, 300e6);
  while (world.uavs()[0].phase == UavPhase::kCollecting) world.step({});
  // Collected in ceil(48.5 s / 10 s) = 5 steps; then it hovers to the end of the step.
  EXPECT_EQ(world.step_index(), 10);
  EXPECT_EQ(world.collector_of(0), 0);
  const double hover_s = 50.0 - collection.duration_s;
  EXPECT_NEAR(world.uavs()[0].flight_energy_j,
              600.0 * p_cruise / 12.0 + collection.energy_j +
                  couav::model::hover_power_w(cfg.uav) * hover_s,
              1e-6);
  // Edge video of 300 MB on 6e10 FLOP/s: 3e13 FLOP -> 500 s and 3200 J, within the budget.
  EXPECT_DOUBLE_EQ(world.processed_fraction(0), 1.0);
  EXPECT_NEAR(world.uavs()[0].processing_energy_j, 6.4 * 3e13 / 6e10, 1e-6);
  EXPECT_NEAR(world.uavs()[0].storage_free_bytes, cfg.uav.storage_bytes, 1e-3);
  // Collected task is masked now; return is the only choice.
  EXPECT_EQ(world.observations()[0].masks[0][0], 0);
  world.step(all_return(world));
  while (!world.done()) world.step({});
  EXPECT_EQ(world.uavs()[0].phase, UavPhase::kLanded);
  EXPECT_EQ(world.uavs()[0].position, Vec3(0, 0, 0));
  const auto m = world.metrics();
  EXPECT_EQ(m.tasks_collected, 1);
  EXPECT_DOUBLE_EQ(m.collection_rate, 1.0);
  EXPECT_DOUBLE_EQ(m.completion_rate, 1.0);
  // Back: 500 + 100 m = 50 s, launched at t = 100 s, landed at 150 s; take-off at 0.
  EXPECT_NEAR(m.processing_time_s, 150.0, 1e-9);
  EXPECT_GT(m.average_reward, 0.0);
}

TEST(World, MaskRejectsTasksBeyondBatteryOrStorage) {
  Config cfg = one_uav_per_station();
  // Far task: from (0,0) to (1400,1400): 1979.9 + 100 m there, same back, ~39.2 kJ of cruise.
  cfg.uav.battery_flight_j = 30e3;
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(hand_scenario(cfg, {{Vec3(1400, 1400, 0), 2}, {Vec3(100, 100, 0), 2}}));
  const auto& mask = world.observations()[0].masks[0];
  EXPECT_EQ(mask[0], 0);
  EXPECT_EQ(mask[1], 1);
  EXPECT_EQ(mask[2], 1);  // return

  Config small_storage = one_uav_per_station();
  small_storage.uav.storage_bytes = 100e6;    // 300 MB edge video does not fit ...
  small_storage.uav.battery_process_j = 0.0;  // ... because nothing can be processed
  World w2(small_storage, {.information = InformationMode::kGlobal});
  w2.reset(hand_scenario(small_storage, {{Vec3(100, 100, 0), 1}, {Vec3(100, 200, 0), 2}}));
  EXPECT_EQ(w2.observations()[0].masks[0][0], 0);
  EXPECT_EQ(w2.observations()[0].masks[0][1], 1);  // 1 MB sensor data fits
}

TEST(World, InvalidActionsAreRejectedWithTheUavNamed) {
  const Config cfg = one_uav_per_station();
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(hand_scenario(cfg, {{Vec3(300, 400, 0), 1}}));
  const std::vector<Action> missing = {{0, 0}};
  EXPECT_THROW(world.step(missing), std::invalid_argument);
  world.reset(hand_scenario(cfg, {{Vec3(300, 400, 0), 1}}));
  const std::vector<Action> twice = {{0, 0}, {1, 0}, {2, 1}, {3, 1}};
  try {
    world.step(twice);
    FAIL() << "same task to two UAVs in global mode must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("UAV 1"), std::string::npos) << e.what();
  }
  world.reset(hand_scenario(cfg, {{Vec3(300, 400, 0), 1}}));
  const std::vector<Action> bad_choice = {{0, 7}, {1, 1}, {2, 1}, {3, 1}};
  EXPECT_THROW(world.step(bad_choice), std::invalid_argument);
}

TEST(World, DistributedStationsCanVisitTheSameTaskTwice) {
  const Config cfg = one_uav_per_station();
  World world(cfg, {.information = InformationMode::kOwn});
  // A sensor task at the centre: stations 0 and 3 are equally far (diagonal 1060.7 m).
  world.reset(hand_scenario(cfg, {{Vec3(750, 750, 0), 2}}));
  const std::vector<Action> actions = {{0, 0}, {1, 1}, {2, 1}, {3, 0}};
  world.step(actions);
  while (!world.done()) world.step(all_return(world));
  const auto m = world.metrics();
  EXPECT_EQ(m.tasks_collected, 1);
  EXPECT_EQ(m.duplicate_visits, 1);
  EXPECT_EQ(world.uavs()[0].phase, UavPhase::kLanded);
  EXPECT_EQ(world.uavs()[3].phase, UavPhase::kLanded);
}

TEST(World, EncountersShareKnowledgeOnlyInSharedMode) {
  Config cfg = one_uav_per_station();
  cfg.sharing.sync_interval_steps = 1000;
  // Stations 0 (0,0) and 1 (1500,0): tasks 100 m apart in the middle of the bottom edge, far
  // closer than the U2U range of about 382 m.
  const auto tasks = std::vector<std::pair<Vec3, int>>{{Vec3(700, 0, 0), 2}, {Vec3(800, 0, 0), 2}};
  for (auto mode : {InformationMode::kOwn, InformationMode::kShared}) {
    World world(cfg, {.information = mode});
    world.reset(hand_scenario(cfg, tasks));
    const std::vector<Action> actions = {{0, 0}, {1, 1}, {2, 2}, {3, 2}};
    world.step(actions);
    while (world.uavs()[0].phase != UavPhase::kIdle || world.uavs()[1].phase != UavPhase::kIdle) {
      world.step({});
    }
    EXPECT_GE(world.metrics().encounters, 1);
    const auto& known_by_0 = *world.observations()[0].knowledge;
    if (mode == InformationMode::kShared) {
      EXPECT_GE(known_by_0.collected_since[1], 0) << "station 0 learns station 1's collection";
      EXPECT_GE(known_by_0.last_heard_step[1], 0);
    } else {
      EXPECT_EQ(known_by_0.collected_since[1], -1);
    }
  }
}

TEST(World, SatelliteSyncEveryT0StepsSharesAllKnowledge) {
  const Config cfg = one_uav_per_station();
  ASSERT_EQ(cfg.sharing.sync_interval_steps, 10);  // T0 of Table I
  World world(cfg, {.information = InformationMode::kShared});
  // Tasks near opposite corners, so no encounter can happen; task 2 keeps UAV 0 airborne.
  world.reset(hand_scenario(
      cfg, {{Vec3(100, 100, 0), 2}, {Vec3(1400, 1400, 0), 2}, {Vec3(100, 900, 0), 2}}));
  const int home = world.return_action();
  const std::vector<Action> actions = {{0, 0}, {1, home}, {2, home}, {3, 1}};
  world.step(actions);
  // Both sensor tasks: 241.4 m (20.1 s) there + 33.5 s collecting -> idle during step 6.
  while (world.uavs()[0].phase != UavPhase::kIdle) world.step({});
  ASSERT_EQ(world.step_index(), 6);
  ASSERT_GE(world.collector_of(1), 0);
  EXPECT_EQ(world.observations()[0].knowledge->collected_since[1], -1);
  const std::vector<Action> next = {{0, 2}, {3, home}};
  world.step(next);
  while (world.step_index() < 9) world.step({});
  EXPECT_EQ(world.observations()[0].knowledge->collected_since[1], -1);
  EXPECT_EQ(world.metrics().satellite_messages, 0);
  const auto& heard_by_3 = world.observations()[3].knowledge->uavs;
  EXPECT_EQ(heard_by_3[0].heard_step, -1) << "no news of UAV 0 before the sync";
  world.step({});  // step 10: the sync
  EXPECT_EQ(world.observations()[0].knowledge->collected_since[1], 10);
  EXPECT_EQ(world.observations()[3].knowledge->collected_since[0], 10);
  // The news carries the senders' UAVs as they are at the sync, only the fields a report bills.
  const auto& reported = world.observations()[3].knowledge->uavs[0];
  EXPECT_EQ(reported.heard_step, 10);
  EXPECT_EQ(reported.state.phase, world.uavs()[0].phase);
  EXPECT_EQ(reported.state.target_task, 2);
  EXPECT_EQ(reported.state.position, world.uavs()[0].position);
  EXPECT_EQ(reported.state.battery_flight_j, world.uavs()[0].battery_flight_j);
  EXPECT_EQ(reported.state.flight_energy_j, 0.0) << "a round statistic is not reported";
  EXPECT_EQ(world.observations()[3].knowledge->uavs[3].heard_step, -1) << "its own UAV";
  // 4 uploads + 12 downloads (each station receives the other three's news).
  EXPECT_EQ(world.metrics().satellite_messages, 16);
}

TEST(World, SameSeedGivesIdenticalRounds) {
  Config cfg;
  for (int p = 0; p < 2; ++p) {
    std::unique_ptr<couav::world::Policy> a;
    std::unique_ptr<couav::world::Policy> b;
    if (p == 0) {
      a = std::make_unique<couav::planners::RandomPolicy>();
      b = std::make_unique<couav::planners::RandomPolicy>();
    } else {
      a = std::make_unique<couav::planners::GreedyPolicy>();
      b = std::make_unique<couav::planners::GreedyPolicy>();
    }
    World w1(cfg, {.information = a->information()});
    World w2(cfg, {.information = b->information()});
    const auto m1 = couav::world::run_round(w1, *a, 5);
    const auto m2 = couav::world::run_round(w2, *b, 5);
    EXPECT_EQ(couav::world::metric_values(m1), couav::world::metric_values(m2));
    const auto m3 = couav::world::run_round(w1, *a, 6);
    EXPECT_NE(couav::world::metric_values(m1), couav::world::metric_values(m3));
  }
}

namespace {

// Plays a round where the satellite syncs cross an "external" ideal link: every station's news
// is delivered to every other station at the step it was sent, as share_globally() does.
couav::world::RoundMetrics round_with_external_ideal_link(const Config& cfg,
                                                          couav::world::Policy& policy,
                                                          std::uint64_t seed) {
  World world(cfg, {.information = policy.information(), .external_satellite = true});
  world.reset(seed);
  policy.begin_round(world, seed);
  auto deliver = [&world] {
    if (!world.satellite_sync_due()) return;
    std::vector<couav::world::NewsDelivery> deliveries;
    for (const auto& news : world.satellite_news()) {
      for (int to = 0; to < 4; ++to) {
        if (to != news.from_station) deliveries.push_back({to, news});
      }
    }
    world.receive_news(deliveries);
    world.add_satellite_traffic(16, 16 * world.satellite_news()[0].payload_bytes);
  };
  deliver();
  std::vector<Action> actions;
  while (!world.done()) {
    actions.clear();
    policy.act(world, actions);
    const auto result = world.step(actions);
    deliver();
    policy.after_step(world, result);
  }
  return world.metrics();
}

}  // namespace

// The services move the satellite sync out of the world; with an ideal link the round must be
// the one the world plays with its built-in sync, in shared (T0) and global (every step) mode.
TEST(World, ExternalIdealSatelliteLinkReproducesTheBuiltInSync) {
  Config cfg;
  cfg.sharing.sync_interval_steps = 5;
  for (const auto mode : {InformationMode::kShared, InformationMode::kGlobal}) {
    for (std::uint64_t seed : {3U, 4U}) {
      couav::planners::GreedyPolicy a(mode);
      couav::planners::GreedyPolicy b(mode);
      World built_in(cfg, {.information = mode});
      const auto expected = couav::world::run_round(built_in, a, seed);
      const auto got = round_with_external_ideal_link(cfg, b, seed);
      EXPECT_EQ(couav::world::metric_values(got), couav::world::metric_values(expected))
          << couav::world::to_string(mode) << " seed " << seed;
      EXPECT_GT(expected.satellite_messages, 0);
    }
  }
}

TEST(World, ExternalNewsOfAnotherRoundIsRejectedByField) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kShared, .external_satellite = true});
  world.reset(1);
  couav::world::StationNews news;
  news.from_station = 1;
  news.collected = {world.scenario().num_tasks()};
  const std::vector<couav::world::NewsDelivery> bad_task = {{0, news}};
  EXPECT_THROW(
      {
        try {
          world.receive_news(bad_task);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("news task"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  news.collected = {0};
  const std::vector<couav::world::NewsDelivery> to_itself = {{1, news}};
  EXPECT_THROW(world.receive_news(to_itself), std::invalid_argument);
  // Nothing was merged by the rejected deliveries.
  EXPECT_EQ(world.observations()[0].knowledge->collected_since[0], -1);
}

// A news carries its station's UAV reports; a delivery reporting another station's UAV, or a
// report that is not a state, is refused naming the report and changes nothing; an older
// report does not replace a newer one.
TEST(World, NewsReportsItsStationsUavsAndAForeignReportIsRefused) {
  Config cfg;
  cfg.sharing.sync_interval_steps = 1;
  World world(cfg, {.information = InformationMode::kShared, .external_satellite = true});
  world.reset(1);
  world.step(all_return(world));
  ASSERT_TRUE(world.satellite_sync_due());
  const auto news = world.satellite_news();
  ASSERT_EQ(news[1].uavs.size(), 4U);
  EXPECT_EQ(news[1].uavs[0].id, 4);
  EXPECT_EQ(news[1].uavs[0].position, world.uavs()[4].position);
  couav::world::StationNews foreign = news[1];
  foreign.uavs[0] = news[2].uavs[0];
  const std::vector<couav::world::NewsDelivery> bad = {{0, foreign}};
  EXPECT_THROW(
      {
        try {
          world.receive_news(bad);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("news.uavs[0]"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  couav::world::StationNews nan_battery = news[1];
  nan_battery.uavs[1].battery_flight_j = std::numeric_limits<double>::quiet_NaN();
  const std::vector<couav::world::NewsDelivery> not_a_state = {{0, nan_battery}};
  EXPECT_THROW(world.receive_news(not_a_state), std::invalid_argument);
  EXPECT_EQ(world.observations()[0].knowledge->uavs[4].heard_step, -1) << "nothing merged";
  const std::vector<couav::world::NewsDelivery> good = {{0, news[1]}};
  world.receive_news(good);
  EXPECT_EQ(world.observations()[0].knowledge->uavs[4].heard_step, 1);
  couav::world::StationNews older = news[1];
  older.sent_step = 0;
  older.uavs[0].battery_flight_j = 1.0;
  const std::vector<couav::world::NewsDelivery> late = {{0, older}};
  world.receive_news(late);
  EXPECT_EQ(world.observations()[0].knowledge->uavs[4].heard_step, 1);
  EXPECT_EQ(world.observations()[0].knowledge->uavs[4].state.battery_flight_j,
            news[1].uavs[0].battery_flight_j);
}

// A replica restored from save_state() continues exactly as the original: this is how a
// centralised policy in another process sees the world.
TEST(World, ReplicaFromSavedStateContinuesIdentically) {
  Config cfg;
  couav::planners::GreedyPolicy policy;
  World original(cfg, {.information = policy.information()});
  original.reset(9);
  std::vector<Action> actions;
  for (int s = 0; s < 20; ++s) {
    actions.clear();
    policy.act(original, actions);
    original.step(actions);
  }
  World replica(cfg, {.information = policy.information()});
  replica.reset(9);
  replica.load_state(original.save_state(), "test state");
  EXPECT_EQ(replica.step_index(), original.step_index());
  EXPECT_EQ(replica.save_state(), original.save_state());
  while (!original.done()) {
    actions.clear();
    policy.act(original, actions);
    std::vector<Action> replica_actions;
    policy.act(replica, replica_actions);
    ASSERT_EQ(replica_actions.size(), actions.size());
    for (std::size_t i = 0; i < actions.size(); ++i) {
      ASSERT_EQ(replica_actions[i].uav, actions[i].uav);
      ASSERT_EQ(replica_actions[i].choice, actions[i].choice);
    }
    original.step(actions);
    replica.step(actions);
  }
  EXPECT_TRUE(replica.done());
  EXPECT_EQ(couav::world::metric_values(replica.metrics()),
            couav::world::metric_values(original.metrics()));
}

TEST(World, MalformedStateIsRejectedAndChangesNothing) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kGlobal});
  world.reset(2);
  const std::string good = world.save_state();
  World other(cfg, {.information = InformationMode::kGlobal});
  other.reset(2);
  const std::string before = other.save_state();
  EXPECT_THROW(other.load_state(good.substr(0, good.size() / 2), "half.state"),
               std::invalid_argument);
  EXPECT_THROW(other.load_state(good + "x", "long.state"), std::invalid_argument);
  Config few;
  few.world.num_tasks = 20;
  World wrong_size(few, {.information = InformationMode::kGlobal});
  wrong_size.reset(2);
  try {
    wrong_size.load_state(good, "big.state");
    ADD_FAILURE() << "a state of another size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("big.state"), std::string::npos) << e.what();
  }
  EXPECT_EQ(other.save_state(), before);
}

// A step whose last action breaks the rule is refused whole: before, the actions ahead of it
// were applied first (UAVs sent off, decisions counted) and then the step threw.
TEST(World, AStepWithOneBadActionChangesNothing) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kShared});
  world.reset(5);
  const std::string before = world.save_state();
  std::vector<Action> actions;
  int task = 0;
  for (const auto& obs : world.observations()) {
    for (const int uav : obs.deciding_uavs) actions.push_back({uav, task++});
  }
  ASSERT_GE(actions.size(), 2U);
  actions.back().choice = actions.front().choice;  // a task given twice...
  actions.back().uav = actions.front().uav;        // ...to one UAV: two actions for it
  EXPECT_THROW(world.check_actions(actions), std::invalid_argument);
  EXPECT_THROW((void)world.step(actions), std::invalid_argument);
  EXPECT_EQ(world.save_state(), before);
  EXPECT_EQ(world.step_index(), 0);
}

// Found by the world_state fuzz target: a state whose UAV is on its way to task -1 was loaded,
// and the claims table was then indexed with -1; then one with an idle UAV at task -1. The state's
// layout (world_state.cpp): a 12-byte header, 48 bytes of counters, then UAV 0: its phase (1 byte),
// position (24), last task (4), target task (4).
TEST(World, AStateWithAUavFlyingToNoTaskIsRefused) {
  Config cfg;
  World world(cfg, {.information = InformationMode::kShared});
  world.reset(5);
  std::vector<Action> actions;
  int task = 0;
  for (const auto& obs : world.observations()) {
    for (const int uav : obs.deciding_uavs) actions.push_back({uav, task++});
  }
  (void)world.step(actions);
  ASSERT_EQ(world.uavs()[0].phase, UavPhase::kFlyingToTask);
  std::string state = world.save_state();
  constexpr std::size_t kTargetOfUav0 = 12 + 48 + 1 + 24 + 4;
  std::int32_t target = 0;
  std::memcpy(&target, state.data() + kTargetOfUav0, 4);
  ASSERT_EQ(target, world.uavs()[0].target_task);  // the layout is as described
  const std::int32_t none = -1;
  std::memcpy(state.data() + kTargetOfUav0, &none, 4);
  const std::string before = world.save_state();
  EXPECT_THROW(world.load_state(state, "test"), std::invalid_argument);
  EXPECT_EQ(world.save_state(), before);
  // The same fuzz target, next: an idle UAV at no task site (its next leg was measured from
  // task -1). UAV 0 took off from its depot, so its last task is -1.
  state = before;
  ASSERT_EQ(world.uavs()[0].last_task, -1);
  state[12 + 48] = static_cast<char>(UavPhase::kIdle);
  EXPECT_THROW(world.load_state(state, "test"), std::invalid_argument);
  EXPECT_EQ(world.save_state(), before);
}
