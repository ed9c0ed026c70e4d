// The parts of `couav experiment` that run: one unit through the embedded services (its
// metrics and training-curve CSV rows) and the MILP gaps on small instances. No file is written
// here; experiment.cpp writes them atomically and decides what to run.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

#include "couav/cli/experiment.hpp"
#include "couav/config/config.hpp"
#include "couav/control/control.pb.h"

namespace couav::cli {

/// A CSV field, quoted when it holds a comma, a quote or a newline.
std::string csv_field(const std::string& s);
/// A double with every digit (%.17g), so a file read back gives the same value.
std::string number(double v);
/// A unit id as a file name: characters other than [A-Za-z0-9.-] become '_'.
std::string safe_name(const std::string& id);

struct UnitCsv {
  std::string metrics;   // rows of metrics.csv (no header)
  std::string curves;    // rows of training_curves.csv (no header)
  std::string timeline;  // rows of timeline.csv (no header): the run's provenance events
};

/// Called from the unit's thread with each status of its run (may be empty).
using UnitProgress = std::function<void(const control::StatusReply&)>;

/// Trains and evaluates `u` through its own embedded services on its own DDS domain (released
/// when it returns): the learners' seed is u.seed (0: base.seed), the evaluation scenarios are
/// those of base.seed for every unit. Saves trained models under `models`. Safe to call from
/// several threads at once (each call has its own services and domain).
UnitCsv run_unit(const config::Config& base, const ExperimentUnit& u, const std::string& run_id,
                 const std::filesystem::path& models, const UnitProgress& progress);

/// Rows of gaps.csv (instance,seed,tasks,uavs,method,objective,optimum,gap_percent,unit,
/// training): every method's §IV objective and gap to the MILP optimum on the plan's small
/// instances. Learners act with every seed's models of the units trained on the small instances
/// (training "in-distribution") and of their smallest default scale ("transfer").
std::string run_gaps(const config::Config& base, const ExperimentPlan& plan,
                     const std::filesystem::path& dir, std::ostream& out);

}  // namespace couav::cli
