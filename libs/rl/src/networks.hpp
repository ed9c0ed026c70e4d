// The learners' networks (torch; for the rl sources only). Every network maps a batch of rows
// [B, inputs] to [B, outputs] and lives in a torch::nn::Sequential, so the agents, their target
// copies, checkpoints and model synchronisation treat both kinds alike.
#pragma once

#include <torch/torch.h>

#include "couav/config/config.hpp"

namespace couav::rl {

/// The layout of an agent's input row: `context` features, then `slots` candidate slots of
/// `slot_features` each (the actor's observation), then `extra` critic-only features, of which
/// the last slots x `extra_per_slot` are the slots' own (slot s's at extra - (slots - s) x
/// extra_per_slot). The last output is the "return" action; outputs 0..slots-1 are the slots.
struct InputLayout {
  int context = 0;
  int slots = 0;
  int slot_features = 0;
  int extra = 0;
  int extra_per_slot = 0;
  [[nodiscard]] int extra_shared() const { return extra - slots * extra_per_slot; }
  [[nodiscard]] int observation() const { return context + slots * slot_features; }
  [[nodiscard]] int inputs() const { return observation() + extra; }
};

/// rl.network = mlp: Linear(inputs, hidden) - ReLU - Linear(hidden, hidden) - ReLU -
/// Linear(hidden, outputs), the paper's reproduction (outputs = slots + 1).
/// rl.network = slots: SlotScorer below with `hidden` / 2 units per layer.
/// Throws std::invalid_argument when the layout does not fit the kind (slots needs slots >= 1,
/// slot_features >= 1 with the first slot feature 1 for a filled slot, 0 for an empty one, and
/// extra_shared() >= 0).
torch::nn::Sequential make_network(config::Network kind, const InputLayout& layout, int hidden);

/// One scorer shared by every candidate slot (DeepSets, Zaheer et al. 2017): each slot, with its
/// own critic-only features, is embedded with the context (the UAV's features and the critic's
/// shared extra features), the filled
/// slots' embeddings are averaged into a summary of the choice, and each slot's logit comes from
/// its embedding and that summary; "return" is scored from the summary alone. Permuting the
/// slots permutes the logits, and weights do not grow with the number of slots.
class SlotScorerImpl : public torch::nn::Module {
 public:
  SlotScorerImpl(const InputLayout& layout, int hidden);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  InputLayout layout_;
  torch::nn::Linear embed_{nullptr}, summary_{nullptr}, joint_{nullptr}, score_{nullptr},
      return_score_{nullptr};
};
TORCH_MODULE(SlotScorer);

}  // namespace couav::rl
