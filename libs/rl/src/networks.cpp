#include "networks.hpp"

#include <stdexcept>
#include <string>

namespace couav::rl {

torch::nn::Sequential make_network(config::Network kind, const InputLayout& layout, int hidden) {
  const int outputs = layout.slots + 1;
  if (kind == config::Network::kMlp) {
    // In-place ReLU: addmm's backward does not need its output, so it may be overwritten.
    const auto relu = torch::nn::ReLUOptions().inplace(true);
    return torch::nn::Sequential(torch::nn::Linear(layout.inputs(), hidden), torch::nn::ReLU(relu),
                                 torch::nn::Linear(hidden, hidden), torch::nn::ReLU(relu),
                                 torch::nn::Linear(hidden, outputs));
  }
  if (layout.slots < 1 || layout.slot_features < 1 || layout.context < 0 || layout.extra < 0 ||
      layout.extra_per_slot < 0 || layout.extra_shared() < 0) {
    throw std::invalid_argument("rl.network = slots needs the observation's slot layout (slots " +
                                std::to_string(layout.slots) + ", features per slot " +
                                std::to_string(layout.slot_features) + ")");
  }
  return torch::nn::Sequential(SlotScorer(layout, std::max(1, hidden / 2)));
}

SlotScorerImpl::SlotScorerImpl(const InputLayout& layout, int hidden) : layout_(layout) {
  const int given = layout.context + layout.extra_shared();  // what every slot is scored with
  embed_ = register_module(
      "embed", torch::nn::Linear(layout.slot_features + layout.extra_per_slot + given, hidden));
  summary_ = register_module("summary", torch::nn::Linear(given + hidden, hidden));
  joint_ = register_module("joint", torch::nn::Linear(2 * hidden, hidden));
  score_ = register_module("score", torch::nn::Linear(hidden, 1));
  return_score_ = register_module("return_score", torch::nn::Linear(hidden, 1));
}

torch::Tensor SlotScorerImpl::forward(const torch::Tensor& x) {
  const auto b = x.size(0);
  const auto k = static_cast<std::int64_t>(layout_.slots);
  const auto slots = x.narrow(1, layout_.context, k * layout_.slot_features)
                         .reshape({b, k, layout_.slot_features});
  auto given = x.narrow(1, 0, layout_.context);
  if (layout_.extra_shared() > 0) {
    given = torch::cat({given, x.narrow(1, layout_.observation(), layout_.extra_shared())}, 1);
  }
  const auto given_per_slot = given.unsqueeze(1).expand({b, k, given.size(1)});
  auto own = slots;
  if (layout_.extra_per_slot > 0) {
    const auto per_slot =
        x.narrow(1, layout_.observation() + layout_.extra_shared(), k * layout_.extra_per_slot)
            .reshape({b, k, layout_.extra_per_slot});
    own = torch::cat({slots, per_slot}, 2);
  }
  const auto h = torch::relu(embed_->forward(torch::cat({own, given_per_slot}, 2)));
  // The mean over the filled slots only (slot feature 0 is 1 for a filled slot): what an empty
  // slot's zeros would embed to must not move the summary.
  const auto filled = slots.select(2, 0).unsqueeze(2);
  const auto pooled = (h * filled).sum(1) / filled.sum(1).clamp_min(1.0);
  const auto summary = torch::relu(summary_->forward(torch::cat({given, pooled}, 1)));
  const auto joint = torch::relu(
      joint_->forward(torch::cat({h, summary.unsqueeze(1).expand({b, k, summary.size(1)})}, 2)));
  return torch::cat({score_->forward(joint).squeeze(2), return_score_->forward(summary)}, 1);
}

}  // namespace couav::rl
