// The lockstep benchmark: one lockstep step with 4 stations, the fleet simulator, the
// satellite link and the metrics collector, policy compute excluded and reported apart.
//
// Set-ups that play the same evaluation episodes (same seed and configuration), side by side
// and interleaved, R times:
//   core       the reference: the same steps through the services' cores in this thread, no
//              middleware (FleetSim, the station's policy and the SatelliteLink core, as the
//              nodes use them; tests/unit/services_core_test.cpp does the same with an ideal
//              link)
//   embedded   every service in this process, each with its own DDS participant and gRPC
//              server (EmbeddedSystem, what `couav run` runs)
//   processes  every service its own `couav <service>` process on loopback; ports are read
//              from their "...: gRPC on port N" line, driven over gRPC (ControlClient)
// each twice: with the method's real station agents (CoUAV-Pro in evaluation by default), and
// with trivial stations (this program's own participants on the Observation and Actions
// topics, answering with the first feasible task of each mask: about 1 us of policy), so that
// the stations' compute does not compete with the middleware for the machine's cores.
//
// The services' steps are timed by fleet_sim itself (RunControl.Status step_timing: from
// writing the step's LinkRequest to having every station's Actions, each station's reported
// compute_us taken off the critical path); the core steps are timed the same way here.
// Overhead of the middleware per step = services step - core step.
//
// Also: the floor under a step (one sample's round trip through DDS: in a process, over shared
// memory, over UDP), and one training run (CoUAV-Pro, a few episodes) in each set-up: its wall
// and CPU time against the time in the world and in the policies/learners, to report what
// share DDS and gRPC take.
//
// Not a unit test: a plain program that times whole runs (docs/PERFORMANCE.md, "Services: one
// lockstep step"). Exit status 0 when both targets are met, 1 when one is missed, 2 on errors.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "control_client.hpp"
#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/lockstep_cores.hpp"
#include "couav/methods/methods.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/station_agent/station_agent.hpp"
#include "couav/transport/dds.hpp"
#include "couav/util/rng.hpp"
#include "embedded.hpp"

namespace {

namespace tp = couav::transport;
using couav::cli::ControlClient;
using couav::fleet_sim::FleetSim;
using couav::fleet_sim::RunSpec;
using Clock = std::chrono::steady_clock;

constexpr double kTargetEmbeddedUs = 150.0;
constexpr double kTargetProcessesUs = 600.0;

double micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }
double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}
double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

// --- The trivial station ---------------------------------------------------------------------

// Each deciding UAV takes the first task of its mask that no other UAV of the station took at
// this step, else returns: valid actions that keep a round going, for about a microsecond.
template <class Feasible>
std::vector<couav::world::Action> trivial_actions(int num_tasks, const std::vector<int>& deciding,
                                                  Feasible feasible) {
  std::vector<couav::world::Action> actions;
  std::vector<int> taken;
  for (std::size_t i = 0; i < deciding.size(); ++i) {
    int choice = num_tasks;
    for (int m = 0; m < num_tasks; ++m) {
      if (feasible(i, m) && std::find(taken.begin(), taken.end(), m) == taken.end()) {
        choice = m;
        taken.push_back(m);
        break;
      }
    }
    actions.push_back({deciding[i], choice});
  }
  return actions;
}

// A station as a participant of its own: Observation in, Actions out, on a thread.
class TrivialStation {
 public:
  // `lockstep_profile`: the deployment's (in_process_keep_all beside an EmbeddedSystem).
  TrivialStation(std::uint32_t domain, int station,
                 std::string_view lockstep_profile = tp::profiles::kReliableKeepAll)
      : station_(station),
        participant_(domain, tp::default_participant_profile(), tp::default_profiles_file(),
                     "trivial_station/" + std::to_string(station)),
        observations_(participant_,
                      std::string(tp::topics::kObservation) + "/" + std::to_string(station),
                      lockstep_profile),
        actions_(participant_, tp::topics::kActions, lockstep_profile),
        thread_([this] { serve(); }) {}
  ~TrivialStation() {
    stop_ = true;
    thread_.join();
  }
  TrivialStation(const TrivialStation&) = delete;
  TrivialStation& operator=(const TrivialStation&) = delete;
  // As StationAgentNode::wait_for_peers: both sides of both matches before a run.
  bool wait_for_peers(std::chrono::milliseconds timeout) {
    return observations_.wait_for_matched(1, timeout) && actions_.wait_for_matched(1, timeout);
  }

 private:
  void serve() {
    std::vector<couav::msg::Observation> in;
    couav::msg::Actions out;
    while (!stop_) {
      if (!observations_.wait_for_data(std::chrono::milliseconds(100))) continue;
      in.clear();
      observations_.take_all(in);
      for (const auto& m : in) {
        if (m.done()) continue;
        const auto t0 = Clock::now();
        const auto row = static_cast<std::size_t>(m.num_tasks()) + 1;
        const auto chosen = trivial_actions(
            m.num_tasks(), m.deciding_uavs(),
            [&](std::size_t i, int task) { return m.masks()[i * row + task] != 0; });
        out.actions().clear();
        for (const auto& a : chosen) {
          couav::msg::Action x;
          x.uav(a.uav);
          x.choice(a.choice);
          out.actions().push_back(x);
        }
        out.compute_us(micros(Clock::now() - t0));
        out.run_id(m.run_id());
        out.episode(m.episode());
        out.phase(m.phase());
        out.step(m.step());
        out.station(station_);
        actions_.write(out);
      }
    }
  }

