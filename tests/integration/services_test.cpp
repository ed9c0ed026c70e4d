// The services over real DDS and gRPC: the embedded default (every service in this process) and
// every service in its own process on loopback. Each test uses a DDS domain of its own and
// waits on matched status and received data (inside the services), never on sleeps.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "couav/agents/training.hpp"
#include "couav/cli/control_client.hpp"
#include "couav/cli/ctl.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/test/configs.hpp"
#include "couav/test/deployment.hpp"
#include "couav/test/run_rounds.hpp"
#include "couav/test/service_process.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "foreign_participant.hpp"

using couav::cli::ControlClient;
using couav::cli::EmbeddedSystem;
using couav::test::ServiceProcess;

namespace {

// A DDS domain of its own for every system a test starts (reserved machine-wide, so tests
// running in parallel never share one).
std::uint32_t domain_for(int /*test*/) { return couav::transport::reserve_free_domain(10); }

couav::config::Config small_config() { return couav::test::small_run_config(5); }

using couav::test::Rounds;
using couav::test::rounds_of;
using couav::test::wait_for_samples;

// A Query's limit and its phase and episode range, applied by the store in SQL, select what
// filtering the whole answer would: the first rows of it, the rows of that episode.
void expect_limits_and_ranges_filter_alike(const ControlClient& metrics, const std::string& run) {
  using couav::control::QueryRequest;
  auto rows = [&](const QueryRequest& q) {
    std::vector<std::string> out;
    const auto reply = metrics.query(q);  // kept: rows() refers into it
    for (const auto& r : reply.rows()) out.push_back(r.ShortDebugString());
    return out;
  };
  for (const auto source :
       {couav::control::METRIC_SOURCE_EPISODE, couav::control::METRIC_SOURCE_TRAINING,
        couav::control::METRIC_SOURCE_LINK}) {
    for (const int phase :
         {-1, int{couav::control::PHASE_TRAIN}, int{couav::control::PHASE_EVAL}}) {
      QueryRequest q;
      q.set_run_id(run);
      q.set_source(source);
      if (phase >= 0) q.set_phase(static_cast<couav::control::Phase>(phase));
      const auto whole = rows(q);
      ASSERT_GT(whole.size(), 6U) << source << " " << phase;
      QueryRequest limited = q;
      limited.set_limit(5);
      EXPECT_EQ(rows(limited), std::vector<std::string>(whole.begin(), whole.begin() + 5))
          << source << " " << phase;
      QueryRequest ranged = q;
      ranged.set_episode_from(1);
      ranged.set_episode_to(1);
      std::vector<std::string> episode_1;
      const auto whole_reply = metrics.query(q);
      for (const auto& r : whole_reply.rows()) {
        if (r.episode() == 1) episode_1.push_back(r.ShortDebugString());
      }
      EXPECT_EQ(rows(ranged), episode_1) << source << " " << phase;
    }
  }
}

// What the in-process training loop gives for the same method, seed and configuration.
Rounds in_process(const couav::config::Config& cfg, const std::string& method, int train,
                  int eval) {
  auto policy = couav::methods::make_policy(method, cfg, cfg.seed);
  Rounds rounds;
  const auto names = couav::world::metric_names();
  auto put = [&](int phase, int episode, const couav::world::RoundMetrics& m) {
    const auto values = couav::world::metric_values(m);
    for (std::size_t i = 0; i < names.size(); ++i) rounds[{phase, episode}][names[i]] = values[i];
  };
  if (auto* learner = couav::methods::as_learner(*policy); learner != nullptr && train > 0) {
    for (const auto& r : couav::agents::train(*learner, cfg, 0, train))
      put(0, r.episode, r.metrics);
  }
  int e = 0;
  for (const auto& m : couav::agents::evaluate(*policy, cfg, eval)) put(1, e++, m);
  return rounds;
}

couav::cli::EmbeddedOptions embedded(std::uint32_t domain, const std::string& method) {
  couav::cli::EmbeddedOptions o;
  o.domain_id = domain;
  o.method = method;
  return o;
}

using couav::cli::start_request;

void expect_world_metrics_equal(const Rounds& got, const Rounds& expected) {
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [key, metrics] : expected) {
    ASSERT_TRUE(got.count(key)) << "phase " << key.first << " episode " << key.second;
    for (const auto& [name, value] : metrics) {
      EXPECT_EQ(got.at(key).at(name), value)
          << name << " phase " << key.first << " episode " << key.second;
    }
  }
}

