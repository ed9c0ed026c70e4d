// Adam (Kingma & Ba 2015) over a list of parameters with multi-tensor (foreach) operations:
// the same update as torch::optim::Adam without amsgrad or weight decay, in a handful of
// calls per step instead of a dozen per parameter, and with the scalar divisions turned into
// multiplications (libtorch's Adam spends most of a small network's step in them). Private to
// couav::rl; rl_test checks it against torch::optim::Adam.
#pragma once

#include <torch/torch.h>

#include <string>
#include <string_view>
#include <vector>

#include "tensor_archive.hpp"

namespace couav::rl {

class MultiTensorAdam {
 public:
  MultiTensorAdam(std::vector<torch::Tensor> params, double lr, double beta1 = 0.9,
                  double beta2 = 0.999, double eps = 1e-8);
  /// Several parameter groups, each with its own learning rate, stepped together.
  MultiTensorAdam(const std::vector<std::pair<std::vector<torch::Tensor>, double>>& groups,
                  double beta1 = 0.9, double beta2 = 0.999, double eps = 1e-8);

  /// Drops the gradients (set to none, as torch's zero_grad does by default).
  void zero_grad();
  /// One step on the parameters' current gradients (a parameter without a gradient is
  /// treated as having a zero gradient, which torch's Adam skips; here all have one).
  void step();

  /// The step count and both moments, as records named prefix.steps, prefix.exp_avg.<i>, ...
  void save(std::string_view prefix, TensorWriter& out) const;
  /// Refuses moments of another shape, or a negative step count (tensor_archive.hpp).
  void load(std::string_view prefix, TensorReader& in);

 private:
  std::vector<torch::Tensor> params_, exp_avg_, exp_avg_sq_;
  std::vector<double> lr_;  // per parameter
  double beta1_, beta2_, eps_;
  std::int64_t steps_ = 0;
};

}  // namespace couav::rl
