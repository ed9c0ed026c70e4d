#include "cli.hpp"

#include <limits>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/agents/training.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/util/table.hpp"
#include "couav/world/policy.hpp"
#include "experiment.hpp"
#include "service_options.hpp"
#include "services_cli.hpp"

namespace couav::cli {
namespace {

constexpr std::string_view kUsage = R"(usage: couav <command> [options]

commands:
  run        the embedded default: every service in one process over DDS and gRPC, a training
             and evaluation run of a method, then its results table (`couav run --help`)
  fleet_sim, station_agent, satellite_link, metrics_collector
             start one service; `couav ctl` calls their control RPCs (`couav ctl --help`)
  experiment run an experiment preset (quickstart, paper, latency-sweep) or plan through the
             services, write results/<run-id>/ and its report (`couav experiment --help`)
  simulate   simulate rounds with a baseline policy in this process and print the round metrics
  train      train a learning method (couav-pro, masac, sac, dqn) in one process, with
             per-episode metrics and checkpoints, then evaluate it on unseen scenarios
  calibrate  collection and completion rates of RND and greedy at 110, 150, 170 tasks, and
             greedy's collection rate as the flight battery varies (docs/CALIBRATION.md)
  config     print the effective configuration as YAML (defaults, file and --set applied)

options (simulate, calibrate, train, config):
  --config FILE     YAML configuration (see docs/CONFIGURATION.md); defaults are Table I
  --set KEY=VALUE   override one key, e.g. --set world.num_tasks=150 (repeatable)
options (config):
  --keys-table      print the table of every key (docs/CONFIGURATION.md) instead
options (simulate):
  --policy NAME     any method: greedy (default), rnd, ga, alns, or a learner (untrained)
  --rounds N        number of rounds (default 5; calibrate: 20); round r uses seed `seed + r`
options (train):
  --method NAME       couav-pro (default), masac, sac or dqn
  --episodes N        training episodes (default rl.episodes, 400)
  --checkpoint FILE   save the learner here (atomically) every 10 episodes and at the end
  --resume            continue from --checkpoint (its episode count) instead of starting anew
  --eval-rounds N     evaluation rounds on unseen scenarios afterwards (default 20)
  -h, --help        this help
)";

struct Options {
  std::string command;
  std::string config_file;
  std::vector<std::string> overrides;
  std::string policy = "greedy";
  bool keys_table = false;
  std::string method = "couav-pro";
  int episodes = 0;
  std::string checkpoint;
  bool resume = false;
  int eval_rounds = 20;
  int rounds = 0;  // 0: the command's default
};

int parse_positive(std::string_view text, std::string_view flag) {
  return parse_number<int>(text, flag, 1, std::numeric_limits<int>::max());
}

Options parse(std::span<const std::string_view> args) {
  Options options;
  if (args.empty()) throw UsageError("missing command");
  options.command = args[0];
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string_view flag = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) throw UsageError(std::string(flag) + ": missing value");
      return args[++i];
    };
    if (flag == "-h" || flag == "--help") {
      options.command = "help";
    } else if (flag == "--config") {
      options.config_file = value();
    } else if (flag == "--set") {
      options.overrides.emplace_back(value());
    } else if (flag == "--method") {
      options.method = value();
    } else if (flag == "--episodes") {
      options.episodes = parse_positive(value(), flag);
    } else if (flag == "--checkpoint") {
      options.checkpoint = value();
    } else if (flag == "--resume") {
      options.resume = true;
    } else if (flag == "--eval-rounds") {
      options.eval_rounds = parse_positive(value(), flag);
    } else if (flag == "--keys-table") {
      options.keys_table = true;
    } else if (flag == "--policy") {
      options.policy = value();
    } else if (flag == "--rounds") {
      options.rounds = parse_positive(value(), flag);
    } else {
      throw UsageError("unknown option '" + std::string(flag) + "'");
    }
  }
  return options;
}

config::Config load(const Options& options) {
  config::Config cfg = options.config_file.empty() ? config::Config{}
                                                   : config::load_config_file(options.config_file);
  for (const auto& assignment : options.overrides) config::apply_override(cfg, assignment);
  config::validate(cfg);
  return cfg;
}

std::unique_ptr<world::Policy> make_policy(const std::string& name, const config::Config& cfg) {
  try {
    return methods::make_policy(name, cfg, cfg.seed);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--policy: ") + e.what());
  }
}

struct MeanRates {
  double collection = 0.0;
  double completion = 0.0;
};

MeanRates mean_rates(const config::Config& cfg, world::Policy& policy, int rounds) {
  world::World world(cfg, world::WorldOptions{.information = policy.information()});
  MeanRates mean;
  for (int r = 0; r < rounds; ++r) {
    const auto m = world::run_round(world, policy, cfg.seed + static_cast<std::uint64_t>(r));
    mean.collection += m.collection_rate / rounds;
    mean.completion += m.completion_rate / rounds;
  }
  return mean;
}