// The rounds of an undisturbed run, its system ended before the next (one system at a time).
// One evaluation episode: a run ends only once every service has matched the others on DDS.
// Until then fleet_sim's wait for its participants counts any reader or writer on their topics,
// a foreign participant's included (telling them apart is DDS Security's job), and could start
// a run before the real station agent is matched: its first observation would then be lost.
void warm_up(EmbeddedSystem& system, const std::string& method, std::uint64_t seed) {
  system.run(start_request("warm-up", method, 0, 1, seed));
}

Rounds undisturbed_rounds(const couav::config::Config& cfg, const std::string& method, int train,
                          int eval, std::uint32_t domain) {
  EmbeddedSystem system(cfg, embedded(domain, method));
  warm_up(system, method, cfg.seed);  // as the attacked system does
  system.run(start_request("undisturbed", method, train, eval, cfg.seed));
  wait_for_samples(system.metrics(), "undisturbed", static_cast<std::uint64_t>(train + eval));
  return rounds_of(system.metrics(), "undisturbed");
}

// Every service of a method in its own process (stations 0: one central agent).
couav::test::Deployment deployment(std::uint32_t domain, const std::string& method,
                                   int stations_count, const std::vector<std::string>& sets,
                                   int step_deadline_ms = 10000) {
  return couav::test::Deployment({.binary = COUAV_BINARY,
                                  .domain = domain,
                                  .method = method,
                                  .stations = stations_count,
                                  .sets = sets,
                                  .step_deadline_ms = step_deadline_ms,
                                  // A station killed for good is given up soon (its episode
                                  // played again without it, docs/RELIABILITY.md).
                                  .fleet_args = {"--rejoin-timeout-ms", "5000"},
                                  .station_args = {}});
}

// Whether a service's gRPC health says SERVING (and its lifecycle is in `state`, if given).
bool serving(const ControlClient& service, couav::control::State state = {}) {
  using couav::transport::ServingStatus;
  auto health = ServingStatus::kUnknown;
  const auto channel = couav::transport::make_channel(service.target());
  return couav::transport::health_check(channel, "", health).ok() &&
         health == ServingStatus::kServing && (state == 0 || service.get_state().state() == state);
}

// The samples dropped on `topic` in a reply's rejected_samples (0 when it has no count).
std::uint64_t count_on(const google::protobuf::Map<std::string, std::uint64_t>& counts,
                       const std::string& topic) {
  return counts.count(topic) != 0 ? counts.at(topic) : 0;
}

}  // namespace

// The embedded default reproduces the in-process loop exactly: same seed and configuration,
// same per-round world metrics, for a distributed learner (CoUAV-Pro: satellite syncs cross the
// satellite_link service) and a centralised one. Every round reaches the collector once.
TEST(Services, EmbeddedRunReproducesTheInProcessLoopAndStoresEveryRoundOnce) {
  const auto cfg = small_config();
  int test = 0;
  for (const std::string method : {"couav-pro", "sac", "greedy"}) {
    const bool learns = couav::methods::method_info(method).learns;
    const int train = learns ? 2 : 0;
    EmbeddedSystem system(cfg, embedded(domain_for(test++), method));
    const auto status = system.run(start_request("t-" + method, method, train, 2, cfg.seed));
    EXPECT_EQ(status.state(), couav::control::RUN_STATE_DONE);
    EXPECT_EQ(status.missed_decisions(), 0U);
    wait_for_samples(system.metrics(), "t-" + method, train + 2U);
    const Rounds got = rounds_of(system.metrics(), "t-" + method);
    expect_world_metrics_equal(got, in_process(cfg, method, train, 2));
    couav::control::CountRequest c;
    c.set_run_id("t-" + method);
    const auto count = system.metrics().count(c);
    EXPECT_EQ(count.episode_samples(), static_cast<std::uint64_t>(train + 2)) << method;
    EXPECT_EQ(count.duplicates(), 0U);
    if (method == "couav-pro") {
      EXPECT_GT(got.begin()->second.at("satellite_messages"), 0.0);
      EXPECT_GT(count.link_samples(), 0U);
      // One TrainingMetrics sample per station and episode.
      EXPECT_EQ(count.training_samples(), 4U * (train + 2U));
      expect_limits_and_ranges_filter_alike(system.metrics(), "t-" + method);
    }
  }
}

