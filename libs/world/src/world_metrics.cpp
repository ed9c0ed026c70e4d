// The metrics of a round so far (World::metrics, RoundMetrics of metrics.hpp), from the state of
// its UAVs and tasks: rewards, collection and completion, processing time and energy,
// utilisation, duplicate visits, encounters, satellite traffic and the §IV objective.
#include <algorithm>
#include <cstddef>

#include "couav/model/formulation.hpp"
#include "couav/world/world.hpp"
#include "world_impl.hpp"

namespace couav::world {

inline RoundMetrics World::Impl::metrics() const {
  RoundMetrics m;
  const double tasks = num_tasks();
  m.total_reward = total_reward;
  m.average_reward = total_reward / num_stations();
  m.tasks_collected = tasks_collected;
  m.collection_rate = tasks_collected / tasks;
  double first_takeoff = -1.0;
  double last_landing = -1.0;
  double energy = 0.0;
  double airborne = 0.0;
  double flight_energy = 0.0;
  double processing_energy = 0.0;
  for (const UavState& u : uavs) {
    energy += u.flight_energy_j + u.processing_energy_j;
    flight_energy += u.flight_energy_j;
    processing_energy += u.processing_energy_j;
    airborne += u.airborne_time_s;
    if (u.takeoff_time_s >= 0.0 && (first_takeoff < 0.0 || u.takeoff_time_s < first_takeoff)) {
      first_takeoff = u.takeoff_time_s;
    }
    const double end =
        u.landing_time_s >= 0.0 ? u.landing_time_s : (is_airborne(u.phase) ? time : -1.0);
    last_landing = std::max(last_landing, end);
  }
  double value = 0.0;
  for (std::size_t t = 0; t < collector.size(); ++t) {
    if (collector[t] < 0) continue;
    if (fraction[t] >= 1.0 - kSlack) ++m.tasks_completed;
    value +=
        model::task_value(scenario.tasks[t].priority, fraction[t], cfg.objective.value_exponent);
  }
  m.completion_rate = m.tasks_completed / tasks;
  m.processing_time_s = first_takeoff >= 0.0 ? last_landing - first_takeoff : 0.0;
  m.energy_per_uav_j = energy / scenario.num_uavs();
  m.uav_utilisation =
      m.processing_time_s > 0.0 ? airborne / (scenario.num_uavs() * m.processing_time_s) : 0.0;
  m.duplicate_visits = duplicate_visits;
  m.encounters = encounters;
  m.satellite_messages = satellite_messages;
  m.satellite_bytes = satellite_bytes;
  m.steps = step;
  m.decisions = decisions;
  m.objective = model::objective(value, flight_energy, processing_energy, cfg.objective.alpha,
                                 cfg.objective.beta);
  return m;
}

RoundMetrics World::metrics() const { return impl_->metrics(); }

}  // namespace couav::world
