// Faults survived (docs/RELIABILITY.md): a service killed with SIGKILL at a seeded step of a
// training run, every service in its own process, and started again with the same command line
// (as compose's restart policy does). The episode it was lost in is abandoned and played again
// once it is back, the stations that were in it go back to their state at its start, and the
// run gives exactly the rounds of the undisturbed run of the same seed. The step is drawn from
// $COUAV_FAULT_SEED (default 1) and logged, so that a failure can be replayed. Each test has a
// DDS domain of its own; the waits are on the run's status and the collector's data.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/test/configs.hpp"
#include "couav/test/deployment.hpp"
#include "couav/test/run_rounds.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/util/files.hpp"

using couav::cli::ControlClient;
using couav::cli::start_request;
using couav::test::Rounds;
namespace control = couav::control;

namespace {

constexpr int kTrain = 4;
constexpr int kEval = 1;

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

// Polls the run's status (over gRPC) until it reaches `at` or ends (a failure guard of 300 s:
// a sanitized build is slow).
void run_until(const ControlClient& fleet, const FaultPoint& at) {
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (std::chrono::steady_clock::now() < guard) {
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

// Which service the fault strikes.
enum class Victim : std::uint8_t { kStation2, kLink, kFleet, kCollector };

struct Survived {
  Rounds rounds;
  std::vector<std::string> faults;  // the run's fault events
  control::StatusReply status;
};

// A training run of `method` with every service in its own process (station agents with a
// checkpoint, fleet_sim with a run record, both in a folder of the test's), `victim` killed
// at the fault point and started again with its command line, as a supervisor would.
Survived run_with_fault(const std::string& method, std::uint64_t seed, Victim victim,
                        const std::string& run_id, bool sigterm = false) {
  const auto cfg = couav::test::small_run_config(seed);
  const couav::test::TempDir tmp;
  couav::test::Deployment d(
      {.binary = COUAV_BINARY,
       .domain = couav::transport::reserve_free_domain(61),
       .method = method,
       .stations = 4,
       .sets = couav::test::small_run_sets(cfg),
       .step_deadline_ms = 60000,
       .fleet_args = {"--data-dir", tmp.path().string()},
       .station_args = [&](int g) {
         return std::vector<std::string>{
             "--checkpoint", (tmp.path() / ("station_" + std::to_string(g) + ".ckpt")).string()};
       }});
  ControlClient(d.fleet->target()).start(start_request(run_id, method, kTrain, kEval, cfg.seed));
  const FaultPoint at = fault_point(run_id.c_str());
  run_until(ControlClient(d.fleet->target()), at);
  const auto restart = [&](couav::test::ServiceProcess*& service) {
    if (sigterm) {
      d.terminate_and_restart(service);
    } else {
      d.kill_and_restart(service);
    }
  };
  switch (victim) {
    case Victim::kStation2: restart(d.stations[2]); break;
    case Victim::kLink: restart(d.link); break;
    case Victim::kFleet: restart(d.fleet); break;
    case Victim::kCollector: restart(d.metrics); break;
  }
  const ControlClient fleet(d.fleet->target());
  // A restarted fleet_sim resumes the run it finds in its data directory (a failure guard of
  // 150 s: its checked start waits up to the rejoin timeout, 120 s, for the participants).
  for (int i = 0; i < 15000 && fleet.status().run_id() != run_id; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling an RPC
  }
  Survived out;
  out.status = couav::cli::wait_for_run(fleet, {});
  const ControlClient metrics(d.metrics->target());
  // A collector started again gets the run's samples once the writers match it (their
  // TRANSIENT_LOCAL histories): a failure guard of 60 s, not the helper's 5.
  control::CountRequest count;
  count.set_run_id(run_id);
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (metrics.count(count).episode_samples() < kTrain + kEval &&
         std::chrono::steady_clock::now() < guard) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC
  }
  out.rounds = couav::test::rounds_of(metrics, run_id);
  out.faults = faults_of(metrics, run_id);
  return out;
}

void expect_one_fault(const Survived& s, const std::string& says) {
  ASSERT_EQ(s.faults.size(), 1U) << ::testing::PrintToString(s.faults);
  EXPECT_NE(s.faults[0].find(says), std::string::npos) << s.faults[0];
}

}  // namespace

TEST(Faults, AStationKilledMidEpisodeAndStartedAgainGivesTheRoundsOfTheUndisturbedRun) {
  const Survived s = run_with_fault("masac", 7, Victim::kStation2, "station-kill");
  ASSERT_EQ(s.status.state(), control::RUN_STATE_DONE) << s.status.message();
  EXPECT_EQ(s.status.missed_decisions(), 0U);
  EXPECT_EQ(s.rounds, undisturbed(couav::test::small_run_config(7), "masac"));
  expect_one_fault(s, "station_agent/2 lost");
  expect_one_fault(s, "played again as attempt 1 once it was back");
}

// SIGTERM (`docker stop`, a supervisor's restart) is as a kill to the run, only sooner: the
// station's participant leaves at once.
TEST(Faults, AStationStoppedWithSigtermAndStartedAgainGivesTheRoundsOfTheUndisturbedRun) {
  const Survived s = run_with_fault("masac", 14, Victim::kStation2, "station-term", true);
  ASSERT_EQ(s.status.state(), control::RUN_STATE_DONE) << s.status.message();
  EXPECT_EQ(s.rounds, undisturbed(couav::test::small_run_config(14), "masac"));
  expect_one_fault(s, "station_agent/2");
}

TEST(Faults, TheSatelliteLinkKilledMidEpisodeAndStartedAgainGivesTheRoundsOfTheUndisturbedRun) {
  const Survived s = run_with_fault("couav-pro", 8, Victim::kLink, "link-kill");
  ASSERT_EQ(s.status.state(), control::RUN_STATE_DONE) << s.status.message();
  EXPECT_EQ(s.rounds, undisturbed(couav::test::small_run_config(8), "couav-pro"));
  expect_one_fault(s, "satellite_link lost");
}

// The episodes the killed fleet_sim played are in the collector because it waited at each
// episode's end for the collector to acknowledge them (matched first: right after a start the
// collector may not be discovered yet).
TEST(Faults, FleetSimKilledMidEpisodeAndStartedAgainResumesItsRunWithTheUndisturbedRounds) {
  const Survived s = run_with_fault("couav-pro", 9, Victim::kFleet, "fleet-kill");
  ASSERT_EQ(s.status.state(), control::RUN_STATE_DONE) << s.status.message();
  EXPECT_EQ(s.status.run_id(), "fleet-kill");
  EXPECT_EQ(s.rounds, undisturbed(couav::test::small_run_config(9), "couav-pro"));
  expect_one_fault(s, "fleet_sim started again");
}

// The collector needs no replay: the metrics topics are TRANSIENT_LOCAL, so a collector started
// again (here with an empty in-memory database) receives every sample written before it.
TEST(Faults, TheCollectorKilledMidRunAndStartedAgainHoldsEveryRoundOnce) {
  const Survived s = run_with_fault("masac", 10, Victim::kCollector, "collector-kill");
  ASSERT_EQ(s.status.state(), control::RUN_STATE_DONE) << s.status.message();
  EXPECT_EQ(s.rounds, undisturbed(couav::test::small_run_config(10), "masac"));
  EXPECT_TRUE(s.faults.empty()) << ::testing::PrintToString(s.faults);
}

namespace {

// A small disk: a tmpfs mounted on `at` (root only) for as long as the object lives.
class SmallDisk {
 public:
  explicit SmallDisk(const std::filesystem::path& at) : at_(at) {
    std::filesystem::create_directories(at_);
    if (::mount("tmpfs", at_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=64m,mode=0700") != 0) {
      error_ = std::strerror(errno);
      permitted_ = errno != EPERM;
    }
  }
  ~SmallDisk() {
    if (error_.empty()) ::umount2(at_.c_str(), MNT_DETACH);
  }
  // "" once mounted, else why not; `permitted` false when mounting is not allowed here (root
  // without CAP_SYS_ADMIN, in a container).
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] bool permitted() const { return permitted_; }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;

