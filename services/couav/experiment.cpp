#include "experiment.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "build_info.hpp"
#include "couav/agents/learner.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/planners/alns.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/planners/genetic.hpp"
#include "couav/planners/milp.hpp"
#include "couav/transport/dds.hpp"
#include "couav/util/files.hpp"
#include "couav/util/table.hpp"
#include "couav/world/policy.hpp"
#include "embedded.hpp"

#ifndef COUAV_SOURCE_DIR
#define COUAV_SOURCE_DIR "."
#endif

namespace couav::cli {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kUsage =
    R"(usage: couav experiment (--preset NAME | --plan FILE) [options]

presets:
  quickstart     CoUAV-Pro, SAC, MASAC, DQN (60 training episodes), GA, RND and the ALNS reference
                 at |Tk| = 110, 10 evaluation episodes each, and the MILP gaps on 5 small
                 instances (about two minutes on 2 cores)
  paper          the six methods and the ALNS reference at |Tk| = 110, 150, 170; learners trained
                 for 400 episodes (models saved); 20 unseen evaluation scenarios per scale; MILP
                 gaps on 10 small instances
  latency-sweep  CoUAV-Pro under the GEO, MEO and LEO link profiles, loss 0 / 10 / 30 % (GEO) and
                 T0 in {1, 5, 10, 20, 50} (GEO), with MASAC (no link) and SAC (every step)

options:
  --results DIR        where results/<run-id> goes (default results)
  --run-id ID          default: the preset's or plan's name; rerunning resumes it
  --episodes N         override every learner's training episodes
  --eval-episodes N    override every unit's evaluation episodes
  --config FILE, --set KEY=VALUE   base configuration of every unit
  --no-report          do not run scripts/report afterwards
  --quiet              no progress bar
)";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// --- Plans ------------------------------------------------------------------------------------

ExperimentUnit unit(const std::string& method, int scale, int train, int eval,
                    std::string variant = "default", std::vector<std::string> overrides = {}) {
  ExperimentUnit u;
  u.method = methods::method_info(method).name;
  u.scale = scale;
  u.variant = std::move(variant);
  u.overrides = std::move(overrides);
  u.train_episodes = methods::method_info(method).learns ? train : 0;
  u.eval_episodes = eval;
  u.id = u.method + "@" + std::to_string(scale) + (u.variant == "default" ? "" : ":" + u.variant);
  return u;
}

}  // namespace

ExperimentPlan preset_plan(std::string_view name) {
  ExperimentPlan plan;
  plan.name = std::string(name);
  const std::vector<std::string> paper_methods = {"couav-pro", "sac", "masac", "dqn",
                                                  "ga",        "rnd", "alns"};
  if (name == "quickstart") {
    for (const auto& m : paper_methods) plan.units.push_back(unit(m, 110, 60, 10));
    plan.gap_instances = 5;
  } else if (name == "paper") {
    for (int scale : {110, 150, 170}) {
      for (const auto& m : paper_methods) plan.units.push_back(unit(m, scale, 400, 20));
    }
    plan.gap_instances = 10;
  } else if (name == "latency-sweep") {
    constexpr int kTrain = 100;
    constexpr int kEval = 10;
    for (const char* profile : {"ideal", "geo", "meo", "leo"}) {
      plan.units.push_back(unit("couav-pro", 110, kTrain, kEval,
                                std::string("profile=") + profile + ";loss=0;T0=10",
                                {std::string("satellite.profile=") + profile}));
    }
    for (const char* loss : {"0.1", "0.3"}) {
      plan.units.push_back(unit("couav-pro", 110, kTrain, kEval,
                                std::string("profile=geo;loss=") + loss + ";T0=10",
                                {"satellite.profile=geo", "satellite.uplink_loss_model=random",
                                 std::string("satellite.uplink_loss_probability=") + loss,
                                 "satellite.downlink_loss_model=random",
                                 std::string("satellite.downlink_loss_probability=") + loss}));
    }
    for (int t0 : {1, 5, 20, 50}) {
      plan.units.push_back(
          unit("couav-pro", 110, kTrain, kEval, "profile=geo;loss=0;T0=" + std::to_string(t0),
               {"satellite.profile=geo", "sharing.sync_interval_steps=" + std::to_string(t0)}));
    }
    plan.units.push_back(unit("masac", 110, kTrain, kEval, "no-link"));
    plan.units.push_back(
        unit("sac", 110, kTrain, kEval, "profile=geo;every-step", {"satellite.profile=geo"}));
  } else {
    throw std::invalid_argument("--preset: unknown preset '" + std::string(name) +
                                "' (quickstart, paper, latency-sweep)");
  }
  return plan;
}

