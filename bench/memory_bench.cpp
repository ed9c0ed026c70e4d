// memory_bench: the resident memory of every service over a long training run
// (docs/RELIABILITY.md, "Bounded memory"). Every service in its own process on loopback, the
// station agents with their per-round checkpoints and fleet_sim with its run record in a
// temporary data directory, as compose runs them. It samples each service's VmRSS once in
// every training episode, at its first streamed status past step 0 (away from the episode's
// end, where a station's checkpoint is serialised: a transient), finds from the collector's
// training metrics the episode at which every station's replay buffer is full (`transitions`
// reaching rl.replay_capacity), and reports the RSS there and at the run's end, and their ratio
// (the target: within 10 %).
//
//   build/release/bench/memory_bench [--method sac] [--episodes 400] [--set KEY=VALUE]...
#include <CLI/CLI.hpp>

#include "couav/cli/command_line.hpp"
#include "lockstep/common.hpp"
#include "lockstep/deployments.hpp"

namespace {

using namespace lockstep_bench;
namespace control = couav::control;

struct Options {
  std::string method = "sac";
  int episodes = 400;
  std::vector<std::string> overrides;
};

using Samples = std::map<std::uint32_t, std::map<std::string, Processes::Resident>>;

// The first training episode after which every station had added `capacity` transitions (its
// buffer full from then on), from the collector's training metrics; nullopt if none did. The
// most transitions a station added is printed.
std::optional<std::uint32_t> episode_buffers_full(const Processes& d, const std::string& run_id,
                                                  double capacity, std::size_t stations) {
  control::QueryRequest query;
  query.set_run_id(run_id);
  query.set_source(control::METRIC_SOURCE_TRAINING);
  query.set_metric("transitions");
  query.set_phase(control::PHASE_TRAIN);
  std::map<std::uint32_t, std::size_t> full_at;  // episode -> stations full after it
  const auto reply = d.metrics().query(query);
  double most = 0.0;
  for (const auto& row : reply.rows()) {
    if (row.value() >= capacity) ++full_at[row.episode()];
    most = std::max(most, row.value());
  }
  std::cout << "transitions added by a station: at most " << fixed(most, 0) << "\n";
  for (const auto& [episode, count] : full_at) {
    if (count >= stations) return episode;
  }
  return std::nullopt;
}

double mib(long kib) { return static_cast<double>(kib) / 1024.0; }

// The sample taken in episode `e`, or in the first episode after it that has one.
Samples::const_iterator sample_at(const Samples& samples, std::uint32_t e) {
  const auto it = samples.lower_bound(e);
  return it != samples.end() ? it : std::prev(samples.end());
}

void report(const Samples& samples, std::optional<std::uint32_t> full, std::uint32_t last) {
  std::vector<std::uint32_t> rows;
  for (std::uint32_t e : {1U, 10U, 25U, 50U, 100U, 150U, 200U, 250U, 300U, 350U}) {
    if (e < last) rows.push_back(sample_at(samples, e)->first);
  }
  const std::uint32_t from = sample_at(samples, full ? *full + 1 : last / 2)->first;
  rows.push_back(from);
  rows.push_back(last);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  const auto& names = samples.at(last);
  std::cout << "| episode |";
  for (const auto& [name, r] : names) std::cout << " " << name << " |";
  std::cout << "\n|---:|";
  for (std::size_t i = 0; i < names.size(); ++i) std::cout << "---:|";
  std::cout << "\n";
  for (std::uint32_t e : rows) {
    std::cout << "| " << e << (full && e == from ? " (buffers full)" : "")
              << (e == last ? " (run done)" : "") << " |";
    for (const auto& [name, r] : samples.at(e)) {
      std::cout << " " << fixed(mib(r.rss_kib), 1) << " |";
    }
    std::cout << "\n";
  }
  std::cout << "\nRSS in MiB, sampled in each episode past its step 0; "
            << (full ? "every replay buffer full after episode " + std::to_string(*full)
                     : "the replay buffers never full: compared from the run's middle")
            << "\nRSS at the run's end / in episode " << from
            << " (target within 10 %), peak (VmHWM) MiB:\n";
  for (const auto& [name, r] : samples.at(last)) {
    const long base = samples.at(from).at(name).rss_kib;  // 0: its /proc entry was unreadable
    const double ratio =
        base > 0 ? static_cast<double>(r.rss_kib) / static_cast<double>(base) : 0.0;
    std::cout << "  " << name << ": " << fixed(ratio, 3) << ", peak " << fixed(mib(r.peak_kib), 1)
              << "\n";
  }
}

int run(const Options& o, const std::string& self) {
  couav::config::Config cfg;
  for (const auto& assignment : o.overrides) couav::config::apply_override(cfg, assignment);
  couav::config::validate(cfg);
  const std::string couav =
      (std::filesystem::path(self).parent_path() / ".." / "bin" / "couav").string();
  const auto data_dir =
      std::filesystem::temp_directory_path() / ("couav-memory-bench-" + std::to_string(getpid()));
  std::filesystem::create_directories(data_dir);
  struct RemovedAtExit {
    std::filesystem::path dir;
    ~RemovedAtExit() {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  } const removed{data_dir};
  const std::uint32_t domain = tp::reserve_free_domain(80);
  Samples samples;
  std::optional<std::uint32_t> full;
  std::uint32_t last = 0;
  {
    Processes d(couav, self, o.overrides, o.method, cfg.world.num_stations, domain, false,
                data_dir.string());
    std::cout << "memory_bench: " << o.method << ", " << o.episodes
              << " training episodes, replay capacity " << cfg.rl.replay_capacity << "\n"
              << std::flush;
    const std::string run_id = "memory";
    d.fleet().start(couav::cli::start_request(run_id, o.method, o.episodes, 0, cfg.seed));
    const auto t0 = Clock::now();
    const auto done = couav::cli::wait_for_run(d.fleet(), [&](const control::StatusReply& s) {
      if (s.phase() == control::PHASE_TRAIN && s.step() > 0 && !samples.contains(s.episode())) {
        samples[s.episode()] = d.resident_by_service();  // in episode s.episode()
        if (s.episode() % 50 == 0) {
          std::cout << "  episode " << s.episode() << " at " << fixed(seconds(Clock::now() - t0), 0)
                    << " s\n"
                    << std::flush;
        }
      }
    });
    if (done.state() != control::RUN_STATE_DONE) throw std::runtime_error("the run did not finish");
    last = static_cast<std::uint32_t>(o.episodes);
    samples[last] = d.resident_by_service();
    const std::size_t stations = d.stations().size();
    control::CountRequest count;
    count.set_run_id(run_id);
    for (int i = 0; d.metrics().count(count).training_samples() < stations * last; ++i) {
      if (i > 400) throw std::runtime_error("the collector misses training metrics");
      std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC, not DDS
    }
    full = episode_buffers_full(d, run_id, static_cast<double>(cfg.rl.replay_capacity), stations);
  }
  report(samples, full, last);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Options o;
    CLI::App app("The resident memory of every service over a long training run", "memory_bench");
    couav::cli::use_conventions(app);
    app.add_option("--method", o.method, "the method trained");
    app.add_option("--episodes", o.episodes, "training episodes")->check(CLI::Range(2, 100000));
    app.add_option("--set", o.overrides, "KEY=VALUE configuration overrides");
    const std::vector<std::string_view> args(argv + 1, argv + argc);
    if (const auto exit = couav::cli::parse_or_exit(app, args, std::cout, std::cerr)) return *exit;
    return run(o, std::filesystem::absolute(argv[0]).string());
  } catch (const std::exception& e) {
    std::cerr << "memory_bench: " << e.what() << "\n";
    return 2;
  }
}
