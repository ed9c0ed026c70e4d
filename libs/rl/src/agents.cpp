// The torch side of the learning agents. One of the few translation units that include torch.
#include "couav/rl/agents.hpp"

#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "adam.hpp"
#include "couav/rl/losses.hpp"
#include "networks.hpp"
#include "tensor_archive.hpp"

namespace couav::rl {
namespace {

// The rows an agent sees: with slot_features > 0, obs = context + (actions - 1) slots.
InputLayout layout_of(int obs, int extra, int actions, int slot_features, int extra_per_slot) {
  const int slots = actions - 1;
  if (slot_features <= 0) return {obs, slots, 0, extra, 0};
  return {obs - slots * slot_features, slots, slot_features, extra, extra_per_slot};
}

torch::Tensor rows(const std::vector<float>& data, int batch, int width) {
  // from_blob does not copy; the Batch outlives the update.
  return torch::from_blob(const_cast<float*>(data.data()), {batch, width}, torch::kFloat32);
}

torch::Tensor mask_rows(const std::vector<std::uint8_t>& data, int batch, int width) {
  // Mask bytes are 0 or 1, a valid bool representation: viewed in place, not converted.
  return torch::from_blob(const_cast<std::uint8_t*>(data.data()), {batch, width}, torch::kBool);
}

torch::Tensor vector_tensor(const std::vector<float>& data) {
  return torch::from_blob(const_cast<float*>(data.data()), {static_cast<std::int64_t>(data.size())},
                          torch::kFloat32);
}

torch::Tensor one_row(std::span<const float> obs) {
  return torch::from_blob(const_cast<float*>(obs.data()),
                          {1, static_cast<std::int64_t>(obs.size())}, torch::kFloat32);
}

void copy_parameters(torch::nn::Module& target, const torch::nn::Module& source) {
  torch::NoGradGuard no_grad;
  const auto t = target.parameters();
  const auto s = source.parameters();
  for (std::size_t i = 0; i < t.size(); ++i) t[i].copy_(s[i]);
}

// libtorch state shared by every agent of a process, which the station agents of `couav run` reach
// from their own gRPC threads at the same time: network initialisation draws from torch's one
// global CPU generator (seeded first; interleaved draws would make weights depend on thread
// timing), and torch::serialize archives mangle names in shared JIT state (a data race that
// ThreadSanitizer found when two stations checkpointed at once). This lock makes each agent's
// "seed, then draw" and each save or load one step.
std::mutex& torch_shared_state_mutex() {
  static std::mutex mutex;
  return mutex;
}

// What a non-finite loss or output is reported as: which one, and its value.
void check_finite(const char* what, double value) {
  if (std::isfinite(value)) return;
  std::ostringstream out;
  out << what << " is " << value << ": the networks have diverged";
  throw Diverged(out.str());
}

int sample_index(const float* probs, int n, util::Rng& rng) {
  double draw = rng.uniform();
  int last_valid = 0;
  for (int a = 0; a < n; ++a) {
    if (probs[a] <= 0.0F) continue;
    last_valid = a;
    draw -= probs[a];
    if (draw < 0.0) return a;
  }
  return last_valid;  // rounding: the mass ran out just short of 1
}

}  // namespace

std::string configure_torch(int threads) {
  torch::set_num_threads(threads);
  // Weight-sized tensors (200 KB) are above glibc's initial mmap threshold (128 KB), so each
  // one would be a fresh mmap, page faults and munmap until glibc's dynamic threshold catches
  // up: the first few hundred updates ran 3-6x slower. Keep them in the heap from the start.
  static std::once_flag malloc_tuned;
  std::call_once(malloc_tuned, [] {
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 128 * 1024 * 1024);
  });
  // Adam's second moments of rarely used weights decay into denormal floats, on which x86
  // arithmetic is two orders of magnitude slower; they carry no information for learning.
  at::globalContext().setFlushDenormal(true);
  // OpenBLAS keeps its own thread pool (one thread per core) whatever torch is told; on a
  // loaded 2-core machine its threads then wait on each other. Give it the same count.
  using SetThreads = void (*)(int);
  if (auto* set_blas_threads =
          reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set_blas_threads(threads);
  }
  static std::once_flag checked;
  static std::string blas_path;
  std::call_once(checked, [] {
    // libtorch calls sgemm_ from the libblas.so.3 that Debian's alternatives select.
    void* symbol = dlsym(RTLD_DEFAULT, "sgemm_");
    Dl_info info{};
    if (symbol != nullptr && dladdr(symbol, &info) != 0 && info.dli_fname != nullptr) {
      char resolved[4096];
      blas_path = realpath(info.dli_fname, resolved) != nullptr ? resolved : info.dli_fname;
    }
  });
  return blas_path;
}

