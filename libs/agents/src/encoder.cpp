#include "couav/agents/encoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "couav/knowledge/decay.hpp"

namespace couav::agents {

namespace {

DecisionEncoder::Scales scales_of(const config::Config& cfg) {
  const bool physical = cfg.rl.feature_scale == config::FeatureScale::kPhysical;
  const config::Config table_i;
  const config::Config& c = physical ? table_i : cfg;
  DecisionEncoder::Scales s;
  s.area_m = c.world.area_m;
  s.battery_flight_j = c.uav.battery_flight_j;
  s.battery_process_j = std::max(c.uav.battery_process_j, 1.0);
  s.storage_bytes = c.uav.storage_bytes;
  s.horizon_s = c.world.max_steps * c.world.dt_s;
  s.step_s = c.world.dt_s;
  s.priority = c.tasks.priority[0];
  s.size_bytes = c.tasks.size_max_bytes[1];
  s.tasks = physical ? 110 : 0;
  return s;
}

}  // namespace

DecisionEncoder::DecisionEncoder(const config::Config& cfg, int candidates, FleetView view)
    : cfg_(cfg), candidates_(candidates), view_(view), scales_(scales_of(cfg)) {}

namespace {

using Scales = DecisionEncoder::Scales;

using Ranked = std::vector<std::pair<double, int>>;
using Peer = DecisionEncoder::Peer;

// Where `u` decides next (its depot, the task site it is at, or the task it flies to or
// collects) and its battery; a returning or landed UAV takes no more tasks.
Peer peer_of(const world::Scenario& scenario, const Scales& sc, const world::UavState& u,
             double weight) {
  Peer p;
  p.station = u.station;
  p.weight = weight;
  p.battery = u.battery_flight_j / sc.battery_flight_j;
  world::Vec3 at = u.position;
  switch (u.phase) {
    case world::UavPhase::kAtDepot:
      at = scenario.stations[static_cast<std::size_t>(u.station)].position;
      p.active = true;
      break;
    case world::UavPhase::kIdle: p.active = true; break;
    case world::UavPhase::kFlyingToTask:
    case world::UavPhase::kCollecting:
      at = scenario.tasks[static_cast<std::size_t>(u.target_task)].position;
      p.active = true;
      break;
    case world::UavPhase::kReturning:
    case world::UavPhase::kLanded: break;
  }
  p.x = at.x();
  p.y = at.y();
  return p;
}

// The other stations' UAVs that `known` has heard of, each trusted with 1 or, with `decay`, with
// Algorithm 1's belief in a report heard that many steps ago.
void add_heard(const world::Scenario& scenario, const config::Config& cfg, const Scales& sc,
               const world::StationKnowledge& known, int station, int step, bool decay,
               std::vector<Peer>& peers) {
  for (const world::HeardUav& h : known.uavs) {
    if (h.heard_step < 0 || h.state.station == station) continue;
    const double w = decay ? knowledge::belief(h.heard_step, step, cfg.sharing.decay_lambda) : 1.0;
    peers.push_back(peer_of(scenario, sc, h.state, w));
  }
}

// Of `peers` (of station `station` only, unless it is -1): the trusted share still taking
// tasks and their mean battery.
std::pair<double, double> fleet_summary(std::span<const Peer> peers, int station) {
  double all = 0.0;
  double active = 0.0;
  double battery = 0.0;
  for (const Peer& p : peers) {
    if (station >= 0 && p.station != station) continue;
    all += p.weight;
    if (!p.active) continue;
    active += p.weight;
    battery += p.weight * p.battery;
  }
  return {all > 0.0 ? active / all : 0.0, active > 0.0 ? battery / active : 0.0};
}

// Whether another UAV is better placed for the task at (tx, ty) than the deciding UAV at
// (sx, sy): the nearest one's margin (its distance minus ours, / the area, in [-1, 1]; 1 when
// there is none, blended towards 1 as it is trusted less), and the trusted count of UAVs nearer
// than ours / 4 (at most 1).
void write_fleet_slot(float* f, std::span<const Peer> peers, double sx, double sy, double tx,
                      double ty, double area) {
  const double own = std::hypot(tx - sx, ty - sy);
  double nearest = -1.0;
  double nearest_weight = 0.0;
  double nearer = 0.0;
  for (const Peer& p : peers) {
    if (!p.active) continue;
    const double d = std::hypot(tx - p.x, ty - p.y);
    if (nearest < 0.0 || d < nearest) {
      nearest = d;
      nearest_weight = p.weight;
    }
    if (d < own) nearer += p.weight;
  }
  const double margin =
      nearest < 0.0
          ? 1.0
          : nearest_weight * std::clamp((nearest - own) / area, -1.0, 1.0) + (1.0 - nearest_weight);
  f[0] = static_cast<float>(margin);
  f[1] = static_cast<float>(std::min(1.0, nearer / 4.0));
}

// The decision being encoded: the deciding UAV, what its station knows, where it decides from.
struct Decision {
  const world::Scenario& scenario;
  const world::CostModel& costs;
  const world::StationObservation& obs;
  const world::UavState& uav;
  const world::StationKnowledge& known;
  world::DecisionPoint from;
  int tasks = 0;
};

struct Counts {
  int feasible = 0;         // tasks the world's mask allows and nobody took this step
  int known_collected = 0;  // tasks the station knows were collected
};

// Candidates: feasible, not handed out this step, ranked by the energy to go and collect.
// With sharing.claim_avoid_belief, tasks another station probably holds (a duplicate visit
// costs a flight leg for nothing) wait behind the others and are offered only if none is left.
// Leaves (energy, task) in `ranked`, its first `k` sorted.
Counts rank_candidates(const config::Config& cfg, const Decision& d,
                       const std::vector<std::uint8_t>& world_mask, const world::StepClaims& taken,
                       int candidates, Ranked& ranked, Ranked& held, std::size_t& k) {
  const auto& costs = d.costs;
  const auto& known = d.known;
  ranked.clear();
  held.clear();
  Counts counts;
  const double avoid = cfg.sharing.claim_avoid_belief;
  for (int m = 0; m < d.tasks; ++m) {
    counts.known_collected += known.collected_since[static_cast<std::size_t>(m)] >= 0 ? 1 : 0;
    if (world_mask[static_cast<std::size_t>(m)] == 0 || !taken.is_free(m, d.obs.station)) continue;
    ++counts.feasible;
    const double energy =
        costs.flight_energy_j(costs.leg_distance_m(d.from, m)) + costs.collection_energy_j(m);
    const bool probably_held =
        avoid > 0.0 && knowledge::belief(known.claimed_since[static_cast<std::size_t>(m)],
                                         d.obs.step, cfg.sharing.decay_lambda) >= avoid;
    (probably_held ? held : ranked).emplace_back(energy, m);
  }
  if (ranked.empty()) ranked.swap(held);
  k = std::min<std::size_t>(ranked.size(), static_cast<std::size_t>(candidates));
  std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(k), ranked.end());
  return counts;
}

// The deciding UAV's features: budgets left, time, position, phase, and how many tasks are
// feasible and known collected.
void write_uav_features(float* f, const Scales& sc, const Decision& d, Counts counts) {
  const auto& uav = d.uav;
  const int tasks = sc.tasks > 0 ? sc.tasks : d.tasks;
  f[0] = static_cast<float>(uav.battery_flight_j / sc.battery_flight_j);
  f[1] = static_cast<float>(uav.battery_process_j / sc.battery_process_j);
  f[2] = static_cast<float>(uav.storage_free_bytes / sc.storage_bytes);
  f[3] = static_cast<float>(uav.processing_time_left_s / sc.horizon_s);
  f[4] = static_cast<float>(d.obs.time_s / sc.horizon_s);
  f[5] = static_cast<float>(uav.position.x() / sc.area_m);
  f[6] = static_cast<float>(uav.position.y() / sc.area_m);
  f[7] = uav.phase == world::UavPhase::kAtDepot ? 1.0F : 0.0F;
  f[8] = static_cast<float>(counts.feasible) / static_cast<float>(tasks);
  f[9] = static_cast<float>(counts.known_collected) / static_cast<float>(tasks);
}

// The deciding UAV's fleet features: of the other UAVs it sees, the share still taking tasks
// and their mean battery.
void write_fleet_features(float* f, std::span<const Peer> peers) {
  const auto [active, battery] = fleet_summary(peers, -1);
  f[10] = static_cast<float>(active);
  f[11] = static_cast<float>(battery);
}

// One candidate slot: task m, which costs `energy` to go and collect.
void write_slot(float* slot, const config::Config& cfg, const Scales& sc, const Decision& d, int m,
                double energy, std::span<const Peer> peers) {
  const auto& costs = d.costs;
  const auto& uav = d.uav;
  const auto& known = d.known;
  const double area = sc.area_m;
  const double battery = sc.battery_flight_j;
  const auto& task = d.scenario.tasks[static_cast<std::size_t>(m)];
  const double go = costs.leg_distance_m(d.from, m);
  const double back = costs.return_distance_m(m, uav.station);
  const double p =
      costs.affordable_fraction(m, uav.id, uav.battery_process_j, uav.processing_time_left_s);
  const double value = task.priority * (1.0 + p);
  // Tasks around the candidate that the station still believes free: worth going there.
  int around = 0;
  for (int other = 0; other < d.tasks; ++other) {
    if (other == m || known.collected_since[static_cast<std::size_t>(other)] >= 0) continue;
    const auto dist = d.scenario.tasks[static_cast<std::size_t>(other)].position - task.position;
    around += dist.squaredNorm() < 150.0 * 150.0 ? 1 : 0;
  }
  slot[0] = 1.0F;
  slot[1] = static_cast<float>(go / area);
  slot[2] = static_cast<float>(energy / battery);
  slot[3] = static_cast<float>(back / area);
  slot[4] =
      static_cast<float>((uav.battery_flight_j - energy - costs.flight_energy_j(back)) / battery);
  slot[5] = static_cast<float>(costs.collection_time_s(m) / (10.0 * sc.step_s));
  slot[6] = static_cast<float>(task.priority / sc.priority);
  slot[7 + task.type] = 1.0F;
  slot[10] = static_cast<float>(task.size_bytes / sc.size_bytes);
  slot[11] = static_cast<float>(p);
  slot[12] = static_cast<float>(value / (2.0 * sc.priority));
  // Algorithm 1: another station's claim, trusted less the longer ago it was heard.
  slot[13] = static_cast<float>(knowledge::belief(known.claimed_since[static_cast<std::size_t>(m)],
                                                  d.obs.step, cfg.sharing.decay_lambda));
  slot[14] = static_cast<float>(around) / 10.0F;
  slot[15] = static_cast<float>(value / (energy / battery) / 100.0);
  // 16, 17: is another UAV the decider sees better placed for this task?
  write_fleet_slot(slot + 16, peers, uav.position.x(), uav.position.y(), task.position.x(),
                   task.position.y(), area);
}

}  // namespace