  // Writes a file until the disk is full.
  void fill() const {
    std::ofstream out(at_ / "filler", std::ios::binary);
    const std::string block(1 << 20, 'x');
    while (out.write(block.data(), static_cast<std::streamsize>(block.size()))) out.flush();
  }
  // Room again: the filler removed.
  void free() const { std::filesystem::remove(at_ / "filler"); }

 private:
  std::filesystem::path at_;
  std::string error_;
  bool permitted_ = true;
};

}  // namespace

// Disk full in a station's data directory: the checkpoint at each later round's end fails,
// which the station says in its Status and goes on deciding; the checkpoint and record it kept
// before stay whole (written atomically), and nothing is left half-written beside them.
TEST(Faults, AFullDiskInAStationsDataDirectoryIsReportedAndCorruptsNothing) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small disk (tmpfs) needs root";
  const auto cfg = couav::test::small_run_config(11);
  const couav::test::TempDir tmp;
  const SmallDisk disk(tmp.path() / "disk");
  if (!disk.permitted()) GTEST_SKIP() << "mounting a tmpfs is not permitted here: " << disk.error();
  ASSERT_EQ(disk.error(), "") << "mount tmpfs";
  const auto checkpoint = tmp.path() / "disk" / "station_2.ckpt";
  const auto record = tmp.path() / "disk" / "station_2.ckpt.round";
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(62),
                             .method = "masac",
                             .stations = 4,
                             .sets = couav::test::small_run_sets(cfg),
                             .step_deadline_ms = 60000,
                             .fleet_args = {},
                             .station_args = [&](int g) {
                               return g == 2 ? std::vector<std::string>{"--checkpoint",
                                                                        checkpoint.string()}
                                             : std::vector<std::string>{};
                             }});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("disk-full", "masac", kTrain, kEval, cfg.seed));
  // The first round's checkpoint kept, then the disk filled.
  for (int i = 0; i < 30000 && !std::filesystem::exists(record); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a file
  }
  ASSERT_TRUE(std::filesystem::exists(record)) << "no round was kept";
  disk.fill();
  const ControlClient station(d.stations[2]->target());
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (station.station_status().checkpoint_problem().empty() &&
         std::chrono::steady_clock::now() < guard) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling an RPC
  }
  // Every save after this one fails: the files now are what the station kept last (its
  // checkpoint alternates between two slots, the record naming its own).
  const auto second_slot = std::filesystem::path(checkpoint.string() + ".1");
  const auto contents = [](const std::filesystem::path& file) {
    return std::filesystem::exists(file) ? couav::util::read_file(file) : std::string("(none)");
  };
  const std::string kept_checkpoint = contents(checkpoint);
  const std::string kept_second = contents(second_slot);
  const std::string kept_record = couav::util::read_file(record);
  const auto status = couav::cli::wait_for_run(fleet, {});
  ASSERT_EQ(status.state(), control::RUN_STATE_DONE) << status.message();
  EXPECT_EQ(status.missed_decisions(), 0U);
  // The run is done before the station has handled its last round's end: wait for that save.
  std::string problem;
  const auto last_guard = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  do {
    problem = station.station_status().checkpoint_problem();
    if (problem.find("evaluation episode 0") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling an RPC
  } while (std::chrono::steady_clock::now() < last_guard);
  EXPECT_NE(problem.find("No space left on device"), std::string::npos) << problem;
  EXPECT_NE(problem.find("evaluation episode 0 was not kept"), std::string::npos) << problem;
  EXPECT_EQ(contents(checkpoint), kept_checkpoint);
  EXPECT_EQ(contents(second_slot), kept_second);
  EXPECT_EQ(couav::util::read_file(record), kept_record);
  for (const auto& entry : std::filesystem::directory_iterator(tmp.path() / "disk")) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "station_2.ckpt" || name == "station_2.ckpt.1" ||
                name == "station_2.ckpt.round" || name == "filler")
        << "left on the disk: " << name;
  }
  // The station decided as if nothing had happened.
  couav::test::wait_for_samples(ControlClient(d.metrics->target()), "disk-full", kTrain + kEval);
  EXPECT_EQ(couav::test::rounds_of(ControlClient(d.metrics->target()), "disk-full"),
            undisturbed(cfg, "masac"));
}

