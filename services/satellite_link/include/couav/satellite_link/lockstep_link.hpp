// The satellite link's core exchanged with the fleet simulator's core in one thread, step by
// step, as satellite_link's node does with each LinkRequest over DDS: the middleware-free
// reference of the lockstep benchmark and of the tests (no DDS, no gRPC here).
#pragma once

#include <cstdint>
#include <utility>

#include "couav/config/config.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/satellite_link/satellite_link.hpp"

namespace couav::satellite_link {

class LockstepLink {
 public:
  /// cfg.satellite in simulated mode (std::invalid_argument otherwise), seeded as the node.
  explicit LockstepLink(const config::Config& cfg);

  /// This step's uplinks broadcast, what is due at it delivered into `sim` with its counts; a
  /// new (phase, episode) starts the link's round with the node's seed. Returns whether the
  /// link is idle afterwards (nothing in flight): LinkResponse.idle.
  bool exchange(fleet_sim::FleetSim& sim);

  [[nodiscard]] const SatelliteLink& link() const { return link_; }

 private:
  std::uint64_t seed_;
  SatelliteLink link_;
  std::pair<int, int> round_{-1, -1};
};

}  // namespace couav::satellite_link