ExperimentPlan load_plan(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  auto where = [&path](const YAML::Node& n) {
    return path + ":" + std::to_string(n.Mark().line + 1) + ": ";
  };
  ExperimentPlan plan;
  plan.name = fs::path(path).stem().string();
  int train = 50;
  int eval = 10;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    try {
      if (key == "name") {
        plan.name = kv.second.as<std::string>();
      } else if (key == "gap_instances") {
        plan.gap_instances = kv.second.as<int>();
      } else if (key == "train_episodes") {
        train = kv.second.as<int>();
      } else if (key == "eval_episodes") {
        eval = kv.second.as<int>();
      } else if (key != "units") {
        throw std::invalid_argument(
            "unknown key '" + key +
            "' (name, gap_instances, train_episodes, eval_episodes, units)");
      }
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(where(kv.second) + key + ": " + e.msg);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where(kv.first) + e.what());
    }
  }
  if (!root["units"] || !root["units"].IsSequence()) {
    throw std::invalid_argument(path + ": 'units' must be a list of {method, scale, ...}");
  }
  std::set<std::string> ids;
  for (const auto& u : root["units"]) {
    try {
      std::string method = "couav-pro";
      int scale = 110;
      int unit_train = train;
      int unit_eval = eval;
      std::string variant = "default";
      std::vector<std::string> sets;
      for (const auto& kv : u) {
        const std::string key = kv.first.as<std::string>();
        if (key == "method") {
          method = kv.second.as<std::string>();
        } else if (key == "scale") {
          scale = kv.second.as<int>();
        } else if (key == "train_episodes") {
          unit_train = kv.second.as<int>();
        } else if (key == "eval_episodes") {
          unit_eval = kv.second.as<int>();
        } else if (key == "variant") {
          variant = kv.second.as<std::string>();
        } else if (key == "set") {
          sets = kv.second.as<std::vector<std::string>>();
        } else {
          throw std::invalid_argument(
              "units: unknown key '" + key +
              "' (method, scale, variant, set, train_episodes, eval_episodes)");
        }
      }
      if (scale < 1 || unit_train < 0 || unit_eval < 0) {
        throw std::invalid_argument("units: scale must be >= 1 and episodes >= 0");
      }
      ExperimentUnit x = unit(method, scale, unit_train, unit_eval, variant, sets);
      if (!ids.insert(x.id).second) {
        throw std::invalid_argument("units: two units are " + x.id + " (give a variant)");
      }
      plan.units.push_back(std::move(x));
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(where(u) + e.msg);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where(u) + e.what());
    }
  }
  return plan;
}