// Disk full under fleet_sim's run record and the collector's database: fleet_sim goes on
// without a record (said in its Status; the stale one removed, so a restart would not resume
// from it) and the collector keeps the batches its database refuses. With room again the
// record is kept again, marked finished at the end, and the collector holds every round once:
// the undisturbed run's.
TEST(Faults, AFullDiskUnderTheRunRecordAndTheCollectorsDatabaseLosesNoRound) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small disk (tmpfs) needs root";
  const auto cfg = couav::test::small_run_config(12);
  const couav::test::TempDir tmp;
  const SmallDisk disk(tmp.path() / "disk");
  if (!disk.permitted()) GTEST_SKIP() << "mounting a tmpfs is not permitted here: " << disk.error();
  ASSERT_EQ(disk.error(), "") << "mount tmpfs";
  const auto run_dir = tmp.path() / "disk" / "fleet";
  std::filesystem::create_directories(run_dir);
  const auto record = run_dir / "run.record";
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(63),
                             .method = "masac",
                             .stations = 4,
                             .sets = couav::test::small_run_sets(cfg),
                             .step_deadline_ms = 60000,
                             .fleet_args = {"--data-dir", run_dir.string()},
                             .collector_db = (tmp.path() / "disk" / "metrics.sqlite").string(),
                             .station_args = {}});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("disk-full-record", "masac", kTrain, kEval, cfg.seed));
  for (int i = 0; i < 30000 && !std::filesystem::exists(record); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a file
  }
  ASSERT_TRUE(std::filesystem::exists(record)) << "no run record was kept";
  disk.fill();
  std::string problem;
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while ((problem = fleet.status().run_record_problem()).empty() &&
         std::chrono::steady_clock::now() < guard) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling an RPC
  }
  EXPECT_NE(problem.find("No space left on device"), std::string::npos) << problem;
  EXPECT_FALSE(std::filesystem::exists(record)) << "a stale run record was left to resume from";
  disk.free();
  const auto status = couav::cli::wait_for_run(fleet, {});
  ASSERT_EQ(status.state(), control::RUN_STATE_DONE) << status.message();
  EXPECT_EQ(status.missed_decisions(), 0U);
  EXPECT_EQ(status.run_record_problem(), "");
  EXPECT_NE(couav::util::read_file(record).find("finished 1"), std::string::npos);
  couav::test::wait_for_samples(ControlClient(d.metrics->target()), "disk-full-record",
                                kTrain + kEval);
  EXPECT_EQ(couav::test::rounds_of(ControlClient(d.metrics->target()), "disk-full-record"),
            undisturbed(cfg, "masac"));
}

