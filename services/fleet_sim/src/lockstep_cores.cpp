#include "couav/fleet_sim/lockstep_cores.hpp"

#include <memory>
#include <stdexcept>
#include <vector>

#include "couav/util/rng.hpp"

namespace couav::fleet_sim {

using satellite_link::LinkStats;
using satellite_link::Outgoing;

station_agent::ObservationData observation_of(const FleetSim& sim, int station) {
  const auto view = sim.view(station);
  station_agent::ObservationData o;
  o.run_id = sim.spec().run_id;
  o.episode = sim.episode();
  o.attempt = sim.attempt();
  o.training = sim.phase() == Phase::kTrain;
  o.step = view.observation->step;
  o.time_s = view.observation->time_s;
  o.station = station;
  o.scenario_seed = sim.scenario_seed();
  o.num_tasks = sim.world().scenario().num_tasks();
  o.uavs.assign(view.observation->own_uavs.begin(), view.observation->own_uavs.end());
  o.knowledge = *view.observation->knowledge;
  // As the topic carries them: only the heard UAVs, apart from the per-task tables.
  o.knowledge.uavs.clear();
  for (const world::HeardUav& h : view.observation->knowledge->uavs) {
    if (h.heard_step >= 0) o.heard.push_back(h);
  }
  o.deciding_uavs = view.observation->deciding_uavs;
  o.masks = view.observation->masks;
  o.previous_rewards = view.previous_rewards;
  o.done = sim.episode_done();
  return o;
}

station_agent::GlobalObservationData global_observation_of(const FleetSim& sim) {
  station_agent::GlobalObservationData g;
  g.run_id = sim.spec().run_id;
  g.episode = sim.episode();
  g.attempt = sim.attempt();
  g.training = sim.phase() == Phase::kTrain;
  g.step = sim.step();
  g.scenario_seed = sim.scenario_seed();
  g.world_state = sim.global_state();
  g.previous_rewards = sim.previous_rewards();
  g.done = sim.episode_done();
  return g;
}

LockstepLink::LockstepLink(const config::Config& cfg) : seed_(cfg.seed), link_(cfg) {
  if (link_.mode() != config::LinkMode::kSimulated) {
    throw std::invalid_argument("LockstepLink: satellite.mode must be simulated");
  }
}

bool LockstepLink::exchange(FleetSim& sim) {
  const std::pair<int, int> key{static_cast<int>(sim.phase()), sim.episode()};
  if (key != round_) {
    // The node's seed of a round: the run's seed and (phase, episode).
    round_ = key;
    link_.begin_round(util::stream_seed(seed_, (static_cast<std::uint64_t>(key.first) << 32U) +
                                                   static_cast<std::uint64_t>(key.second)));
  }
  const LinkStats before = link_.stats();
  for (const auto& news : sim.uplinks()) {
    Outgoing out;
    out.sender = news.from_station;
    out.bytes = static_cast<std::uint64_t>(news.payload_bytes);
    out.payload = std::make_shared<const world::StationNews>(news);
    link_.broadcast(out, sim.step());
  }
  const auto copies = link_.collect(sim.step());
  const LinkStats& after = link_.stats();
  std::vector<world::NewsDelivery> deliveries;
  deliveries.reserve(copies.size());
  for (const auto& d : copies) {
    deliveries.push_back(
        {d.receiver, *std::static_pointer_cast<const world::StationNews>(d.payload)});
  }
  const auto messages = (after.uplink.submitted - before.uplink.submitted) +
                        (after.downlink.submitted - before.downlink.submitted);
  const auto bytes = (after.uplink.bytes_submitted - before.uplink.bytes_submitted) +
                     (after.downlink.bytes_submitted - before.downlink.bytes_submitted);
  sim.deliver(deliveries, static_cast<int>(messages), static_cast<double>(bytes),
              after.end_to_end.cost - before.end_to_end.cost,
              static_cast<int>(after.end_to_end.lost() - before.end_to_end.lost()));
  return !link_.next_delivery_step().has_value();
}

}  // namespace couav::fleet_sim
