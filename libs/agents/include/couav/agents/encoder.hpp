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

inline constexpr int kUavFeatures = 12;
inline constexpr int kSlotFeatures = 18;
/// CoUAV-Pro's critic-only input: per other station kStationExtras, per slot kSlotExtras.
inline constexpr int kStationExtras = 3;
inline constexpr int kSlotExtras = 2;

/// Which other UAVs the actor sees beside the deciding one: its own station's (the distributed
/// methods: a station observes its own UAVs), or also the other stations' as this station last
/// heard of them (the centralised methods, which the paper gives the global state; in global
/// mode every station hears every UAV at every step, over the satellite).
enum class FleetView : std::uint8_t { kOwnStation, kWholeFleet };

class DecisionEncoder {
 public:
  DecisionEncoder(const config::Config& cfg, int candidates, FleetView view);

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

  /// Size of CoUAV-Pro's critic-only input: kStationExtras per other station, then kSlotExtras
  /// per candidate slot (the slots' blocks last, in slot order).
  [[nodiscard]] int critic_extra_dim() const {
    return kStationExtras * (cfg_.world.num_stations - 1) + kSlotExtras * candidates_;
  }
  /// CoUAV-Pro's critic-only input for the decision of obs.deciding_uavs[index] whose slots hold
  /// `slot_task` (encode()'s): what the station last heard of the other stations' UAVs, each
  /// trusted with Algorithm 1's belief in a report that old, which its actor does not see.
  void encode_critic_extra(const world::Scenario& scenario, const world::StationObservation& obs,
                           std::size_t index, std::span<const int> slot_task,
                           std::span<float> extra) const;

  /// What the features are divided by: the configuration's maxima, or with rl.feature_scale =
  /// physical those of the default configuration (Table I) and 110 tasks; `tasks` 0 means the
  /// round's |Tk|.
  struct Scales {
    double area_m = 0.0, battery_flight_j = 0.0, battery_process_j = 0.0, storage_bytes = 0.0;
    double horizon_s = 0.0, step_s = 0.0, priority = 0.0, size_bytes = 0.0;
    int tasks = 0;
  };
  [[nodiscard]] const Scales& scales() const { return scales_; }

  /// A UAV the fleet features look at: where it decides next, its flight battery left as a
  /// share, whether it may still take a task, and how much it is trusted (1, or the belief in a
  /// report heard some steps ago).
  struct Peer {
    int station = 0;
    double x = 0.0, y = 0.0;
    double battery = 0.0;
    bool active = false;
    double weight = 1.0;
  };

 private:
  config::Config cfg_;
  int candidates_;
  FleetView view_;
  Scales scales_;
  mutable std::vector<Peer> peers_;                     // scratch
  mutable std::vector<std::pair<double, int>> ranked_;  // scratch: (energy, task)
  mutable std::vector<std::pair<double, int>> held_;    // scratch: probably another's
};

}  // namespace couav::agents
