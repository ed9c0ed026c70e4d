// The time-stepped world of one round, as a multi-agent parallel environment: reset(seed) draws
// a scenario; every step each station receives an observation of its own UAVs, the task sites,
// what it knows of the allocation status, and an action mask for each of its UAVs that must
// decide now; step(actions) advances simulated time by dt. No middleware, no learning here.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/world/costs.hpp"
#include "couav/world/metrics.hpp"
#include "couav/world/scenario.hpp"

namespace couav::world {

enum class UavPhase : std::uint8_t {
  kAtDepot,  // on the ground before take-off, awaiting its first decision
  kIdle,     // airborne at a task it just finished, awaiting a decision
  kFlyingToTask,
  kCollecting,
  kReturning,
  kLanded,  // back at its station (or never took off): done for the round
};
std::string to_string(UavPhase phase);

struct UavState {
  int id = 0;
  int station = 0;
  UavPhase phase = UavPhase::kAtDepot;
  // Eigen leaves a vector uninitialised: zero, so that a UAV that has flown no leg yet carries
  // no stray bytes in its observations and saved states (the wire checks refused them under
  // ASan, where the stray bytes differ).
  Vec3 position = Vec3::Zero();
  int last_task = -1;             // task it is at (kIdle) or left from; -1 = depot
  int target_task = -1;           // task it flies to or collects
  Vec3 leg_start = Vec3::Zero();  // for position interpolation along the current leg
  double leg_length_m = 0.0;
  double remaining = 0.0;  // metres left of a leg, or seconds left of a collection
  double battery_flight_j = 0.0;
  double battery_process_j = 0.0;
  double processing_time_left_s = 0.0;
  double storage_free_bytes = 0.0;
  // Round statistics.
  double flight_energy_j = 0.0;
  double processing_energy_j = 0.0;
  double airborne_time_s = 0.0;
  double takeoff_time_s = -1.0;
  double landing_time_s = -1.0;
  int tasks_collected = 0;
};

/// Who learns of other stations' claims and collections, and how (paper §V-C, docs/LEARNING.md).
enum class InformationMode : std::uint8_t {
  kOwn,     // MASAC: own UAVs only (plus what a UAV sees on arrival at a collected task)
  kShared,  // CoUAV-Pro: own + U2U encounters + satellite sync every T0 steps (ideal link)
  kGlobal,  // centralised methods: everything, every step
};
std::string to_string(InformationMode mode);

/// Another station's UAV as a station last heard of it, by U2U encounter or satellite news:
/// `state` holds only what a report carries (reported()), as of `heard_step` (-1: never).
struct HeardUav {
  int heard_step = -1;
  UavState state;
};

/// What a report of a UAV carries, the fields WorldOptions::knowledge_bytes_per_uav bills: id,
/// station, phase, position, last and target task, flight and processing battery, free storage.
/// Every other field is zero.
UavState reported(const UavState& u);

/// What one station knows of the allocation status. Steps are the step at which the station
/// learned the fact (-1: not known); they feed the decay model of Algorithm 1.
struct StationKnowledge {
  std::vector<int> collected_since;  // per task
  std::vector<int> claimed_since;    // per task: claimed by a UAV of another station
  std::vector<int> last_heard_step;  // per station: last step this station got its news
  /// Per UAV of the fleet, by id: what the station last heard of another station's UAV (the
  /// state of its own UAVs is in the observation; their entries stay unheard). Heard steps are
  /// the step the report describes (the sending step of satellite news).
  std::vector<HeardUav> uavs;
};

/// One decision of one UAV: a task index in [0, |Tk|), or kReturn.
struct Action {
  int uav = 0;
  int choice = 0;
};

struct StationObservation {
  int station = 0;
  int step = 0;
  double time_s = 0.0;
  std::span<const UavState> own_uavs;  // this station's UAVs, ordered by id
  const StationKnowledge* knowledge = nullptr;
  std::vector<int> deciding_uavs;  // ids of own UAVs that must be given an action this step
  /// masks[i][m] for deciding_uavs[i]: 1 if task m is feasible; masks[i][|Tk|] is "return",
  /// always 1. A task is infeasible when the UAV cannot go, collect, wait one step and still
  /// fly home within battery and the round's horizon, when the data it would keep after
  /// onboard processing overflows storage, when the station knows it collected, or when one of
  /// the station's own UAVs already claims it (every UAV in kGlobal mode).
  std::vector<std::vector<std::uint8_t>> masks;
};

struct StepResult {
  std::vector<double> rewards;      // per station, Eq. (reward) summed over this step's collections
  std::vector<double> uav_rewards;  // the same terms per collecting UAV (for per-decision credit)
  bool done = false;
};

struct WorldOptions {
  InformationMode information = InformationMode::kGlobal;  // T0 is config.sharing
  double knowledge_bytes_per_task = 4.0;  // satellite payload model (status + step)
  double knowledge_bytes_per_uav = 40.0;  // position, battery, storage, phase
  /// Satellite syncs cross an external link (the satellite_link service): the world does not
  /// merge at sync steps by itself; the caller takes satellite_news() and hands the link's
  /// deliveries to receive_news(). Encounters stay inside the world (they are physics).
  bool external_satellite = false;
};

/// One station's news for a satellite sync: what it knows was collected (own and learned),
/// what its own UAVs claim now, and their reported states. payload_bytes is the size model of
/// WorldOptions.
struct StationNews {
  int from_station = 0;
  int sent_step = 0;
  std::vector<int> collected;
  std::vector<int> claimed;
  std::vector<UavState> uavs;  // reported() state of each of its own UAVs, by id
  double payload_bytes = 0.0;
};

/// A delivery of the satellite link: `news` reaches station `to_station` now.
struct NewsDelivery {
  int to_station = 0;
  StationNews news;
};

/// Values beyond any quantity of the model (metres, joules, seconds, bytes): a state that holds
/// one came from the wire, and its features would overflow a float.
inline constexpr double kMaxStateMagnitude = 1e15;

/// What makes `u` impossible in a world of `cfg` with `num_tasks` tasks ("" if nothing): a value
/// that is not finite or beyond kMaxStateMagnitude, a position (or leg start) outside the area
/// by more than the area's side or the altitude range, a task index outside [-1, num_tasks), a
/// UAV flying to or collecting no task, an idle UAV at no task site. The one rule for UAV
/// states from the wire: an Observation's (station_agent) and a world state's
/// (World::load_state).
std::string uav_state_problem(const UavState& u, const config::Config& cfg, int num_tasks);

class World {
 public:
  World(const config::Config& cfg, WorldOptions options);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  /// Starts a round on a fresh scenario drawn from `seed`.
  void reset(std::uint64_t seed);
  /// Starts a round on a given scenario (planners and tests).
  void reset(Scenario scenario);