  int station_;
  tp::Participant participant_;
  tp::Reader<couav::msg::Observation> observations_;
  tp::Writer<couav::msg::Actions> actions_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// `lockstep_bench --trivial-station G DOMAIN`: one trivial station as a process, until SIGTERM.
int trivial_station_process(int station, std::uint32_t domain) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before any thread: all inherit it
  {
    const TrivialStation trivial(domain, station);
    std::cout << "trivial_station/" << station << ": ready, DDS domain " << domain << std::endl;
    int received = 0;
    sigwait(&signals, &received);
  }
  return 0;
}

// --- The reference: the cores in this thread --------------------------------------------------

struct CoreRun {
  std::vector<double> step_us;     // LinkRequest -> every station's actions, compute excluded
  std::vector<double> compute_us;  // the stations' compute of the step (one after the other)
  std::vector<double> advance_us;
  double wall_s = 0.0;
  double world_s = 0.0;    // begin_episode + advance
  double compute_s = 0.0;  // every observation's policy, the done ones included
  int steps = 0;
  std::vector<std::map<std::string, double>> rounds;  // per episode, training then evaluation
};

using couav::fleet_sim::global_observation_of;
using couav::fleet_sim::observation_of;

// Plays the run in lockstep through the cores: the method's station agents, or trivial ones.
CoreRun play_core(const couav::config::Config& cfg, const RunSpec& spec, bool trivial) {
  CoreRun run;
  FleetSim sim(cfg, spec);
  if (trivial && sim.centralised()) {
    throw std::invalid_argument("lockstep_bench: trivial stations need a distributed method");
  }
  std::vector<std::unique_ptr<couav::station_agent::StationAgent>> agents;
  if (!trivial) {
    for (int p : sim.participants()) {
      agents.push_back(
          std::make_unique<couav::station_agent::StationAgent>(cfg, spec.method, p, cfg.seed));
    }
  }
  // The reference asks the link at every step (the services skip its idle steps).
  couav::fleet_sim::LockstepLink link(cfg);
  const auto play_start = Clock::now();
  // One observation to every participant; returns the compute of their policies.
  auto observe = [&](bool submit) {
    double compute = 0.0;
    for (std::size_t i = 0; i < sim.participants().size(); ++i) {
      const int p = sim.participants()[i];
      std::vector<couav::world::Action> actions;
      if (sim.centralised()) {
        const auto g = global_observation_of(sim);
        const auto c0 = Clock::now();
        actions = agents[i]->on_global_observation(g);
        compute += micros(Clock::now() - c0);
      } else {
        const auto o = observation_of(sim, p);
        const auto c0 = Clock::now();
        if (!trivial) {
          actions = agents[i]->on_observation(o);
        } else if (!o.done) {
          actions = trivial_actions(o.num_tasks, o.deciding_uavs, [&](std::size_t u, int task) {
            return o.masks[u][static_cast<std::size_t>(task)] != 0;
          });
        }
        compute += micros(Clock::now() - c0);
      }
      if (submit) sim.submit(p, actions);
    }
    return compute;
  };
  while (!sim.finished()) {
    const auto b0 = Clock::now();
    sim.begin_episode();
    run.world_s += seconds(Clock::now() - b0);
    auto t0 = Clock::now();
    link.exchange(sim);
    while (!sim.episode_done()) {
      const double compute = observe(true);
      const auto answered = Clock::now();
      sim.advance();
      const auto advanced = Clock::now();
      run.step_us.push_back(micros(answered - t0) - compute);
      run.compute_us.push_back(compute);
      run.advance_us.push_back(micros(advanced - answered));
      run.world_s += seconds(advanced - answered);
      run.compute_s += compute * 1e-6;
      ++run.steps;
      t0 = advanced;
      link.exchange(sim);
    }
    run.compute_s += observe(false) * 1e-6;  // done: the last step's rewards
    std::map<std::string, double> round;
    for (const auto& [name, value] : sim.episode_metrics()) round[name] = value;
    run.rounds.push_back(std::move(round));
  }
  run.wall_s = seconds(Clock::now() - play_start);
  return run;
}

// --- The services ------------------------------------------------------------------------------

class Deployment {
 public:
  virtual ~Deployment() = default;
  [[nodiscard]] virtual const ControlClient& fleet() const = 0;
  [[nodiscard]] virtual const ControlClient& metrics() const = 0;
  /// The station agents' control clients (none for trivial stations).
  [[nodiscard]] virtual const std::vector<ControlClient>& stations() const = 0;
  /// CPU seconds (user + system) used so far by every service of the deployment.
  [[nodiscard]] virtual double cpu_s() const = 0;
};

double self_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

