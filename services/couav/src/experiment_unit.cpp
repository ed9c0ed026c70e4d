// One unit of an experiment run through the embedded services, and the MILP gap table.
#include "couav/cli/experiment_unit.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "couav/agents/learner.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/planners/milp.hpp"
#include "couav/transport/dds.hpp"
#include "couav/world/policy.hpp"

namespace couav::cli {
namespace fs = std::filesystem;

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
  for (char c : id) {
    out += (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '.') ? c : '_';
  }
  return out;
}

namespace {

// The unit's configuration: the base with its scale, its seed (0 keeps the base's) and its
// overrides, validated.
config::Config unit_config(const config::Config& base, const ExperimentUnit& u) {
  config::Config cfg = base;
  cfg.world.num_tasks = u.scale;
  if (u.seed != 0) cfg.seed = u.seed;
  for (const auto& o : u.overrides) config::apply_override(cfg, o);
  config::validate(cfg);
  return cfg;
}

// Waits until the collector holds every round of the run, exactly once, so that the files
// written from it are complete, and every station's learner statistics of its last round: a
// station writes them once it has ended the round, so its learner is then between rounds and
// can be checkpointed (the run's DONE comes as soon as fleet_sim has sent the last step).
void wait_for_every_round(const EmbeddedSystem& system, const std::string& unit_run,
                          const ExperimentUnit& u) {
  control::CountRequest count;
  count.set_run_id(unit_run);
  const auto rounds = static_cast<std::uint64_t>(u.train_episodes + u.eval_episodes);
  const auto training =
      methods::method_info(u.method).learns ? rounds * system.stations().size() : 0;
  for (int i = 0;; ++i) {
    const auto counted = system.metrics().count(count);
    // The start event too (the run's provenance, written at Start, long before the end).
    if (counted.episode_samples() >= rounds && counted.training_samples() >= training &&
        !system.metrics().timeline(unit_run).events().empty()) {
      return;
    }
    if (i > 400) throw std::runtime_error(u.id + ": the collector did not get every round");
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
}

// Trained models, one checkpoint per station agent, written atomically by the agents.
void save_checkpoints(const EmbeddedSystem& system) {
  for (std::size_t g = 0; g < system.stations().size(); ++g) {
    const auto name = system.stations().size() == 1 ? std::string("central.ckpt")
                                                    : "station_" + std::to_string(g) + ".ckpt";
    system.stations()[g].checkpoint(name);
  }
}

// Each training episode's round metrics, by metric name.
using EpisodeValues = std::map<std::uint32_t, std::map<std::string, double>>;

// Rows of metrics.csv: every round metric of the run, each after `prefix`. Fills
// `train_values` with the training rounds' values, for the curves.
std::string metrics_rows(const EmbeddedSystem& system, const std::string& unit_run,
                         const std::string& prefix, EpisodeValues& train_values) {
  std::ostringstream metrics;
  control::QueryRequest q;
  q.set_run_id(unit_run);
  q.set_source(control::METRIC_SOURCE_EPISODE);
  const auto rows = system.metrics().query(q);
  for (const auto& r : rows.rows()) {
    metrics << prefix << r.seed() << "," << r.episode() << ","
            << (r.phase() == control::PHASE_EVAL ? "eval" : "train") << "," << csv_field(r.metric())
            << "," << number(r.value()) << "\n";
    if (r.phase() == control::PHASE_TRAIN) train_values[r.episode()][r.metric()] = r.value();
  }
  return metrics.str();
}

// Rows of training_curves.csv, each after `curve_prefix`: the round's reward and rates, and the
// learners' statistics averaged over the station agents, by training episode (the step of
// every plot).
std::string curve_rows(const EmbeddedSystem& system, const std::string& unit_run,
                       const std::string& curve_prefix, const EpisodeValues& train_values) {
  std::map<std::uint32_t, std::map<std::string, std::pair<double, int>>> learner_values;
  control::QueryRequest q;
  q.set_run_id(unit_run);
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
        curves << curve_prefix << episode << "," << tag << "," << number(values.at(tag)) << "\n";
      }
    }
    for (const auto& [tag, sum_n] : learner_values[episode]) {
      curves << curve_prefix << episode << "," << csv_field(tag) << ","
             << number(sum_n.first / sum_n.second) << "\n";
    }
  }
  return curves.str();
}

// Rows of timeline.csv, each after `prefix`: the run's events (docs/SERVICES.md,
// "Provenance") in the collector's order, their facts as "key=value" joined by "; ".
std::string timeline_rows(const EmbeddedSystem& system, const std::string& unit_run,
                          const std::string& prefix) {
  std::ostringstream rows;
  const control::TimelineReply timeline = system.metrics().timeline(unit_run);
  for (const auto& e : timeline.events()) {
    std::map<std::string, std::string> sorted(e.facts().begin(), e.facts().end());
    std::string facts;
    for (const auto& [key, value] : sorted) {
      if (!facts.empty()) facts += "; ";
      facts.append(key).append("=").append(value);
    }
    rows << prefix << (e.phase() == control::PHASE_EVAL ? "eval" : "train") << "," << e.episode()
         << "," << e.step() << "," << csv_field(e.source()) << "," << csv_field(e.kind()) << ","
         << csv_field(e.detail()) << "," << csv_field(facts) << "\n";
  }
  return rows.str();
}

}  // namespace