  /// Applies one action per deciding UAV (all stations together) and advances by dt.
  /// Throws std::invalid_argument naming the UAV and choice if an action is missing, masked or
  /// duplicated; then nothing has changed.
  StepResult step(std::span<const Action> actions);
  /// The rule step() checks of its actions, for some of them (one participant's): each for a
  /// deciding UAV, once, with a choice in range that the UAV's mask allows, and no task given
  /// to two UAVs of one decision domain (a station; every UAV in kGlobal mode). Throws
  /// std::invalid_argument naming the UAV and the choice.
  void check_actions(std::span<const Action> actions) const;

  [[nodiscard]] const std::vector<StationObservation>& observations() const;
  [[nodiscard]] bool done() const;
  [[nodiscard]] int step_index() const;
  [[nodiscard]] double time_s() const;
  [[nodiscard]] const Scenario& scenario() const;
  [[nodiscard]] const CostModel& costs() const;
  [[nodiscard]] const config::Config& config() const;
  [[nodiscard]] const WorldOptions& options() const;
  [[nodiscard]] std::span<const UavState> uavs() const;
  /// -1 if not collected, else the UAV that collected it.
  [[nodiscard]] int collector_of(int task) const;
  /// Onboard fraction processed of a collected task (CR_m).
  [[nodiscard]] double processed_fraction(int task) const;
  [[nodiscard]] int return_action() const { return scenario().num_tasks(); }
  /// Horizon of the round in seconds (max_steps * dt).
  [[nodiscard]] double horizon_s() const;
  /// U2U range derived from the rate model (communication.hpp).
  [[nodiscard]] double encounter_range_m() const;
  /// Recomputes the action mask of `uav` as of now into `mask` (size |Tk| + 1), by the rules of
  /// StationObservation::masks. For planners that look ahead, and for benchmarks.
  void feasibility_mask(int uav, std::vector<std::uint8_t>& mask) const;
  /// The metrics of the round so far (final once done()).
  [[nodiscard]] RoundMetrics metrics() const;

  /// True if a UAV of station `a` and one of station `b` were within U2U range of each other at
  /// the last step (both airborne): the stations could exchange news by encounter.
  [[nodiscard]] bool stations_in_contact(int a, int b) const;

  /// True when the stations sync over the satellite at the current step: every T0 steps in
  /// shared mode (not at step 0), every step in global mode, never in own mode.
  [[nodiscard]] bool satellite_sync_due() const;
  /// Every station's news as of now, all taken before any is merged (so the result does not
  /// depend on the order of deliveries). For WorldOptions::external_satellite.
  [[nodiscard]] std::vector<StationNews> satellite_news() const;
  /// Merges the link's deliveries into the receivers' knowledge as a sync merges (learned now;
  /// last heard of the sender = the step it sent), then rebuilds the observations and masks.
  /// Throws std::invalid_argument naming the field of a delivery that does not fit the round.
  void receive_news(std::span<const NewsDelivery> deliveries);
  /// Counts satellite traffic handled outside (an external link's messages and bytes) in the
  /// round's metrics.
  void add_satellite_traffic(int messages, double bytes);

  /// The round's whole dynamic state (UAVs, tasks, knowledge, counters) as bytes; with the same
  /// scenario, load_state() on another World continues exactly as this one would. Centralised
  /// policies in other processes act on such a replica.
  [[nodiscard]] std::string save_state() const;
  /// Restores save_state() of a World on the same configuration and scenario (reset first);
  /// throws std::invalid_argument naming `what` if the bytes are malformed or do not fit.
  void load_state(std::string_view state, std::string_view what);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::world
