#include "couav/cli/cli.hpp"

#include <CLI/CLI.hpp>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/agents/training.hpp"
#include "couav/cli/command_line.hpp"
#include "couav/cli/ctl.hpp"
#include "couav/cli/experiment.hpp"
#include "couav/cli/security_cli.hpp"
#include "couav/cli/services_cli.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/util/table.hpp"
#include "couav/world/policy.hpp"

namespace couav::cli {
namespace {

constexpr const char* kDescription =
    "couav: the services of the paper's system, the embedded default (run), experiments, and\n"
    "the in-process tools.";

constexpr const char* kFooter =
    "`couav <command> --help` lists a command's options; docs/SERVICES.md, docs/EXPERIMENTS.md.\n";

// The options of simulate, calibrate, train and config (each takes its own).
struct Options {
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
  if (options.resume) {  // the command line gives --checkpoint with it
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

int run_rounds(const Options& options, std::ostream& out) {
  const int rounds = options.rounds > 0 ? options.rounds : 5;
  const config::Config cfg = load(options);
  auto policy = make_policy(options.policy, cfg);
  world::World world(cfg, world::WorldOptions{.information = policy->information()});
  out << "couav simulate: policy " << policy->name() << ", " << cfg.world.num_tasks << " tasks, "
      << cfg.world.num_stations * cfg.world.uavs_per_station << " UAVs, seed " << cfg.seed << ", "
      << rounds << " rounds\n\n";
  util::TextTable table({"round", "reward", "collect", "complete", "time_s", "energy_kJ", "util",
                         "dup", "enc", "steps"});
  world::RoundMetrics sum;
  for (int r = 0; r < rounds; ++r) {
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
  const double n = rounds;
  table.add_row({"mean", util::format_fixed(sum.average_reward / n, 3),
                 util::format_fixed(sum.collection_rate / n, 3),
                 util::format_fixed(sum.completion_rate / n, 3),
                 util::format_fixed(sum.processing_time_s / n, 0),
                 util::format_fixed(sum.energy_per_uav_j / n / 1e3, 1),
                 util::format_fixed(sum.uav_utilisation / n, 3), "", "", ""});
  out << table.render();
  return 0;
}

int print_config(const Options& options, std::ostream& out) {
  out << (options.keys_table ? config::keys_markdown_table() : config::dump_yaml(load(options)));
  return 0;
}

// The in-process commands' errors: a bad name (method, policy) is a usage error too.
int run_in_process(const std::string& name, std::ostream& err, const std::function<int()>& body) {
  return run_reporting_errors(name, err, [&] {
    try {
      return body();
    } catch (const std::invalid_argument& e) {
      err << name << ": " << e.what() << '\n';
      return kUsageExitStatus;
    } catch (const config::ConfigError& e) {
      err << name << ": configuration error: " << e.what() << '\n';
      return 1;
    }
  });
}

using InProcessBody = int (*)(const Options&, std::ostream&);

CLI::App* add_in_process(CLI::App& couav, const std::string& name, const std::string& description,
                         Options& options, InProcessBody body, std::vector<Command>& commands) {
  CLI::App* app = couav.add_subcommand(name, description);
  add_config_options(*app, options.config_file, options.overrides);
  commands.push_back({app, [&options, body, name](std::ostream& out, std::ostream& err) {
                        return run_in_process("couav " + name, err,
                                              [&] { return body(options, out); });
                      }});
  return app;
}

void add_in_process_commands(CLI::App& couav, Options& o, std::vector<Command>& commands) {
  constexpr int kMax = std::numeric_limits<int>::max();
  CLI::App* simulate =
      add_in_process(couav, "simulate",
                     "simulate rounds with a baseline policy in this process and print\n"
                     "the round metrics",
                     o, run_rounds, commands);
  simulate
      ->add_option("--policy", o.policy,
                   "any method: greedy (default), rnd, ga, alns, or a learner\n"
                   "(untrained)")
      ->type_name("NAME");
  add_number_option(*simulate, "--rounds", o.rounds, 1, kMax,
                    "number of rounds (default 5); round r uses seed `seed + r`");
  CLI::App* train =
      add_in_process(couav, "train",
                     "train a learning method (couav-pro, masac, sac, dqn) in one\n"
                     "process, with per-episode metrics and checkpoints, then evaluate\n"
                     "it on unseen scenarios",
                     o, train_method, commands);
  train->add_option("--method", o.method, "couav-pro (default), masac, sac or dqn")
      ->type_name("NAME");
  add_number_option(*train, "--episodes", o.episodes, 1, kMax,
                    "training episodes (default rl.episodes, 400)");
  auto* checkpoint =
      train
          ->add_option("--checkpoint", o.checkpoint,
                       "save the learner here (atomically) every 10 episodes and at\n"
                       "the end")
          ->type_name("FILE");
  train->add_flag("--resume", o.resume, "continue from --checkpoint (its episode count)")
      ->needs(checkpoint);
  add_number_option(*train, "--eval-rounds", o.eval_rounds, 1, kMax,
                    "evaluation rounds on unseen scenarios afterwards (default 20)");
  CLI::App* calibrate_app =
      add_in_process(couav, "calibrate",
                     "collection and completion rates of RND and greedy at 110, 150 and\n"
                     "170 tasks, and greedy's as the batteries vary\n"
                     "(docs/CALIBRATION.md)",
                     o, calibrate, commands);
  add_number_option(*calibrate_app, "--rounds", o.rounds, 1, kMax,
                    "rounds per mean (default 20); round r uses seed `seed + r`");
  CLI::App* config =
      add_in_process(couav, "config",
                     "print the effective configuration as YAML (defaults, file and\n"
                     "--set applied)",
                     o, print_config, commands);
  config->add_flag("--keys-table", o.keys_table,
                   "print the table of every key (docs/CONFIGURATION.md) instead");
}

}  // namespace

int run_command_line(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  CLI::App couav(kDescription, "couav");
  use_conventions(couav);
  couav.require_subcommand(1);
  std::vector<Command> commands = add_service_commands(couav);
  commands.push_back(add_ctl_command(couav));
  commands.push_back(add_experiment_command(couav));
  commands.push_back(add_security_command(couav));
  Options options;
  add_in_process_commands(couav, options, commands);
  CLI::App* help = couav.add_subcommand("help", "this list of commands (as couav --help)");
  commands.push_back({help, [&couav](std::ostream& o, std::ostream&) {
                        o << couav.get_formatter()->make_help(&couav, "couav",
                                                              CLI::AppFormatMode::Normal);
                        return 0;
                      }});
  couav.footer(kFooter);  // after the subcommands, which would inherit it
  if (const auto exit = parse_or_exit(couav, args, out, err)) return *exit;
  for (const auto& command : commands) {
    if (command.app->parsed()) return command.run(out, err);
  }
  return usage_error_exit("couav", "missing command", err);
}

}  // namespace couav::cli
