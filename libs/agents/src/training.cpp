#include "couav/agents/training.hpp"

#include <algorithm>

#include "couav/util/rng.hpp"
#include "couav/world/policy.hpp"

namespace couav::agents {

std::uint64_t training_seed(std::uint64_t seed, int episode) {
  return util::stream_seed(seed, static_cast<std::uint64_t>(episode));
}

std::uint64_t evaluation_seed(std::uint64_t seed, int round) {
  // A separate family of streams: (1 << 40) + round never collides with an episode index.
  return util::stream_seed(seed, (1ULL << 40U) + static_cast<std::uint64_t>(round));
}

std::vector<EpisodeResult> train(Learner& learner, const config::Config& cfg, int first_episode,
                                 int episodes,
                                 const std::function<void(const EpisodeResult&)>& on_episode) {
  learner.set_training(true);
  world::World world(cfg, world::WorldOptions{.information = learner.information()});
  std::vector<EpisodeResult> results;
  for (int e = first_episode; e < first_episode + episodes; ++e) {
    EpisodeResult r;
    r.episode = e;
    r.metrics = world::run_round(world, learner, training_seed(cfg.seed, e));
    r.stats = learner.stats();
    if (on_episode) on_episode(r);
    results.push_back(r);
  }
  return results;
}

std::vector<world::RoundMetrics> evaluate(world::Policy& policy, const config::Config& cfg,
                                          int rounds) {
  auto* learner = dynamic_cast<Learner*>(&policy);
  const bool was_training = learner != nullptr && learner->training();
  if (learner != nullptr) learner->set_training(false);
  world::World world(cfg, world::WorldOptions{.information = policy.information()});
  std::vector<world::RoundMetrics> metrics;
  metrics.reserve(static_cast<std::size_t>(std::max(rounds, 0)));
  for (int r = 0; r < rounds; ++r) {
    metrics.push_back(world::run_round(world, policy, evaluation_seed(cfg.seed, r)));
  }
  if (learner != nullptr) learner->set_training(was_training);
  return metrics;
}

}  // namespace couav::agents
