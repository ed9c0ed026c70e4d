// Benchmarks of the learning agents: one discrete-SAC update at batch 64 with the network of
// the default configuration (228 inputs, two hidden layers of 256, 13 actions), one DQN update,
// and one decision (observation encoding + masked action) at step 0 of a round (every UAV at its
// depot, the most tasks feasible) and mid-round (after 20 greedy steps). Each is timed in pairs
// against the fixed reference kernel of bench/support/pairs.hpp and counted under callgrind;
// bench/rl_vs_pytorch.py pairs the SAC update with the same update in PyTorch instead, through
// `--serve`. Refuses to run on the reference BLAS: libtorch is ten times slower with it.
#include <cstdlib>
#include <iostream>
#include <memory>

#include "couav/agents/encoder.hpp"
#include "couav/agents/learner.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/rl/agents.hpp"
#include "support/pairs.hpp"

namespace {

using couav::bench::Kernel;

const couav::config::Config kConfig;

couav::rl::Batch make_batch(int obs_dim, int actions, int size) {
  couav::util::Rng rng(1);
  couav::rl::ReplayBuffer buffer(static_cast<std::size_t>(size), obs_dim, 0, actions);
  std::vector<float> obs(static_cast<std::size_t>(obs_dim));
  std::vector<float> next(static_cast<std::size_t>(obs_dim));
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(actions), 1);
  for (int i = 0; i < size; ++i) {
    for (auto& v : obs) v = static_cast<float>(rng.uniform());
    for (auto& v : next) v = static_cast<float>(rng.uniform());
    buffer.add({obs,
                {},
                mask,
                static_cast<int>(rng.below(static_cast<std::uint64_t>(actions))),
                static_cast<float>(rng.uniform()),
                next,
                {},
                mask,
                false});
  }
  couav::rl::Batch batch;
  buffer.sample(size, rng, batch);
  return batch;
}

couav::config::Config with_network(couav::config::Network network) {
  couav::config::Config c = kConfig;
  c.rl.network = network;
  return c;
}

// rl.network = mlp keeps the kernels' names of before; slots prefixes them with "Slots".
std::string kernel_name(couav::config::Network network, const std::string& name) {
  return network == couav::config::Network::kMlp ? name : "Slots" + name;
}

Kernel sac_update(couav::config::Network network) {
  const couav::config::Config cfg = with_network(network);
  const couav::agents::DecisionEncoder encoder(cfg, cfg.rl.candidates,
                                               couav::agents::FleetView::kWholeFleet);
  auto sac = std::make_shared<couav::rl::DiscreteSac>(encoder.obs_dim(), 0, encoder.num_actions(),
                                                      cfg.rl, 1, couav::agents::kSlotFeatures);
  auto batch = std::make_shared<couav::rl::Batch>(
      make_batch(encoder.obs_dim(), encoder.num_actions(), cfg.rl.batch_size));
  return {kernel_name(network, "SacUpdate"),
          network == couav::config::Network::kMlp
              ? "one discrete-SAC update, batch 64, 228-256-256-13 networks"
              : "one discrete-SAC update, batch 64, the shared slot scorer (128 units)",
          couav::bench::whole([sac, batch] {
            const double loss = sac->update(*batch).critic_loss;
            asm volatile("" : : "r"(&loss) : "memory");
          }),
          3};
}

Kernel dqn_update() {
  const couav::agents::DecisionEncoder encoder(kConfig, kConfig.rl.candidates,
                                               couav::agents::FleetView::kWholeFleet);
  auto dqn =
      std::make_shared<couav::rl::Dqn>(encoder.obs_dim(), encoder.num_actions(), kConfig.rl, 1);
  auto batch = std::make_shared<couav::rl::Batch>(
      make_batch(encoder.obs_dim(), encoder.num_actions(), kConfig.rl.batch_size));
  return {"DqnUpdate", "one DQN update, batch 64", couav::bench::whole([dqn, batch] {
            const double loss = dqn->update(*batch).loss;
            asm volatile("" : : "r"(&loss) : "memory");
          }),
          3};
}

// One decision of station 0's first deciding UAV: encode its observation (candidate ranking,
// features) and draw a masked action from the actor. `steps` greedy steps are played first
// (0: every UAV at its depot; 20: mid-round, UAVs spread over the area, some tasks collected).
Kernel decision(int steps, couav::config::Network network) {
  struct State {
    explicit State(const couav::config::Config& c) : cfg(c) {}
    couav::config::Config cfg;
    couav::planners::GreedyPolicy greedy;
    couav::world::World world{cfg, {.information = greedy.information()}};
    couav::agents::DecisionEncoder encoder{cfg, cfg.rl.candidates,
                                           couav::agents::FleetView::kWholeFleet};
    couav::rl::DiscreteSac sac{encoder.obs_dim(),           0, encoder.num_actions(), cfg.rl, 1,
                               couav::agents::kSlotFeatures};
    couav::util::Rng rng{2};
    std::vector<float> features = std::vector<float>(static_cast<std::size_t>(encoder.obs_dim()));
    std::vector<std::uint8_t> mask =
        std::vector<std::uint8_t>(static_cast<std::size_t>(encoder.num_actions()));
    std::vector<int> slots = std::vector<int>(static_cast<std::size_t>(encoder.candidates()));
  };
  auto s = std::make_shared<State>(with_network(network));
  s->world.reset(3);
  std::vector<couav::world::Action> actions;
  for (int i = 0;
       (i < steps || s->world.observations()[0].deciding_uavs.empty()) && !s->world.done(); ++i) {
    actions.clear();
    s->greedy.act(s->world, actions);
    s->world.step(actions);
  }
  const int at = s->world.observations()[0].step;
  return {kernel_name(network, "Decision/step" + std::to_string(steps)),
          "encode + masked action, station 0's first deciding UAV at step " + std::to_string(at) +
              " of a 110-task round",
          couav::bench::whole([s] {
            const auto& obs = s->world.observations()[0];
            const couav::world::StepClaims claims(s->world.scenario().num_tasks(), 4,
                                                  s->world.options().information);
            s->encoder.encode(s->world.scenario(), s->world.costs(), obs, 0, claims, s->features,
                              s->mask, s->slots);
            const int a = s->sac.act(s->features, s->mask, s->rng, true);
            asm volatile("" : : "r"(a) : "memory");
          }),
          100};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string blas = couav::rl::configure_torch(kConfig.rl.threads);
  std::cerr << "libtorch BLAS: " << blas << '\n';
  if (blas.find("openblas") == std::string::npos) {
    std::cerr << "FATAL: libtorch uses the reference BLAS (" << blas
              << "), which is ten times slower; install libopenblas0-pthread (scripts/setup.sh)\n";
    return 3;
  }
  using couav::config::Network;
  return couav::bench::main(
      argc, argv,
      {decision(0, Network::kMlp), decision(20, Network::kMlp), sac_update(Network::kMlp),
       dqn_update(), decision(20, Network::kSlots), sac_update(Network::kSlots)},
      401);  // the updates' memory traffic makes them the noisiest kernels
}