namespace {

struct Options {
  std::string preset;
  std::string plan_file;
  std::string results = "results";
  std::string run_id;
  int episodes = -1;
  int eval_episodes = -1;
  std::string config_file;
  std::vector<std::string> overrides;
  bool report = true;
  bool quiet = false;
};

int parse_count(std::string_view text, std::string_view flag) {
  try {
    std::size_t used = 0;
    const int v = std::stoi(std::string(text), &used);
    if (used != text.size() || v < 0) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    throw UsageError(std::string(flag) + ": expected a count, got '" + std::string(text) + "'");
  }
}

Options parse(std::span<const std::string_view> args) {
  Options o;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string_view flag = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw UsageError(std::string(flag) + ": missing value");
      return std::string(args[++i]);
    };
    if (flag == "--preset") {
      o.preset = value();
    } else if (flag == "--plan") {
      o.plan_file = value();
    } else if (flag == "--results") {
      o.results = value();
    } else if (flag == "--run-id") {
      o.run_id = value();
    } else if (flag == "--episodes") {
      o.episodes = parse_count(value(), flag);
    } else if (flag == "--eval-episodes") {
      o.eval_episodes = parse_count(value(), flag);
    } else if (flag == "--config") {
      o.config_file = value();
    } else if (flag == "--set") {
      o.overrides.push_back(value());
    } else if (flag == "--no-report") {
      o.report = false;
    } else if (flag == "--quiet") {
      o.quiet = true;
    } else if (flag == "-h" || flag == "--help") {
      throw UsageError("");
    } else {
      throw UsageError("unknown option '" + std::string(flag) + "'");
    }
  }
  if (o.preset.empty() == o.plan_file.empty()) throw UsageError("give --preset or --plan");
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string safe_name(const std::string& id) {
  std::string out;
  for (char c : id)
    out += (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '.') ? c : '_';
  return out;
}

// A unit is complete when its CSVs exist and match the checksums of its .done file.
struct UnitFiles {
  fs::path metrics, curves, done;
};

UnitFiles files_of(const fs::path& dir, const ExperimentUnit& u) {
  const std::string base = safe_name(u.id);
  return {dir / "units" / (base + ".metrics.csv"), dir / "units" / (base + ".curves.csv"),
          dir / "units" / (base + ".done")};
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

std::string shell_output(const std::string& command) {
  std::string out;
  if (FILE* p = popen(command.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, p) != nullptr) out += buf;
    pclose(p);
  }
  return out;
}

std::string versions_text() {
  std::ostringstream v;
  v << "couav 0.1.0, commit " << git_commit() << "\n";
  v << shell_output(
      "dpkg-query -W -f='${Package} ${Version}\\n' libtorch-dev libopenblas0-pthread "
      "libfastrtps-dev libgrpc++-dev libprotobuf-dev coinor-libcbc-dev libsqlite3-dev "
      "python3-matplotlib 2>/dev/null");
  v << shell_output("uname -srm");
  return v.str();
}

std::string plan_text(const ExperimentPlan& plan) {
  std::ostringstream p;
  p << "plan " << plan.name << ": " << plan.units.size() << " units, MILP gap instances "
    << plan.gap_instances << "\n";
  for (const auto& u : plan.units) {
    p << u.id << ": method " << u.method << ", |Tk| " << u.scale << ", " << u.train_episodes
      << " training + " << u.eval_episodes << " evaluation episodes";
    for (const auto& o : u.overrides) p << ", " << o;
    p << "\n";
  }
  return p.str();
}

