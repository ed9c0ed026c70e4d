#include "couav/fleet_sim/messages.hpp"

#include <cstdint>
#include <string>
#include <vector>

#include "couav/common/uav_report.hpp"

namespace couav::fleet_sim {

msg::News to_msg(const world::StationNews& n) {
  msg::News m;
  m.from_station(n.from_station);
  m.sent_step(n.sent_step);
  m.collected(std::vector<std::int32_t>(n.collected.begin(), n.collected.end()));
  m.claimed(std::vector<std::int32_t>(n.claimed.begin(), n.claimed.end()));
  for (const auto& u : n.uavs) m.uavs().push_back(common::to_msg(u));
  m.payload_bytes(n.payload_bytes);
  return m;
}

world::StationNews from_msg(const msg::News& m) {
  world::StationNews n;
  n.from_station = m.from_station();
  n.sent_step = m.sent_step();
  n.collected.assign(m.collected().begin(), m.collected().end());
  n.claimed.assign(m.claimed().begin(), m.claimed().end());
  for (std::size_t i = 0; i < m.uavs().size(); ++i) {
    n.uavs.push_back(common::from_msg(m.uavs()[i], "news.uavs[" + std::to_string(i) + "]"));
  }
  n.payload_bytes = m.payload_bytes();
  return n;
}

msg::Observation observation_msg(const FleetSim& sim, int station) {
  const StationView view = sim.view(station);
  const world::StationObservation& o = *view.observation;
  msg::Observation m;
  stamp(m, sim);
  m.time_s(o.time_s);
  m.station(station);
  m.scenario_seed(sim.scenario_seed());
  m.num_tasks(sim.world().scenario().num_tasks());
  for (const auto& u : o.own_uavs) m.uavs().push_back(common::to_msg(u));
  m.collected_since(std::vector<std::int32_t>(o.knowledge->collected_since.begin(),
                                              o.knowledge->collected_since.end()));
  m.claimed_since(std::vector<std::int32_t>(o.knowledge->claimed_since.begin(),
                                            o.knowledge->claimed_since.end()));
  m.last_heard_step(std::vector<std::int32_t>(o.knowledge->last_heard_step.begin(),
                                              o.knowledge->last_heard_step.end()));
  for (const world::HeardUav& h : o.knowledge->uavs) {
    if (h.heard_step < 0) continue;
    m.heard_uavs().push_back(common::to_msg(h.state));
    m.heard_steps().push_back(h.heard_step);
  }
  m.deciding_uavs(std::vector<std::int32_t>(o.deciding_uavs.begin(), o.deciding_uavs.end()));
  for (const auto& mask : o.masks) m.masks().insert(m.masks().end(), mask.begin(), mask.end());
  m.uav_rewards(view.previous_rewards);
  m.done(sim.episode_done());
  return m;
}

msg::GlobalObservation global_observation_msg(const FleetSim& sim) {
  msg::GlobalObservation g;
  stamp(g, sim);
  g.scenario_seed(sim.scenario_seed());
  const std::string state = sim.global_state();
  g.world_state(std::vector<std::uint8_t>(state.begin(), state.end()));
  g.uav_rewards(sim.previous_rewards());
  g.done(sim.episode_done());
  return g;
}

msg::EpisodeMetrics episode_metrics_msg(const FleetSim& sim, const config::Config& cfg) {
  msg::EpisodeMetrics m;
  m.run_id(sim.spec().run_id);
  m.method(sim.spec().method);
  m.scale(cfg.world.num_tasks);
  m.seed(sim.spec().seed);
  m.episode(static_cast<std::uint32_t>(sim.episode()));
  m.attempt(sim.attempt());
  m.phase(static_cast<std::uint8_t>(sim.phase()));
  for (const auto& [name, value] : sim.episode_metrics()) {
    msg::Metric metric;
    metric.name(name);
    metric.value(value);
    m.metrics().push_back(metric);
  }
  return m;
}

}  // namespace couav::fleet_sim