// --- Discrete SAC ------------------------------------------------------------------------------

struct DiscreteSac::Impl {
  int obs_dim, extra_dim, num_actions;
  config::RlParams params;
  // Two separate critics, not one batched module: CPU bmm's backward is 1.7x slower per
  // critic than two addmm (measured with the autograd profiler).
  torch::nn::Sequential actor, q1, q2, q1_target, q2_target;
  torch::Tensor log_alpha;
  // Actor, critics and temperature in one optimiser with three learning-rate groups: the
  // same Adam updates, stepped in one pass of multi-tensor operations.
  std::unique_ptr<MultiTensorAdam> optimiser;
  std::vector<torch::Tensor> critic_params, critic_target_params;

  Impl(int obs, int extra, int actions, const config::RlParams& p, std::uint64_t seed,
       int slot_features, int extra_per_slot)
      : obs_dim(obs), extra_dim(extra), num_actions(actions), params(p) {
    const InputLayout actor_in = layout_of(obs, 0, actions, slot_features, 0);
    const InputLayout critic_in = layout_of(obs, extra, actions, slot_features, extra_per_slot);
    const std::lock_guard seeded(torch_shared_state_mutex());
    torch::manual_seed(seed);
    actor = make_network(p.network, actor_in, p.hidden_units);
    q1 = make_network(p.network, critic_in, p.hidden_units);
    q2 = make_network(p.network, critic_in, p.hidden_units);
    q1_target = make_network(p.network, critic_in, p.hidden_units);
    q2_target = make_network(p.network, critic_in, p.hidden_units);
    copy_parameters(*q1_target, *q1);
    copy_parameters(*q2_target, *q2);
    for (auto& t : q1_target->parameters()) t.set_requires_grad(false);
    for (auto& t : q2_target->parameters()) t.set_requires_grad(false);
    log_alpha = torch::full({1}, std::log(p.initial_alpha), torch::requires_grad());
    critic_params = q1->parameters();
    for (auto& t : q2->parameters()) critic_params.push_back(t);
    critic_target_params = q1_target->parameters();
    for (auto& t : q2_target->parameters()) critic_target_params.push_back(t);
    optimiser = std::make_unique<MultiTensorAdam>(
        std::vector<std::pair<std::vector<torch::Tensor>, double>>{
            {actor->parameters(), p.actor_lr},
            {critic_params, p.critic_lr},
            {{log_alpha}, p.alpha_lr}});
  }

  [[nodiscard]] double alpha() const { return std::exp(log_alpha.item<double>()); }

  std::vector<torch::nn::Module*> modules() {
    return {actor.ptr().get(), q1.ptr().get(), q2.ptr().get(), q1_target.ptr().get(),
            q2_target.ptr().get()};
  }
};

DiscreteSac::DiscreteSac(int obs_dim, int extra_dim, int num_actions,
                         const config::RlParams& params, std::uint64_t seed, int slot_features,
                         int extra_per_slot)
    : impl_(std::make_unique<Impl>(obs_dim, extra_dim, num_actions, params, seed, slot_features,
                                   extra_per_slot)) {}
DiscreteSac::~DiscreteSac() = default;
DiscreteSac::DiscreteSac(DiscreteSac&&) noexcept = default;
DiscreteSac& DiscreteSac::operator=(DiscreteSac&&) noexcept = default;