int calibrate(const Options& options, std::ostream& out) {
  const config::Config base = load(options);
  const int rounds = options.rounds > 0 ? options.rounds : 20;
  out << "couav calibrate: means over " << rounds << " seeded rounds (seeds " << base.seed << ".."
      << base.seed + static_cast<std::uint64_t>(rounds) - 1 << ")\n\n";
  util::TextTable by_size(
      {"tasks", "RND collect", "RND complete", "greedy collect", "greedy complete"});
  for (int tasks : {110, 150, 170}) {
    config::Config cfg = base;
    cfg.world.num_tasks = tasks;
    planners::RandomPolicy random;
    planners::GreedyPolicy greedy;
    const MeanRates r = mean_rates(cfg, random, rounds);
    const MeanRates g = mean_rates(cfg, greedy, rounds);
    by_size.add_row({std::to_string(tasks), util::format_fixed(r.collection, 3),
                     util::format_fixed(r.completion, 3), util::format_fixed(g.collection, 3),
                     util::format_fixed(g.completion, 3)});
  }
  out << by_size.render() << '\n';
  util::TextTable by_battery(
      {"battery_flight_kJ", "greedy collect @110", "greedy complete @110", "greedy collect @170"});
  for (double battery : {30e3, 45e3, 55e3, 70e3, 90e3, 150e3}) {
    config::Config cfg = base;
    cfg.uav.battery_flight_j = battery;
    planners::GreedyPolicy greedy;
    cfg.world.num_tasks = 110;
    const MeanRates small = mean_rates(cfg, greedy, rounds);
    cfg.world.num_tasks = 170;
    const MeanRates large = mean_rates(cfg, greedy, rounds);
    by_battery.add_row(
        {util::format_fixed(battery / 1e3, 0), util::format_fixed(small.collection, 3),
         util::format_fixed(small.completion, 3), util::format_fixed(large.collection, 3)});
  }
  out << by_battery.render() << '\n';
  util::TextTable by_processing({"battery_process_kJ", "greedy collect @110",
                                 "greedy complete @110", "greedy complete @170"});
  for (double budget : {2e3, 4e3, 8e3, 16e3, 32e3}) {
    config::Config cfg = base;
    cfg.uav.battery_process_j = budget;
    planners::GreedyPolicy greedy;
    cfg.world.num_tasks = 110;
    const MeanRates small = mean_rates(cfg, greedy, rounds);
    cfg.world.num_tasks = 170;
    const MeanRates large = mean_rates(cfg, greedy, rounds);
    by_processing.add_row(
        {util::format_fixed(budget / 1e3, 0), util::format_fixed(small.collection, 3),
         util::format_fixed(small.completion, 3), util::format_fixed(large.completion, 3)});
  }
  out << by_processing.render();
  return 0;
}

void add_summary_row(util::TextTable& table, const std::string& label,
                     const std::vector<world::RoundMetrics>& rounds) {
  world::RoundMetrics mean;
  const double n = static_cast<double>(rounds.size());
  for (const auto& m : rounds) {
    mean.average_reward += m.average_reward / n;
    mean.collection_rate += m.collection_rate / n;
    mean.completion_rate += m.completion_rate / n;
    mean.processing_time_s += m.processing_time_s / n;
    mean.energy_per_uav_j += m.energy_per_uav_j / n;
    mean.uav_utilisation += m.uav_utilisation / n;
    mean.satellite_bytes += m.satellite_bytes / n;
    mean.duplicate_visits += m.duplicate_visits;
  }
  table.add_row({label, util::format_fixed(mean.average_reward, 3),
                 util::format_fixed(mean.collection_rate, 3),
                 util::format_fixed(mean.completion_rate, 3),
                 util::format_fixed(mean.processing_time_s, 0),
                 util::format_fixed(mean.energy_per_uav_j / 1e3, 1),
                 util::format_fixed(mean.uav_utilisation, 3),
                 util::format_fixed(mean.duplicate_visits / n, 1)});
}

