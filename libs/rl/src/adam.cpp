#include "adam.hpp"

#include <cmath>
#include <stdexcept>

namespace couav::rl {

MultiTensorAdam::MultiTensorAdam(std::vector<torch::Tensor> params, double lr, double beta1,
                                 double beta2, double eps)
    : MultiTensorAdam({{std::move(params), lr}}, beta1, beta2, eps) {}

MultiTensorAdam::MultiTensorAdam(
    const std::vector<std::pair<std::vector<torch::Tensor>, double>>& groups, double beta1,
    double beta2, double eps)
    : beta1_(beta1), beta2_(beta2), eps_(eps) {
  for (const auto& [params, lr] : groups) {
    for (const auto& p : params) {
      params_.push_back(p);
      lr_.push_back(lr);
      exp_avg_.push_back(torch::zeros_like(p));
      exp_avg_sq_.push_back(torch::zeros_like(p));
    }
  }
}

void MultiTensorAdam::zero_grad() {
  // Undefined rather than zeroed: backward then writes fresh gradients instead of adding to
  // zeros, which costs a third of a small network's backward pass.
  for (auto& p : params_) p.mutable_grad().reset();
}

void MultiTensorAdam::step() {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> grads;
  grads.reserve(params_.size());
  for (auto& p : params_) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  ++steps_;
  const double bias_correction1 = 1.0 - std::pow(beta1_, static_cast<double>(steps_));
  const double bias_correction2 = 1.0 - std::pow(beta2_, static_cast<double>(steps_));
  // m <- beta1 m + (1 - beta1) g;  v <- beta2 v + (1 - beta2) g^2
  at::_foreach_mul_(exp_avg_, beta1_);
  at::_foreach_add_(exp_avg_, grads, 1.0 - beta1_);
  at::_foreach_mul_(exp_avg_sq_, beta2_);
  at::_foreach_addcmul_(exp_avg_sq_, grads, grads, 1.0 - beta2_);
  // p <- p - lr / bc1 * m / (sqrt(v) / sqrt(bc2) + eps), as torch::optim::Adam computes it.
  auto denom = at::_foreach_sqrt(exp_avg_sq_);
  at::_foreach_mul_(denom, 1.0 / std::sqrt(bias_correction2));
  at::_foreach_add_(denom, eps_);
  std::vector<at::Scalar> step_sizes;
  step_sizes.reserve(lr_.size());
  for (double lr : lr_) step_sizes.emplace_back(-lr / bias_correction1);
  at::_foreach_addcdiv_(params_, exp_avg_, denom, step_sizes);
}

void MultiTensorAdam::save(std::string_view prefix, TensorWriter& out) const {
  const std::string p(prefix);
  out.integer(p + ".steps", steps_);
  for (std::size_t i = 0; i < params_.size(); ++i) {
    out.tensor(p + ".exp_avg." + std::to_string(i), exp_avg_[i]);
    out.tensor(p + ".exp_avg_sq." + std::to_string(i), exp_avg_sq_[i]);
  }
}

void MultiTensorAdam::load(std::string_view prefix, TensorReader& in) {
  const std::string p(prefix);
  const std::int64_t steps = in.integer(p + ".steps");
  if (steps < 0) throw std::runtime_error("checkpoint record " + p + ".steps: negative");
  std::vector<torch::Tensor> avg;
  std::vector<torch::Tensor> avg_sq;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    avg.push_back(torch::zeros_like(params_[i]));
    avg_sq.push_back(torch::zeros_like(params_[i]));
    in.tensor(p + ".exp_avg." + std::to_string(i), avg.back());
    in.tensor(p + ".exp_avg_sq." + std::to_string(i), avg_sq.back());
  }
  steps_ = steps;
  exp_avg_ = std::move(avg);
  exp_avg_sq_ = std::move(avg_sq);
}

}  // namespace couav::rl