namespace {

// deploy/dds/profiles.xml with the metrics writers' histories cut to a few samples (`metrics`
// 2, `link_metrics` 8), written to `to`: a test pauses a collector past them in a few episodes
// instead of 256. The participants' lease is 300 s there (20 s by default): a pause that a
// slow machine makes longer than the lease would unmatch the collector, a loss, not a pause.
void write_profiles_with_small_metrics_histories(const std::filesystem::path& to) {
  std::string xml = couav::util::read_file(couav::transport::default_profiles_file());
  const auto shrink = [&xml](const std::string& profile, const std::string& from,
                             const std::string& keep) {
    const std::size_t begin = xml.find("<data_writer profile_name=\"" + profile + "\">");
    ASSERT_NE(begin, std::string::npos) << profile;
    const std::size_t end = xml.find("</data_writer>", begin);
    std::string section = xml.substr(begin, end - begin);
    const auto element = [](const std::string& tag, const std::string& value) {
      return std::string("<").append(tag).append(">").append(value).append("</").append(tag) + ">";
    };
    for (const std::string tag : {"max_samples", "max_samples_per_instance"}) {
      const std::string old = element(tag, from);
      const std::size_t at = section.find(old);
      ASSERT_NE(at, std::string::npos) << profile << " " << tag;
      section.replace(at, old.size(), element(tag, keep));
    }
    const std::size_t a = section.find("<allocated_samples>");
    const std::size_t b = section.find("</allocated_samples>");
    ASSERT_TRUE(a != std::string::npos && b != std::string::npos) << profile;
    section.replace(a, b - a, "<allocated_samples>" + keep);
    xml.replace(begin, end - begin, section);
  };
  shrink("metrics", "256", "2");
  shrink("link_metrics", "8192", "8");
  const std::string name = "<name>couav</name>";
  const std::size_t at =
      xml.find(name, xml.find("<participant profile_name=\"couav_participant\""));
  ASSERT_NE(at, std::string::npos);
  xml.insert(at + name.size(),
             "<builtin><discovery_config><leaseDuration><sec>300</sec></leaseDuration>"
             "</discovery_config></builtin>");
  couav::util::write_file_atomically(to, xml);
}

// $name = value for as long as the object lives (the services started meanwhile inherit it).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    ::setenv(name_, value.c_str(), 1);
  }
  ~ScopedEnv() { ::unsetenv(name_); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
};

}  // namespace

