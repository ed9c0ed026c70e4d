// The services' cores in lockstep in one thread, without DDS or gRPC: what crosses the
// Observation / GlobalObservation topics, built from the simulator's state as fleet_sim's node
// builds the IDL samples, and the satellite link's core exchanged step by step as
// satellite_link's node does with each LinkRequest. The middleware-free reference of the
// lockstep benchmark and of the tests.
#pragma once

#include <cstdint>
#include <utility>

#include "couav/config/config.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/station_agent/station_agent.hpp"

namespace couav::fleet_sim {

/// Station `station`'s observation of this step (the Observation topic's content).
station_agent::ObservationData observation_of(const FleetSim& sim, int station);
/// The central agent's observation of this step (the GlobalObservation topic's content).
station_agent::GlobalObservationData global_observation_of(const FleetSim& sim);

class LockstepLink {
 public:
  /// cfg.satellite in simulated mode (std::invalid_argument otherwise), seeded as the node.
  explicit LockstepLink(const config::Config& cfg);

  /// This step's uplinks broadcast, what is due at it delivered into `sim` with its counts; a
  /// new (phase, episode) starts the link's round with the node's seed. Returns whether the
  /// link is idle afterwards (nothing in flight): LinkResponse.idle.
  bool exchange(FleetSim& sim);

  [[nodiscard]] const satellite_link::SatelliteLink& link() const { return link_; }

 private:
  std::uint64_t seed_;
  satellite_link::SatelliteLink link_;
  std::pair<int, int> round_{-1, -1};
};

}  // namespace couav::fleet_sim