class Embedded final : public Deployment {
 public:
  Embedded(const couav::config::Config& cfg, const std::string& method, std::uint32_t domain,
           bool trivial)
      : system_(cfg, {.domain_id = domain,
                      .method = method,
                      .database_path = ":memory:",
                      .http_address = "127.0.0.1:0",
                      .step_deadline = std::chrono::milliseconds(10000),
                      .participant_profile = {},
                      .station_agents = !trivial}) {
    if (trivial) {
      for (int g = 0; g < cfg.world.num_stations; ++g) {
        trivial_.push_back(
            std::make_unique<TrivialStation>(domain, g, tp::profiles::kInProcessKeepAll));
      }
      for (const auto& t : trivial_) {
        if (!t->wait_for_peers(std::chrono::seconds(30))) {
          throw std::runtime_error("embedded: a trivial station did not match fleet_sim");
        }
      }
    }
  }
  [[nodiscard]] const ControlClient& fleet() const override { return system_.fleet(); }
  [[nodiscard]] const ControlClient& metrics() const override { return system_.metrics(); }
  [[nodiscard]] const std::vector<ControlClient>& stations() const override {
    return system_.stations();
  }
  // The whole process: its other threads are idle while a run of this deployment goes on.
  [[nodiscard]] double cpu_s() const override { return self_cpu_s(); }

 private:
  couav::cli::EmbeddedSystem system_;
  std::vector<std::unique_ptr<TrivialStation>> trivial_;
};

// Every service its own process: `couav <service>`, or this program as a trivial station.
// Children are ended by their pid (SIGTERM, then SIGKILL after 10 s), in the destructor.
class Processes final : public Deployment {
 public:
  Processes(const std::string& couav, const std::string& self,
            const std::vector<std::string>& overrides, const std::string& method, int stations,
            std::uint32_t domain, bool trivial) {
    const std::string tag = std::to_string(getpid()) + "-" + std::to_string(domain);
    db_ = (std::filesystem::temp_directory_path() / ("couav-lockstep-" + tag + ".sqlite")).string();
    std::vector<std::string> common = {"--domain", std::to_string(domain)};
    for (const auto& o : overrides) {
      common.emplace_back("--set");
      common.push_back(o);
    }
    auto with = [&](std::vector<std::string> args) {
      args.insert(args.end(), common.begin(), common.end());
      return args;
    };
    metrics_.emplace(*spawn(couav,
                            with({"metrics_collector", "--db", db_, "--http", "127.0.0.1:0"}),
                            "metrics_collector", tag));
    spawn(couav, with({"satellite_link"}), "satellite_link", tag);
    std::vector<int> ids;
    if (couav::methods::method_info(method).distributed) {
      for (int g = 0; g < stations; ++g) ids.push_back(g);
    } else {
      ids.push_back(-1);
    }
    for (int g : ids) {
      const std::string name = g < 0 ? "station_central" : "station_" + std::to_string(g);
      if (trivial) {
        spawn(self, {"--trivial-station", std::to_string(g), std::to_string(domain)}, name, tag);
        continue;
      }
      auto args = g < 0 ? std::vector<std::string>{"station_agent", "--central"}
                        : std::vector<std::string>{"station_agent", "--station", std::to_string(g)};
      args.emplace_back("--method");
      args.push_back(method);
      stations_.push_back(*spawn(couav, with(args), name, tag));
    }
    fleet_.emplace(*spawn(couav, with({"fleet_sim"}), "fleet_sim", tag));
  }

