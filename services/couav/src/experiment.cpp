// `couav experiment`: its command line, which units to run (resuming complete ones), running them
// on
// --jobs threads, and gathering their files into the results folder.
#include "couav/cli/experiment.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "couav/cli/command_line.hpp"
#include "couav/cli/experiment_unit.hpp"
#include "couav/cli/process.hpp"
#include "couav/cli/progress.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/service/build_info.hpp"
#include "couav/util/files.hpp"
#include "couav/util/table.hpp"

#ifndef COUAV_SOURCE_DIR
#define COUAV_SOURCE_DIR "."
#endif

namespace couav::cli {
namespace fs = std::filesystem;
namespace {

constexpr const char* kDescription =
    "run an experiment preset or plan through the services, write\n"
    "results/<run-id>/ and its report; rerunning resumes it";

constexpr const char* kPresetsHelp = R"(presets:
  quickstart     CoUAV-Pro, SAC, MASAC, DQN (60 training episodes), GA, RND and the ALNS
                 references (the §IV objective's and the reward's) at |Tk| = 110, 10 evaluation
                 episodes each, and the MILP gaps on 5 small instances (about two minutes)
  paper          the six methods and the two ALNS references at |Tk| = 110, 150, 170; learners
                 trained for 400 episodes with 5 seeds each (models saved); 50 held-out
                 evaluation scenarios per scale, the same for every method and seed; MILP gaps
                 on 10 small instances, with learners trained there too (in distribution)
  paper-quick    the paper preset at |Tk| = 110 only, with 3 seeds
  latency-sweep  CoUAV-Pro under the GEO, MEO and LEO link profiles, loss 0 / 10 / 30 % (GEO) and
                 T0 in {1, 5, 10, 20, 50} (GEO), with MASAC (no link) and SAC (every step)
)";

struct Options {
  std::string preset;
  std::string plan_file;
  std::string results = "results";
  std::string run_id;
  int episodes = -1;
  int eval_episodes = -1;
  int seeds = 0;  // 0: the plan's
  int jobs = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  std::string config_file;
  std::vector<std::string> overrides;
  bool report = true;
  bool quiet = false;
};

// Each running unit leases a DDS domain of its own (ids 100..232).
constexpr int kMaxJobs = 64;

void add_experiment_options(CLI::App& app, Options& o) {
  constexpr int kMax = std::numeric_limits<int>::max();
  app.add_option("--preset", o.preset, "a preset (below)")->type_name("NAME");
  app.add_option("--plan", o.plan_file, "a plan of one's own (docs/EXPERIMENTS.md)")
      ->type_name("FILE");
  app.add_option("--results", o.results, "where results/<run-id> goes (default results)")
      ->type_name("DIR");
  app.add_option("--run-id", o.run_id, "default: the preset's or plan's name; rerunning resumes it")
      ->type_name("ID");
  add_number_option(app, "--episodes", o.episodes, 0, kMax,
                    "override every learner's training episodes");
  add_number_option(app, "--eval-episodes", o.eval_episodes, 0, kMax,
                    "override every unit's evaluation episodes");
  add_number_option(app, "--seeds", o.seeds, 1, 1000,  // as a plan file's seeds
                    "train every learner with seeds 1..N (default: the plan's)");
  add_number_option(app, "--jobs", o.jobs, 1, kMaxJobs,
                    "units run at once, each with its own services and DDS domain\n"
                    "(default: the number of cores); the results do not depend on it");
  add_config_options(app, o.config_file, o.overrides);
  app.add_flag_callback(
      "--no-report", [&o] { o.report = false; }, "do not run scripts/report afterwards");
  app.add_flag("--quiet", o.quiet, "no progress line");
  app.footer(kPresetsHelp);
}

// A unit is complete when its CSVs exist and match the checksums of its .done file.
struct UnitFiles {
  fs::path metrics, curves, done;
  fs::path timeline;  // not in the .done checksums: units of results without it resume
};

UnitFiles files_of(const fs::path& dir, const ExperimentUnit& u) {
  const std::string base = safe_name(u.id);
  return {dir / "units" / (base + ".metrics.csv"), dir / "units" / (base + ".curves.csv"),
          dir / "units" / (base + ".done"), dir / "units" / (base + ".timeline.csv")};
}

bool unit_complete(const UnitFiles& f, std::string& why) {
  if (!fs::exists(f.done)) {
    why = "not run";
    return false;
  }
  try {
    std::istringstream done(util::read_file(f.done));
    std::uint64_t metrics_hash = 0;
    std::uint64_t curves_hash = 0;
    done >> std::hex >> metrics_hash >> curves_hash;
    if (!done) throw std::runtime_error("malformed .done file");
    if (util::fnv1a64(util::read_file(f.metrics)) != metrics_hash ||
        util::fnv1a64(util::read_file(f.curves)) != curves_hash) {
      why = "its files do not match their checksums (corrupt or partial): redone";
      return false;
    }
  } catch (const std::exception& e) {
    why = std::string(e.what()) + ": redone";
    return false;
  }
  return true;
}

// The CPU: libtorch dispatches its kernels by the CPU's vector extensions (AVX2 or AVX-512), and
// kernels that sum in another order round differently, so training runs of the same binary and
// seed agree bit for bit on one kind of CPU, not across kinds (docs/EXPERIMENTS.md).
std::string cpu_text() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  std::string model = "unknown";
  std::string extensions = "no avx2";
  while (std::getline(cpuinfo, line)) {
    const std::size_t colon = line.find(':');
    const std::string value = colon == std::string::npos ? "" : line.substr(colon + 1);
    const std::size_t first = value.find_first_not_of(' ');
    if (line.rfind("model name", 0) == 0 && model == "unknown" && first != std::string::npos) {
      model = value.substr(first);
    }
    if (line.rfind("flags", 0) == 0) {
      const auto has = [&](const char* flag) {
        return (" " + value + " ").find(std::string(" ") + flag + " ") != std::string::npos;
      };
      extensions = has("avx512f") ? "avx2, avx512f" : has("avx2") ? "avx2, no avx512f" : "no avx2";
      break;
    }
  }
  return "cpu " + model + " (" + extensions + ")\n";
}

