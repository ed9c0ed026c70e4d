// Configurations small enough for a test: learners with 32 hidden units that start updating
// after 32 transitions, so a few episodes exercise every code path of training.
#pragma once

#include <string>
#include <vector>

#include "couav/config/config.hpp"

namespace couav::test {

/// The default configuration with small, fast learners (the world is left as it is).
inline config::Config small_learning_config() {
  config::Config cfg;
  cfg.rl.hidden_units = 32;
  cfg.rl.batch_size = 16;
  cfg.rl.warmup_transitions = 32;
  cfg.rl.replay_capacity = 4000;
  return cfg;
}

/// small_learning_config() with the given seed, 40 tasks and a sync every 5 steps: a whole run
/// of a few episodes through the services in seconds.
inline config::Config small_run_config(std::uint64_t seed) {
  config::Config cfg = small_learning_config();
  cfg.seed = seed;
  cfg.world.num_tasks = 40;
  cfg.sharing.sync_interval_steps = 5;
  return cfg;
}

/// small_run_config(cfg.seed) as the --set options of a service's command line (the tests that
/// start every service in its own process).
inline std::vector<std::string> small_run_sets(const config::Config& cfg) {
  return {"seed=" + std::to_string(cfg.seed),
          "world.num_tasks=" + std::to_string(cfg.world.num_tasks),
          "rl.hidden_units=32",
          "rl.batch_size=16",
          "rl.warmup_transitions=32",
          "rl.replay_capacity=4000",
          "sharing.sync_interval_steps=5"};
}

}  // namespace couav::test
