// control_load_bench: the control plane under load while a training run goes on
// (docs/RELIABILITY.md, "Load"). Every service in its own process on loopback (lockstep_bench's
// processes set-up); runs of the same length alternate between quiet and loaded, so a drift of
// the machine falls on both alike. Loaded: `--clients` gRPC clients (a channel each) call
// RunControl.Status, MetricsQuery.Query, MetricsQuery.ListRuns and SatelliteLink.GetStats in
// turn at `--rate-hz` each, a scraper GETs /metrics at `--scrape-hz`, and two clients hold
// connections open without sending (one on /metrics, reconnecting whenever the server drops
// it, one on fleet_sim's gRPC port). It reports fleet_sim's step p50 of each run (compute
// taken off) and the ratio loaded / quiet, every failed RPC and scrape, the slowest scrape,
// and each server's CPU time per RPC (its CPU in the loaded run less the quiet one's, over
// the calls it answered).
//
//   build/release/bench/control_load_bench [--pairs 3] [--episodes 6] [--clients 16]
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <CLI/CLI.hpp>

#include "couav/cli/command_line.hpp"
#include "lockstep/common.hpp"
#include "lockstep/deployments.hpp"

namespace {

using namespace lockstep_bench;
namespace control = couav::control;

struct Options {
  int pairs = 3;
  int episodes = 6;
  int clients = 16;
  double rate_hz = 50.0;
  double scrape_hz = 10.0;
  std::string method = "masac";
  std::vector<std::string> overrides;
};

// A connection to 127.0.0.1:port, or -1.
int connect_to(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) {
    return fd;
  }
  if (fd >= 0) ::close(fd);
  return -1;
}

