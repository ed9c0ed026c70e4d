// The lockstep benchmark's deployments of the services (embedded, processes) and one run
// through them.
#pragma once

#include "common.hpp"
#include "trivial_station.hpp"

namespace lockstep_bench {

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

inline double self_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

// $COUAV_SECURITY_DIR: DDS Security in every set-up (the services of the processes set-up read
// it themselves); trivial stations have no identity, so use --stations agents with it.
inline std::string keystore_from_env() {
  const char* dir = std::getenv(couav::transport::kSecurityDirEnv);
  return dir != nullptr ? dir : "";
}

class Embedded final : public Deployment {
 public:
  Embedded(const couav::config::Config& cfg, const std::string& method, std::uint32_t domain,
           bool trivial)
      : system_(cfg, {.domain_id = domain,
                      .method = method,
                      .database_path = ":memory:",
                      .http_address = "127.0.0.1:0",
                      .collector_data_dir = {},
                      .station_data_dir = {},
                      .step_deadline = std::chrono::milliseconds(10000),
                      .participant_profile = {},
                      .keystore = keystore_from_env(),
                      .tls = {},
                      .station_agents = !trivial}) {
    if (trivial) {
      for (int g = 0; g < cfg.world.num_stations; ++g) {
        trivial_.push_back(std::make_unique<TrivialStation>(
            domain, g, cfg, method, tp::profiles::kInProcessKeepAll,
            couav::cli::embedded_participant_profile()));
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
// Children are ended by their pid (SIGTERM, then SIGKILL after 10 s), in the destructor. With a
// `data_dir`, the station agents keep `--checkpoint data_dir/<name>.ckpt` and fleet_sim its run
// record there (`--data-dir`), as compose runs them.
class Processes final : public Deployment {
 public:
  Processes(const std::string& couav, const std::string& self,
            const std::vector<std::string>& overrides, const std::string& method, int stations,
            std::uint32_t domain, bool trivial, const std::string& data_dir = {}) {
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
    link_ = spawn(couav, with({"satellite_link"}), "satellite_link", tag);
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
      if (!data_dir.empty()) {
        args.emplace_back("--checkpoint");
        args.push_back((std::filesystem::path(data_dir) / (name + ".ckpt")).string());
      }
      stations_.push_back(*spawn(couav, with(args), name, tag));
    }
    auto fleet_args = data_dir.empty()
                          ? std::vector<std::string>{"fleet_sim"}
                          : std::vector<std::string>{"fleet_sim", "--data-dir", data_dir};
    fleet_.emplace(*spawn(couav, with(fleet_args), "fleet_sim", tag));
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
  [[nodiscard]] const ControlClient& link() const { return *link_; }
  /// The collector's /metrics port.
  [[nodiscard]] int metrics_http_port() const { return metrics_http_port_; }
  [[nodiscard]] double cpu_s() const override {
    double total = 0.0;
    for (const auto& [name, s] : cpu_by_service()) total += s;
    return total;
  }
  /// CPU seconds (user + system) used so far by each service, by its name (station_0, ...).
  [[nodiscard]] std::map<std::string, double> cpu_by_service() const {
    std::map<std::string, double> out;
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
      out[c.name] = (utime + stime) / ticks;
    }
    return out;
  }
  /// Resident set size (VmRSS) and its peak so far (VmHWM) of each service, in KiB, by name.
  struct Resident {
    long rss_kib = 0;
    long peak_kib = 0;
  };
  [[nodiscard]] std::map<std::string, Resident> resident_by_service() const {
    std::map<std::string, Resident> out;
    for (const auto& c : children_) {
      std::ifstream in("/proc/" + std::to_string(c.pid) + "/status");
      Resident r;
      for (std::string key; in >> key;) {
        if (key == "VmRSS:") in >> r.rss_kib;
        if (key == "VmHWM:") in >> r.peak_kib;
        in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
      }
      out[c.name] = r;
    }
    return out;
  }

 private:
  struct Child {
    std::string name;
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
    child.name = name;
    child.log =
        (std::filesystem::temp_directory_path() / ("couav-lockstep-" + tag + "-" + name + ".log"))
            .string();
    std::vector<std::string> argv_text = {program};
    argv_text.insert(argv_text.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      // Only stdin, stdout and stderr cross: not the fds this process inherited (e.g. the
      // build lock that `flock` holds open for it).
      dup2(fds[1], STDOUT_FILENO);
      close_range(3, ~0U, 0);
      // A benchmark that crashes or is killed takes its services with it: none is left in
      // the DDS domain that the next run reserves.
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(127);  // the benchmark ended before the prctl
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
      if (const auto http = line.find("/metrics on port "); http != std::string::npos) {
        metrics_http_port_ = std::stoi(line.substr(http + std::strlen("/metrics on port ")));
      }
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
  std::optional<ControlClient> fleet_, metrics_, link_;
  int metrics_http_port_ = 0;
  std::vector<ControlClient> stations_;
};

struct ServicesRun {
  std::map<std::string, double> timing;  // StatusReply.step_timing
  double cpu_s = 0.0;
  int polls = 0;  // statuses WatchStatus sent while waiting (before it: Status calls)
  std::vector<std::map<std::string, double>> rounds;  // from the collector, in episode order
};

inline ServicesRun run_services(const Deployment& d, const couav::control::StartRequest& request) {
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
inline int differences(const std::vector<std::map<std::string, double>>& core,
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
inline double status_rtt_us(const ControlClient& fleet) {
  std::vector<double> rtt;
  for (int i = 0; i < 200; ++i) {
    const auto t0 = Clock::now();
    (void)fleet.status();
    rtt.push_back(micros(Clock::now() - t0));
  }
  return median(rtt);
}

}  // namespace lockstep_bench
