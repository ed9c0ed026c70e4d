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

#include <CLI/CLI.hpp>
#include <limits>

#include "couav/cli/command_line.hpp"
#include "lockstep/common.hpp"
#include "lockstep/deployments.hpp"
#include "lockstep/hops.hpp"
#include "lockstep/trivial_station.hpp"

namespace {

using namespace lockstep_bench;  // NOLINT(google-build-using-namespace): this program's own parts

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
  // This program as a child of its own set-ups (hidden options).
  std::vector<std::string> echo;             // DOMAIN PROFILE: echo samples back (hops.hpp)
  std::vector<std::string> trivial_station;  // G DOMAIN: one trivial station
};

constexpr const char* kDescription =
    "lockstep_bench: one lockstep step of the services (4 stations), in one process and across\n"
    "processes, against the middleware-free core (docs/PERFORMANCE.md). Exit status 0 when\n"
    "both targets are met, 1 when one is missed, 2 on errors.";

void add_options(CLI::App& app, Options& o, std::string& only, std::string& stations) {
  using couav::cli::add_number_option;
  constexpr int kMax = std::numeric_limits<int>::max();
  app.add_option("--couav", o.couav,
                 "the couav binary of the processes set-up (default: ../bin/couav\n"
                 "next to this program)")
      ->type_name("PATH");
  app.add_option("--method", o.method,
                 "a distributed method (default couav-pro), its stations in\nevaluation")
      ->type_name("M");
  add_number_option(app, "--episodes", o.episodes, 1, kMax,
                    "evaluation episodes per run (default 10, about 55 steps each)");
  add_number_option(app, "--repetitions", o.repetitions, 1, kMax,
                    "runs of each set-up, interleaved (default 3)");
  add_number_option(app, "--train-episodes", o.train_episodes, 0, kMax,
                    "episodes of the CoUAV-Pro training run that measures the\n"
                    "middleware's share of a run (default 10; 0: none)")
      ->type_name("E");
  app.add_option("--only", only, "one services set-up only")
      ->type_name("embedded|processes")
      ->check(CLI::IsMember({"embedded", "processes"}).description(""));
  app.add_option("--stations", stations,
                 "only the method's station agents, or only trivial stations")
      ->type_name("agents|trivial")
      ->check(CLI::IsMember({"agents", "trivial"}).description(""));
  app.add_flag_callback(
      "--no-hops", [&o] { o.hops = false; },
      "skip the round-trip floor (one sample through DDS and back)");
  app.add_option("--set", o.overrides,
                 "configuration override, as couav --set (every set-up gets it)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
  app.add_option("--echo", o.echo)->expected(2)->group("");
  app.add_option("--trivial-station", o.trivial_station)->expected(2)->group("");
}

// The options of `argv`, or the exit status to end with (after --help or a usage error).
std::optional<int> parse(int argc, char** argv, Options& o) {
  o.self = std::filesystem::absolute(argv[0]).string();
  o.couav = (std::filesystem::path(o.self).parent_path() / ".." / "bin" / "couav").string();
  CLI::App app(kDescription, "lockstep_bench");
  couav::cli::use_conventions(app);
  std::string only;
  std::string stations;
  add_options(app, o, only, stations);
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (const auto exit = couav::cli::parse_or_exit(app, args, std::cout, std::cerr)) return exit;
  if (!only.empty()) {
    o.embedded = only == "embedded";
    o.processes = only == "processes";
  }
  if (!stations.empty()) {
    o.agents = stations == "agents";
    o.trivial = stations == "trivial";
  }
  return std::nullopt;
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
         " CPU | steps outside the policies + episode ends, s | share of wall | gRPC: statuses"
         " streamed x round trip (us), share of wall | rounds differing from core |\n"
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

// Domains 226..230, above those of the tests (10..160) and of `couav run` (100..199); a
// participant of another program on one of them would show as rounds differing from core.
constexpr std::uint32_t kEmbedded = 226, kEmbeddedTrivial = 227, kHops = 228, kProcesses = 229,
                        kProcessesTrivial = 230;

// The services set-ups of the options, started.
std::vector<Setup> start_setups(const Options& o, const couav::config::Config& cfg,
                                const std::string& method) {
  std::vector<Setup> setups;
  const auto s0 = Clock::now();
  for (const bool trivial : {false, true}) {
    if (trivial ? !o.trivial : !o.agents) continue;
    if (o.embedded) {
      setups.push_back(
          {"embedded",
           trivial,
           std::make_unique<Embedded>(cfg, method, trivial ? kEmbeddedTrivial : kEmbedded, trivial),
           {}});
    }
    if (o.processes) {
      setups.push_back(
          {"processes",
           trivial,
           std::make_unique<Processes>(o.couav, o.self, o.overrides, method, cfg.world.num_stations,
                                       trivial ? kProcessesTrivial : kProcesses, trivial),
           {}});
    }
  }
  std::cout << "services up in " << fixed(seconds(Clock::now() - s0), 1) << " s\n" << std::flush;
  return setups;
}

// The repetitions, interleaved: the cores' reps (by trivial), the set-ups' in `setups`.
std::map<bool, std::vector<Rep>> play_repetitions(const Options& o,
                                                  const couav::config::Config& cfg,
                                                  const std::string& method,
                                                  std::vector<Setup>& setups) {
  std::map<bool, std::vector<Rep>> core_reps;  // by trivial
  for (int r = 0; r < o.repetitions; ++r) {
    std::map<bool, CoreRun> cores;
    for (const bool trivial : {false, true}) {
      if (trivial ? !o.trivial : !o.agents) continue;
      cores[trivial] = play_core(cfg, RunSpec{"core", method, 0, o.episodes, cfg.seed}, trivial);
      core_reps[trivial].push_back(rep_of(cores[trivial]));
    }
    for (auto& s : setups) {
      const auto request =
          start_request("lockstep-" + s.name + (s.trivial ? "-trivial-" : "-") + std::to_string(r),
                        method, 0, o.episodes, cfg.seed);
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
  return core_reps;
}

// One set-up's row of the step table; true when it meets its target.
bool print_setup_row(const Setup& s, const std::vector<Rep>& core, const std::string& stations) {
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
  std::cout << "| " << s.name << " | " << stations << " | " << fixed(med(v, &Rep::steps), 0)
            << " | " << fixed(p50, 1) << " | " << fixed(med(v, &Rep::p90), 1) << " | "
            << fixed(median(ratio), 0) << " | " << fixed(median(overhead), 1) << " | "
            << fixed(med(v, &Rep::compute_p50), 1) << " / " << fixed(med(v, &Rep::compute_p90), 1)
            << " | " << fixed(med(v, &Rep::raw_p50), 1) << " | " << fixed(med(v, &Rep::link_p50), 1)
            << " | " << fixed(med(v, &Rep::observe_p50), 1) << " | "
            << fixed(med(v, &Rep::actions_p50), 1) << " | " << fixed(med(v, &Rep::advance_p50), 1)
            << " | " << fixed(med(v, &Rep::episode_end_mean), 0) << " | "
            << fixed(med(v, &Rep::cpu_per_step_us), 0) << " | " << differ << " | "
            << (p50 <= target ? "met" : "MISSED") << " (<= " << fixed(target, 0) << ") |\n";
  return p50 <= target;
}

// The step table, core rows first; true when every set-up meets its target.
bool print_step_table(const Options& o, const std::string& method,
                      const std::map<bool, std::vector<Rep>>& core_reps,
                      const std::vector<Setup>& setups) {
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
  for (const auto& [trivial, core] : core_reps) {
    const std::string stations = trivial ? "trivial" : method + " (eval)";
    std::cout << "| core (no middleware) | " << stations << " | "
              << fixed(med(core, &Rep::steps), 0) << " | " << fixed(med(core, &Rep::p50), 1)
              << " | " << fixed(med(core, &Rep::p90), 1) << " | 1 | 0 | "
              << fixed(med(core, &Rep::compute_p50), 1) << " / "
              << fixed(med(core, &Rep::compute_p90), 1) << " | "
              << fixed(med(core, &Rep::raw_p50), 1) << " | | | | "
              << fixed(med(core, &Rep::advance_p50), 1) << " | | "
              << fixed(med(core, &Rep::cpu_per_step_us), 0) << " | | |\n";
    for (const auto& s : setups) {
      if (s.trivial == trivial) met = print_setup_row(s, core, stations) && met;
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
  return met;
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
  std::cout << "lockstep_bench: " << info.name << " in evaluation, " << cfg.world.num_tasks
            << " tasks, " << cfg.world.num_stations << " stations x " << cfg.world.uavs_per_station
            << " UAVs, " << o.episodes << " episodes per run, " << o.repetitions
            << " repetitions, seed " << cfg.seed << ", " << std::thread::hardware_concurrency()
            << " cores\n"
            << std::flush;
  if (o.hops) hops(o.self, cfg, kHops);
  std::vector<Setup> setups = start_setups(o, cfg, info.name);
  const auto core_reps = play_repetitions(o, cfg, info.name, setups);
  const bool met = print_step_table(o, info.name, core_reps, setups);
  if (o.train_episodes > 0 && o.agents) print_training_share(o, cfg, setups);
  return met ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  using couav::cli::parse_number;
  try {
    Options o;
    if (const auto exit = parse(argc, argv, o)) return *exit;
    if (!o.echo.empty()) {
      return echo(parse_number<std::uint32_t>(o.echo[0], "--echo", 0, 232), o.echo[1]);
    }
    if (!o.trivial_station.empty()) {
      return trivial_station_process(
          parse_number<int>(o.trivial_station[0], "--trivial-station", -1, 255),
          parse_number<std::uint32_t>(o.trivial_station[1], "--trivial-station", 0, 232));
    }
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "lockstep_bench: " << e.what() << "\n";
    return 2;
  }
}