int train_method(const Options& options, std::ostream& out) {
  config::Config cfg = load(options);
  const agents::Method method = agents::parse_method(options.method);
  agents::Learner learner(method, cfg, cfg.seed);
  int first = 0;
  if (options.resume) {
    if (options.checkpoint.empty()) throw UsageError("--resume needs --checkpoint FILE");
    learner.load(options.checkpoint);
    first = static_cast<int>(learner.stats().episodes);
    out << "resumed " << options.checkpoint << " after episode " << first << '\n';
  }
  const int episodes = options.episodes > 0 ? options.episodes : cfg.rl.episodes;
  out << "couav train: " << learner.name() << ", " << cfg.world.num_tasks << " tasks, episodes "
      << first << ".." << first + episodes - 1 << ", seed " << cfg.seed << "\n";
  out << "episode  reward  collect  complete  dup  updates  alpha\n";
  agents::train(learner, cfg, first, episodes, [&](const agents::EpisodeResult& r) {
    out << std::to_string(r.episode) << "  " << util::format_fixed(r.metrics.average_reward, 3)
        << "  " << util::format_fixed(r.metrics.collection_rate, 3) << "  "
        << util::format_fixed(r.metrics.completion_rate, 3) << "  " << r.metrics.duplicate_visits
        << "  " << r.stats.updates << "  " << util::format_fixed(r.stats.alpha, 4) << '\n';
    if (!options.checkpoint.empty() && (r.episode + 1) % 10 == 0) learner.save(options.checkpoint);
  });
  if (!options.checkpoint.empty()) {
    learner.save(options.checkpoint);
    out << "saved " << options.checkpoint << '\n';
  }
  out << "\nevaluation on " << options.eval_rounds << " unseen scenarios:\n";
  util::TextTable table(
      {"method", "reward", "collect", "complete", "time_s", "energy_kJ", "util", "dup"});
  planners::RandomPolicy random;
  add_summary_row(table, "RND", agents::evaluate(random, cfg, options.eval_rounds));
  add_summary_row(table, learner.name(), agents::evaluate(learner, cfg, options.eval_rounds));
  out << table.render();
  return 0;
}

int run_rounds(Options options, std::ostream& out) {
  if (options.rounds == 0) options.rounds = 5;
  const config::Config cfg = load(options);
  auto policy = make_policy(options.policy, cfg);
  world::World world(cfg, world::WorldOptions{.information = policy->information()});
  out << "couav simulate: policy " << policy->name() << ", " << cfg.world.num_tasks << " tasks, "
      << cfg.world.num_stations * cfg.world.uavs_per_station << " UAVs, seed " << cfg.seed << ", "
      << options.rounds << " rounds\n\n";
  util::TextTable table({"round", "reward", "collect", "complete", "time_s", "energy_kJ", "util",
                         "dup", "enc", "steps"});
  world::RoundMetrics sum;
  for (int r = 0; r < options.rounds; ++r) {
    const auto m = world::run_round(world, *policy, cfg.seed + static_cast<std::uint64_t>(r));
    table.add_row({std::to_string(r), util::format_fixed(m.average_reward, 3),
                   util::format_fixed(m.collection_rate, 3),
                   util::format_fixed(m.completion_rate, 3),
                   util::format_fixed(m.processing_time_s, 0),
                   util::format_fixed(m.energy_per_uav_j / 1e3, 1),
                   util::format_fixed(m.uav_utilisation, 3), std::to_string(m.duplicate_visits),
                   std::to_string(m.encounters), std::to_string(m.steps)});
    sum.average_reward += m.average_reward;
    sum.collection_rate += m.collection_rate;
    sum.completion_rate += m.completion_rate;
    sum.processing_time_s += m.processing_time_s;
    sum.energy_per_uav_j += m.energy_per_uav_j;
    sum.uav_utilisation += m.uav_utilisation;
  }
  const double n = options.rounds;
  table.add_row({"mean", util::format_fixed(sum.average_reward / n, 3),
                 util::format_fixed(sum.collection_rate / n, 3),
                 util::format_fixed(sum.completion_rate / n, 3),
                 util::format_fixed(sum.processing_time_s / n, 0),
                 util::format_fixed(sum.energy_per_uav_j / n / 1e3, 1),
                 util::format_fixed(sum.uav_utilisation / n, 3), "", "", ""});
  out << table.render();
  return 0;
}

}  // namespace

int run_command_line(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  if (!args.empty() && (args[0] == "-h" || args[0] == "--help" || args[0] == "help")) {
    out << kUsage;
    return 0;
  }
  if (!args.empty() && is_service_command(args[0])) return run_service_command(args, out, err);
  if (!args.empty() && args[0] == "experiment") return experiment_command(args, out, err);
  try {
    const Options options = parse(args);
    if (options.command == "help") {
      out << kUsage;
      return 0;
    }
    if (options.command == "simulate") return run_rounds(options, out);
    if (options.command == "calibrate") return calibrate(options, out);
    if (options.command == "train") return train_method(options, out);
    if (options.command == "config") {
      out << (options.keys_table ? config::keys_markdown_table()
                                 : config::dump_yaml(load(options)));
      return 0;
    }
    throw UsageError("unknown command '" + options.command + "'");
  } catch (const UsageError& e) {
    err << "couav: " << e.what() << "\n\n" << kUsage;
    return 2;
  } catch (const std::invalid_argument& e) {
    err << "couav: " << e.what() << '\n';
    return 2;
  } catch (const config::ConfigError& e) {
    err << "couav: configuration error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    err << "couav: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace couav::cli