  ~Processes() override {
    for (auto& c : children_) kill(c.pid, SIGTERM);
    for (auto& c : children_) {
      const auto deadline = Clock::now() + std::chrono::seconds(10);
      int status = 0;
      while (waitpid(c.pid, &status, WNOHANG) == 0) {
        if (Clock::now() > deadline) {
          kill(c.pid, SIGKILL);
          waitpid(c.pid, &status, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      close(c.out);
      std::error_code ignored;
      std::filesystem::remove(c.log, ignored);
    }
    std::error_code ignored;
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      std::filesystem::remove(db_ + suffix, ignored);
    }
  }
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;

  [[nodiscard]] const ControlClient& fleet() const override { return *fleet_; }
  [[nodiscard]] const ControlClient& metrics() const override { return *metrics_; }
  [[nodiscard]] const std::vector<ControlClient>& stations() const override { return stations_; }
  [[nodiscard]] double cpu_s() const override {
    double total = 0.0;
    const auto ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
    for (const auto& c : children_) {
      std::ifstream in("/proc/" + std::to_string(c.pid) + "/stat");
      std::string text;
      std::getline(in, text);
      const auto close_paren = text.rfind(')');
      if (close_paren == std::string::npos) continue;
      std::istringstream fields(text.substr(close_paren + 2));
      std::string field;
      double utime = 0.0;
      double stime = 0.0;
      for (int i = 3; i <= 15 && fields >> field; ++i) {  // fields 14 and 15: utime, stime
        if (i == 14) utime = std::stod(field);
        if (i == 15) stime = std::stod(field);
      }
      total += (utime + stime) / ticks;
    }
    return total;
  }

 private:
  struct Child {
    pid_t pid = -1;
    int out = -1;
    std::string log;
  };

  // Starts `program args...` with stdout on a pipe and stderr in a log file, and reads its
  // stdout until the line that says it is up: "...: gRPC on port N" (its control client is
  // returned) or "...: ready" (a trivial station, no gRPC).
  std::optional<ControlClient> spawn(const std::string& program,
                                     const std::vector<std::string>& args, const std::string& name,
                                     const std::string& tag) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    Child child;
    child.log =
        (std::filesystem::temp_directory_path() / ("couav-lockstep-" + tag + "-" + name + ".log"))
            .string();
    std::vector<std::string> argv_text = {program};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      // Only stdin, stdout and stderr cross: not the fds this process inherited (e.g. the
      // build lock that `flock` holds open for it).
      dup2(fds[1], STDOUT_FILENO);
      close_range(3, ~0U, 0);
      const int log = open(child.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log >= 0) {
        dup2(log, STDERR_FILENO);
        close(log);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    child.pid = pid;
    child.out = fds[0];
    children_.push_back(child);
    // libtorch and DDS make start-up take a few seconds.
    std::string line;
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      pollfd p{fds[0], POLLIN, 0};
      if (left.count() <= 0 || poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        throw std::runtime_error(name + " did not say it is up (see " + child.log + ")");
      }
      char c = 0;
      if (read(fds[0], &c, 1) != 1) {
        throw std::runtime_error(name + " ended before it was up (see " + child.log + ")");
      }
      if (c != '\n') {
        line += c;
        continue;
      }
      if (line.find(": ready") != std::string::npos) return std::nullopt;
      const auto at = line.find("gRPC on port ");
      if (at != std::string::npos) {
        const int port = std::stoi(line.substr(at + std::strlen("gRPC on port ")));
        ControlClient client("127.0.0.1:" + std::to_string(port));
        client.wait_until_serving(std::chrono::seconds(10));
        return client;
      }
      line.clear();
    }
  }

  std::string db_;
  std::vector<Child> children_;
  std::optional<ControlClient> fleet_, metrics_;
  std::vector<ControlClient> stations_;
};

struct ServicesRun {
  std::map<std::string, double> timing;  // StatusReply.step_timing
  double cpu_s = 0.0;
  int polls = 0;                                      // Status calls made while waiting
  std::vector<std::map<std::string, double>> rounds;  // from the collector, in episode order
};

ServicesRun run_services(const Deployment& d, const couav::control::StartRequest& request) {
  ServicesRun run;
  const double cpu0 = d.cpu_s();
  d.fleet().start(request);
  const auto status = couav::cli::wait_for_run(
      d.fleet(), [&](const couav::control::StatusReply& /*status*/) { ++run.polls; });
  run.cpu_s = d.cpu_s() - cpu0;
  if (status.state() != couav::control::RUN_STATE_DONE) {
    throw std::runtime_error("run " + request.run_id() + " did not finish");
  }
  run.timing.insert(status.step_timing().begin(), status.step_timing().end());
  // The rounds as the collector stored them (they arrive asynchronously: wait for all).
  const std::size_t expected = request.episodes() + request.eval_episodes();
  couav::control::CountRequest count;
  count.set_run_id(request.run_id());
  for (int i = 0; d.metrics().count(count).episode_samples() < expected; ++i) {
    if (i > 400)
      throw std::runtime_error("run " + request.run_id() + ": the collector misses episodes");
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC, not DDS
  }
  couav::control::QueryRequest query;
  query.set_run_id(request.run_id());
  query.set_source(couav::control::METRIC_SOURCE_EPISODE);
  std::map<std::pair<int, int>, std::map<std::string, double>> by_round;
  const auto reply = d.metrics().query(query);
  for (const auto& row : reply.rows()) {
    by_round[{row.phase(), static_cast<int>(row.episode())}][row.metric()] = row.value();
  }
  for (auto& [key, round] : by_round) run.rounds.push_back(std::move(round));
  return run;
}

// Rounds of the services that differ from the reference's (0: the same steps were played).
int differences(const std::vector<std::map<std::string, double>>& core,
                const std::vector<std::map<std::string, double>>& services) {
  if (core.size() != services.size()) return static_cast<int>(std::max(core.size(), 1UL));
  int differ = 0;
  for (std::size_t r = 0; r < core.size(); ++r) {
    for (const auto& [name, value] : core[r]) {
      const auto it = services[r].find(name);
      if (it == services[r].end() || it->second != value) {
        if (differ == 0) {
          std::cerr << "lockstep_bench: round " << r << " differs from the core's: " << name << " "
                    << value << " vs "
                    << (it == services[r].end() ? std::string("missing")
                                                : std::to_string(it->second))
                    << "\n";
        }
        ++differ;
        break;
      }
    }
  }
  return differ;
}

// Median round trip of RunControl.Status, the only RPC made while a run goes on.
double status_rtt_us(const ControlClient& fleet) {
  std::vector<double> rtt;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = Clock::now();
    (void)fleet.status();
    rtt.push_back(micros(Clock::now() - t0));
  }
  return median(rtt);
}

// --- Hops: the floor under a step ------------------------------------------------------------
// A lockstep step has two request/answer round trips on its critical path (fleet_sim ->
// satellite_link -> fleet_sim, then fleet_sim -> stations -> fleet_sim). These time one round
// trip of a sample through the same wrappers and QoS profile: between two threads without DDS
// (the wake-up alone), between two participants of this process, and to an echo process.

constexpr std::string_view kPing = "couav/bench/ping";
constexpr std::string_view kPong = "couav/bench/pong";