// One GET /metrics: true if the answer is a whole 200.
bool scrape(int port) {
  const int fd = connect_to(port);
  if (fd < 0) return false;
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  const std::string request = "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n";
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  std::string answer;
  char buffer[8192];
  for (ssize_t n = 0; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) {
    answer.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return answer.rfind("HTTP/1.1 200", 0) == 0;
}

struct Counts {
  std::atomic<long> fleet{0}, metrics{0}, link{0}, failed{0}, scrapes{0}, scrapes_failed{0},
      scrapes_over_1s{0}, silent_connections{0}, silent_refused{0};
  std::mutex mutex;
  double slowest_scrape_ms = 0.0;
  std::string first_failure;
};

// The load of one run: started with the run, stopped when it ends.
class Load {
 public:
  Load(const Options& o, const Processes& d, const std::string& run_id, Counts& into)
      : counts(into) {
    for (int i = 0; i < o.clients; ++i) {
      threads_.emplace_back([this, &o, &d, run_id, i] { client(o, d, run_id, i); });
    }
    threads_.emplace_back([this, &o, &d] { scraper(o, d.metrics_http_port()); });
    threads_.emplace_back([this, &d] { silent(d.metrics_http_port()); });
    const std::string fleet = d.fleet().target();
    silent_grpc_ = connect_to(std::stoi(fleet.substr(fleet.rfind(':') + 1)));
  }
  ~Load() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    if (silent_grpc_ >= 0) ::close(silent_grpc_);
  }
  Load(const Load&) = delete;
  Load& operator=(const Load&) = delete;

 private:
  Counts& counts;

  void client(const Options& o, const Processes& d, const std::string& run_id, int i) {
    const ControlClient fleet(d.fleet().target());
    const ControlClient metrics(d.metrics().target());
    const ControlClient link(d.link().target());
    control::QueryRequest query;
    query.set_run_id(run_id);
    query.set_source(control::METRIC_SOURCE_EPISODE);
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz));
    auto next = Clock::now();
    for (long k = i; !stop_; ++k) {
      try {
        switch (k % 4) {
          case 0: (void)fleet.status(), ++counts.fleet; break;
          case 1: (void)metrics.query(query), ++counts.metrics; break;
          case 2: (void)metrics.list_runs(), ++counts.metrics; break;
          default: (void)link.link_stats(), ++counts.link; break;
        }
      } catch (const std::exception& e) {
        ++counts.failed;
        const std::lock_guard lock(counts.mutex);
        if (counts.first_failure.empty()) counts.first_failure = e.what();
      }
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  void scraper(const Options& o, int port) {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / o.scrape_hz));
    auto next = Clock::now();
    while (!stop_) {
      const auto t0 = Clock::now();
      const bool ok = scrape(port);
      const double ms = micros(Clock::now() - t0) / 1000.0;
      ++counts.scrapes;
      if (!ok) ++counts.scrapes_failed;
      if (ms > 1000.0) ++counts.scrapes_over_1s;
      {
        const std::lock_guard lock(counts.mutex);
        counts.slowest_scrape_ms = std::max(counts.slowest_scrape_ms, ms);
      }
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  // Half a request, then silence; connected again as soon as the server drops it.
  void silent(int port) {
    while (!stop_) {
      const int fd = connect_to(port);
      if (fd < 0) {
        ++counts.silent_refused;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      ++counts.silent_connections;
      ::send(fd, "GET /met", 8, MSG_NOSIGNAL);
      char byte = 0;
      pollfd p{fd, POLLIN, 0};
      while (!stop_ && ::poll(&p, 1, 50) == 0) {
      }
      if (!stop_) (void)::recv(fd, &byte, 1, 0);
      ::close(fd);
    }
  }

  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
  int silent_grpc_ = -1;
};

struct RunFigures {
  double step_p50_us = 0.0;
  double wall_s = 0.0;
  double clients_cpu_s = 0.0;           // this process: the load's clients (quiet: next to nothing)
  std::map<std::string, double> cpu_s;  // by service
};

RunFigures one_run(const Processes& d, const Options& o, const couav::config::Config& cfg,
                   const std::string& run_id) {
  const auto cpu0 = d.cpu_by_service();
  const double self0 = self_cpu_s();
  const auto t0 = Clock::now();
  const ServicesRun run =
      run_services(d, couav::cli::start_request(run_id, o.method, o.episodes, 0, cfg.seed));
  RunFigures f;
  f.step_p50_us = run.timing.at("step_us_p50");
  f.wall_s = seconds(Clock::now() - t0);
  f.clients_cpu_s = self_cpu_s() - self0;
  for (const auto& [name, s] : d.cpu_by_service()) f.cpu_s[name] = s - cpu0.at(name);
  return f;
}

void report(const std::vector<RunFigures>& quiet, const std::vector<RunFigures>& loaded,
            const std::vector<std::unique_ptr<Counts>>& counts) {
  std::vector<double> ratios;
  std::cout << "| pair | quiet step p50 (us) | loaded step p50 (us) | loaded / quiet |\n"
            << "|---:|---:|---:|---:|\n";
  for (std::size_t i = 0; i < quiet.size(); ++i) {
    ratios.push_back(loaded[i].step_p50_us / quiet[i].step_p50_us);
    std::cout << "| " << i + 1 << " | " << fixed(quiet[i].step_p50_us, 0) << " | "
              << fixed(loaded[i].step_p50_us, 0) << " | " << fixed(ratios.back(), 3) << " |\n";
  }
  long fleet = 0, metrics = 0, link = 0, failed = 0, scrapes = 0, scrapes_failed = 0, over = 0,
       silent = 0, refused = 0;
  double slowest = 0.0;
  for (const auto& c : counts) {
    fleet += c->fleet, metrics += c->metrics, link += c->link, failed += c->failed;
    scrapes += c->scrapes, scrapes_failed += c->scrapes_failed, over += c->scrapes_over_1s;
    silent += c->silent_connections, refused += c->silent_refused;
    slowest = std::max(slowest, c->slowest_scrape_ms);
    if (!c->first_failure.empty()) std::cout << "first failed RPC: " << c->first_failure << "\n";
  }
  std::cout << "\nmedian loaded / quiet: " << fixed(median(ratios), 3) << " (target <= 1.25)\n"
            << "RPCs answered: fleet_sim " << fleet << ", metrics_collector " << metrics
            << ", satellite_link " << link << "; failed " << failed << "\n"
            << "scrapes: " << scrapes << ", failed " << scrapes_failed << ", over 1 s " << over
            << ", slowest " << fixed(slowest, 1) << " ms\n"
            << "silent /metrics connections held: " << silent << " (each until the server "
            << "dropped it), refused " << refused << "\n";
  auto extra_cpu = [&](const std::string& name) {
    double s = 0.0;
    for (std::size_t i = 0; i < quiet.size(); ++i) {
      s += loaded[i].cpu_s.at(name) - quiet[i].cpu_s.at(name);
    }
    return s;
  };
  double servers = 0.0, clients = 0.0, wall = 0.0;
  for (std::size_t i = 0; i < quiet.size(); ++i) {
    for (const auto& [name, cpu] : loaded[i].cpu_s) servers += cpu - quiet[i].cpu_s.at(name);
    clients += loaded[i].clients_cpu_s - quiet[i].clients_cpu_s;
    wall += loaded[i].wall_s;
  }
  std::cout << "the load's CPU, in cores over the loaded runs: servers " << fixed(servers / wall, 2)
            << ", clients " << fixed(clients / wall, 2) << " (of "
            << std::thread::hardware_concurrency() << ")\n";
  auto per_call = [](double s, long calls) {
    return calls > 0 ? 1e6 * s / static_cast<double>(calls) : 0.0;
  };
  // The difference also counts, as the load's, CPU that grows with the loaded run's longer wall
  // time (polling threads, DDS heartbeats): small beside the steps' work, which is the same.
  std::cout << "server CPU per call (loaded CPU - quiet CPU, over the calls): fleet_sim "
            << fixed(per_call(extra_cpu("fleet_sim"), fleet), 1) << " us, metrics_collector "
            << fixed(per_call(extra_cpu("metrics_collector"), metrics + scrapes), 1)
            << " us (RPCs and scrapes), satellite_link "
            << fixed(per_call(extra_cpu("satellite_link"), link), 1) << " us\n";
}

int run(const Options& o, const std::string& self) {
  couav::config::Config cfg;
  for (const auto& assignment : o.overrides) couav::config::apply_override(cfg, assignment);
  couav::config::validate(cfg);
  const std::string couav =
      (std::filesystem::path(self).parent_path() / ".." / "bin" / "couav").string();
  const std::uint32_t domain = tp::reserve_free_domain(80);
  Processes d(couav, self, o.overrides, o.method, cfg.world.num_stations, domain, false);
  std::cout << "control_load_bench: " << o.method << ", " << o.episodes
            << " training episodes per run, " << o.pairs << " pairs, " << o.clients
            << " clients at " << o.rate_hz << " Hz, /metrics at " << o.scrape_hz << " Hz, "
            << std::thread::hardware_concurrency() << " cores\n"
            << std::flush;
  (void)one_run(d, o, cfg, "warm-up");  // the learners past their first updates
  std::vector<RunFigures> quiet, loaded;
  std::vector<std::unique_ptr<Counts>> counts;
  for (int p = 0; p < o.pairs; ++p) {
    for (int which = 0; which < 2; ++which) {
      const bool load_first = p % 2 == 1;  // the order alternates
      const bool loaded_run = (which == 0) == load_first;
      const std::string id = (loaded_run ? "loaded-" : "quiet-") + std::to_string(p);
      if (loaded_run) {
        counts.push_back(std::make_unique<Counts>());
        const Load load(o, d, id, *counts.back());
        loaded.push_back(one_run(d, o, cfg, id));
      } else {
        quiet.push_back(one_run(d, o, cfg, id));
      }
    }
  }
  report(quiet, loaded, counts);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Options o;
    CLI::App app("The control plane under load while a training run goes on", "control_load_bench");
    couav::cli::use_conventions(app);
    app.add_option("--pairs", o.pairs, "quiet and loaded runs, interleaved");
    app.add_option("--episodes", o.episodes, "training episodes per run");
    app.add_option("--clients", o.clients, "concurrent gRPC clients");
    app.add_option("--rate-hz", o.rate_hz, "calls per second of each client");
    app.add_option("--scrape-hz", o.scrape_hz, "/metrics scrapes per second");
    app.add_option("--method", o.method, "a distributed method");
    app.add_option("--set", o.overrides, "KEY=VALUE configuration overrides");
    const std::vector<std::string_view> args(argv + 1, argv + argc);
    if (const auto exit = couav::cli::parse_or_exit(app, args, std::cout, std::cerr)) return *exit;
    return run(o, std::filesystem::absolute(argv[0]).string());
  } catch (const std::exception& e) {
    std::cerr << "control_load_bench: " << e.what() << "\n";
    return 2;
  }
}
