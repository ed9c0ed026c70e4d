#include "couav/agents/encoder.hpp"

#include <algorithm>
#include <cmath>

#include "couav/knowledge/decay.hpp"

namespace couav::agents {

DecisionEncoder::DecisionEncoder(const config::Config& cfg, int candidates)
    : cfg_(cfg), candidates_(candidates), horizon_s_(cfg.world.max_steps * cfg.world.dt_s) {}

void DecisionEncoder::encode(const world::Scenario& scenario, const world::CostModel& costs,
                             const world::StationObservation& obs, std::size_t index,
                             const world::StepClaims& taken, std::span<float> features,
                             std::span<std::uint8_t> mask, std::span<int> slot_task) const {
  const int uav_id = obs.deciding_uavs[index];
  const auto& uav = obs.own_uavs[static_cast<std::size_t>(uav_id) -
                                 static_cast<std::size_t>(obs.own_uavs.front().id)];
  const auto& world_mask = obs.masks[index];
  const auto& known = *obs.knowledge;
  const int tasks = scenario.num_tasks();
  const world::DecisionPoint from{uav.station,
                                  uav.phase == world::UavPhase::kAtDepot ? -1 : uav.last_task};
  const double area = cfg_.world.area_m;
  const double battery = cfg_.uav.battery_flight_j;

  // Candidates: feasible, not handed out this step, ranked by the energy to go and collect.
  // With sharing.claim_avoid_belief, tasks another station probably holds (a duplicate visit
  // costs a flight leg for nothing) wait behind the others and are offered only if none is left.
  ranked_.clear();
  held_.clear();
  int feasible = 0;
  int known_collected = 0;
  const double avoid = cfg_.sharing.claim_avoid_belief;
  for (int m = 0; m < tasks; ++m) {
    known_collected += known.collected_since[static_cast<std::size_t>(m)] >= 0 ? 1 : 0;
    if (world_mask[static_cast<std::size_t>(m)] == 0 || !taken.is_free(m, obs.station)) continue;
    ++feasible;
    const double energy =
        costs.flight_energy_j(costs.leg_distance_m(from, m)) + costs.collection_energy_j(m);
    const bool probably_held =
        avoid > 0.0 && knowledge::belief(known.claimed_since[static_cast<std::size_t>(m)], obs.step,
                                         cfg_.sharing.decay_lambda) >= avoid;
    (probably_held ? held_ : ranked_).emplace_back(energy, m);
  }
  if (ranked_.empty()) ranked_.swap(held_);
  const auto k = std::min<std::size_t>(ranked_.size(), static_cast<std::size_t>(candidates_));
  std::partial_sort(ranked_.begin(), ranked_.begin() + static_cast<std::ptrdiff_t>(k),
                    ranked_.end());

  std::fill(features.begin(), features.end(), 0.0F);
  std::fill(mask.begin(), mask.end(), 0);
  std::fill(slot_task.begin(), slot_task.end(), -1);
  float* f = features.data();
  f[0] = static_cast<float>(uav.battery_flight_j / battery);
  f[1] = static_cast<float>(uav.battery_process_j / std::max(cfg_.uav.battery_process_j, 1.0));
  f[2] = static_cast<float>(uav.storage_free_bytes / cfg_.uav.storage_bytes);
  f[3] = static_cast<float>(uav.processing_time_left_s / horizon_s_);
  f[4] = static_cast<float>(obs.time_s / horizon_s_);
  f[5] = static_cast<float>(uav.position.x() / area);
  f[6] = static_cast<float>(uav.position.y() / area);
  f[7] = uav.phase == world::UavPhase::kAtDepot ? 1.0F : 0.0F;
  f[8] = static_cast<float>(feasible) / static_cast<float>(tasks);
  f[9] = static_cast<float>(known_collected) / static_cast<float>(tasks);

  for (std::size_t s = 0; s < k; ++s) {
    const int m = ranked_[s].second;
    const auto& task = scenario.tasks[static_cast<std::size_t>(m)];
    const double go = costs.leg_distance_m(from, m);
    const double back = costs.return_distance_m(m, uav.station);
    const double energy = ranked_[s].first;
    const double p =
        costs.affordable_fraction(m, uav.id, uav.battery_process_j, uav.processing_time_left_s);
    const double value = task.priority * (1.0 + p);
    // Tasks around the candidate that the station still believes free: worth going there.
    int around = 0;
    for (int other = 0; other < tasks; ++other) {
      if (other == m || known.collected_since[static_cast<std::size_t>(other)] >= 0) continue;
      const auto d = scenario.tasks[static_cast<std::size_t>(other)].position - task.position;
      around += d.squaredNorm() < 150.0 * 150.0 ? 1 : 0;
    }
    float* slot = f + kUavFeatures + static_cast<std::ptrdiff_t>(s) * kSlotFeatures;
    slot[0] = 1.0F;
    slot[1] = static_cast<float>(go / area);
    slot[2] = static_cast<float>(energy / battery);
    slot[3] = static_cast<float>(back / area);
    slot[4] =
        static_cast<float>((uav.battery_flight_j - energy - costs.flight_energy_j(back)) / battery);
    slot[5] = static_cast<float>(costs.collection_time_s(m) / (10.0 * cfg_.world.dt_s));
    slot[6] = static_cast<float>(task.priority / cfg_.tasks.priority[0]);
    slot[7 + task.type] = 1.0F;
    slot[10] = static_cast<float>(task.size_bytes / cfg_.tasks.size_max_bytes[1]);
    slot[11] = static_cast<float>(p);
    slot[12] = static_cast<float>(value / (2.0 * cfg_.tasks.priority[0]));
    // Algorithm 1: another station's claim, trusted less the longer ago it was heard.
    slot[13] = static_cast<float>(knowledge::belief(
        known.claimed_since[static_cast<std::size_t>(m)], obs.step, cfg_.sharing.decay_lambda));
    slot[14] = static_cast<float>(around) / 10.0F;
    slot[15] = static_cast<float>(value / (energy / battery) / 100.0);
    mask[s] = 1;
    slot_task[s] = m;
  }
  if (k == 0) mask[static_cast<std::size_t>(candidates_)] = 1;  // return only when nothing else
}

}  // namespace couav::agents