// A collector matched but paused (SIGSTOP) for longer than its writers' histories: before, the
// first write that found a history full waited 10 s and failed the run. Now the run completes,
// each service counts the metrics samples it had no room for (GetState's unsent_samples), and
// the collector, once it runs again, holds what the histories kept: with the unsent ones,
// every episode exactly once.
TEST(Faults, ACollectorPausedPastItsWritersHistoriesCostsTheRunOnlyTheSamplesItCounts) {
  namespace tp = couav::transport::topics;
  const couav::test::TempDir tmp;
  write_profiles_with_small_metrics_histories(tmp.path() / "profiles.xml");
  const ScopedEnv profiles(couav::transport::kProfilesFileEnv,
                           (tmp.path() / "profiles.xml").string());
  const auto cfg = couav::test::small_run_config(12);
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(62),
                             .method = "couav-pro",
                             .stations = 4,
                             .sets = couav::test::small_run_sets(cfg),
                             .step_deadline_ms = 60000,
                             .fleet_args = {},
                             .station_args = {}});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("paused-collector", "couav-pro", kTrain, kEval, cfg.seed));
  run_until(fleet, {.episode = 0, .step = 1});
  d.metrics->pause();
  const control::StatusReply status = couav::cli::wait_for_run(fleet, {});
  d.metrics->resume();
  ASSERT_EQ(status.state(), control::RUN_STATE_DONE) << status.message();

  const auto unsent = [](const couav::test::ServiceProcess* service, std::string_view topic) {
    const auto counts = ControlClient(service->target()).get_state().unsent_samples();
    const auto it = counts.find(std::string(topic));
    return it == counts.end() ? -1 : static_cast<std::int64_t>(it->second);
  };
  const std::int64_t episodes_unsent = unsent(d.fleet, tp::kEpisodeMetrics);
  EXPECT_EQ(episodes_unsent, kTrain + kEval - 2);  // a history of 2, nothing acknowledged
  // A station's training metrics: one sample a round, evaluation rounds too.
  EXPECT_EQ(unsent(d.stations[1], tp::station_topic(tp::kTrainingMetrics, 1)), kTrain + kEval - 2);
  EXPECT_GT(unsent(d.link, tp::kLinkMetrics), 0);

  const ControlClient metrics(d.metrics->target());
  control::CountRequest count;
  count.set_run_id("paused-collector");
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (metrics.count(count).episode_samples() < 2 && std::chrono::steady_clock::now() < guard) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC
  }
  EXPECT_EQ(static_cast<std::int64_t>(metrics.count(count).episode_samples()) + episodes_unsent,
            kTrain + kEval);
}

// satellite_link paused (SIGSTOP) past the step deadline: unlike a station's decisions, the
// link's answer cannot be counted as missed, so the step waits up to its deadline and the run
// fails naming the link.
TEST(Faults, TheSatelliteLinkPausedPastTheDeadlineFailsTheRunNamingIt) {
  const auto cfg = couav::test::small_run_config(13);
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(63),
                             .method = "couav-pro",
                             .stations = 4,
                             .sets = couav::test::small_run_sets(cfg),
                             .step_deadline_ms = 2000,
                             .fleet_args = {},
                             .station_args = {}});
  const ControlClient fleet(d.fleet->target());
  fleet.start(start_request("paused-link", "couav-pro", kTrain, kEval, cfg.seed));
  run_until(fleet, {.episode = 0, .step = 1});
  d.link->pause();
  std::string failure;
  try {
    (void)couav::cli::wait_for_run(fleet, {});
  } catch (const std::exception& e) {
    failure = e.what();
  }
  d.link->resume();
  EXPECT_NE(failure.find("satellite_link did not answer"), std::string::npos) << failure;
  EXPECT_EQ(fleet.status().state(), control::RUN_STATE_FAILED);
}

// fleet_sim stopped with SIGTERM mid-run (with a run record): the run is stopped, its record
// marked finished, so that a fleet_sim started again does not resume it.
TEST(Faults, FleetSimStoppedWithSigtermEndsItsRunAndIsNotResumedWhenStartedAgain) {
  const auto cfg = couav::test::small_run_config(15);
  const couav::test::TempDir tmp;
  couav::test::Deployment d({.binary = COUAV_BINARY,
                             .domain = couav::transport::reserve_free_domain(64),
                             .method = "masac",
                             .stations = 4,
                             .sets = couav::test::small_run_sets(cfg),
                             .step_deadline_ms = 60000,
                             .fleet_args = {"--data-dir", tmp.path().string()},
                             .station_args = {}});
  ControlClient(d.fleet->target())
      .start(start_request("fleet-term", "masac", kTrain, kEval, cfg.seed));
  run_until(ControlClient(d.fleet->target()), {.episode = 1, .step = 1});
  d.terminate_and_restart(d.fleet);
  const std::string record = couav::util::read_file(tmp.path() / "run.record");
  EXPECT_NE(record.find("run_id fleet-term"), std::string::npos) << record;
  EXPECT_NE(record.find("finished 1"), std::string::npos) << record;
  const control::StatusReply status = ControlClient(d.fleet->target()).status();
  EXPECT_NE(status.state(), control::RUN_STATE_RUNNING) << status.message();
  EXPECT_NE(status.run_id(), "fleet-term") << status.message();
}