void DiscreteSac::policy(std::span<const float> obs, std::span<const std::uint8_t> mask,
                         std::vector<float>& probs) const {
  // One row: the network runs in torch, the masked softmax over a dozen logits in plain C++
  // (a dozen tensor ops cost more than the arithmetic).
  std::vector<float> logits(static_cast<std::size_t>(impl_->num_actions));
  {
    c10::InferenceMode inference;
    const auto out = impl_->actor->forward(one_row(obs)).contiguous();
    std::copy_n(out.data_ptr<float>(), logits.size(), logits.begin());
  }
  for (const float logit : logits) check_finite("an actor logit", logit);
  probs.assign(logits.size(), 0.0F);
  float top = -std::numeric_limits<float>::infinity();
  for (std::size_t a = 0; a < logits.size(); ++a) {
    if (mask[a] != 0) top = std::max(top, logits[a]);
  }
  double total = 0.0;
  for (std::size_t a = 0; a < logits.size(); ++a) {
    if (mask[a] == 0) continue;
    probs[a] = std::exp(logits[a] - top);  // masked actions stay exactly 0
    total += probs[a];
  }
  for (float& p : probs) p = static_cast<float>(p / total);
}

int DiscreteSac::act(std::span<const float> obs, std::span<const std::uint8_t> mask, util::Rng& rng,
                     bool explore) const {
  std::vector<float> probs;
  policy(obs, mask, probs);
  if (explore) return sample_index(probs.data(), impl_->num_actions, rng);
  return static_cast<int>(std::max_element(probs.begin(), probs.end()) - probs.begin());
}

SacStats DiscreteSac::update(const Batch& batch) {
  // Christodoulou 2019's order: every loss from the networks as they are, then the steps. The
  // actor loss therefore uses the critics' values already computed for the critic loss
  // (detached) instead of evaluating the critics again.
  Impl& m = *impl_;
  const int b = batch.size;
  const auto obs = rows(batch.observation, b, m.obs_dim);
  const auto next_obs = rows(batch.next_observation, b, m.obs_dim);
  auto critic_in = obs;
  auto next_critic_in = next_obs;
  if (m.extra_dim > 0) {
    critic_in = torch::cat({obs, rows(batch.critic_extra, b, m.extra_dim)}, 1);
    next_critic_in = torch::cat({next_obs, rows(batch.next_critic_extra, b, m.extra_dim)}, 1);
  }
  const auto mask = mask_rows(batch.mask, b, m.num_actions);
  const auto next_mask = mask_rows(batch.next_mask, b, m.num_actions);
  const auto action =
      torch::from_blob(const_cast<std::int64_t*>(batch.action.data()), {b, 1}, torch::kInt64);
  const auto reward = vector_tensor(batch.reward);
  const auto done = vector_tensor(batch.done);
  const double alpha = m.alpha();

  torch::Tensor target;
  {
    // The next-state pass runs without autograd: batching it with the current states would
    // make the actor's backward twice as long for rows that carry no gradient.
    torch::NoGradGuard no_grad;
    const auto next_pi = masked_policy(m.actor->forward(next_obs), next_mask.logical_not());
    const auto& next_probs = next_pi.probs;
    const auto& next_log_probs = next_pi.log_probs;
    target = soft_q_target(reward, done, m.params.gamma, next_probs, next_log_probs,
                           m.q1_target->forward(next_critic_in),
                           m.q2_target->forward(next_critic_in), alpha);
  }
  const auto q1 = m.q1->forward(critic_in);
  const auto q2 = m.q2->forward(critic_in);
  const auto q_loss = critic_loss(q1.gather(1, action).squeeze(1), target) +
                      critic_loss(q2.gather(1, action).squeeze(1), target);
  const auto pi = masked_policy(m.actor->forward(obs), mask.logical_not());
  const auto& probs = pi.probs;
  const auto& log_probs = pi.log_probs;
  const auto pi_loss = actor_loss(probs, log_probs, q1.detach(), q2.detach(), alpha);
  // Target entropy per state: a share of the maximum, log(number of feasible actions).
  const auto target_entropy = m.params.target_entropy_ratio * mask.sum(1).to(torch::kFloat32).log();
  const auto a_loss = alpha_loss(m.log_alpha, probs.detach(), log_probs.detach(), target_entropy);
  SacStats stats;
  stats.critic_loss = q_loss.item<double>();
  stats.actor_loss = pi_loss.item<double>();
  stats.alpha_loss = a_loss.item<double>();
  // Checked before the step: one NaN gradient would make every parameter NaN.
  check_finite("the SAC critic loss", stats.critic_loss);
  check_finite("the SAC actor loss", stats.actor_loss);
  check_finite("the SAC temperature loss", stats.alpha_loss);

  m.optimiser->zero_grad();
  // The three losses share no graph (the actor sees detached Q values, alpha detached
  // probabilities), so one backward pass of their sum gives each its own gradients.
  (q_loss + pi_loss + a_loss).backward();
  m.optimiser->step();
  {
    torch::NoGradGuard no_grad;  // soft update of both target critics in two calls
    at::_foreach_mul_(m.critic_target_params, 1.0 - m.params.tau);
    at::_foreach_add_(m.critic_target_params, m.critic_params, m.params.tau);
  }

  stats.alpha = m.alpha();
  return stats;
}