// Every service in its own process on loopback gives the same rounds as the embedded run.
TEST(Services, SeparateProcessesGiveTheSameRoundsAsTheEmbeddedRun) {
  const auto cfg = small_config();
  auto d = deployment(domain_for(10), "masac", 4, couav::test::small_run_sets(cfg));
  const ControlClient fleet(d.fleet->target());
  const ControlClient metrics(d.metrics->target());
  fleet.start(start_request("mp", "masac", 2, 1, cfg.seed));
  const auto status = couav::cli::wait_for_run(fleet, {});
  EXPECT_EQ(status.missed_decisions(), 0U);
  wait_for_samples(metrics, "mp", 3);
  const Rounds processes = rounds_of(metrics, "mp");
  EmbeddedSystem system(cfg, embedded(domain_for(11), "masac"));
  system.run(start_request("emb", "masac", 2, 1, cfg.seed));
  wait_for_samples(system.metrics(), "emb", 3);
  const Rounds embedded = rounds_of(system.metrics(), "emb");
  ASSERT_EQ(processes.size(), 3U);
  EXPECT_EQ(processes, embedded);
  // A clean shutdown through the Lifecycle API ends the process with status 0.
  ControlClient(d.stations[0]->target()).change_state(couav::control::TRANSITION_SHUTDOWN);
  EXPECT_EQ(d.stations[0]->wait_exit(), 0);
}