// An observation of the default size at step 0 (every UAV deciding), or an empty one.
couav::msg::Observation hop_sample(const couav::config::Config& cfg, bool full) {
  couav::msg::Observation m;
  m.run_id("hops");
  if (!full) return m;
  const auto tasks = static_cast<std::size_t>(cfg.world.num_tasks);
  const auto uavs = static_cast<std::size_t>(cfg.world.uavs_per_station);
  m.num_tasks(cfg.world.num_tasks);
  m.uavs().resize(uavs);
  m.collected_since(std::vector<std::int32_t>(tasks, -1));
  m.claimed_since(std::vector<std::int32_t>(tasks, -1));
  m.last_heard_step(
      std::vector<std::int32_t>(static_cast<std::size_t>(cfg.world.num_stations), -1));
  m.deciding_uavs(std::vector<std::int32_t>(uavs, 0));
  m.masks(std::vector<std::uint8_t>(uavs * (tasks + 1), 1));
  m.uav_rewards(std::vector<double>(uavs, 0.0));
  return m;
}

// Answers every ping with the same sample until one with done = true.
int echo(std::uint32_t domain, const std::string& profile) {
  tp::Participant participant(domain, profile, tp::default_profiles_file(), "echo");
  tp::Reader<couav::msg::Observation> ping(participant, kPing, tp::profiles::kReliableKeepAll);
  tp::Writer<couav::msg::Observation> pong(participant, kPong, tp::profiles::kReliableKeepAll);
  std::vector<couav::msg::Observation> in;
  for (;;) {
    if (!ping.wait_for_data(std::chrono::seconds(60))) return 1;
    in.clear();
    ping.take_all(in);
    for (const auto& m : in) {
      if (m.done()) return 0;
      pong.write(m);
    }
  }
}

struct Hop {
  double rtt_us = 0.0;    // write -> the echo's answer taken
  double write_us = 0.0;  // the write() call alone
};

// Median round trip through an echo on `domain`, for each sample.
std::vector<Hop> ping_pong(std::uint32_t domain, const std::string& profile,
                           const std::vector<couav::msg::Observation>& samples) {
  tp::Participant participant(domain, profile, tp::default_profiles_file(), "ping");
  tp::Writer<couav::msg::Observation> ping(participant, kPing, tp::profiles::kReliableKeepAll);
  tp::Reader<couav::msg::Observation> pong(participant, kPong, tp::profiles::kReliableKeepAll);
  if (!ping.wait_for_matched(1, std::chrono::seconds(60)) ||
      !pong.wait_for_matched(1, std::chrono::seconds(60))) {
    throw std::runtime_error("hops: the echo did not match");
  }
  std::vector<Hop> hops;
  std::vector<couav::msg::Observation> in;
  for (const auto& sample : samples) {
    std::vector<double> rtt;
    std::vector<double> writes;
    for (int i = 0; i < 2200; ++i) {
      const auto t0 = Clock::now();
      ping.write(sample);
      const auto written = Clock::now();
      in.clear();
      if (!pong.wait_take(in, 1, std::chrono::seconds(10))) {
        throw std::runtime_error("hops: no answer from the echo");
      }
      if (i >= 200) {  // after a warm-up
        rtt.push_back(micros(Clock::now() - t0));
        writes.push_back(micros(written - t0));
      }
    }
    hops.push_back({median(rtt), median(writes)});
  }
  couav::msg::Observation done;
  done.done(true);
  ping.write(done);
  ping.wait_for_acknowledgments(std::chrono::seconds(5));
  return hops;
}

double thread_ping_pong() {
  std::mutex mutex;
  std::condition_variable cv;
  int turn = 0;
  constexpr int kRounds = 20000;
  std::thread other([&] {
    for (int i = 0; i < kRounds; ++i) {
      std::unique_lock lock(mutex);
      cv.wait(lock, [&] { return turn == 1; });
      turn = 0;
      cv.notify_all();
    }
  });
  std::vector<double> rtt;
  for (int i = 0; i < kRounds; ++i) {
    const auto t0 = Clock::now();
    std::unique_lock lock(mutex);
    turn = 1;
    cv.notify_all();
    cv.wait(lock, [&] { return turn == 0; });
    rtt.push_back(micros(Clock::now() - t0));
  }
  other.join();
  return median(rtt);
}

// Must run before any thread of this program exists (it forks).
void hops(const std::string& self, const couav::config::Config& cfg, std::uint32_t domain) {
  const std::vector<couav::msg::Observation> samples = {hop_sample(cfg, false),
                                                        hop_sample(cfg, true)};
  std::cout << "\nOne round trip, median of 2000 (us): the floor under a step's two round trips\n"
            << "| between | empty sample | observation (step 0) | its write() alone |\n"
            << "|---|---:|---:|---:|\n";
  auto row = [](const std::string& what, const std::vector<Hop>& h) {
    std::cout << "| " << what << " | " << fixed(h[0].rtt_us, 1) << " | " << fixed(h[1].rtt_us, 1)
              << " | " << fixed(h[1].write_us, 1) << " |\n";
  };
  const std::string pairs = std::string(tp::profiles::kParticipant);
  std::vector<std::pair<std::string, std::string>> transports = {
      {pairs, "two processes, shared memory + UDP (couav_participant)"},
      {std::string(tp::profiles::kParticipantUdp),
       "two processes, UDPv4 only (couav_participant_udp)"}};
  for (const auto& [profile, what] : transports) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      close_range(3, ~0U, 0);
      execl(self.c_str(), self.c_str(), "--echo", std::to_string(domain).c_str(), profile.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    const auto h = ping_pong(domain, profile, samples);
    int status = 0;
    waitpid(pid, &status, 0);
    row(what, h);
  }
  {
    std::thread echo_thread([&] { echo(domain, pairs); });
    const auto h = ping_pong(domain, pairs, samples);
    echo_thread.join();
    row("two participants of one process (intra-process delivery)", h);
  }
  std::cout << "| two threads, condition variable (no DDS) | " << fixed(thread_ping_pong(), 1)
            << " | | |\n"
            << std::flush;
}