// The results folder's format (format.txt), which the report checks: raised, with a line in
// CHANGELOG.md, whenever a file's columns or meaning change (scripts/report/inputs.py reads it).
constexpr const char* kFormatLine = "couav results format 1\n";

std::string versions_text() {
  std::ostringstream v;
  v << "couav " << service::kVersion << ", commit " << service::git_commit() << "\n";
  v << run_process({"/usr/bin/dpkg-query", "-W", "-f=${Package} ${Version}\n", "libtorch-dev",
                    "libopenblas0-pthread", "libfastrtps-dev", "libgrpc++-dev", "libprotobuf-dev",
                    "coinor-libcbc-dev", "libsqlite3-dev", "python3-matplotlib"},
                   /*capture=*/true, /*quiet=*/true)
           .out;
  v << run_process({"/usr/bin/uname", "-srm"}, /*capture=*/true, /*quiet=*/true).out;
  v << cpu_text();
  return v.str();
}

std::string plan_text(const ExperimentPlan& plan) {
  std::ostringstream p;
  p << "plan " << plan.name << ": " << plan.units.size() << " units, MILP gap instances "
    << plan.gap_instances << "\n";
  for (const auto& u : plan.units) {
    p << u.id << ": method " << u.method << ", |Tk| " << u.scale << ", " << u.train_episodes
      << " training + " << u.eval_episodes << " evaluation episodes";
    if (u.seed != 0) p << ", seed " << u.seed;
    for (const auto& o : u.overrides) p << ", " << o;
    p << "\n";
  }
  return p.str();
}

double recorded_wall(const UnitFiles& f) {
  std::istringstream done(util::read_file(f.done));
  std::string word;
  double wall = 0.0;
  while (done >> word) {
    if (word == "wall_s") done >> wall;
  }
  return wall;
}

// units.csv, metrics.csv and training_curves.csv from the complete units' files.
void gather(const ExperimentPlan& plan, const std::set<std::string>& run_now, const fs::path& dir) {
  std::string units_csv = "unit,method,scale,variant,seed,status,wall_s\n";
  std::string all_metrics = "run_id,unit,method,scale,variant,seed,episode,phase,metric,value\n";
  std::string all_curves = "run_id,unit,method,scale,variant,seed,step,tag,value\n";
  std::string timeline =
      "run_id,unit,method,scale,variant,seed,phase,episode,step,source,kind,detail,facts\n";
  for (const auto& u : plan.units) {
    const UnitFiles f = files_of(dir, u);
    std::string why;
    if (!unit_complete(f, why)) continue;  // a unit that failed: reported by run_units
    units_csv += csv_field(u.id) + "," + u.method + "," + std::to_string(u.scale) + "," +
                 csv_field(u.variant) + "," + std::to_string(u.seed) + "," +
                 (run_now.count(u.id) != 0 ? "run" : "resumed") + "," + number(recorded_wall(f)) +
                 "\n";
    all_metrics += util::read_file(f.metrics);
    all_curves += util::read_file(f.curves);
    if (fs::exists(f.timeline)) timeline += util::read_file(f.timeline);
  }
  util::write_file_atomically(dir / "units.csv", units_csv);
  util::write_file_atomically(dir / "metrics.csv", all_metrics);
  util::write_file_atomically(dir / "training_curves.csv", all_curves);
  util::write_file_atomically(dir / "timeline.csv", timeline);
}

