// Experiment plans: the presets and plan files (docs/EXPERIMENTS.md), expanded into units.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/cli/experiment.hpp"
#include "couav/methods/methods.hpp"

namespace couav::cli {
namespace fs = std::filesystem;
namespace {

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

std::vector<std::uint64_t> first_seeds(int n) {
  std::vector<std::uint64_t> seeds;
  for (int k = 1; k <= n; ++k) seeds.push_back(static_cast<std::uint64_t>(k));
  return seeds;
}

void add_paper_units(ExperimentPlan& plan, const std::vector<int>& scales, int train, int eval) {
  for (int scale : scales) {
    for (const char* m : {"couav-pro", "sac", "masac", "dqn", "ga", "rnd", "alns", "alns-reward"}) {
      plan.units.push_back(unit(m, scale, train, eval));
    }
  }
}

void add_latency_sweep_units(ExperimentPlan& plan) {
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
}

std::vector<std::uint64_t> seeds_from_yaml(const YAML::Node& node) {
  if (node.IsScalar()) {
    const int n = node.as<int>();
    if (n < 1 || n > 1000) throw std::invalid_argument("seeds: a count in [1, 1000] or a list");
    return first_seeds(n);
  }
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const auto& s : node) {
    const auto seed = s.as<std::uint64_t>();
    if (seed == 0) throw std::invalid_argument("seeds: 0 is not a seed (1, 2, ...)");
    if (!seen.insert(seed).second) {
      throw std::invalid_argument("seeds: " + std::to_string(seed) + " is listed twice");
    }
    seeds.push_back(seed);
  }
  if (seeds.empty()) throw std::invalid_argument("seeds: the list is empty");
  return seeds;
}

ExperimentUnit unit_from_yaml(const YAML::Node& u, int train, int eval) {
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
      throw std::invalid_argument("units: unknown key '" + key +
                                  "' (method, scale, variant, set, train_episodes, eval_episodes)");
    }
  }
  if (scale < 1 || unit_train < 0 || unit_eval < 0) {
    throw std::invalid_argument("units: scale must be >= 1 and episodes >= 0");
  }
  return unit(method, scale, unit_train, unit_eval, variant, sets);
}

// One unit per learning method of the plan, trained and evaluated on the small instances.
void add_small_instance_units(ExperimentPlan& plan) {
  if (plan.gap_train_episodes <= 0 || plan.gap_instances <= 0) return;
  std::set<std::string> learners;
  for (const auto& u : plan.units) {
    if (methods::method_info(u.method).learns) learners.insert(u.method);
  }
  for (const auto& method : learners) {
    plan.units.push_back(unit(method, 12, plan.gap_train_episodes, 10, kSmallInstancesVariant,
                              small_instance_overrides()));
  }
}

}  // namespace

std::vector<std::string> small_instance_overrides() {
  return {"world.num_tasks=12", "world.uavs_per_station=1", "uav.battery_flight_j=35000"};
}

void expand_seeds(ExperimentPlan& plan) {
  if (plan.seeds.empty()) return;
  std::vector<ExperimentUnit> units;
  for (const auto& u : plan.units) {
    if (!methods::method_info(u.method).learns || u.train_episodes == 0) {
      units.push_back(u);  // once: what does not train does not depend on a training seed
      continue;
    }
    for (const std::uint64_t seed : plan.seeds) {
      ExperimentUnit s = u;
      s.seed = seed;
      if (plan.seeds.size() > 1) s.id += "/seed" + std::to_string(seed);
      units.push_back(std::move(s));
    }
  }
  plan.units = std::move(units);
}

ExperimentPlan preset_plan(std::string_view name) {
  ExperimentPlan plan;
  plan.name = std::string(name);
  if (name == "quickstart") {
    add_paper_units(plan, {110}, 60, 10);
    plan.gap_instances = 5;
  } else if (name == "paper") {
    add_paper_units(plan, {110, 150, 170}, 400, 50);
    plan.seeds = first_seeds(5);
    plan.gap_instances = 10;
    plan.gap_train_episodes = 400;
  } else if (name == "paper-quick") {
    add_paper_units(plan, {110}, 400, 50);
    plan.seeds = first_seeds(3);
    plan.gap_instances = 10;
    plan.gap_train_episodes = 400;
  } else if (name == "latency-sweep") {
    add_latency_sweep_units(plan);
  } else {
    throw std::invalid_argument("--preset: unknown preset '" + std::string(name) +
                                "' (quickstart, paper, paper-quick, latency-sweep)");
  }
  add_small_instance_units(plan);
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
      } else if (key == "gap_train_episodes") {
        plan.gap_train_episodes = kv.second.as<int>();
      } else if (key == "seeds") {
        plan.seeds = seeds_from_yaml(kv.second);
      } else if (key != "units") {
        throw std::invalid_argument(
            "unknown key '" + key +
            "' (name, gap_instances, gap_train_episodes, train_episodes, eval_episodes, seeds, "
            "units)");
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
      ExperimentUnit x = unit_from_yaml(u, train, eval);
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
  add_small_instance_units(plan);
  return plan;
}

}  // namespace couav::cli