double DiscreteSac::alpha() const { return impl_->alpha(); }
int DiscreteSac::obs_dim() const { return impl_->obs_dim; }
int DiscreteSac::extra_dim() const { return impl_->extra_dim; }
int DiscreteSac::num_actions() const { return impl_->num_actions; }

void DiscreteSac::save(std::ostream& out) const {
  const std::lock_guard serialised(torch_shared_state_mutex());
  const Impl& m = *impl_;
  TensorWriter w;
  w.module("actor", *m.actor);
  w.module("q1", *m.q1);
  w.module("q2", *m.q2);
  w.module("q1_target", *m.q1_target);
  w.module("q2_target", *m.q2_target);
  m.optimiser->save("optimiser", w);
  w.tensor("log_alpha", m.log_alpha);
  out << w.bytes();
}

// Into this agent's own tensors (so the optimiser's and the soft update's references to them
// stay valid); the caller restores into a fresh agent when a failure must change nothing.
void DiscreteSac::load(std::istream& in) {
  const std::lock_guard serialised(torch_shared_state_mutex());
  Impl& m = *impl_;
  TensorReader r(std::string(std::istreambuf_iterator<char>(in), {}));
  r.module("actor", *m.actor);
  r.module("q1", *m.q1);
  r.module("q2", *m.q2);
  r.module("q1_target", *m.q1_target);
  r.module("q2_target", *m.q2_target);
  m.optimiser->load("optimiser", r);
  r.tensor("log_alpha", m.log_alpha);
  r.finish();
}