void DecisionEncoder::encode(const world::Scenario& scenario, const world::CostModel& costs,
                             const world::StationObservation& obs, std::size_t index,
                             const world::StepClaims& taken, std::span<float> features,
                             std::span<std::uint8_t> mask, std::span<int> slot_task) const {
  const int uav_id = obs.deciding_uavs[index];
  const auto& uav = obs.own_uavs[static_cast<std::size_t>(uav_id) -
                                 static_cast<std::size_t>(obs.own_uavs.front().id)];
  const Decision d{scenario,
                   costs,
                   obs,
                   uav,
                   *obs.knowledge,
                   {uav.station, uav.phase == world::UavPhase::kAtDepot ? -1 : uav.last_task},
                   scenario.num_tasks()};
  std::size_t k = 0;
  const Counts counts =
      rank_candidates(cfg_, d, obs.masks[index], taken, candidates_, ranked_, held_, k);

  std::fill(features.begin(), features.end(), 0.0F);
  std::fill(mask.begin(), mask.end(), 0);
  std::fill(slot_task.begin(), slot_task.end(), -1);
  // The other UAVs the actor sees: its station's, and with the whole fleet's view every other
  // UAV as last heard of.
  peers_.clear();
  for (const world::UavState& other : obs.own_uavs) {
    if (other.id != uav.id) peers_.push_back(peer_of(scenario, scales_, other, 1.0));
  }
  if (view_ == FleetView::kWholeFleet) {
    add_heard(scenario, cfg_, scales_, d.known, obs.station, obs.step, false, peers_);
  }
  float* f = features.data();
  write_uav_features(f, scales_, d, counts);
  write_fleet_features(f, peers_);
  for (std::size_t s = 0; s < k; ++s) {
    const int m = ranked_[s].second;
    write_slot(f + kUavFeatures + static_cast<std::ptrdiff_t>(s) * kSlotFeatures, cfg_, scales_, d,
               m, ranked_[s].first, peers_);
    mask[s] = 1;
    slot_task[s] = m;
  }
  if (k == 0) mask[static_cast<std::size_t>(candidates_)] = 1;  // return only when nothing else
}

