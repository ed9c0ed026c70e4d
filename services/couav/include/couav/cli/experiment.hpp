// `couav experiment`: a plan of units (method x scale x variant x training seed), each a training
// and evaluation run through the embedded services, written to results/<run-id>/ with atomic files
// so an interrupted experiment resumes from its last completed unit; then scripts/report
// draws the figures and writes report.md.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/cli/command_line.hpp"

namespace couav::cli {

struct ExperimentUnit {
  std::string id;  // unique in the plan, e.g. "couav-pro@110" or "couav-pro@110:T0=5"
  std::string method;
  int scale = 110;                     // |Tk|
  std::string variant = "default";     // e.g. "profile=geo;loss=0.1;T0=10"
  std::vector<std::string> overrides;  // config "key=value" applied for this unit
  int train_episodes = 0;              // learners only
  int eval_episodes = 20;
  std::uint64_t seed = 0;  // the learners' training seed; 0: the base configuration's
};

struct ExperimentPlan {
  std::string name;
  std::vector<ExperimentUnit> units;
  int gap_instances = 0;  // small instances (12 tasks, 4 UAVs) solved by the MILP; 0 = none
  // Training seeds of every learning unit; empty: one run with the configuration's seed.
  // Evaluation uses the configuration's seed's held-out scenarios whatever the training seed.
  std::vector<std::uint64_t> seeds;
  // Training episodes of the learners trained on the small instances' distribution (units of
  // variant kSmallInstancesVariant), for gap tables in distribution; 0: none.
  int gap_train_episodes = 0;
};

/// The variant of the units that train learners on the MILP gaps' small instances.
inline constexpr const char* kSmallInstancesVariant = "small-instances";
/// The small instances of the MILP gaps, as configuration overrides: 12 tasks, one UAV per
/// station, a 35 kJ flight battery (docs/PLANNERS.md).
std::vector<std::string> small_instance_overrides();

/// One unit per seed for every unit that trains (ids gain "/seed<k>" when there are several
/// seeds); units that do not train stay one. Call once, after the plan's seeds are final.
void expand_seeds(ExperimentPlan& plan);

/// The presets (quickstart, paper, paper-quick, latency-sweep), seeds not yet expanded.
/// Throws std::invalid_argument for another name.
ExperimentPlan preset_plan(std::string_view name);
/// A plan from a YAML file (docs/EXPERIMENTS.md), seeds not yet expanded; errors name the key
/// and line.
ExperimentPlan load_plan(const std::string& path);

/// `couav experiment` alone: args[0] is "experiment"; returns the exit code.
int experiment_command(std::span<const std::string_view> args, std::ostream& out,
                       std::ostream& err);
/// Adds `experiment` to the `couav` command line.
Command add_experiment_command(CLI::App& couav);

}  // namespace couav::cli