std::vector<float> DiscreteSac::flat_parameters() const {
  std::vector<float> flat;
  for (torch::nn::Module* module : impl_->modules()) {
    for (const auto& p : module->parameters()) {
      const auto c = p.detach().contiguous();
      flat.insert(flat.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    }
  }
  return flat;
}

void DiscreteSac::set_flat_parameters(std::span<const float> values) {
  torch::NoGradGuard no_grad;
  std::size_t offset = 0;
  for (torch::nn::Module* module : impl_->modules()) {
    for (auto& p : module->parameters()) {
      const auto n = static_cast<std::size_t>(p.numel());
      if (offset + n > values.size()) {
        throw std::invalid_argument("set_flat_parameters: too few values");
      }
      p.copy_(
          torch::from_blob(const_cast<float*>(values.data() + offset), p.sizes(), torch::kFloat32));
      offset += n;
    }
  }
  if (offset != values.size()) throw std::invalid_argument("set_flat_parameters: too many values");
}

// --- DQN ---------------------------------------------------------------------------------------

struct Dqn::Impl {
  int obs_dim, num_actions;
  config::RlParams params;
  torch::nn::Sequential q, q_target;
  std::unique_ptr<MultiTensorAdam> opt;

  Impl(int obs, int actions, const config::RlParams& p, std::uint64_t seed, int slot_features)
      : obs_dim(obs), num_actions(actions), params(p) {
    const InputLayout in = layout_of(obs, 0, actions, slot_features, 0);
    const std::lock_guard seeded(torch_shared_state_mutex());
    torch::manual_seed(seed);
    q = make_network(p.network, in, p.hidden_units);
    q_target = make_network(p.network, in, p.hidden_units);
    copy_parameters(*q_target, *q);
    for (auto& t : q_target->parameters()) t.set_requires_grad(false);
    opt = std::make_unique<MultiTensorAdam>(q->parameters(), p.dqn_lr);
  }
};

Dqn::Dqn(int obs_dim, int num_actions, const config::RlParams& params, std::uint64_t seed,
         int slot_features)
    : impl_(std::make_unique<Impl>(obs_dim, num_actions, params, seed, slot_features)) {}
Dqn::~Dqn() = default;
Dqn::Dqn(Dqn&&) noexcept = default;
Dqn& Dqn::operator=(Dqn&&) noexcept = default;

void Dqn::q_values(std::span<const float> obs, std::vector<float>& q) const {
  c10::InferenceMode inference;
  const auto values = impl_->q->forward(one_row(obs)).contiguous();
  q.assign(values.data_ptr<float>(), values.data_ptr<float>() + impl_->num_actions);
  for (const float v : q) check_finite("a DQN Q value", v);
}

int Dqn::act(std::span<const float> obs, std::span<const std::uint8_t> mask, util::Rng& rng,
             double epsilon) const {
  if (rng.uniform() < epsilon) {
    std::vector<int> feasible;
    for (std::size_t a = 0; a < mask.size(); ++a) {
      if (mask[a] != 0) feasible.push_back(static_cast<int>(a));
    }
    if (feasible.empty()) return static_cast<int>(mask.size()) - 1;
    return feasible[rng.below(feasible.size())];
  }
  std::vector<float> q;
  q_values(obs, q);
  int best = -1;
  for (std::size_t a = 0; a < mask.size(); ++a) {
    if (mask[a] != 0 && (best < 0 || q[a] > q[static_cast<std::size_t>(best)])) {
      best = static_cast<int>(a);
    }
  }
  return best < 0 ? static_cast<int>(mask.size()) - 1 : best;
}

DqnStats Dqn::update(const Batch& batch) {
  Impl& m = *impl_;
  const int b = batch.size;
  const auto obs = rows(batch.observation, b, m.obs_dim);
  const auto next_obs = rows(batch.next_observation, b, m.obs_dim);
  const auto next_mask = mask_rows(batch.next_mask, b, m.num_actions);
  const auto action =
      torch::from_blob(const_cast<std::int64_t*>(batch.action.data()), {b, 1}, torch::kInt64);
  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    target = dqn_target(vector_tensor(batch.reward), vector_tensor(batch.done), m.params.gamma,
                        m.q_target->forward(next_obs), next_mask);
  }
  const auto q_taken = m.q->forward(obs).gather(1, action).squeeze(1);
  const auto loss = torch::smooth_l1_loss(q_taken, target);
  const double value = loss.item<double>();
  check_finite("the DQN loss", value);
  m.opt->zero_grad();
  loss.backward();
  m.opt->step();
  soft_update(*m.q_target, *m.q, m.params.tau);
  return {value};
}

std::vector<float> Dqn::flat_parameters() const {
  std::vector<float> flat;
  for (const auto* module : {impl_->q.ptr().get(), impl_->q_target.ptr().get()}) {
    for (const auto& p : module->parameters()) {
      const auto c = p.detach().contiguous();
      flat.insert(flat.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    }
  }
  return flat;
}

void Dqn::save(std::ostream& out) const {
  const std::lock_guard serialised(torch_shared_state_mutex());
  TensorWriter w;
  w.module("q", *impl_->q);
  w.module("q_target", *impl_->q_target);
  impl_->opt->save("opt", w);
  out << w.bytes();
}

void Dqn::load(std::istream& in) {
  const std::lock_guard serialised(torch_shared_state_mutex());
  TensorReader r(std::string(std::istreambuf_iterator<char>(in), {}));
  r.module("q", *impl_->q);
  r.module("q_target", *impl_->q_target);
  impl_->opt->load("opt", r);
  r.finish();
}

}  // namespace couav::rl