// --- The benchmark -----------------------------------------------------------------------------

struct Options {
  std::string self;  // this program: the echo and trivial-station processes
  std::string couav;
  std::string method = "couav-pro";
  int episodes = 10;
  int repetitions = 3;
  int train_episodes = 10;
  bool embedded = true;
  bool processes = true;
  bool agents = true;
  bool trivial = true;
  bool hops = true;
  std::vector<std::string> overrides;
};

constexpr const char* kUsage =
    R"(usage: lockstep_bench [--couav PATH] [--method M] [--episodes N] [--repetitions R]
                      [--train-episodes E] [--only embedded|processes] [--stations agents|trivial]
                      [--no-hops] [--set KEY=VALUE]...
  --couav PATH        the couav binary of the processes set-up (default: ../bin/couav next to
                      this program)
  --method M          a distributed method (default couav-pro), its stations in evaluation
  --episodes N        evaluation episodes per run (default 10, about 55 steps each)
  --repetitions R     runs of each set-up, interleaved (default 3)
  --train-episodes E  episodes of the CoUAV-Pro training run that measures the middleware's
                      share of a run (default 10; 0: none)
  --only S            one services set-up only
  --stations S        only the method's station agents, or only trivial stations
  --no-hops           skip the round-trip floor (one sample through DDS and back)
  --set KEY=VALUE     configuration override, as couav --set (every set-up gets it)
)";

Options parse(int argc, char** argv) {
  Options o;
  o.self = std::filesystem::absolute(argv[0]).string();
  o.couav = (std::filesystem::path(o.self).parent_path() / ".." / "bin" / "couav").string();
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(flag + ": missing value");
      return argv[++i];
    };
    if (flag == "--couav") {
      o.couav = value();
    } else if (flag == "--method") {
      o.method = value();
    } else if (flag == "--episodes") {
      o.episodes = std::stoi(value());
    } else if (flag == "--repetitions") {
      o.repetitions = std::stoi(value());
    } else if (flag == "--train-episodes") {
      o.train_episodes = std::stoi(value());
    } else if (flag == "--only") {
      const std::string s = value();
      o.embedded = s == "embedded";
      o.processes = s == "processes";
      if (!o.embedded && !o.processes) throw std::invalid_argument("--only: embedded|processes");
    } else if (flag == "--stations") {
      const std::string s = value();
      o.agents = s == "agents";
      o.trivial = s == "trivial";
      if (!o.agents && !o.trivial) throw std::invalid_argument("--stations: agents|trivial");
    } else if (flag == "--set") {
      o.overrides.push_back(value());
    } else if (flag == "--no-hops") {
      o.hops = false;
    } else if (flag == "-h" || flag == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option " + flag + "\n" + kUsage);
    }
  }
  if (o.episodes < 1 || o.repetitions < 1 || o.train_episodes < 0) {
    throw std::invalid_argument("--episodes and --repetitions must be >= 1");
  }
  return o;
}

using couav::cli::start_request;

// One run of one set-up.
struct Rep {
  double p50 = 0, p90 = 0, raw_p50 = 0, compute_p50 = 0, compute_p90 = 0, link_p50 = 0,
         observe_p50 = 0, actions_p50 = 0, advance_p50 = 0, episode_end_mean = 0, steps = 0,
         cpu_per_step_us = 0;
  int differ = 0;
};

Rep rep_of(const CoreRun& core) {
  Rep c;
  c.p50 = median(core.step_us);
  c.p90 = quantile(core.step_us, 0.9);
  std::vector<double> raw(core.step_us.size());
  for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = core.step_us[i] + core.compute_us[i];
  c.raw_p50 = median(raw);
  c.compute_p50 = median(core.compute_us);
  c.compute_p90 = quantile(core.compute_us, 0.9);
  c.advance_p50 = median(core.advance_us);
  c.steps = core.steps;
  c.cpu_per_step_us = core.wall_s * 1e6 / core.steps;  // one thread, never waiting
  return c;
}

Rep rep_of(const ServicesRun& run, const CoreRun& core) {
  auto t = [&](const char* key) {
    const auto it = run.timing.find(key);
    return it == run.timing.end() ? 0.0 : it->second;
  };
  Rep r;
  r.p50 = t("step_us_p50");
  r.p90 = t("step_us_p90");
  r.raw_p50 = t("raw_step_us_p50");
  r.compute_p50 = t("compute_us_p50");
  r.compute_p90 = t("compute_us_p90");
  r.link_p50 = t("link_us_p50");
  r.observe_p50 = t("observe_us_p50");
  r.actions_p50 = t("actions_us_p50");
  r.advance_p50 = t("advance_us_p50");
  r.episode_end_mean = t("episode_end_us_mean");
  r.steps = t("steps");
  r.cpu_per_step_us = r.steps > 0 ? run.cpu_s * 1e6 / r.steps : 0.0;
  r.differ = differences(core.rounds, run.rounds);
  return r;
}

struct Setup {
  std::string name;  // "embedded" or "processes"
  bool trivial = false;
  std::unique_ptr<Deployment> deployment;
  std::vector<Rep> reps;
};

