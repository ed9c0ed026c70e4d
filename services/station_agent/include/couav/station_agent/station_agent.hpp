// The station agent's core: one ground station's agent of a distributed method (CoUAV-Pro,
// MASAC), or the central agent of a centralised one (SAC, DQN, GA, ALNS, greedy, RND). It turns
// the simulator's observations into actions and learns from the rewards that come with the next
// observation. No middleware here: station_agent_node.cpp moves these values over DDS.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "couav/agents/learner.hpp"
#include "couav/config/config.hpp"
#include "couav/world/costs.hpp"
#include "couav/world/scenario.hpp"
#include "couav/world/world.hpp"

namespace couav::station_agent {

inline constexpr int kCentral = -1;

/// A station's observation as the Observation topic carries it.
struct ObservationData {
  std::string run_id;
  int episode = 0;
  std::uint32_t attempt = 0;  // the episode's, one more at each replay after a fault
  bool training = false;
  int step = 0;
  double time_s = 0.0;
  int station = 0;
  std::uint64_t scenario_seed = 0;
  int num_tasks = 0;
  std::vector<world::UavState> uavs;   // the station's own UAVs, by id
  world::StationKnowledge knowledge;   // its uavs stay empty: `heard` carries them
  std::vector<world::HeardUav> heard;  // other stations' UAVs as heard, only the heard ones
  std::vector<int> deciding_uavs;
  std::vector<std::vector<std::uint8_t>> masks;  // per deciding UAV, num_tasks + 1 entries
  std::vector<double> previous_rewards;          // per own UAV, in the step just played
  bool done = false;
};

/// The world as the GlobalObservation topic carries it to the central agent.
struct GlobalObservationData {
  std::string run_id;
  int episode = 0;
  std::uint32_t attempt = 0;
  bool training = false;
  int step = 0;
  std::uint64_t scenario_seed = 0;
  std::string world_state;               // world::World::save_state()
  std::vector<double> previous_rewards;  // per UAV
  bool done = false;
};

class StationAgent {
 public:
  /// `station` 0..3 for a distributed method, kCentral for a centralised one; throws
  /// std::invalid_argument when they do not fit the method.
  StationAgent(const config::Config& cfg, const std::string& method, int station,
               std::uint64_t seed);
  ~StationAgent();
  StationAgent(const StationAgent&) = delete;
  StationAgent& operator=(const StationAgent&) = delete;

  [[nodiscard]] const std::string& method() const { return method_; }
  [[nodiscard]] int station() const { return station_; }
  [[nodiscard]] bool centralised() const { return station_ == kCentral; }

  /// Actions of this station's deciding UAVs (none once done). Throws std::invalid_argument
  /// naming the field if the observation does not fit (another station, sizes, ranges, values
  /// that are not finite) or does not follow the run's clock: within an episode the steps
  /// follow one another from 0; a run's next episode starts after its last one has ended, and
  /// another run starts at step 0 of its episode 0. A rejected observation changes nothing (an
  /// agent that joins a run late waits for the next run).
  std::vector<world::Action> on_observation(const ObservationData& obs);
  /// Actions of every deciding UAV, from the central agent's replica of the world; the same
  /// rules, and world_state must be a state of the observation's step.
  std::vector<world::Action> on_global_observation(const GlobalObservationData& obs);

  /// The learner (nullptr for a planner): statistics, checkpoints.
  [[nodiscard]] agents::Learner* learner() const;
  /// Forces evaluation (greedy actions, no learning) regardless of the run's phase.
  void set_evaluation_only(bool on) { evaluation_only_ = on; }
  [[nodiscard]] bool evaluation_only() const { return evaluation_only_; }
  /// Episodes whose end this agent has seen (done observations).
  [[nodiscard]] int episodes_seen() const { return episodes_seen_; }

  /// Replays (docs/RELIABILITY.md): with this on, the agent keeps its learner's state at the
  /// start of each round (Learner::checkpoint, in memory), and a later attempt of the round in
  /// progress or of the last one begun (an episode fleet_sim plays again after a fault) takes
  /// it back before it begins. Off (the default, and the embedded system, where no service can
  /// be lost alone), a later attempt is refused like any round out of order.
  void keep_round_starts(bool on);
  /// Where a run stands for this agent, to carry over a restart: the last round it saw end.
  struct Resume {
    std::string run_id;
    bool training = false;
    int episode = 0;
  };
  [[nodiscard]] std::optional<Resume> last_round_ended() const;
  /// After a restart (its learner restored from the checkpoint written at the end of `last`):
  /// the next round this agent takes is any later round of `last`'s run, at its step 0.
  void resume_after(const Resume& last);

 private:
  /// The episode an observation belongs to.
  struct RoundKey {
    std::string run_id;
    bool training = false;
    int episode = 0;
    std::uint32_t attempt = 0;
    friend bool operator==(const RoundKey&, const RoundKey&) = default;
    [[nodiscard]] bool same_episode(const RoundKey& o) const {
      return run_id == o.run_id && training == o.training && episode == o.episode;
    }
  };
  enum class RoundStart : std::uint8_t {
    kContinues,  // the round in progress
    kBegins,     // the next round of the run, or a run's first
    kReplays,    // a later attempt of the round in progress or of the last one begun
  };
  /// Where an observation of `key` at `step` stands; std::invalid_argument naming
  /// `field`.step / .episode / .attempt if it is none of those.
  [[nodiscard]] RoundStart check_round(std::string_view field, const RoundKey& key, int step) const;
  /// Makes `key` the current round (after every check of its first observation passed); a
  /// replay first takes the learner back to its state at the round's start.
  void enter_round(const RoundKey& key, RoundStart start);

  config::Config cfg_;
  std::string method_;
  int station_;
  std::unique_ptr<world::Policy> policy_;
  agents::Learner* learner_ = nullptr;
  bool evaluation_only_ = false;
  int episodes_seen_ = 0;
  std::optional<RoundKey> round_;       // the round in progress (none between rounds)
  std::optional<RoundKey> last_round_;  // the last round begun, for the order of a run's rounds
  bool keep_round_starts_ = false;
  bool resumed_ = false;  // resume_after: the next round may be any later one of the run
  std::optional<std::string> round_start_;  // the learner at the last round's start (replays)
  int last_step_ = -1;
  std::optional<world::Scenario> scenario_;
  std::unique_ptr<world::CostModel> costs_;
  world::WorldOptions replica_options_;
  std::unique_ptr<world::World> replica_;  // central agent only
};

}  // namespace couav::station_agent