void DecisionEncoder::encode_critic_extra(const world::Scenario& scenario,
                                          const world::StationObservation& obs, std::size_t index,
                                          std::span<const int> slot_task,
                                          std::span<float> extra) const {
  const int uav_id = obs.deciding_uavs[index];
  const auto& uav = obs.own_uavs[static_cast<std::size_t>(uav_id) -
                                 static_cast<std::size_t>(obs.own_uavs.front().id)];
  std::fill(extra.begin(), extra.end(), 0.0F);
  peers_.clear();
  add_heard(scenario, cfg_, scales_, *obs.knowledge, obs.station, obs.step, true, peers_);
  // Per other station: the belief in its latest news, and as heard (trusted that much) the
  // share of its UAVs still taking tasks and their mean battery.
  float* f = extra.data();
  for (int h = 0; h < cfg_.world.num_stations; ++h) {
    if (h == obs.station) continue;
    const double w = knowledge::belief(obs.knowledge->last_heard_step[static_cast<std::size_t>(h)],
                                       obs.step, cfg_.sharing.decay_lambda);
    const auto [active, battery] = fleet_summary(peers_, h);
    f[0] = static_cast<float>(w);
    f[1] = static_cast<float>(w * active);
    f[2] = static_cast<float>(w * battery);
    f += kStationExtras;
  }
  // Per slot: is one of the other stations' UAVs, as heard, better placed for its task?
  for (std::size_t s = 0; s < slot_task.size(); ++s, f += kSlotExtras) {
    const int m = slot_task[s];
    if (m < 0) continue;
    const auto& task = scenario.tasks[static_cast<std::size_t>(m)];
    write_fleet_slot(f, peers_, uav.position.x(), uav.position.y(), task.position.x(),
                     task.position.y(), scales_.area_m);
  }
}

}  // namespace couav::agents
