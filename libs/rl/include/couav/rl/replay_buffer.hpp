// Replay buffer of fixed capacity over flat float arrays (no torch here): cheap to fill from
// the decision loop, sampled into a Batch the learners turn into tensors without copying.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <span>
#include <vector>

#include "couav/util/rng.hpp"

namespace couav::rl {

struct Transition {
  std::span<const float> observation;
  std::span<const float> critic_extra;  // extra critic input (may be empty when extra_dim = 0)
  std::span<const std::uint8_t> mask;
  int action = 0;
  float reward = 0.0F;
  std::span<const float> next_observation;
  std::span<const float> next_critic_extra;
  std::span<const std::uint8_t> next_mask;
  bool done = false;
};

/// Row-major batch: observation[b * obs_dim + i], ...
struct Batch {
  int size = 0;
  std::vector<float> observation, critic_extra, next_observation, next_critic_extra;
  std::vector<std::uint8_t> mask, next_mask;
  std::vector<std::int64_t> action;
  std::vector<float> reward, done;
};

class ReplayBuffer {
 public:
  ReplayBuffer(std::size_t capacity, int obs_dim, int extra_dim, int num_actions);

  /// Adds a transition, overwriting the oldest when full. A terminal transition whose next
  /// mask allows nothing gets its last action (return) marked valid, so the next-state softmax
  /// stays finite; it is multiplied by (1 - done) anyway.
  void add(const Transition& t);
  /// Uniform sample with replacement, drawn from `rng`.
  void sample(int batch_size, util::Rng& rng, Batch& out) const;

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] int obs_dim() const { return obs_dim_; }
  [[nodiscard]] int extra_dim() const { return extra_dim_; }
  [[nodiscard]] int num_actions() const { return num_actions_; }

  /// Drops the transitions added since the buffer held `fill` of them (a replayed round's
  /// learner going back to its start: Learner::rewind). std::logic_error if it holds fewer, or
  /// has overwritten a row since (it was full): those rows are gone.
  void truncate(std::size_t fill);

  /// Binary (de)serialisation of the contents, for checkpoints.
  void save(std::ostream& out) const;
  void load(std::istream& in);

 private:
  std::size_t capacity_;
  int obs_dim_, extra_dim_, num_actions_;
  std::size_t next_ = 0;
  std::size_t size_ = 0;
  std::vector<float> obs_, extra_, next_obs_, next_extra_, reward_, done_;
  std::vector<std::uint8_t> mask_, next_mask_;
  std::vector<std::int64_t> action_;
};

}  // namespace couav::rl