double med(const std::vector<Rep>& v, double Rep::*field) {
  std::vector<double> x;
  for (const auto& r : v) x.push_back(r.*field);
  return median(x);
}

// A training run through the cores and through each set-up with the method's agents. The same
// rounds (checked) mean the same decisions and gradient updates, so the core's time is the
// work of the policies, the learners and the world, and the services' extra CPU time is the
// middleware's (DDS, gRPC, the nodes' conversions, the collector's store). On the wall clock,
// the stations compute at the same time as each other, so the middleware's share is read from
// the steps themselves: their time outside the policies (step_us) plus the episodes' ends.
void print_training_share(const Options& o, const couav::config::Config& cfg,
                          std::vector<Setup>& setups) {
  const std::string method = "couav-pro";
  const RunSpec spec{"core-train", method, o.train_episodes, 0, cfg.seed};
  const CoreRun core = play_core(cfg, spec, false);
  std::cout
      << "\nA training run: " << method << ", " << o.train_episodes << " episodes, " << core.steps
      << " steps; core: " << fixed(core.compute_s, 2) << " s in the policies and learners, "
      << fixed(core.world_s, 3) << " s in the world\n"
      << "| set-up | wall s | CPU s, every thread | middleware CPU s (CPU - core's) | share of"
         " CPU | steps outside the policies + episode ends, s | share of wall | gRPC: Status"
         " polls x round trip (us), share of wall | rounds differing from core |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  std::cout << "| core (no middleware, one thread) | " << fixed(core.wall_s, 2) << " | "
            << fixed(core.wall_s, 2) << " | 0 | 0 % | "
            << fixed(core.wall_s - core.compute_s - core.world_s, 3) << " | "
            << fixed(100.0 * (core.wall_s - core.compute_s - core.world_s) / core.wall_s, 1)
            << " % | | |\n";
  for (auto& s : setups) {
    if (s.trivial || o.method != method) continue;  // the deployment's stations must learn
    const Deployment& d = *s.deployment;
    const auto request =
        start_request("lockstep-train-" + s.name, method, o.train_episodes, 0, cfg.seed);
    const ServicesRun run = run_services(d, request);
    const double wall = run.timing.at("run_s");
    const double outside = (run.timing.at("step_us_mean") * run.timing.at("steps") +
                            run.timing.at("episode_end_us_mean") * run.timing.at("episodes")) *
                           1e-6;
    const double middleware_cpu = run.cpu_s - core.wall_s;
    const double rtt = status_rtt_us(d.fleet());
    std::cout << "| " << s.name << " | " << fixed(wall, 2) << " | " << fixed(run.cpu_s, 2) << " | "
              << fixed(middleware_cpu, 2) << " | " << fixed(100.0 * middleware_cpu / run.cpu_s, 1)
              << " % | " << fixed(outside, 3) << " | " << fixed(100.0 * outside / wall, 1)
              << " % | " << run.polls << " x " << fixed(rtt, 0) << ", "
              << fixed(100.0 * run.polls * rtt * 1e-6 / wall, 2) << " % | "
              << differences(core.rounds, run.rounds) << " |\n";
  }
  std::cout << std::flush;
}