// A station killed in the middle of a run: the run completes, the miss is counted and shows in
// the metrics that reach the collector.
TEST(Services, AStationKilledMidRunIsCountedAndTheRunCompletes) {
  const auto cfg = small_config();
  auto d = deployment(domain_for(20), "masac", 4, couav::test::small_run_sets(cfg),
                      /*step_deadline_ms=*/1500);
  const ControlClient fleet(d.fleet->target());
  const ControlClient metrics(d.metrics->target());
  fleet.start(start_request("kill", "masac", 3, 1, cfg.seed));
  // Kill station 2 once the run is under way (the status is polled over gRPC).
  for (int i = 0; i < 400; ++i) {
    const auto s = fleet.status();
    if (s.episode() >= 1 || s.state() != couav::control::RUN_STATE_RUNNING) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  d.stations[2]->kill_hard();
  const auto status = couav::cli::wait_for_run(fleet, {});
  EXPECT_EQ(status.state(), couav::control::RUN_STATE_DONE);
  EXPECT_GT(status.missed_decisions(), 0U);
  bool dead_reported = false;
  for (const auto& p : status.participants()) {
    if (p.participant() == "station_agent/2") dead_reported = !p.live() && p.missed_steps() > 0;
  }
  EXPECT_TRUE(dead_reported);
  wait_for_samples(metrics, "kill", 4);
  const Rounds rounds = rounds_of(metrics, "kill");
  ASSERT_EQ(rounds.size(), 4U);
  double missed = 0.0;
  for (const auto& [key, m] : rounds) missed += m.at("missed_decisions");
  EXPECT_GT(missed, 0.0);
}

// A central agent paused past the step deadline (alive, only late) misses that episode's
// remaining decisions and is waited for again at the next episode's first step, where it
// rejoins: the later episodes have no missed decision. Before, with no live participant left
// to wait for, fleet_sim raced through the rest of the run with every decision missed.
TEST(Services, ACentralAgentPausedPastTheDeadlineRejoinsAtTheNextEpisode) {
  const auto cfg = small_config();
  // A 3 s deadline and a 4.5 s pause: under TSan a step across processes once took more than
  // the former 1 s without any pause (a sample recovered by a retransmission).
  auto d = deployment(domain_for(21), "greedy", 0, couav::test::small_run_sets(cfg),
                      /*step_deadline_ms=*/3000);
  const ControlClient fleet(d.fleet->target());
  const ControlClient metrics(d.metrics->target());
  fleet.start(start_request("pause", "greedy", 0, 4, cfg.seed));
  for (int i = 0; i < 400; ++i) {  // into the second episode (the status is polled over gRPC)
    const auto s = fleet.status();
    if ((s.episode() >= 1 && s.step() >= 3) || s.state() != couav::control::RUN_STATE_RUNNING) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  d.stations[0]->pause_for(std::chrono::milliseconds(4500));
  const auto status = couav::cli::wait_for_run(fleet, {});
  ASSERT_EQ(status.state(), couav::control::RUN_STATE_DONE);
  EXPECT_GT(status.missed_decisions(), 0U);
  wait_for_samples(metrics, "pause", 4);
  const Rounds rounds = rounds_of(metrics, "pause");
  ASSERT_EQ(rounds.size(), 4U);
  EXPECT_GT(rounds.at({1, 1}).at("missed_decisions"), 0.0);
  EXPECT_EQ(rounds.at({1, 3}).at("missed_decisions"), 0.0) << "the agent did not rejoin";
  EXPECT_GT(rounds.at({1, 3}).at("average_reward"), 0.0);
}

// A station that cannot decide (its learner diverged, say) says so in its Actions: the fleet
// fails the run with its reason instead of carrying on without it. A failure sent for a station
// that is not a participant of the run is ignored.
TEST(Services, AStationsFailureFailsTheRunWithItsReason) {
  namespace tp = couav::transport;
  const auto cfg = small_config();
  const std::uint32_t domain = domain_for(25);
  EmbeddedSystem system(cfg, {.domain_id = domain,
                              .method = "masac",
                              .database_path = ":memory:",
                              .http_address = "127.0.0.1:0",
                              .collector_data_dir = {},
                              .station_data_dir = {},
                              .step_deadline = std::chrono::milliseconds(20000),
                              .participant_profile = {},
                              .keystore = {},
                              .tls = {},
                              .station_agents = false});
  // This test's one participant plays the four stations: station 1 reports a failure at its
  // first observation; the others stay silent, so the step waits (up to its deadline) and the
  // failure is what ends it.
  tp::Participant participant(domain, couav::cli::embedded_participant_profile(),
                              tp::default_profiles_file(), "failing_station");
  std::vector<std::unique_ptr<tp::Reader<couav::msg::Observation>>> observations;
  for (int g = 0; g < 4; ++g) {
    observations.push_back(std::make_unique<tp::Reader<couav::msg::Observation>>(
        participant, tp::topics::station_topic(tp::topics::kObservation, g),
        tp::profiles::kInProcessKeepAll));
  }
  // One Actions writer per station, on its own topic, as four station agents would have: the
  // fleet waits for each before it starts the run.
  std::vector<std::unique_ptr<tp::Writer<couav::msg::Actions>>> writers;
  for (int g = 0; g < 4; ++g) {
    writers.push_back(std::make_unique<tp::Writer<couav::msg::Actions>>(
        participant, tp::topics::station_topic(tp::topics::kActions, g),
        tp::profiles::kInProcessKeepAll));
  }
  for (const auto& r : observations) ASSERT_TRUE(r->wait_for_matched(1, std::chrono::seconds(30)));
  for (const auto& w : writers) ASSERT_TRUE(w->wait_for_matched(1, std::chrono::seconds(30)));
  // And it announces the four, as their nodes would: the fleet checks them before the run.
  tp::Writer<couav::msg::ParticipantInfo> announcer(participant, tp::topics::kParticipantInfo,
                                                    tp::profiles::kLatestState);
  for (int g = 0; g < 4; ++g) {
    announcer.write(couav::service::announcement_of(tp::topics::station_participant(g),
                                                    "station_agent", couav::service::State::kActive,
                                                    "masac", cfg));
  }
  auto& actions = *writers[1];
  system.fleet().start(start_request("failing", "masac", 1, 0, cfg.seed));
  ASSERT_TRUE(observations[1]->wait_for_data(std::chrono::seconds(30)));
  std::vector<couav::msg::Observation> in;
  observations[1]->take_all(in);
  ASSERT_FALSE(in.empty());
  couav::msg::Actions out;
  out.run_id(in[0].run_id());
  out.episode(in[0].episode());
  out.phase(in[0].phase());
  out.step(in[0].step());
  out.station(9);  // not a participant: ignored
  out.failure("an impostor's failure");
  actions.write(out);
  out.station(0);  // a participant, but on station 1's topic: not station 0's, ignored
  out.failure("an impostor's failure as station 0");
  actions.write(out);
  out.station(1);
  out.failure("station_agent/1 (masac) failed: the SAC critic loss is nan");
  actions.write(out);
  EXPECT_THROW(couav::cli::wait_for_run(system.fleet(), {}), couav::cli::ControlError);
  const auto status = system.fleet().status();
  EXPECT_EQ(status.state(), couav::control::RUN_STATE_FAILED);
  EXPECT_NE(status.message().find("station 1 failed: station_agent/1 (masac) failed: the SAC "
                                  "critic loss is nan"),
            std::string::npos)
      << status.message();
  EXPECT_EQ(status.message().find("impostor"), std::string::npos) << status.message();
}

// What a client names for the services to write or read stays inside the folders the services
// were started with: an escape, a symbolic link, a device or the live database is refused
// naming the path, and changes nothing (before: any path, written as the services' user).
TEST(Services, ClientPathsStayInsideTheServicesOwnFolders) {
  namespace fs = std::filesystem;
  const couav::test::TempDir tmp;
  const fs::path dir = tmp.path();
  fs::create_directories(dir / "models");
  auto options = embedded(domain_for(35), "sac");
  options.database_path = (dir / "metrics.sqlite").string();  // the export folder: dir
  options.station_data_dir = (dir / "models").string();
  EmbeddedSystem system(small_config(), options);
  auto refused = [](const auto& call, const std::string& says, const char* code) {
    try {
      call();
      ADD_FAILURE() << says << ": accepted";
    } catch (const couav::cli::ControlError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(code), std::string::npos) << e.what();
    }
  };
  const auto& station = system.stations()[0];
  for (const std::string bad : {"../escape.ckpt", "/tmp/escape.ckpt", "a/../../escape.ckpt"}) {
    refused([&] { station.checkpoint(bad); }, "path: '" + bad + "'", "code 3");
  }
  EXPECT_FALSE(fs::exists(dir / "escape.ckpt"));
  const auto saved = station.checkpoint("sac/central.ckpt");
  EXPECT_EQ(fs::path(saved.path()), fs::canonical(dir / "models") / "sac" / "central.ckpt");
  EXPECT_GT(fs::file_size(saved.path()), 0U);
  EXPECT_EQ(station.restore("sac/central.ckpt").episode(), 0U);
  ASSERT_EQ(::mkfifo((dir / "models" / "fifo").c_str(), 0600), 0);  // a Restore would block
  refused([&] { station.restore("fifo"); }, "is not a regular file", "code 3");
  refused([&] { station.restore("missing.ckpt"); }, "does not exist", "code 3");

  couav::control::ExportCsvRequest csv;
  for (const std::string bad : {"metrics.sqlite", "metrics.sqlite-wal", "../escape.csv"}) {
    csv.set_path(bad);
    refused([&] { system.metrics().export_csv(csv); }, "path: '" + bad + "'", "code 3");
  }
  EXPECT_FALSE(fs::exists(dir.parent_path() / "escape.csv"));
  csv.set_path("exports/all.csv");
  EXPECT_EQ(fs::path(system.metrics().export_csv(csv).path()),
            fs::canonical(dir) / "exports" / "all.csv");
  EXPECT_TRUE(fs::is_regular_file(dir / "exports" / "all.csv"));

  // Without the folders (the defaults of an in-memory store and of a station agent given no
  // --data-dir), both are refused as preconditions.
  EmbeddedSystem bare(small_config(), embedded(domain_for(36), "sac"));
  refused([&] { bare.stations()[0].checkpoint("x.ckpt"); }, "--data-dir", "code 9");
  csv.set_path("x.csv");
  refused([&] { bare.metrics().export_csv(csv); }, "--data-dir", "code 9");
}

// A link sample whose count is not one (NaN, negative, 1e300: casting it to an integer was
// undefined behaviour) is rejected naming the metric; the collector stores the good samples
// around it and stays SERVING.
TEST(Services, LinkSamplesWithCountsThatAreNotCountsAreRejected) {
  namespace tp = couav::transport;
  const std::uint32_t domain = domain_for(40);
  EmbeddedSystem system(small_config(), embedded(domain, "greedy"));
  tp::Participant participant(domain, couav::cli::embedded_participant_profile(),
                              tp::default_profiles_file(), "link_forger");
  tp::Writer<couav::msg::LinkMetrics> writer(participant, tp::topics::kLinkMetrics,
                                             tp::profiles::kLinkMetrics);
  ASSERT_TRUE(writer.wait_for_matched(1, std::chrono::seconds(30)));
  auto sample = [](const std::string& run, int step, double bytes) {
    couav::msg::LinkMetrics m;
    m.run_id(run);
    m.step(step);
    for (const auto& [name, value] : {std::pair<const char*, double>{"uplink_messages", 4.0},
                                      {"uplink_bytes", bytes},
                                      {"uplink_cost", 0.5}}) {
      couav::msg::Metric x;
      x.name(name);
      x.value(value);
      m.metrics().push_back(x);
    }
    return m;
  };
  int step = 0;
  for (const double bad : {std::nan(""), -1.0, 1e300}) writer.write(sample("forged", step++, bad));
  writer.write(sample("good", 0, 640.0));
  couav::control::CountRequest good;
  good.set_run_id("good");
  for (int i = 0; i < 400 && system.metrics().count(good).link_samples() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC, not DDS
  }
  EXPECT_GT(system.metrics().count(good).link_samples(), 0U);
  couav::control::CountRequest forged;
  forged.set_run_id("forged");
  EXPECT_EQ(system.metrics().count(forged).link_samples(), 0U);
  EXPECT_TRUE(serving(system.metrics()));
}

// A foreign participant publishes malformed samples of every type the services read through a
// run (foreign_participant.hpp): the run's rounds are an undisturbed run's, every service stays
// SERVING and counts its drops on each topic attacked (before, forged samples changed a run).
TEST(Services, MalformedSamplesOfAForeignParticipantAreCountedAndChangeNoRun) {
  const auto cfg = small_config();
  int test = 50;
  for (const auto& [method, train, eval] :
       {std::tuple{std::string("couav-pro"), 1, 1}, std::tuple{std::string("greedy"), 0, 2}}) {
    const auto rounds = static_cast<std::uint64_t>(train + eval);
    const Rounds expected = undisturbed_rounds(cfg, method, train, eval, domain_for(test++));
    ASSERT_EQ(expected.size(), rounds);
    const std::uint32_t domain = domain_for(test++);
    EmbeddedSystem system(cfg, embedded(domain, method));
    warm_up(system, method, cfg.seed);
    const bool centralised = !couav::methods::method_info(method).distributed;
    couav::test::ForeignParticipant foreign(domain, centralised, cfg);
    ASSERT_TRUE(foreign.wait_for_services(std::chrono::seconds(30))) << method;
    ASSERT_TRUE(foreign.publish_metrics(std::chrono::seconds(30))) << method;
    foreign.start();
    const auto status = system.run(start_request("attacked", method, train, eval, cfg.seed));
    foreign.stop();
    EXPECT_EQ(status.state(), couav::control::RUN_STATE_DONE) << status.message();
    EXPECT_GT(foreign.bursts(), 0U);
    wait_for_samples(system.metrics(), "attacked", rounds);
    EXPECT_EQ(rounds_of(system.metrics(), "attacked"), expected) << method;
    std::vector<std::pair<const ControlClient*, std::string>> attacked = {
        {&system.fleet(), foreign.actions_topic()},  {&system.fleet(), "couav/link/response"},
        {&system.satellite(), "couav/link/request"}, {&system.metrics(), "couav/metrics/episode"},
        {&system.metrics(), "couav/metrics/link"},   {&system.metrics(), foreign.training_topic()}};
    for (std::size_t g = 0; g < system.stations().size(); ++g) {
      attacked.emplace_back(&system.stations()[g], foreign.observation_topic(g));
    }
    for (const auto& [client, topic] : attacked) {
      for (int i = 0; i < 200 && count_on(client->get_state().rejected_samples(), topic) == 0;
           ++i) {  // the collector counts as it stores, asynchronously: poll its RPC
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
      }
      EXPECT_GT(count_on(client->get_state().rejected_samples(), topic), 0U)
          << method << " " << topic;
      EXPECT_TRUE(serving(*client, couav::control::STATE_ACTIVE)) << method << " " << topic;
    }
    EXPECT_GT(count_on(system.fleet().status().rejected_samples(), foreign.actions_topic()), 0U);
  }
}

TEST(Services, BadRequestsGetInvalidArgumentNamingTheField) {
  const auto cfg = small_config();
  EmbeddedSystem system(cfg, embedded(domain_for(30), "greedy"));
  try {
    system.fleet().start(start_request("x", "no-such-method", 0, 1, 1));
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("method:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("code 3"), std::string::npos)
        << e.what();  // INVALID_ARGUMENT
  }
  // A run id the size of a file (it once made every later call fail on gRPC's metadata limit)
  // or with a newline (it would split the services' log lines) is refused, and no run starts.
  for (const auto& [id, says] : std::vector<std::pair<std::string, std::string>>{
           {std::string(129, 'r'), "129 bytes"}, {"two\nlines", "byte 3 is 0x0a"}}) {
    try {
      system.fleet().start(start_request(id, "greedy", 0, 1, 1));
      ADD_FAILURE() << "accepted";
    } catch (const couav::cli::ControlError& e) {
      EXPECT_NE(std::string(e.what()).find("run_id: " + says), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("code 3"), std::string::npos) << e.what();
    }
  }
  // A request the size of a file is refused before it is parsed (it once made every later call
  // fail on gRPC's metadata limit); the server goes on answering.
  try {
    system.fleet().start(start_request(std::string(3 << 20, 'r'), "greedy", 0, 1, 1));
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("code 8"), std::string::npos) << e.what();
  }
  EXPECT_EQ(system.fleet().status().state(), couav::control::RUN_STATE_IDLE);
  couav::control::QueryRequest bad_filter;
  bad_filter.set_metric("average reward");
  try {
    (void)system.metrics().query(bad_filter);
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("metric: byte 7 is 0x20"), std::string::npos) << e.what();
  }
  // `ctl configure` with a bad value or key: refused naming it, and the fleet stays active
  // (it used to be taken down to unconfigured before the configuration was read).
  for (const std::string_view set : {"world.num_tasks=nan", "world.no_such_key=1"}) {
    std::ostringstream out, err;
    const std::string_view args[] = {"ctl",       "--target", system.fleet().target(),
                                     "configure", "--set",    set};
    EXPECT_EQ(couav::cli::ctl_main(args, out, err), 1) << err.str();
    EXPECT_NE(err.str().find(set.substr(0, set.find('='))), std::string::npos) << err.str();
    EXPECT_EQ(system.fleet().get_state().state(), couav::control::STATE_ACTIVE);
  }
  auto rescaled = start_request("x", "greedy", 0, 1, 1);
  rescaled.set_scale(cfg.world.num_tasks + 10);  // the stations would not know the scenarios
  try {
    system.fleet().start(rescaled);
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("scale:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("world.num_tasks"), std::string::npos) << e.what();
  }
  couav::control::SetImpairmentsRequest bad;
  (*bad.mutable_fields())["uplink_latency_s"] = "-1";
  try {
    system.satellite().set_impairments(bad);
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("fields[uplink_latency_s]"), std::string::npos)
        << e.what();
  }
  try {
    system.stations()[0].checkpoint("");
    ADD_FAILURE() << "accepted";
  } catch (const couav::cli::ControlError& e) {
    EXPECT_NE(std::string(e.what()).find("path"), std::string::npos) << e.what();
  }
}