// Runs `todo` on `jobs` threads; each unit's files are written as it completes and the
// combined files gathered again, so an interrupted experiment keeps (and can report) every
// finished unit. The first failure stops new units from starting and is rethrown once the
// running ones end (no worker thread dies silently).
void run_units(const std::vector<const ExperimentUnit*>& todo, int jobs, const ExperimentPlan& plan,
               const std::set<std::string>& run_now, const config::Config& base,
               const std::string& run_id, const fs::path& dir, bool quiet, std::ostream& out,
               std::ostream& err) {
  std::mutex print_mutex;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;  // under print_mutex
  std::atomic<bool> failed{false};
  std::exception_ptr first_error;
  auto work = [&] {
    for (std::size_t i = next++; i < todo.size() && !failed; i = next++) {
      const ExperimentUnit& u = *todo[i];
      try {
        const auto start = std::chrono::steady_clock::now();
        // One unit at a time: its progress (in place on a terminal, a line per tenth of its
        // episodes in a log); with several, the line per finished unit below.
        ProgressLine line(err, stderr_is_terminal(), "  " + u.id + ": ");
        UnitProgress progress;
        if (!quiet && jobs == 1) progress = [&](const control::StatusReply& s) { line.update(s); };
        const UnitCsv csv = run_unit(base, u, run_id, dir / "models" / safe_name(u.id), progress);
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const UnitFiles f = files_of(dir, u);
        util::write_file_atomically(f.metrics, csv.metrics);
        util::write_file_atomically(f.curves, csv.curves);
        util::write_file_atomically(f.timeline, csv.timeline);
        std::ostringstream done;
        done << std::hex << util::fnv1a64(csv.metrics) << " " << util::fnv1a64(csv.curves) << "\n"
             << std::dec << "wall_s " << wall << "\n";
        util::write_file_atomically(f.done, done.str());  // last: marks the unit complete
        const std::lock_guard lock(print_mutex);
        gather(plan, run_now, dir);
        line.finish();
        out << "  " << u.id << ": " << util::format_fixed(wall, 1) << " s (" << ++finished << " of "
            << todo.size() << ")\n"
            << std::flush;
      } catch (...) {
        const std::lock_guard lock(print_mutex);
        if (!failed.exchange(true)) first_error = std::current_exception();
      }
    }
  };
  const int threads = std::min<int>(jobs, static_cast<int>(todo.size()));
  std::vector<std::thread> pool;
  try {
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  } catch (...) {  // no thread for another job: the ones started finish their units
    failed = true;
    for (auto& t : pool) t.join();
    throw;
  }
  work();
  for (auto& t : pool) t.join();
  if (first_error) std::rethrow_exception(first_error);
}

ExperimentPlan plan_of(const Options& o) {
  ExperimentPlan plan = o.preset.empty() ? load_plan(o.plan_file) : preset_plan(o.preset);
  for (auto& u : plan.units) {
    if (o.episodes >= 0 && u.train_episodes > 0) u.train_episodes = o.episodes;
    if (o.eval_episodes >= 0) u.eval_episodes = o.eval_episodes;
  }
  if (o.seeds > 0) {
    plan.seeds.clear();
    for (int k = 1; k <= o.seeds; ++k) plan.seeds.push_back(static_cast<std::uint64_t>(k));
  }
  expand_seeds(plan);
  return plan;
}

