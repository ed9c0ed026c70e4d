// The fleet simulator's conversions between the world's types and the DDS samples it writes
// (UavReport, News, the observations and a round's metrics) and the News the satellite link
// delivers back. Used by the node, and by the fuzz targets' seed writer (fuzz/).
#pragma once

#include <cstdint>

#include "couav/config/config.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/msg/couav.h"
#include "couav/world/world.hpp"

namespace couav::fleet_sim {

msg::News to_msg(const world::StationNews& n);
world::StationNews from_msg(const msg::News& m);

/// Stamps a lockstep sample with the run, phase, episode and step in progress.
template <class T>
void stamp(T& m, const FleetSim& sim) {
  m.run_id(sim.spec().run_id);
  m.episode(static_cast<std::uint32_t>(sim.episode()));
  m.attempt(sim.attempt());
  m.phase(static_cast<std::uint8_t>(sim.phase()));
  m.step(sim.step());
}

/// Station `station`'s observation of the step in progress, stamped.
msg::Observation observation_msg(const FleetSim& sim, int station);
/// The central agent's observation of the step in progress, stamped.
msg::GlobalObservation global_observation_msg(const FleetSim& sim);
/// The round's metrics, once it is done.
msg::EpisodeMetrics episode_metrics_msg(const FleetSim& sim, const config::Config& cfg);

}  // namespace couav::fleet_sim
