// The fleet simulator's core: it owns the world and the simulation clock of a run (training
// episodes, then evaluation rounds), turns the world into per-station observations, takes the
// stations' actions, counts a silent station's missed decisions (its deciding UAVs return),
// hands the satellite sync's news to the link and merges its deliveries. No middleware here:
// services/fleet_sim/src/fleet_sim_node.cpp moves these values over DDS in lockstep.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/world/world.hpp"

namespace couav::fleet_sim {

/// What to run: a method's training episodes, then its evaluation rounds on unseen scenarios.
struct RunSpec {
  std::string run_id = "run";
  std::string method = "couav-pro";
  int train_episodes = 0;  // 0 for planners, which do not learn
  int eval_episodes = 1;
  std::uint64_t seed = 1;       // scenario seeds: couav::agents::training_seed / evaluation_seed
  std::uint64_t eval_seed = 0;  // of the evaluation scenarios; 0: `seed`
};

enum class Phase : std::uint8_t { kTrain = 0, kEval = 1 };
std::string to_string(Phase phase);

/// The participant that acts for station g: g itself, or the central agent (kCentral) that
/// acts for every station of a centralised method.
inline constexpr int kCentral = -1;

/// One station's part of the world at the current step (what the Observation topic carries).
struct StationView {
  int station = 0;
  const world::StationObservation* observation = nullptr;
  std::vector<double> previous_rewards;  // per own UAV: its reward in the step just played
};

/// Numbers a run adds to the world's RoundMetrics.
struct RunCounters {
  int missed_steps = 0;      // station-steps in which an expected participant did not answer
  int missed_decisions = 0;  // decisions taken for it (its deciding UAVs sent home)
  // Live mode (world.wall_clock_speedup > 0): decisions that came after their step was over
  // (dropped; the step had counted them missed), and steps whose work outlasted their period.
  int late_decisions = 0;
  int overrun_steps = 0;
  int late_link_responses = 0;  // the link's answers that came after their episode (dropped)
  int link_messages = 0;        // satellite messages (uplinks + downlinks) the link reported
  double link_bytes = 0.0;
  double link_cost = 0.0;
  int link_lost = 0;
  // The decay gap of paper §V-C, measured: per station and sync interval of T0 steps,
  // exp(-lambda n) with n the steps in which it heard (by encounter) from no other station.
  double decay_gap_sum = 0.0;
  int decay_intervals = 0;
  std::vector<int> steps_without_contact;  // per station, in the current interval
  long pair_contacts = 0;                  // (station, other station, step) with news
  long pair_steps = 0;
};

class FleetSim {
 public:
  FleetSim(const config::Config& cfg, RunSpec spec);

  [[nodiscard]] const RunSpec& spec() const { return spec_; }
  [[nodiscard]] bool centralised() const { return !distributed_; }
  /// The participants whose actions a step waits for: stations 0..3, or {kCentral}.
  [[nodiscard]] const std::vector<int>& participants() const { return participants_; }
  /// The participants of a run of `method` (a name methods::method_info knows) under `cfg`.
  [[nodiscard]] static std::vector<int> participants_of(const std::string& method,
                                                        const config::Config& cfg);

  /// True once every episode of the run has been played.
  [[nodiscard]] bool finished() const;
  /// Starts the next episode (training first, then evaluation) on its scenario.
  void begin_episode();
  /// Abandons the episode in progress (a participant was lost, docs/RELIABILITY.md) and starts
  /// it again from its first step, on the same scenario, as its next attempt: nothing of the
  /// abandoned attempt stays (world, counters, submissions).
  void replay_episode();
  /// A run taken up after fleet_sim itself was lost (docs/RELIABILITY.md): `episode` of `phase`
  /// begun as `attempt`, as if the episodes before it had been played. Throws
  /// std::invalid_argument for an episode the run does not have.
  void resume_at(Phase phase, int episode, std::uint32_t attempt);
  [[nodiscard]] int episode() const { return episode_; }  // index within its phase
  /// The episode's attempt: 0, one more at each replay_episode().
  [[nodiscard]] std::uint32_t attempt() const { return attempt_; }
  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] std::uint64_t scenario_seed() const { return scenario_seed_; }
  [[nodiscard]] const world::World& world() const { return world_; }
  [[nodiscard]] int step() const { return world_.step_index(); }
  [[nodiscard]] bool episode_done() const { return world_.done(); }

  /// The news the stations send over the satellite at this step (empty when no sync is due).
  [[nodiscard]] std::vector<world::StationNews> uplinks() const;
  /// The link's deliveries due at this step, and what the link counted for them.
  void deliver(std::span<const world::NewsDelivery> deliveries, int messages, double bytes,
               double cost, int lost);
  /// Whether this step must be exchanged with the link, given whether the link said after the
  /// last exchange that it is idle (simulated time, nothing in flight). Not when it is idle and
  /// there is nothing to send: its answer could only be empty (then deliver({}, 0, 0, 0, 0)).
  /// Always at step 0, which starts the link's round.
  [[nodiscard]] bool link_exchange_needed(bool link_idle) const;

  /// Station g's observation of this step, with its UAVs' rewards of the previous step.
  [[nodiscard]] StationView view(int station) const;
  /// The whole world for the central agent, and every UAV's reward of the previous step.
  [[nodiscard]] std::string global_state() const { return world_.save_state(); }
  [[nodiscard]] const std::vector<double>& previous_rewards() const { return last_rewards_; }

  /// The actions of one participant for this step. Throws std::invalid_argument naming the
  /// field when an action is not for a deciding UAV of that participant or is repeated, or
  /// breaks the world's rule with what the step already holds (World::check_actions: a masked
  /// choice, a task given twice in one decision domain); a second submission of the same
  /// participant in one step is rejected too. A refused submission changes nothing.
  void submit(int participant, std::span<const world::Action> actions);
  [[nodiscard]] bool has_submitted(int participant) const;
  /// The participant did not answer in time: its deciding UAVs return home, the miss is counted.
  void miss(int participant);
  /// Live mode: an answer of `decisions` decisions came after its step (it was dropped).
  void note_late(int decisions) { counters_.late_decisions += decisions; }
  /// Live mode: the step's work outlasted its wall-clock period.
  void note_overrun() { ++counters_.overrun_steps; }
  /// Live mode: a LinkResponse of an episode that is over came (its news was dropped).
  void note_late_link_response() { ++counters_.late_link_responses; }
  /// Applies every participant's actions (all must be in or missed) and advances one step.
  world::StepResult advance();

  /// The round's metrics, with the run's counters (once episode_done()).
  [[nodiscard]] std::vector<std::pair<std::string, double>> episode_metrics() const;
  [[nodiscard]] const RunCounters& counters() const { return counters_; }

 private:
  [[nodiscard]] std::vector<int> deciding_of(int participant) const;
  void count_contacts();
  void start_attempt();  // the episode's scenario and world, counters and submissions cleared

  config::Config cfg_;
  RunSpec spec_;
  bool distributed_ = false;
  std::vector<int> participants_;
  world::World world_;
  Phase phase_ = Phase::kTrain;
  int episode_ = -1;
  std::uint32_t attempt_ = 0;
  bool started_ = false;
  std::uint64_t scenario_seed_ = 0;
  std::vector<double> last_rewards_;                                  // per UAV
  std::vector<std::optional<std::vector<world::Action>>> submitted_;  // per participant slot
  RunCounters counters_;
};

}  // namespace couav::fleet_sim