UnitCsv run_unit(const config::Config& base, const ExperimentUnit& u, const std::string& run_id,
                 const fs::path& models, const UnitProgress& progress) {
  const config::Config cfg = unit_config(base, u);
  // The unit's own domain, released when the unit ends, so plans of any length run.
  const transport::DomainLease domain(100);
  EmbeddedOptions e;
  e.domain_id = domain.id();
  e.method = u.method;
  const bool saves_models = methods::method_info(u.method).learns && u.train_episodes > 0;
  if (saves_models) {
    fs::create_directories(models);
    e.station_data_dir = models.string();  // the checkpoints below are names inside it
  }
  EmbeddedSystem system(cfg, e);
  const std::string unit_run = run_id + "/" + u.id;
  control::StartRequest request =
      start_request(unit_run, u.method, u.train_episodes, u.eval_episodes, cfg.seed);
  // Every training seed is evaluated on the scenarios of the base configuration's seed: the
  // same held-out scenarios for every method and seed, so results pair scenario by scenario.
  request.set_eval_seed(base.seed);
  system.run(request, [&](const control::StatusReply& s) {
    if (progress) progress(s);
  });
  wait_for_every_round(system, unit_run, u);
  if (saves_models) save_checkpoints(system);
  const std::string prefix = csv_field(run_id) + "," + csv_field(u.id) + "," + u.method + "," +
                             std::to_string(u.scale) + "," + csv_field(u.variant) + ",";
  const std::string curve_prefix = prefix + std::to_string(cfg.seed) + ",";
  EpisodeValues train_values;
  std::string metrics = metrics_rows(system, unit_run, prefix, train_values);
  std::string curves = curve_rows(system, unit_run, curve_prefix, train_values);
  std::string timeline = timeline_rows(system, unit_run, curve_prefix);
  return {std::move(metrics), std::move(curves), std::move(timeline)};
}

namespace {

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
    for (auto& l : learners_) {
      l->act(world.scenario(), world.costs(), world.observations(), actions);
    }
  }
  void after_step(const world::World& /*world*/, const world::StepResult& result) override {
    for (auto& l : learners_) l->after_step(result);
  }

 private:
  std::string name_;
  world::InformationMode information_ = world::InformationMode::kGlobal;
  std::vector<std::unique_ptr<agents::Learner>> learners_;
};

}  // namespace

namespace {

struct GapPolicy {
  std::unique_ptr<world::Policy> policy;
  std::string unit;      // the unit whose models act; empty for a planner
  std::string training;  // "none" (planner), "in-distribution" or "transfer"
};

// The trained learners that act on the small instances: every seed of each learning method's
// units trained on the small instances' distribution (in-distribution), and of its smallest
// default-variant scale (transfer: trained elsewhere, evaluated here).
std::vector<GapPolicy> trained_gap_policies(const config::Config& base, const ExperimentPlan& plan,
                                            const fs::path& dir, std::ostream& out) {
  std::map<std::string, int> smallest_scale;
  for (const auto& u : plan.units) {
    if (methods::method_info(u.method).learns && u.variant == "default") {
      auto [it, fresh] = smallest_scale.emplace(u.method, u.scale);
      if (!fresh) it->second = std::min(it->second, u.scale);
    }
  }
  std::vector<GapPolicy> policies;
  for (const auto& u : plan.units) {
    const fs::path models = dir / "models" / safe_name(u.id);
    if (!methods::method_info(u.method).learns || !fs::exists(models)) continue;
    std::string training;
    if (u.variant == kSmallInstancesVariant) {
      training = "in-distribution";
    } else if (u.variant == "default" && u.scale == smallest_scale[u.method]) {
      training = "transfer";
    } else {
      continue;
    }
    try {
      // The unit's own settings (its network, its learners' parameters), on the small instance.
      config::Config cfg = base;
      for (const auto& o : u.overrides) config::apply_override(cfg, o);
      for (const auto& o : small_instance_overrides()) config::apply_override(cfg, o);
      config::validate(cfg);
      policies.push_back({std::make_unique<TrainedTeam>(u.method, cfg, models), u.id, training});
    } catch (const std::exception& e) {
      out << "  MILP gaps: " << u.id << "'s models not used: " << e.what() << "\n";
    }
  }
  return policies;
}

}  // namespace

// Every method's §IV objective against the exact optimum, as in docs/PLANNERS.md.
std::string run_gaps(const config::Config& base, const ExperimentPlan& plan, const fs::path& dir,
                     std::ostream& out) {
  config::Config cfg = base;
  for (const auto& o : small_instance_overrides()) config::apply_override(cfg, o);
  config::validate(cfg);
  world::World world(cfg, {.information = world::InformationMode::kGlobal});
  planners::MilpPolicy milp;
  std::vector<GapPolicy> policies;
  for (const std::string method : {"rnd", "greedy", "ga", "alns"}) {
    policies.push_back({methods::make_policy(method, cfg, cfg.seed), "", "none"});
  }
  for (auto& p : trained_gap_policies(base, plan, dir, out)) policies.push_back(std::move(p));
  std::ostringstream csv;
  for (int i = 1; i <= plan.gap_instances; ++i) {
    const auto seed = static_cast<std::uint64_t>(i);
    world::run_round(world, milp, seed);
    const double optimum = milp.result().bound;
    for (auto& p : policies) {
      world::World own(cfg, {.information = p.policy->information()});
      const double value = world::run_round(own, *p.policy, seed).objective;
      const double gap = optimum != 0.0 ? 100.0 * (optimum - value) / optimum : 0.0;
      csv << "small-" << i << "," << seed << "," << cfg.world.num_tasks << ","
          << cfg.world.num_stations * cfg.world.uavs_per_station << ","
          << methods::method_info(p.policy->name()).name << "," << number(value) << ","
          << number(optimum) << "," << number(std::abs(gap) < 1e-9 ? 0.0 : gap) << ","
          << csv_field(p.unit) << "," << p.training << "\n";
    }
  }
  out << "  MILP gaps: " << plan.gap_instances << " small instances, " << policies.size()
      << " policies\n";
  return csv.str();
}

}  // namespace couav::cli
