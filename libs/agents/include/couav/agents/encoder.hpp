// Observation and action encoding of one UAV's decision for the learning agents
// (docs/LEARNING.md). The network sees the deciding UAV and K candidate tasks, the K feasible
// tasks cheapest to reach and collect; the action is a candidate slot, or "return" (offered
// only when no task is feasible). The sizes do not depend on |Tk|, so one trained network
// serves 110, 150 and 170 tasks.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/world/costs.hpp"
#include "couav/world/policy.hpp"

namespace couav::agents {

inline constexpr int kUavFeatures = 10;
inline constexpr int kSlotFeatures = 16;

class DecisionEncoder {
 public:
  DecisionEncoder(const config::Config& cfg, int candidates);

  [[nodiscard]] int obs_dim() const { return kUavFeatures + candidates_ * kSlotFeatures; }
  [[nodiscard]] int num_actions() const { return candidates_ + 1; }
  [[nodiscard]] int return_action() const { return candidates_; }
  [[nodiscard]] int candidates() const { return candidates_; }

  /// Encodes the decision of obs.deciding_uavs[index]. `taken` lists tasks already handed out
  /// in this step (they are not offered). Writes features [obs_dim], mask [num_actions] and the
  /// task behind each slot [candidates] (-1 for an empty slot).
  void encode(const world::Scenario& scenario, const world::CostModel& costs,
              const world::StationObservation& obs, std::size_t index,
              const world::StepClaims& taken, std::span<float> features,
              std::span<std::uint8_t> mask, std::span<int> slot_task) const;

 private:
  config::Config cfg_;
  int candidates_;
  double horizon_s_;
  mutable std::vector<std::pair<double, int>> ranked_;  // scratch: (energy, task)
  mutable std::vector<std::pair<double, int>> held_;    // scratch: probably another's
};

}  // namespace couav::agents