// A resumed experiment must be the same experiment.
void write_plan_files(const ExperimentPlan& plan, const config::Config& base, const fs::path& dir) {
  const std::string plan_now = plan_text(plan);
  const std::string config_now = config::dump_yaml(base);
  if (fs::exists(dir / "format.txt") && util::read_file(dir / "format.txt") != kFormatLine) {
    throw std::invalid_argument(dir.string() + " holds results of another format (" +
                                (dir / "format.txt").string() +
                                "): give another --run-id, or remove the folder to start over");
  }
  if (fs::exists(dir / "plan.txt")) {
    if (util::read_file(dir / "plan.txt") != plan_now ||
        util::read_file(dir / "config.yaml") != config_now) {
      throw std::invalid_argument(dir.string() +
                                  " holds another plan or configuration: give another "
                                  "--run-id, or remove the folder to start over");
    }
  }
  util::write_file_atomically(dir / "format.txt", kFormatLine);
  util::write_file_atomically(dir / "plan.txt", plan_now);
  util::write_file_atomically(dir / "config.yaml", config_now);
  util::write_file_atomically(dir / "versions.txt", versions_text());
  // Which method is which (label, learner, central or distributed, the paper's or not): the
  // report reads it here instead of keeping its own list.
  util::write_file_atomically(dir / "methods.csv", methods::methods_csv());
}

int run_report(const fs::path& dir, std::ostream& out, std::ostream& err) {
  const std::string script = std::string(COUAV_SOURCE_DIR) + "/scripts/report";
  out << "report: /usr/bin/python3 " << script << " " << dir.string() << "\n" << std::flush;
  // No shell: the folder's name is an argument, whatever it contains.
  if (run_process({"/usr/bin/python3", script, dir.string()}, false, false).exit_code != 0) {
    err << "couav experiment: the report script failed (the results are complete)\n";
    return 1;
  }
  out << "report: " << (dir / "report.md").string() << "\n";
  return 0;
}

int run_experiment(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.preset.empty() == o.plan_file.empty()) {
    return usage_error_exit("couav experiment", "give --preset or --plan", err);
  }
  try {
    const ExperimentPlan plan = plan_of(o);
    config::Config base =
        o.config_file.empty() ? config::Config{} : config::load_config_file(o.config_file);
    for (const auto& s : o.overrides) config::apply_override(base, s);
    config::validate(base);
    if (base.seed == 0) {
      // The base seed names the held-out scenarios of every unit (StartRequest.eval_seed),
      // where 0 would mean each run's own seed and the units would no longer pair.
      throw std::invalid_argument("seed: 0 cannot be an experiment's seed (1 or more)");
    }
    const std::string run_id = o.run_id.empty() ? plan.name : o.run_id;
    const fs::path dir = fs::path(o.results) / run_id;
    fs::create_directories(dir / "units");
    write_plan_files(plan, base, dir);
    out << "couav experiment " << run_id << ": " << plan.units.size() << " units -> "
        << dir.string() << "\n";
    std::vector<const ExperimentUnit*> todo;
    std::set<std::string> run_now;
    for (const auto& u : plan.units) {
      std::string why;
      if (unit_complete(files_of(dir, u), why)) {
        out << "  " << u.id << ": done before, kept\n";
        continue;
      }
      if (why != "not run") out << "  " << u.id << ": " << why << "\n";
      todo.push_back(&u);
      run_now.insert(u.id);
    }
    if (!todo.empty()) {
      out << "  running " << todo.size() << " units, " << std::min<std::size_t>(o.jobs, todo.size())
          << " at a time\n"
          << std::flush;
    }
    try {
      run_units(todo, o.jobs, plan, run_now, base, run_id, dir, o.quiet, out, err);
    } catch (...) {
      gather(plan, run_now, dir);  // the results so far can be reported
      throw;
    }
    gather(plan, run_now, dir);
    if (plan.gap_instances > 0) {
      util::write_file_atomically(
          dir / "gaps.csv",
          "instance,seed,tasks,uavs,method,objective,optimum,gap_percent,unit,training\n" +
              run_gaps(base, plan, dir, out));
    }
    return o.report ? run_report(dir, out, err) : 0;
  } catch (const std::exception& e) {
    err << "couav experiment: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int experiment_command(std::span<const std::string_view> args, std::ostream& out,
                       std::ostream& err) {
  CLI::App app(kDescription, "couav experiment");
  use_conventions(app);
  Options o;
  add_experiment_options(app, o);
  if (const auto exit = parse_or_exit(app, args.empty() ? args : args.subspan(1), out, err)) {
    return *exit;
  }
  return run_experiment(o, out, err);
}

Command add_experiment_command(CLI::App& couav) {
  CLI::App* app = couav.add_subcommand("experiment", kDescription);
  auto o = std::make_shared<Options>();
  add_experiment_options(*app, *o);
  return {app, [o](std::ostream& out, std::ostream& err) { return run_experiment(*o, out, err); }};
}

}  // namespace couav::cli
