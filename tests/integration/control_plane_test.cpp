// The control plane a script drives (issue: checked starts, idempotent Start, streaming
// status): fleet_sim refuses a run whose participants disagree with it, naming the participant
// and the first difference; a repeated Start is one run; WatchStatus streams every change.
// Each test has a DDS domain of its own and waits on matched status and received data.
#include <gtest/gtest.h>

#include <future>
#include <string>
#include <thread>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/test/configs.hpp"
#include "couav/test/run_rounds.hpp"
#include "couav/test/service_process.hpp"
#include "couav/transport/dds.hpp"

using couav::cli::ControlClient;
using couav::cli::ControlError;
using couav::cli::EmbeddedSystem;
using couav::cli::start_request;
using couav::test::ServiceProcess;
namespace tp = couav::transport;

namespace {

constexpr auto kGuard = std::chrono::seconds(30);  // failure guard only

std::uint32_t own_domain() { return tp::reserve_free_domain(40); }

// The message of the ControlError `call` throws ("" and a test failure if it succeeds).
template <class Call>
std::string refusal_of(Call&& call) {
  try {
    call();
  } catch (const ControlError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted";
  return {};
}

bool says(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

// Four stations announced by this test's participant (as four station agents would): one of
// another method, configuration or seed is refused, naming it and the difference, and no run
// starts. Before, the run started and the station's learner silently used its own.
TEST(ControlPlane, StartRefusesAStationOfAnotherMethodConfigurationOrSeedNamingIt) {
  const auto cfg = couav::test::small_run_config(3);
  const std::uint32_t domain = own_domain();
  couav::cli::EmbeddedOptions options;
  options.domain_id = domain;
  options.method = "masac";
  options.station_agents = false;
  EmbeddedSystem system(cfg, options);
  tp::Participant participant(domain, couav::cli::embedded_participant_profile(),
                              tp::default_profiles_file(), "announcer");
  tp::Writer<couav::msg::ParticipantInfo> announcer(participant, tp::topics::kParticipantInfo,
                                                    tp::profiles::kLatestState);
  ASSERT_TRUE(announcer.wait_for_matched(1, kGuard));  // fleet_sim's reader
  const auto announce = [&](int station, const std::string& method,
                            const couav::config::Config& as) {
    announcer.write(couav::service::announcement_of(tp::topics::station_participant(station),
                                                    "station_agent", couav::service::State::kActive,
                                                    method, as));
    ASSERT_TRUE(announcer.wait_for_acknowledgments(kGuard));
  };
  for (int g = 0; g < 4; ++g) announce(g, "masac", cfg);
  const auto request = start_request("checked", "masac", 1, 1, cfg.seed);

  announce(2, "dqn", cfg);
  std::string why = refusal_of([&] { system.fleet().start(request); });
  EXPECT_TRUE(says(why, "station_agent/2 runs method 'dqn', the run's is 'masac'")) << why;
  EXPECT_TRUE(says(why, "gRPC code 9")) << why;  // FAILED_PRECONDITION

  auto other = cfg;
  other.world.area_m = 2000.0;
  announce(2, "masac", other);
  why = refusal_of([&] { system.fleet().start(request); });
  EXPECT_TRUE(says(why,
                   "station_agent/2's configuration differs from fleet_sim's at "
                   "world.area_m: 2000.0 (fleet_sim: 1500.0)"))
      << why;

  announce(2, "masac", cfg);
  other = cfg;
  other.seed = 8;
  announce(0, "masac", other);
  why = refusal_of([&] { system.fleet().start(request); });
  EXPECT_TRUE(says(why, "station_agent/0 is configured with seed 8, the run's seed is 3")) << why;
  // The request's seed is the run's: the stations' seed 3 then differs from it.
  announce(0, "masac", cfg);
  why = refusal_of([&] { system.fleet().start(start_request("checked", "masac", 1, 1, 4)); });
  EXPECT_TRUE(says(why, "is configured with seed 3, the run's seed is 4")) << why;

  // Nothing started: no run, and the refused run id is free.
  const auto status = system.fleet().status();
  EXPECT_EQ(status.state(), couav::control::RUN_STATE_IDLE);
  EXPECT_EQ(status.run_id(), "");
}

// Every service in its own process, as compose runs them: the link started with another
// configuration and the central station with another seed are refused in turn, each named;
// configured like the others through its Lifecycle API, the run starts and completes.
TEST(ControlPlane, ServicesStartedWithAnotherConfigurationOrSeedAreRefusedUntilConfiguredAlike) {
  const std::vector<std::string> sets = {"seed=2", "world.num_tasks=20", "rl.hidden_units=16",
                                         "rl.batch_size=8", "rl.warmup_transitions=16"};
  const std::string domain = std::to_string(own_domain());
  const auto args = [&](std::vector<std::string> a, const std::vector<std::string>& extra) {
    a.insert(a.end(), {"--domain", domain});
    for (const auto& s : sets) a.insert(a.end(), {"--set", s});
    for (const auto& s : extra) a.insert(a.end(), {"--set", s});
    return a;
  };
  ServiceProcess link(COUAV_BINARY, args({"satellite_link"}, {"world.area_m=1800"}));
  ServiceProcess station(COUAV_BINARY,
                         args({"station_agent", "--method", "sac", "--central"}, {"seed=9"}));
  ServiceProcess fleet_process(COUAV_BINARY, args({"fleet_sim"}, {}));
  const ControlClient fleet(fleet_process.target());
  const auto request = start_request("agreed", "sac", 1, 1, 0);

  std::string why = refusal_of([&] { fleet.start(request); });
  EXPECT_TRUE(says(why,
                   "satellite_link's configuration differs from fleet_sim's at "
                   "world.area_m: 1800.0"))
      << why;
  const auto reconfigure = [&](const ServiceProcess& service) {
    const ControlClient client(service.target());
    client.change_state(couav::control::TRANSITION_DEACTIVATE);
    client.change_state(couav::control::TRANSITION_CLEANUP);
    client.change_state(couav::control::TRANSITION_CONFIGURE, {}, sets);
    client.change_state(couav::control::TRANSITION_ACTIVATE);
  };
  reconfigure(link);
  why = refusal_of([&] { fleet.start(request); });
  EXPECT_TRUE(says(why, "station_agent/central is configured with seed 9, the run's seed is 2"))
      << why;
  EXPECT_EQ(fleet.status().state(), couav::control::RUN_STATE_IDLE);
  reconfigure(station);
  EXPECT_EQ(fleet.start(request).run_id(), "agreed");
  const auto status = couav::cli::wait_for_run(fleet, {});
  EXPECT_EQ(status.state(), couav::control::RUN_STATE_DONE);
  EXPECT_EQ(status.missed_decisions(), 0U);
}

// A Start repeated (a client that retries after a lost answer) returns the run it repeats and
// starts nothing; another request under the same run id is ALREADY_EXISTS. Before, each Start
// was a run of its own and the collector got every round twice.
TEST(ControlPlane, AStartRepeatedIsOneRunAndAnotherRequestUnderItsIdIsRefused) {
  const auto cfg = couav::test::small_run_config(5);
  couav::cli::EmbeddedOptions options;
  options.domain_id = own_domain();
  options.method = "greedy";
  EmbeddedSystem system(cfg, options);
  const auto request = start_request("once", "greedy", 0, 2, cfg.seed);
  // Two at once (a retry while the first is still checking the participants), then one more
  // while the run runs: each is the one run.
  auto first = std::async(std::launch::async, [&] { return system.fleet().start(request); });
  auto second = std::async(std::launch::async, [&] { return system.fleet().start(request); });
  EXPECT_EQ(first.get().run_id(), "once");
  EXPECT_EQ(second.get().run_id(), "once");
  EXPECT_EQ(system.fleet().start(request).run_id(), "once");  // while it runs
  const auto status = couav::cli::wait_for_run(system.fleet(), {}, "once");
  EXPECT_EQ(status.state(), couav::control::RUN_STATE_DONE);
  EXPECT_EQ(system.fleet().start(request).run_id(), "once");  // after it is done
  EXPECT_EQ(system.fleet().status().state(), couav::control::RUN_STATE_DONE);
  couav::test::wait_for_samples(system.metrics(), "once", 2);
  couav::control::CountRequest count;
  count.set_run_id("once");
  const auto counted = system.metrics().count(count);
  EXPECT_EQ(counted.episode_samples(), 2U);
  EXPECT_EQ(counted.duplicates(), 0U);

  auto changed = request;
  changed.set_eval_episodes(3);
  const std::string why = refusal_of([&] { system.fleet().start(changed); });
  EXPECT_TRUE(says(why, "run_id: run once exists with another request")) << why;
  EXPECT_TRUE(says(why, "gRPC code 6")) << why;  // ALREADY_EXISTS
}

// A watch opened before the Start sees the run's every change in order: running, each of its
// episodes, done; then the stream ends.
TEST(ControlPlane, WatchStatusSeesEveryStateChangeOfAShortRun) {
  const auto cfg = couav::test::small_run_config(5);
  couav::cli::EmbeddedOptions options;
  options.domain_id = own_domain();
  options.method = "greedy";
  EmbeddedSystem system(cfg, options);
  std::promise<void> watching;
  std::vector<couav::control::StatusReply> seen;
  std::string watch_error;
  std::thread watcher([&] {
    bool first = true;
    try {
      // The longest interval: what arrives is the event log alone, no step snapshots.
      system.fleet().watch_status("watched", std::chrono::milliseconds(600000),
                                  [&](const couav::control::StatusReply& s) {
                                    seen.push_back(s);
                                    if (first) watching.set_value();
                                    first = false;
                                  });
    } catch (const std::exception& e) {
      watch_error = e.what();
    }
    if (first) watching.set_value();  // nothing came: the test below fails, it does not hang
  });
  watching.get_future().wait();
  system.fleet().start(start_request("watched", "greedy", 0, 4, cfg.seed));
  watcher.join();
  EXPECT_EQ(watch_error, "");
  ASSERT_GE(seen.size(), 3U);
  EXPECT_EQ(seen.front().state(), couav::control::RUN_STATE_IDLE);  // before the Start
  EXPECT_EQ(seen.back().state(), couav::control::RUN_STATE_DONE);
  EXPECT_EQ(seen.back().run_id(), "watched");
  std::vector<std::uint32_t> episodes;
  for (const auto& s : seen) {
    if (s.state() != couav::control::RUN_STATE_RUNNING) continue;
    EXPECT_EQ(s.run_id(), "watched");
    if (episodes.empty() || episodes.back() != s.episode()) episodes.push_back(s.episode());
  }
  EXPECT_EQ(episodes, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  // Watching the current run once it is over ends at once with its last status; so does
  // watching a run that is over once another has started since.
  const auto last = system.fleet().watch_status("", std::chrono::milliseconds(0), {});
  EXPECT_EQ(last.state(), couav::control::RUN_STATE_DONE);
  system.run(start_request("next", "greedy", 0, 1, cfg.seed));
  const auto earlier = system.fleet().watch_status("watched", std::chrono::milliseconds(0), {});
  EXPECT_EQ(earlier.run_id(), "watched");
  EXPECT_EQ(earlier.state(), couav::control::RUN_STATE_DONE);
  EXPECT_EQ(earlier.episode(), 3U);
}
