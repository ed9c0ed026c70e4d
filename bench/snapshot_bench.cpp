// What keeping an episode's start costs (docs/RELIABILITY.md): a station agent in separate
// processes takes its learner's checkpoint (Learner::checkpoint, replay buffer included) at
// every episode's start (Learner::round_start: the checkpoint with the replay buffers as fill
// levels while they have room for a round), so that an episode played again after a fault
// starts from it; the whole checkpoint (Learner::checkpoint) is what `--checkpoint` writes after
// every episode. Each paired against the reference, beside one training episode of the same
// learner: the ratio of two kernels' times is the overhead per episode. The learner is CoUAV-Pro at
// the default configuration, trained
// --episodes (default 60) rounds first, so that its buffer holds what it holds then (it grows
// by about the same each episode; the paper preset's reaches about 12,000 transitions a station
// at episode 400, five times episode 60's).
#include <iostream>
#include <memory>

#include "couav/agents/learner.hpp"
#include "couav/agents/training.hpp"
#include "support/pairs.hpp"

namespace {

using couav::bench::Kernel;

struct Trained {
  couav::config::Config cfg;
  std::unique_ptr<couav::agents::Learner> learner;
  int episodes = 0;
};

std::shared_ptr<Trained> trained(int episodes) {
  auto t = std::make_shared<Trained>();
  t->learner =
      std::make_unique<couav::agents::Learner>(couav::agents::Method::kCoUavPro, t->cfg, 1);
  couav::agents::train(*t->learner, t->cfg, 0, episodes);
  t->episodes = episodes;
  std::cerr << "snapshot_bench: trained " << episodes << " episodes, "
            << t->learner->stats().transitions << " transitions, a checkpoint of "
            << t->learner->checkpoint().size() / 1e6 << " MB (4 stations)\n";
  return t;
}

Kernel checkpoint(const std::shared_ptr<Trained>& t) {
  return {"Snapshot/checkpoint",
          "Learner::checkpoint() of the four stations' learner (one station's: divide by 4)",
          couav::bench::whole([t] { (void)t->learner->checkpoint(); })};
}

Kernel round_start(const std::shared_ptr<Trained>& t) {
  return {"Snapshot/round_start",
          "Learner::round_start(): what a station keeps (buffers as fill levels while they fit)",
          couav::bench::whole([t] { (void)t->learner->round_start(); })};
}

Kernel episode(const std::shared_ptr<Trained>& t) {
  // A copy trains on, so that the checkpoint kernel's learner keeps its size.
  auto copy = std::make_shared<couav::agents::Learner>(couav::agents::Method::kCoUavPro, t->cfg, 1);
  copy->restore(t->learner->checkpoint(), "the trained learner");
  return {"Snapshot/episode", "one training episode of the same learner (four stations)",
          couav::bench::whole([t, copy, next = std::make_shared<int>(t->episodes)] {
            couav::agents::train(*copy, t->cfg, (*next)++, 1);
          })};
}

}  // namespace

int main(int argc, char** argv) {
  int episodes = 60;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--episodes") episodes = std::stoi(argv[i + 1]);
  }
  // --episodes is this program's; the harness sees the rest.
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]) == "--episodes") {
      ++i;
      continue;
    }
    rest.push_back(argv[i]);
  }
  const auto t = trained(episodes);
  return couav::bench::main(static_cast<int>(rest.size()), rest.data(),
                            {checkpoint(t), round_start(t), episode(t)}, 21);
}
