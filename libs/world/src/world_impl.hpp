// World::Impl, the state of one round, shared by the world's sources (private to couav::world).
// world.cpp holds the time-stepped dynamics (reset, masks, actions, flight, encounters),
// world_sharing.cpp the satellite syncs and the news of an external link, world_state.cpp the
// byte image of save_state()/load_state(), world_metrics.cpp the round's metrics.
//
// The member functions declared `inline` are defined in the one source that calls them. The
// step's hot path (step_once, advance, build_observations, fill_mask, ...) thus stays in one
// translation unit and is inlined there as when the whole of Impl was written inside its class
// (the build has no LTO; bench/callgrind_gate.py counts the instructions). Only the functions
// declared without `inline` are called across sources.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/model/communication.hpp"
#include "couav/world/costs.hpp"
#include "couav/world/feasibility.hpp"
#include "couav/world/metrics.hpp"
#include "couav/world/scenario.hpp"
#include "couav/world/world.hpp"

namespace couav::world {

// Slack for floating-point comparisons of energies (J), times (s) and bytes.
inline constexpr double kSlack = kFeasibilitySlack;

inline bool is_airborne(UavPhase phase) {
  return phase == UavPhase::kIdle || phase == UavPhase::kFlyingToTask ||
         phase == UavPhase::kCollecting || phase == UavPhase::kReturning;
}

struct World::Impl {
  config::Config cfg;
  WorldOptions options;
  Scenario scenario;
  std::unique_ptr<CostModel> costs;
  double encounter_range_m = 0.0;

  std::vector<UavState> uavs;
  std::vector<int> collector;      // per task: UAV that collected it, -1
  std::vector<int> collecting_by;  // per task: UAV collecting it now, -1
  std::vector<double> fraction;    // per task: CR_m, the onboard fraction processed
  std::vector<StationKnowledge> knowledge;
  std::vector<StationObservation> observations;
  std::vector<std::uint8_t> in_range;     // [uav * n + uav] at the previous step
  std::vector<std::uint32_t> claim_bits;  // per task, see update_claims()

  int step = 0;
  double time = 0.0;
  int tasks_collected = 0;
  double total_reward = 0.0;
  int duplicate_visits = 0;
  int encounters = 0;
  int satellite_messages = 0;
  double satellite_bytes = 0.0;
  int decisions = 0;
  std::vector<double> step_rewards;
  std::vector<double> uav_step_rewards;

  Impl(const config::Config& c, WorldOptions o) : cfg(c), options(o) {
    encounter_range_m = model::u2u_range_m(cfg.comm);
  }

  [[nodiscard]] int num_stations() const { return static_cast<int>(scenario.stations.size()); }
  [[nodiscard]] int num_tasks() const { return scenario.num_tasks(); }
  [[nodiscard]] double horizon() const { return cfg.world.max_steps * cfg.world.dt_s; }
  [[nodiscard]] Vec3 cruise_point(int task) const {
    const Vec3& p = scenario.tasks[static_cast<std::size_t>(task)].position;
    return {p.x(), p.y(), cfg.world.z_max_m};
  }

  [[nodiscard]] bool done() const {
    if (step >= cfg.world.max_steps) return true;
    return std::all_of(uavs.begin(), uavs.end(),
                       [](const UavState& u) { return u.phase == UavPhase::kLanded; });
  }

  [[nodiscard]] bool sync_due() const {
    if (options.information == InformationMode::kGlobal) return true;
    return options.information == InformationMode::kShared && step > 0 &&
           step % cfg.sharing.sync_interval_steps == 0;
  }

  // --- world.cpp: the dynamics ---------------------------------------------------------------

  inline void reset(Scenario s);
  inline void update_claims();
  [[nodiscard]] inline bool claimed_by_domain(int task, int station) const;
  inline void merge(int from, int to);
  inline void detect_encounters();
  inline void fill_mask(const UavState& uav, std::vector<std::uint8_t>& mask) const;
  // Every station's observation and masks as of now (also after news and a loaded state).
  void build_observations();
  inline const std::vector<std::uint8_t>& mask_of(int uav) const;
  inline void check_actions(std::span<const Action> actions) const;
  inline void apply(const Action& action);
  static inline void start_leg(UavState& uav, double length);
  inline Vec3 leg_end(const UavState& uav) const;
  inline void update_leg_position(UavState& uav) const;
  inline void spend_flight(UavState& uav, double energy, double seconds);
  inline void arrive(UavState& uav);
  inline void finish_collection(UavState& uav);
  inline void advance(UavState& uav);
  inline StepResult step_once(std::span<const Action> actions);

  // --- world_sharing.cpp: satellite syncs and an external link's news ------------------------

  [[nodiscard]] inline double knowledge_payload_bytes() const;
  // Every station learns everything: called by the dynamics at reset and at sync steps.
  void share_globally();
  [[nodiscard]] inline std::vector<StationNews> news() const;
  inline void check_reports(const StationNews& news, const std::string& where) const;
  inline void receive(std::span<const NewsDelivery> deliveries);

  // --- world_state.cpp and world_metrics.cpp -------------------------------------------------

  [[nodiscard]] inline std::string save_state() const;
  inline void load_state(std::string_view state, std::string_view what);
  [[nodiscard]] inline RoundMetrics metrics() const;
};

}  // namespace couav::world
