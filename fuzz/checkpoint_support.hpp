// The checkpoint target's learners, shared with the seed writer (which writes their
// checkpoints as seeds). Apart from fuzz_support.hpp: only these two link the learners.
#pragma once

#include <cstdint>
#include <memory>

#include "couav/agents/learner.hpp"
#include "fuzz_support.hpp"

namespace couav::fuzz {

/// The checkpoint target's learners, one per method, built once: small networks and buffer, so
/// that a checkpoint is a few kilobytes. The low two bits of `selector` pick SAC, DQN, or
/// CoUAV-Pro's station 0 (3 is SAC again).
inline agents::Learner& checkpoint_learner(std::uint8_t selector) {
  static auto make = [](agents::Method method, int station) {
    config::Config cfg = small_config();
    cfg.rl.hidden_units = 8;
    cfg.rl.replay_capacity = 64;
    return std::make_unique<agents::Learner>(method, cfg, 1, station);
  };
  static const std::unique_ptr<agents::Learner> learners[3] = {make(agents::Method::kSac, -1),
                                                               make(agents::Method::kDqn, -1),
                                                               make(agents::Method::kCoUavPro, 0)};
  const unsigned which = selector & 3U;
  return *learners[which == 3 ? 0 : which];
}

/// Bit 2 of the checkpoint target's first byte: the rest is a payload to seal (1) or a file (0).
inline bool checkpoint_input_is_payload(std::uint8_t selector) { return (selector & 4U) != 0; }

}  // namespace couav::fuzz