int run(const Options& o) {
  couav::config::Config cfg;
  for (const auto& assignment : o.overrides) couav::config::apply_override(cfg, assignment);
  couav::config::validate(cfg);
  const auto& info = couav::methods::method_info(o.method);
  if (!info.distributed) {
    throw std::invalid_argument("lockstep_bench: " + info.name +
                                " is centralised (one central agent, not 4 stations)");
  }
  // Domains 226..230, above those of the tests (10..160) and of `couav run` (100..199); a
  // participant of another program on one of them would show as rounds differing from core.
  constexpr std::uint32_t kEmbedded = 226, kEmbeddedTrivial = 227, kHops = 228, kProcesses = 229,
                          kProcessesTrivial = 230;

  std::cout << "lockstep_bench: " << info.name << " in evaluation, " << cfg.world.num_tasks
            << " tasks, " << cfg.world.num_stations << " stations x " << cfg.world.uavs_per_station
            << " UAVs, " << o.episodes << " episodes per run, " << o.repetitions
            << " repetitions, seed " << cfg.seed << ", " << std::thread::hardware_concurrency()
            << " cores\n"
            << std::flush;
  if (o.hops) hops(o.self, cfg, kHops);

  std::vector<Setup> setups;
  const auto s0 = Clock::now();
  for (const bool trivial : {false, true}) {
    if (trivial ? !o.trivial : !o.agents) continue;
    if (o.embedded) {
      setups.push_back({"embedded",
                        trivial,
                        std::make_unique<Embedded>(cfg, info.name,
                                                   trivial ? kEmbeddedTrivial : kEmbedded, trivial),
                        {}});
    }
    if (o.processes) {
      setups.push_back({"processes",
                        trivial,
                        std::make_unique<Processes>(
                            o.couav, o.self, o.overrides, info.name, cfg.world.num_stations,
                            trivial ? kProcessesTrivial : kProcesses, trivial),
                        {}});
    }
  }
  std::cout << "services up in " << fixed(seconds(Clock::now() - s0), 1) << " s\n" << std::flush;

  std::map<bool, std::vector<Rep>> core_reps;  // by trivial
  for (int r = 0; r < o.repetitions; ++r) {
    std::map<bool, CoreRun> cores;
    for (const bool trivial : {false, true}) {
      if (trivial ? !o.trivial : !o.agents) continue;
      cores[trivial] = play_core(cfg, RunSpec{"core", info.name, 0, o.episodes, cfg.seed}, trivial);
      core_reps[trivial].push_back(rep_of(cores[trivial]));
    }
    for (auto& s : setups) {
      const auto request =
          start_request("lockstep-" + s.name + (s.trivial ? "-trivial-" : "-") + std::to_string(r),
                        info.name, 0, o.episodes, cfg.seed);
      const ServicesRun services = run_services(*s.deployment, request);
      s.reps.push_back(rep_of(services, cores[s.trivial]));
    }
    std::cout << "repetition " << r + 1 << " (median step, compute excluded, us):";
    for (const auto& [trivial, reps] : core_reps) {
      std::cout << " core" << (trivial ? "/trivial " : " ") << fixed(reps.back().p50, 1);
    }
    for (const auto& s : setups) {
      std::cout << ", " << s.name << (s.trivial ? "/trivial " : " ") << fixed(s.reps.back().p50, 1);
    }
    std::cout << "\n" << std::flush;
  }

  std::cout
      << "\nOne lockstep step, medians over " << o.repetitions
      << " runs of each set-up's per-run quantiles (us; compute = the slowest station's,"
         " excluded from step)\n"
      << "| set-up | stations | steps/run | step p50 | step p90 | ratio to core (p50) |"
         " overhead vs core (p50) | compute p50 / p90 | raw step p50 | link | observe |"
         " actions | advance | episode end, mean | CPU per step | rounds differing from"
         " core | target |\n"
      << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  bool met = true;
  for (const bool trivial : {false, true}) {
    if (!core_reps.contains(trivial)) continue;
    const auto& core = core_reps[trivial];
    const std::string stations = trivial ? "trivial" : info.name + " (eval)";
    std::cout << "| core (no middleware) | " << stations << " | "
              << fixed(med(core, &Rep::steps), 0) << " | " << fixed(med(core, &Rep::p50), 1)
              << " | " << fixed(med(core, &Rep::p90), 1) << " | 1 | 0 | "
              << fixed(med(core, &Rep::compute_p50), 1) << " / "
              << fixed(med(core, &Rep::compute_p90), 1) << " | "
              << fixed(med(core, &Rep::raw_p50), 1) << " | | | | "
              << fixed(med(core, &Rep::advance_p50), 1) << " | | "
              << fixed(med(core, &Rep::cpu_per_step_us), 0) << " | | |\n";
    for (const auto& s : setups) {
      if (s.trivial != trivial) continue;
      const auto& v = s.reps;
      std::vector<double> ratio, overhead;
      int differ = 0;
      for (std::size_t i = 0; i < v.size(); ++i) {
        ratio.push_back(v[i].p50 / std::max(core[i].p50, 0.1));
        overhead.push_back(v[i].p50 - core[i].p50);
        differ += v[i].differ;
      }
      const double target = s.name == "embedded" ? kTargetEmbeddedUs : kTargetProcessesUs;
      const double p50 = med(v, &Rep::p50);
      met = met && p50 <= target;
      std::cout << "| " << s.name << " | " << stations << " | " << fixed(med(v, &Rep::steps), 0)
                << " | " << fixed(p50, 1) << " | " << fixed(med(v, &Rep::p90), 1) << " | "
                << fixed(median(ratio), 0) << " | " << fixed(median(overhead), 1) << " | "
                << fixed(med(v, &Rep::compute_p50), 1) << " / "
                << fixed(med(v, &Rep::compute_p90), 1) << " | " << fixed(med(v, &Rep::raw_p50), 1)
                << " | " << fixed(med(v, &Rep::link_p50), 1) << " | "
                << fixed(med(v, &Rep::observe_p50), 1) << " | "
                << fixed(med(v, &Rep::actions_p50), 1) << " | "
                << fixed(med(v, &Rep::advance_p50), 1) << " | "
                << fixed(med(v, &Rep::episode_end_mean), 0) << " | "
                << fixed(med(v, &Rep::cpu_per_step_us), 0) << " | " << differ << " | "
                << (p50 <= target ? "met" : "MISSED") << " (<= " << fixed(target, 0) << ") |\n";
    }
  }
  std::cout << "per-run step p50:";
  for (int r = 0; r < o.repetitions; ++r) {
    std::cout << " [";
    const char* sep = "";
    for (const auto& s : setups) {
      std::cout << sep << s.name << (s.trivial ? "/trivial " : " ")
                << fixed(s.reps[static_cast<std::size_t>(r)].p50, 0);
      sep = ", ";
    }
    std::cout << "]";
  }
  std::cout << "\n" << std::flush;

  if (o.train_episodes > 0 && o.agents) print_training_share(o, cfg, setups);
  return met ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::string(argv[1]) == "--echo") {
      return echo(static_cast<std::uint32_t>(std::stoul(argv[2])), argv[3]);
    }
    if (argc == 4 && std::string(argv[1]) == "--trivial-station") {
      return trivial_station_process(std::stoi(argv[2]),
                                     static_cast<std::uint32_t>(std::stoul(argv[3])));
    }
    return run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::cerr << "lockstep_bench: " << e.what() << "\n";
    return 2;
  }
}
