// Discrete soft actor-critic (Christodoulou 2019) and DQN (Mnih 2015) over masked discrete
// actions. A narrow interface with no torch types: the networks live behind a pimpl, so code
// that uses an agent never includes torch and never recompiles when torch code changes.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/rl/replay_buffer.hpp"
#include "couav/util/rng.hpp"

namespace couav::rl {

/// Sets torch's intra-op thread count (results are bit-reproducible for a fixed count) and
/// checks once that libtorch's BLAS is OpenBLAS; returns the BLAS library's path.
std::string configure_torch(int threads);

/// Thrown by an update whose loss is not finite, or by a decision whose network output is not:
/// the networks have diverged. The update that finds it changes nothing (no gradient step), but
/// nothing the agent decides afterwards would be the method's, so the caller must stop it.
class Diverged : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SacStats {
  double critic_loss = 0.0;
  double actor_loss = 0.0;
  double alpha_loss = 0.0;
  double alpha = 0.0;
};

class DiscreteSac {
 public:
  /// obs_dim: actor and critic input; extra_dim: additional critic-only input (CoUAV-Pro's
  /// other-agent information, zero when absent); the last action index is "return".
  /// slot_features > 0: the observation is context features, then num_actions - 1 candidate
  /// slots of slot_features each (the first 1 for a filled slot), which params.network = slots
  /// needs (std::invalid_argument without it). The last (num_actions - 1) x extra_per_slot
  /// critic-only features are the slots' own, in slot order: the slots network scores each slot
  /// with its own block (the MLP takes the row as it is).
  DiscreteSac(int obs_dim, int extra_dim, int num_actions, const config::RlParams& params,
              std::uint64_t seed, int slot_features = 0, int extra_per_slot = 0);
  ~DiscreteSac();
  DiscreteSac(DiscreteSac&&) noexcept;
  DiscreteSac& operator=(DiscreteSac&&) noexcept;

  /// pi(.|obs) with the mask applied before the softmax (masked actions get exactly 0).
  void policy(std::span<const float> obs, std::span<const std::uint8_t> mask,
              std::vector<float>& probs) const;
  /// Samples from pi (explore) or takes its most likely action; never a masked action.
  int act(std::span<const float> obs, std::span<const std::uint8_t> mask, util::Rng& rng,
          bool explore) const;
  /// One gradient step of both critics (Eq. loss), the actor (Eq. actor loss) and the
  /// temperature, then the soft update of the target critics. Diverged, before any step, when
  /// a loss is not finite.
  SacStats update(const Batch& batch);

  [[nodiscard]] double alpha() const;
  [[nodiscard]] int obs_dim() const;
  [[nodiscard]] int extra_dim() const;
  [[nodiscard]] int num_actions() const;

  /// Networks, target networks, optimisers and log alpha.
  void save(std::ostream& out) const;
  void load(std::istream& in);

  /// All network parameters (actor, critics, targets) flattened, for model synchronisation.
  [[nodiscard]] std::vector<float> flat_parameters() const;
  void set_flat_parameters(std::span<const float> values);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct DqnStats {
  double loss = 0.0;
};

class Dqn {
 public:
  /// slot_features: as for DiscreteSac.
  Dqn(int obs_dim, int num_actions, const config::RlParams& params, std::uint64_t seed,
      int slot_features = 0);
  ~Dqn();
  Dqn(Dqn&&) noexcept;
  Dqn& operator=(Dqn&&) noexcept;

  /// Epsilon-greedy over the feasible actions: with probability epsilon a uniformly random
  /// feasible action, else the feasible action of highest Q.
  int act(std::span<const float> obs, std::span<const std::uint8_t> mask, util::Rng& rng,
          double epsilon) const;
  void q_values(std::span<const float> obs, std::vector<float>& q) const;
  /// One step on the Huber loss against r + gamma (1 - d) max_a' Q_target(s', a'), then the
  /// soft update of the target network.
  DqnStats update(const Batch& batch);

  void save(std::ostream& out) const;
  void load(std::istream& in);

  /// Q and target network parameters flattened (for fingerprints).
  [[nodiscard]] std::vector<float> flat_parameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::rl