// Runs one unit through the embedded services; returns its CSV texts.
std::pair<std::string, std::string> run_unit(const config::Config& base, const ExperimentUnit& u,
                                             const std::string& run_id, const fs::path& models,
                                             bool quiet, std::ostream& err) {
  config::Config cfg = base;
  cfg.world.num_tasks = u.scale;
  for (const auto& o : u.overrides) config::apply_override(cfg, o);
  config::validate(cfg);
  // The unit's own domain, released when the unit ends, so plans of any length run.
  const transport::DomainLease domain(100);
  EmbeddedOptions e;
  e.domain_id = domain.id();
  e.method = u.method;
  EmbeddedSystem system(cfg, e);
  const std::string unit_run = run_id + "/" + u.id;
  const control::StartRequest request =
      start_request(unit_run, u.method, u.train_episodes, u.eval_episodes, cfg.seed);
  system.run(request, [&](const control::StatusReply& s) {
    if (quiet) return;
    err << "\r  " << u.id << ": " << (s.phase() == control::PHASE_EVAL ? "eval " : "train")
        << " episode " << s.episode() + 1 << " step " << s.step() << "        " << std::flush;
  });
  if (!quiet) err << "\n";
  // Every round in the collector, exactly once, before the files are written.
  control::CountRequest count;
  count.set_run_id(unit_run);
  const auto expected = static_cast<std::uint64_t>(u.train_episodes + u.eval_episodes);
  for (int i = 0; system.metrics().count(count).episode_samples() < expected; ++i) {
    if (i > 400) throw std::runtime_error(u.id + ": the collector did not get every round");
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  // Trained models, one checkpoint per station agent, written atomically by the agents.
  if (methods::method_info(u.method).learns && u.train_episodes > 0) {
    fs::create_directories(models);
    for (std::size_t g = 0; g < system.stations().size(); ++g) {
      const auto name = system.stations().size() == 1 ? std::string("central.ckpt")
                                                      : "station_" + std::to_string(g) + ".ckpt";
      system.stations()[g].checkpoint((models / name).string());
    }
  }
  const std::string prefix = csv_field(run_id) + "," + csv_field(u.id) + "," + u.method + "," +
                             std::to_string(u.scale) + "," + csv_field(u.variant) + ",";
  std::ostringstream metrics;
  control::QueryRequest q;
  q.set_run_id(unit_run);
  q.set_source(control::METRIC_SOURCE_EPISODE);
  const auto rows = system.metrics().query(q);
  std::map<std::uint32_t, std::map<std::string, double>> train_values;
  for (const auto& r : rows.rows()) {
    metrics << prefix << r.seed() << "," << r.episode() << ","
            << (r.phase() == control::PHASE_EVAL ? "eval" : "train") << "," << csv_field(r.metric())
            << "," << number(r.value()) << "\n";
    if (r.phase() == control::PHASE_TRAIN) train_values[r.episode()][r.metric()] = r.value();
  }
  // Training curves: the round's reward and rates, and the learners' statistics averaged over
  // the station agents, by training episode (the step of every plot).
  std::map<std::uint32_t, std::map<std::string, std::pair<double, int>>> learner_values;
  q.set_source(control::METRIC_SOURCE_TRAINING);
  q.set_phase(control::PHASE_TRAIN);
  const auto training = system.metrics().query(q);
  for (const auto& r : training.rows()) {
    auto& [sum, n] = learner_values[r.episode()][r.metric()];
    sum += r.value();
    ++n;
  }
  std::ostringstream curves;
  for (const auto& [episode, values] : train_values) {
    for (const char* tag :
         {"average_reward", "collection_rate", "completion_rate", "duplicate_visits"}) {
      if (values.count(tag) != 0) {
        curves << prefix << episode << "," << tag << "," << number(values.at(tag)) << "\n";
      }
    }
    for (const auto& [tag, sum_n] : learner_values[episode]) {
      curves << prefix << episode << "," << csv_field(tag) << ","
             << number(sum_n.first / sum_n.second) << "\n";
    }
  }
  return {metrics.str(), curves.str()};
}

// The trained learners of a unit, loaded from its checkpoints: four single-station learners
// acting together (CoUAV-Pro, MASAC) or the central one (SAC, DQN), as one world::Policy.
class TrainedTeam final : public world::Policy {
 public:
  TrainedTeam(const std::string& method, const config::Config& cfg, const fs::path& models) {
    const auto& info = methods::method_info(method);
    information_ = info.information;
    name_ = info.name;
    const auto m = agents::parse_method(info.name);
    if (info.distributed) {
      for (int g = 0; g < cfg.world.num_stations; ++g) {
        learners_.push_back(std::make_unique<agents::Learner>(m, cfg, cfg.seed, g));
        learners_.back()->load(models / ("station_" + std::to_string(g) + ".ckpt"));
      }
    } else {
      learners_.push_back(std::make_unique<agents::Learner>(m, cfg, cfg.seed));
      learners_.back()->load(models / "central.ckpt");
    }
    for (auto& l : learners_) l->set_training(false);
  }
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] world::InformationMode information() const override { return information_; }
  void begin_round(const world::World& world, std::uint64_t seed) override {
    for (auto& l : learners_) l->begin_round(world, seed);
  }
  void act(const world::World& world, std::vector<world::Action>& actions) override {
    for (auto& l : learners_)
      l->act(world.scenario(), world.costs(), world.observations(), actions);
  }
  void after_step(const world::World& /*world*/, const world::StepResult& result) override {
    for (auto& l : learners_) l->after_step(result);
  }

 private:
  std::string name_;
  world::InformationMode information_ = world::InformationMode::kGlobal;
  std::vector<std::unique_ptr<agents::Learner>> learners_;
};

