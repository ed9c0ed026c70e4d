#include "couav/rl/replay_buffer.hpp"

#include <algorithm>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

namespace couav::rl {
namespace {

template <class T>
void copy_row(std::span<const T> from, std::vector<T>& to, std::size_t row, int width,
              const char* field) {
  if (static_cast<int>(from.size()) != width) {
    throw std::invalid_argument(std::string("replay buffer: ") + field + " has " +
                                std::to_string(from.size()) + " values, expected " +
                                std::to_string(width));
  }
  std::copy(from.begin(), from.end(), to.begin() + static_cast<std::ptrdiff_t>(row * width));
}

template <class T>
void gather(const std::vector<T>& from, std::vector<T>& to, std::size_t dst, std::size_t src,
            int width) {
  const auto w = static_cast<std::size_t>(width);
  std::copy_n(from.begin() + static_cast<std::ptrdiff_t>(src * w), w,
              to.begin() + static_cast<std::ptrdiff_t>(dst * w));
}

// The first `rows` rows of width `width` (rows beyond size() were never written).
template <class T>
void write_rows(std::ostream& out, const std::vector<T>& v, std::size_t rows, int width) {
  out.write(reinterpret_cast<const char*>(v.data()),
            static_cast<std::streamsize>(rows * static_cast<std::size_t>(width) * sizeof(T)));
}

template <class T>
void read_rows(std::istream& in, std::vector<T>& v, std::size_t rows, int width) {
  std::fill(v.begin(), v.end(), T{});
  in.read(reinterpret_cast<char*>(v.data()),
          static_cast<std::streamsize>(rows * static_cast<std::size_t>(width) * sizeof(T)));
}

}  // namespace

ReplayBuffer::ReplayBuffer(std::size_t capacity, int obs_dim, int extra_dim, int num_actions)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      extra_dim_(extra_dim),
      num_actions_(num_actions),
      obs_(capacity * static_cast<std::size_t>(obs_dim)),
      extra_(capacity * static_cast<std::size_t>(extra_dim)),
      next_obs_(capacity * static_cast<std::size_t>(obs_dim)),
      next_extra_(capacity * static_cast<std::size_t>(extra_dim)),
      reward_(capacity),
      done_(capacity),
      mask_(capacity * static_cast<std::size_t>(num_actions)),
      next_mask_(capacity * static_cast<std::size_t>(num_actions)),
      action_(capacity) {
  if (capacity == 0) throw std::invalid_argument("replay buffer: capacity must be positive");
}

void ReplayBuffer::add(const Transition& t) {
  const std::size_t row = next_;
  copy_row(t.observation, obs_, row, obs_dim_, "observation");
  copy_row(t.next_observation, next_obs_, row, obs_dim_, "next_observation");
  copy_row(t.critic_extra, extra_, row, extra_dim_, "critic_extra");
  copy_row(t.next_critic_extra, next_extra_, row, extra_dim_, "next_critic_extra");
  copy_row(t.mask, mask_, row, num_actions_, "mask");
  copy_row(t.next_mask, next_mask_, row, num_actions_, "next_mask");
  const auto first = row * static_cast<std::size_t>(num_actions_);
  const bool any =
      std::any_of(next_mask_.begin() + static_cast<std::ptrdiff_t>(first),
                  next_mask_.begin() + static_cast<std::ptrdiff_t>(first) + num_actions_,
                  [](std::uint8_t m) { return m != 0; });
  if (!any) next_mask_[first + static_cast<std::size_t>(num_actions_ - 1)] = 1;
  if (t.action < 0 || t.action >= num_actions_ || t.mask[static_cast<std::size_t>(t.action)] == 0) {
    throw std::invalid_argument("replay buffer: action " + std::to_string(t.action) +
                                " is outside the mask");
  }
  action_[row] = t.action;
  reward_[row] = t.reward;
  done_[row] = t.done ? 1.0F : 0.0F;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::sample(int batch_size, util::Rng& rng, Batch& out) const {
  if (size_ == 0) throw std::logic_error("replay buffer: sample from an empty buffer");
  const auto b = static_cast<std::size_t>(batch_size);
  out.size = batch_size;
  out.observation.resize(b * static_cast<std::size_t>(obs_dim_));
  out.next_observation.resize(b * static_cast<std::size_t>(obs_dim_));
  out.critic_extra.resize(b * static_cast<std::size_t>(extra_dim_));
  out.next_critic_extra.resize(b * static_cast<std::size_t>(extra_dim_));
  out.mask.resize(b * static_cast<std::size_t>(num_actions_));
  out.next_mask.resize(b * static_cast<std::size_t>(num_actions_));
  out.action.resize(b);
  out.reward.resize(b);
  out.done.resize(b);
  for (std::size_t i = 0; i < b; ++i) {
    const std::size_t row = rng.below(size_);
    gather(obs_, out.observation, i, row, obs_dim_);
    gather(next_obs_, out.next_observation, i, row, obs_dim_);
    gather(extra_, out.critic_extra, i, row, extra_dim_);
    gather(next_extra_, out.next_critic_extra, i, row, extra_dim_);
    gather(mask_, out.mask, i, row, num_actions_);
    gather(next_mask_, out.next_mask, i, row, num_actions_);
    out.action[i] = action_[row];
    out.reward[i] = reward_[row];
    out.done[i] = done_[row];
  }
}

void ReplayBuffer::truncate(std::size_t fill) {
  // Until the buffer is first full, rows are appended: next_ == size_.
  if (fill > size_ || next_ != size_ % capacity_ || size_ == capacity_) {
    throw std::logic_error("ReplayBuffer::truncate: " + std::to_string(fill) + " of " +
                           std::to_string(size_) + " rows, with the buffer " +
                           (size_ == capacity_ ? "full" : "not appended to since"));
  }
  size_ = fill;
  next_ = fill;
}

void ReplayBuffer::save(std::ostream& out) const {
  const std::uint64_t header[6] = {0x43554156'52504C31ULL,  // "CUAVRPL1"
                                   capacity_,
                                   static_cast<std::uint64_t>(obs_dim_),
                                   static_cast<std::uint64_t>(extra_dim_),
                                   static_cast<std::uint64_t>(num_actions_),
                                   (static_cast<std::uint64_t>(next_) << 32U) | size_};
  out.write(reinterpret_cast<const char*>(header), sizeof header);
  write_rows(out, obs_, size_, obs_dim_);
  write_rows(out, extra_, size_, extra_dim_);
  write_rows(out, next_obs_, size_, obs_dim_);
  write_rows(out, next_extra_, size_, extra_dim_);
  write_rows(out, reward_, size_, 1);
  write_rows(out, done_, size_, 1);
  write_rows(out, mask_, size_, num_actions_);
  write_rows(out, next_mask_, size_, num_actions_);
  write_rows(out, action_, size_, 1);
}

void ReplayBuffer::load(std::istream& in) {
  std::uint64_t header[6] = {};
  in.read(reinterpret_cast<char*>(header), sizeof header);
  if (!in || header[0] != 0x43554156'52504C31ULL) {
    throw std::runtime_error("replay buffer: not a replay buffer checkpoint");
  }
  if (header[1] != capacity_ || header[2] != static_cast<std::uint64_t>(obs_dim_) ||
      header[3] != static_cast<std::uint64_t>(extra_dim_) ||
      header[4] != static_cast<std::uint64_t>(num_actions_)) {
    throw std::runtime_error("replay buffer: checkpoint shape does not match this buffer");
  }
  const auto next = static_cast<std::size_t>(header[5] >> 32U);
  const auto size = static_cast<std::size_t>(header[5] & 0xFFFFFFFFULL);
  if (size > capacity_ || next >= capacity_) {
    throw std::runtime_error("replay buffer: checkpoint has an impossible fill level");
  }
  next_ = next;
  size_ = size;
  read_rows(in, obs_, size_, obs_dim_);
  read_rows(in, extra_, size_, extra_dim_);
  read_rows(in, next_obs_, size_, obs_dim_);
  read_rows(in, next_extra_, size_, extra_dim_);
  read_rows(in, reward_, size_, 1);
  read_rows(in, done_, size_, 1);
  read_rows(in, mask_, size_, num_actions_);
  read_rows(in, next_mask_, size_, num_actions_);
  read_rows(in, action_, size_, 1);
  if (!in) throw std::runtime_error("replay buffer: checkpoint is truncated");
}

}  // namespace couav::rl
