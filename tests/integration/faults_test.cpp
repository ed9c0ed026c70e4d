// Faults survived (docs/RELIABILITY.md): a service killed with SIGKILL at a seeded step of a
// training run, every service in its own process, and started again with the same command line
// (as compose's restart policy does). The episode it was lost in is abandoned and played again
// once it is back, the stations that were in it go back to their state at its start, and the
// run gives exactly the rounds of the undisturbed run of the same seed. The step is drawn from
// $COUAV_FAULT_SEED (default 1) and logged, so that a failure can be replayed. Each test has a
// DDS domain of its own; the waits are on the run's status and the collector's data.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>
#include <thread>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/test/configs.hpp"
#include "couav/test/deployment.hpp"
#include "couav/test/run_rounds.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"

using couav::cli::ControlClient;
using couav::cli::start_request;
using couav::test::Rounds;
namespace control = couav::control;

namespace {

constexpr int kTrain = 4;
constexpr int kEval = 1;

std::vector<std::string> sets_of(const couav::config::Config& cfg) {
  return {"seed=" + std::to_string(cfg.seed),
          "world.num_tasks=" + std::to_string(cfg.world.num_tasks),
          "rl.hidden_units=32",
          "rl.batch_size=16",
          "rl.warmup_transitions=32",
          "rl.replay_capacity=4000",
          "sharing.sync_interval_steps=5"};
}

// The rounds of the undisturbed run: the embedded system gives the rounds of separate
// processes (Services.SeparateProcessesGiveTheSameRoundsAsTheEmbeddedRun).
Rounds undisturbed(const couav::config::Config& cfg, const std::string& method) {
  couav::cli::EmbeddedOptions o;
  o.domain_id = couav::transport::reserve_free_domain(60);
  o.method = method;
  couav::cli::EmbeddedSystem system(cfg, o);
  system.run(start_request("undisturbed", method, kTrain, kEval, cfg.seed));
  couav::test::wait_for_samples(system.metrics(), "undisturbed", kTrain + kEval);
  return couav::test::rounds_of(system.metrics(), "undisturbed");
}

// Where the fault strikes: a training episode after the first (so that a station has a
// checkpoint to take up) and a step early in it, drawn from $COUAV_FAULT_SEED.
struct FaultPoint {
  int episode = 0;
  int step = 0;
};

FaultPoint fault_point(const char* what) {
  const char* env = std::getenv("COUAV_FAULT_SEED");
  const unsigned seed = env != nullptr ? static_cast<unsigned>(std::strtoul(env, nullptr, 10)) : 1U;
  std::mt19937 rng(seed);
  const FaultPoint p{1 + static_cast<int>(rng() % (kTrain - 1)), 1 + static_cast<int>(rng() % 8)};
  std::cout << what << ": COUAV_FAULT_SEED=" << seed << " strikes at training episode " << p.episode
            << ", step " << p.step << "\n";
  return p;
}

// Polls the run's status (over gRPC) until it reaches `at` or ends.
void run_until(const ControlClient& fleet, const FaultPoint& at) {
  for (int i = 0; i < 6000; ++i) {
    const auto s = fleet.status();
    if (s.state() == control::RUN_STATE_DONE || s.state() == control::RUN_STATE_FAILED) return;
    if (s.phase() == control::PHASE_EVAL || static_cast<int>(s.episode()) > at.episode ||
        (static_cast<int>(s.episode()) == at.episode && s.step() >= at.step)) {
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// The run's fault events (RunEvent kind "fault"), as the collector keeps them.
std::vector<std::string> faults_of(const ControlClient& metrics, const std::string& run_id) {
  std::vector<std::string> out;
  const control::TimelineReply timeline = metrics.timeline(run_id);
  for (const auto& e : timeline.events()) {
    if (e.kind() == "fault") out.push_back(e.detail());
  }
  return out;
}

}  // namespace

TEST(Faults, AStationKilledMidEpisodeAndStartedAgainGivesTheRoundsOfTheUndisturbedRun) {
  const auto cfg = couav::test::small_run_config(7);
  const Rounds expected = undisturbed(cfg, "masac");
  const couav::test::TempDir tmp;
  couav::test::Deployment d(
      {.binary = COUAV_BINARY,
       .domain = couav::transport::reserve_free_domain(61),
       .method = "masac",
       .stations = 4,
       .sets = sets_of(cfg),
       .step_deadline_ms = 60000,
       .fleet_args = {},
       .station_args = [&](int g) {
         return std::vector<std::string>{
             "--checkpoint", (tmp.path() / ("station_" + std::to_string(g) + ".ckpt")).string()};
       }});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("station-kill", "masac", kTrain, kEval, cfg.seed));
  const FaultPoint at = fault_point("station_agent/2 killed");
  run_until(fleet, at);
  d.kill_and_restart(d.stations[2]);
  const auto status = couav::cli::wait_for_run(fleet, {});
  ASSERT_EQ(status.state(), control::RUN_STATE_DONE) << status.message();
  EXPECT_EQ(status.missed_decisions(), 0U);
  const ControlClient metrics(d.metrics->target());
  couav::test::wait_for_samples(metrics, "station-kill", kTrain + kEval);
  EXPECT_EQ(couav::test::rounds_of(metrics, "station-kill"), expected);
  const auto faults = faults_of(metrics, "station-kill");
  ASSERT_EQ(faults.size(), 1U) << ::testing::PrintToString(faults);
  EXPECT_NE(faults[0].find("station_agent/2 lost"), std::string::npos) << faults[0];
  EXPECT_NE(faults[0].find("played again as attempt 1 once it was back"), std::string::npos)
      << faults[0];
}

TEST(Faults, TheSatelliteLinkKilledMidEpisodeAndStartedAgainGivesTheRoundsOfTheUndisturbedRun) {
  const auto cfg = couav::test::small_run_config(8);
  const Rounds expected = undisturbed(cfg, "couav-pro");
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(62),
                             .method = "couav-pro",
                             .stations = 4,
                             .sets = sets_of(cfg),
                             .step_deadline_ms = 60000,
                             .fleet_args = {},
                             .station_args = {}});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("link-kill", "couav-pro", kTrain, kEval, cfg.seed));
  const FaultPoint at = fault_point("satellite_link killed");
  run_until(fleet, at);
  d.kill_and_restart(d.link);
  const auto status = couav::cli::wait_for_run(fleet, {});
  ASSERT_EQ(status.state(), control::RUN_STATE_DONE) << status.message();
  const ControlClient metrics(d.metrics->target());
  couav::test::wait_for_samples(metrics, "link-kill", kTrain + kEval);
  EXPECT_EQ(couav::test::rounds_of(metrics, "link-kill"), expected);
  const auto faults = faults_of(metrics, "link-kill");
  ASSERT_EQ(faults.size(), 1U) << ::testing::PrintToString(faults);
  EXPECT_NE(faults[0].find("satellite_link lost"), std::string::npos) << faults[0];
}