// The MILP gaps on small instances (12 tasks, one UAV per station, a tight flight battery):
// every method's objective against the exact optimum, as in docs/PLANNERS.md. The learners are
// the ones the plan trained at the smallest scale (the encoder's sizes do not depend on |Tk| or
// on the number of UAVs, so the same networks act here).
std::string run_gaps(const config::Config& base, const ExperimentPlan& plan, const fs::path& dir,
                     std::ostream& out) {
  config::Config cfg = base;
  cfg.world.uavs_per_station = 1;
  cfg.world.num_tasks = 12;
  cfg.uav.battery_flight_j = 35e3;
  world::World world(cfg, {.information = world::InformationMode::kGlobal});
  planners::MilpPolicy milp;
  std::vector<std::unique_ptr<world::Policy>> policies;
  for (const std::string method : {"rnd", "greedy", "ga", "alns"}) {
    policies.push_back(methods::make_policy(method, cfg, cfg.seed));
  }
  std::set<std::string> trained;
  for (const auto& u : plan.units) {
    const fs::path models = dir / "models" / safe_name(u.id);
    if (!methods::method_info(u.method).learns || u.variant != "default" || !fs::exists(models) ||
        trained.count(u.method) != 0) {
      continue;
    }
    try {
      policies.push_back(std::make_unique<TrainedTeam>(u.method, cfg, models));
      trained.insert(u.method);
    } catch (const std::exception& e) {
      out << "  MILP gaps: " << u.id << "'s models not used: " << e.what() << "\n";
    }
  }
  std::ostringstream csv;
  for (int i = 1; i <= plan.gap_instances; ++i) {
    const auto seed = static_cast<std::uint64_t>(i);
    world::run_round(world, milp, seed);
    const double optimum = milp.result().bound;
    for (auto& policy : policies) {
      world::World own(cfg, {.information = policy->information()});
      const double value = world::run_round(own, *policy, seed).objective;
      const double gap = optimum != 0.0 ? 100.0 * (optimum - value) / optimum : 0.0;
      csv << "small-" << i << "," << seed << ",12,4," << methods::method_info(policy->name()).name
          << "," << number(value) << "," << number(optimum) << ","
          << number(std::abs(gap) < 1e-9 ? 0.0 : gap) << "\n";
    }
  }
  out << "  MILP gaps: " << plan.gap_instances << " small instances, " << policies.size()
      << " methods\n";
  return csv.str();
}

}  // namespace

