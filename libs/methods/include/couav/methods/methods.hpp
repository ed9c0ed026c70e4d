// Every method by name: the learners (CoUAV-Pro, MASAC, SAC, DQN), the paper's baselines (GA,
// RND) and the references beyond the paper (greedy, the ALNS heuristic).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "couav/agents/learner.hpp"
#include "couav/config/config.hpp"
#include "couav/world/policy.hpp"

namespace couav::methods {

struct MethodInfo {
  std::string name;  // canonical: "couav-pro", "masac", "sac", "dqn", "ga", "alns", "greedy", "rnd"
  std::string label;         // how tables and figures name it: "CoUAV-Pro", "ALNS (reward)"
  bool learns = false;       // a Learner: trains, checkpoints
  bool distributed = false;  // one agent per station (otherwise one central agent)
  bool in_paper = false;     // one of the paper's six methods (§VI), not a reference beyond it
  world::InformationMode information = world::InformationMode::kGlobal;
};

/// All methods in the paper's order, then the references.
const std::vector<MethodInfo>& all_methods();
/// The method table as the results folder's methods.csv holds it (name, label, learns,
/// distributed, in_paper; 1 or 0), in all_methods()'s order: what the report reads instead of
/// keeping its own list.
std::string methods_csv();
/// Looks a method up by name (case-insensitive; "random" = "rnd", "heuristic" = "alns");
/// throws std::invalid_argument listing the valid names.
const MethodInfo& method_info(std::string_view name);

/// A policy of the method. `station` >= 0 builds one station's agent of a distributed method
/// (a station_agent service); -1 builds the whole method (every station, or the central agent).
std::unique_ptr<world::Policy> make_policy(std::string_view name, const config::Config& cfg,
                                           std::uint64_t seed, int station = -1);

/// The policy as a Learner, or nullptr for a planner.
agents::Learner* as_learner(world::Policy& policy);

}  // namespace couav::methods
