// Live mode (docs/SERVICES.md, "Live mode"): with world.wall_clock_speedup > 0 fleet_sim gives
// each step a wall-clock period and does not wait past it, so real latency (here the
// stations' own compute and transport, far longer than a 10 µs step) changes the allocation:
// the answers that come too late are missed and counted, and the run differs from the
// lockstep run of the same seed, whose every decision is taken. An untrained central SAC
// with wide layers acts: a decision takes far longer than a step (a greedy planner, or a small
// network, can answer within the microseconds between the observation and fleet_sim's look). Its
// own DDS domains; waits on the run's status and on the collector's data.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <string>
#include <thread>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/test/configs.hpp"
#include "couav/transport/dds.hpp"

using couav::cli::EmbeddedSystem;
using couav::cli::start_request;
namespace control = couav::control;

namespace {

constexpr int kEpisodes = 2;

// Every evaluation round's metrics of `run_id` once the collector holds them all (a failure
// guard of 30 s), summed over the rounds, by metric.
std::map<std::string, double> run_metrics(const couav::config::Config& cfg,
                                          const std::string& run_id) {
  couav::cli::EmbeddedOptions options;
  options.domain_id = couav::transport::reserve_free_domain(40);
  options.method = "sac";
  EmbeddedSystem system(cfg, options);
  system.run(start_request(run_id, "sac", 0, kEpisodes, cfg.seed));
  control::CountRequest count;
  count.set_run_id(run_id);
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (system.metrics().count(count).episode_samples() < kEpisodes &&
         std::chrono::steady_clock::now() < guard) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  control::QueryRequest q;
  q.set_run_id(run_id);
  q.set_source(control::METRIC_SOURCE_EPISODE);
  std::map<std::string, double> sums;
  const control::QueryReply rows = system.metrics().query(q);
  for (const auto& row : rows.rows()) sums[row.metric()] += row.value();
  const control::TimelineReply timeline = system.metrics().timeline(run_id);
  if (timeline.events_size() > 0) {
    const auto& facts = timeline.events(0).facts();
    sums["clock_is_wall"] = facts.at("clock") == "wall" ? 1.0 : 0.0;
    sums["deterministic"] = facts.at("deterministic") == "yes" ? 1.0 : 0.0;
  }
  return sums;
}

}  // namespace

TEST(LiveMode, AnswersLaterThanTheirStepAreMissedCountedAndChangeTheRun) {
  couav::config::Config cfg = couav::test::small_run_config(6);
  cfg.rl.hidden_units = 512;  // a decision takes about a millisecond
  const auto lockstep = run_metrics(cfg, "lockstep");
  cfg.world.wall_clock_speedup = 1e5;  // a 10 s step in 0.1 ms
  const auto live = run_metrics(cfg, "live");

  ASSERT_GT(lockstep.count("decisions"), 0U);
  EXPECT_EQ(lockstep.at("missed_decisions"), 0.0);
  EXPECT_EQ(lockstep.at("late_decisions"), 0.0);
  EXPECT_EQ(lockstep.at("clock_is_wall"), 0.0);
  EXPECT_EQ(lockstep.at("deterministic"), 1.0);

  ASSERT_GT(live.count("decisions"), 0U);
  EXPECT_GT(live.at("missed_decisions"), 0.0);
  EXPECT_GT(live.at("late_decisions"), 0.0);  // the answers that came after their step
  EXPECT_GT(live.at("overrun_steps"), 0.0);
  EXPECT_EQ(live.at("clock_is_wall"), 1.0);
  EXPECT_EQ(live.at("deterministic"), 0.0);
  // The missed decisions sent UAVs home: the allocation, and so the round, changed.
  EXPECT_NE(live.at("tasks_collected"), lockstep.at("tasks_collected"));
}