int experiment_command(std::span<const std::string_view> args, std::ostream& out,
                       std::ostream& err) {
  Options o;
  try {
    o = parse(args);
  } catch (const UsageError& e) {
    if (std::string(e.what()).empty()) {
      out << kUsage;
      return 0;
    }
    err << "couav experiment: " << e.what() << "\n\n" << kUsage;
    return 2;
  }
  try {
    ExperimentPlan plan = o.preset.empty() ? load_plan(o.plan_file) : preset_plan(o.preset);
    for (auto& u : plan.units) {
      if (o.episodes >= 0 && u.train_episodes > 0) u.train_episodes = o.episodes;
      if (o.eval_episodes >= 0) u.eval_episodes = o.eval_episodes;
    }
    config::Config base =
        o.config_file.empty() ? config::Config{} : config::load_config_file(o.config_file);
    for (const auto& s : o.overrides) config::apply_override(base, s);
    config::validate(base);
    const std::string run_id = o.run_id.empty() ? plan.name : o.run_id;
    const fs::path dir = fs::path(o.results) / run_id;
    fs::create_directories(dir / "units");
    // A resumed experiment must be the same experiment.
    const std::string plan_now = plan_text(plan);
    const std::string config_now = config::dump_yaml(base);
    if (fs::exists(dir / "plan.txt")) {
      if (util::read_file(dir / "plan.txt") != plan_now ||
          util::read_file(dir / "config.yaml") != config_now) {
        throw std::invalid_argument(dir.string() +
                                    " holds another plan or configuration: give another "
                                    "--run-id, or remove the folder to start over");
      }
    }
    util::write_file_atomically(dir / "plan.txt", plan_now);
    util::write_file_atomically(dir / "config.yaml", config_now);
    util::write_file_atomically(dir / "versions.txt", versions_text());
    out << "couav experiment " << run_id << ": " << plan.units.size() << " units -> "
        << dir.string() << "\n";
    std::string units_csv = "unit,method,scale,variant,status,wall_s\n";
    std::string all_metrics = "run_id,unit,method,scale,variant,seed,episode,phase,metric,value\n";
    std::string all_curves = "run_id,unit,method,scale,variant,step,tag,value\n";
    for (const auto& u : plan.units) {
      const UnitFiles f = files_of(dir, u);
      std::string why;
      std::string status = "resumed";
      double wall = 0.0;
      if (unit_complete(f, why)) {
        out << "  " << u.id << ": done before, kept\n";
      } else {
        if (why != "not run") out << "  " << u.id << ": " << why << "\n";
        const auto start = std::chrono::steady_clock::now();
        const auto [metrics, curves] =
            run_unit(base, u, run_id, dir / "models" / safe_name(u.id), o.quiet, err);
        wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        util::write_file_atomically(f.metrics, metrics);
        util::write_file_atomically(f.curves, curves);
        std::ostringstream done;
        done << std::hex << util::fnv1a64(metrics) << " " << util::fnv1a64(curves) << "\n"
             << std::dec << "wall_s " << wall << "\n";
        util::write_file_atomically(f.done, done.str());  // last: marks the unit complete
        status = "run";
        out << "  " << u.id << ": " << util::format_fixed(wall, 1) << " s\n";
      }
      if (status == "resumed") {
        std::istringstream done(util::read_file(f.done));
        std::string word;
        while (done >> word) {
          if (word == "wall_s") done >> wall;
        }
      }
      units_csv += csv_field(u.id) + "," + u.method + "," + std::to_string(u.scale) + "," +
                   csv_field(u.variant) + "," + status + "," + number(wall) + "\n";
      all_metrics += util::read_file(f.metrics);
      all_curves += util::read_file(f.curves);
      // After every unit, so an interrupted experiment's results so far can be reported.
      util::write_file_atomically(dir / "units.csv", units_csv);
      util::write_file_atomically(dir / "metrics.csv", all_metrics);
      util::write_file_atomically(dir / "training_curves.csv", all_curves);
    }
    if (plan.gap_instances > 0) {
      util::write_file_atomically(
          dir / "gaps.csv", "instance,seed,tasks,uavs,method,objective,optimum,gap_percent\n" +
                                run_gaps(base, plan, dir, out));
    }
    if (o.report) {
      const std::string script = std::string(COUAV_SOURCE_DIR) + "/scripts/report";
      const std::string command = "/usr/bin/python3 '" + script + "' '" + dir.string() + "'";
      out << "report: " << command << "\n" << std::flush;
      if (std::system(command.c_str()) != 0) {
        err << "couav experiment: the report script failed (the results are complete)\n";
        return 1;
      }
      out << "report: " << (dir / "report.md").string() << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    err << "couav experiment: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace couav::cli
