// The learning methods (docs/LEARNING.md) as world::Policy implementations:
//   CoUAV-Pro  one discrete SAC per station; shared information (encounters, satellite sync
//              every T0 with Algorithm 1's decay in between); at sync steps the critic also
//              takes the other agents' information and actions as last received; optional
//              parameter averaging over the satellite, its bytes counted.
//   MASAC      one discrete SAC per station, own information only.
//   SAC        one central discrete SAC for all 16 UAVs, global information.
//   DQN        one central DQN, global information.
// No torch here: the networks live in couav::rl behind a narrow interface.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/world/policy.hpp"

namespace couav::agents {

enum class Method : std::uint8_t { kCoUavPro, kMasac, kSac, kDqn };

std::string method_name(Method method);
/// "couav-pro", "masac", "sac", "dqn" (case-insensitive); throws std::invalid_argument.
Method parse_method(std::string_view name);
world::InformationMode information_of(Method method);

struct LearnerStats {
  std::uint64_t episodes = 0;     // training rounds completed
  std::uint64_t decisions = 0;    // all decisions taken (exploration schedules count these)
  std::uint64_t transitions = 0;  // transitions added to replay buffers
  std::uint64_t updates = 0;      // gradient updates (of all agents)
  double critic_loss_sum = 0.0;   // SAC critic loss or DQN loss, summed over updates
  double alpha = 0.0;             // mean temperature of the SAC agents (0 for DQN)
  std::uint64_t model_syncs = 0;  // parameter averagings (CoUAV-Pro)
  double model_sync_bytes = 0.0;  // their satellite payload: 4 uploads + 4 downloads
};

class Learner final : public world::Policy {
 public:
  /// `station` >= 0 makes a learner of one station only (CoUAV-Pro and MASAC), as a
  /// station_agent service runs it; it draws the same numbers as that station's part of a
  /// learner of all stations (-1). Throws std::invalid_argument for a centralised method.
  Learner(Method method, const config::Config& cfg, std::uint64_t seed, int station = -1);
  ~Learner() override;
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  [[nodiscard]] std::string name() const override;
  [[nodiscard]] world::InformationMode information() const override;
  void begin_round(const world::World& world, std::uint64_t seed) override;
  void act(const world::World& world, std::vector<world::Action>& actions) override;
  void after_step(const world::World& world, const world::StepResult& result) override;

  /// The same, without a World: for a station agent that rebuilds its observation from
  /// messages. Only the observations of the stations this learner serves are read.
  void begin_round(int num_uavs);
  void act(const world::Scenario& scenario, const world::CostModel& costs,
           std::span<const world::StationObservation> observations,
           std::vector<world::Action>& actions);
  void after_step(const world::StepResult& result);
  /// The station served, or -1 for all.
  [[nodiscard]] int station() const;

  /// Training: explore, store transitions, update. Evaluation: the most likely action.
  void set_training(bool training);
  [[nodiscard]] bool training() const;
  [[nodiscard]] Method method() const;
  [[nodiscard]] const LearnerStats& stats() const;

  /// Everything needed to continue training identically: networks, target networks,
  /// optimisers, temperatures, replay buffers, the RNG and the counters. Only between rounds.
  [[nodiscard]] std::string checkpoint() const;
  /// Restores a checkpoint() of the same method and configuration; `what` names the source in
  /// errors (a truncated, corrupt or mismatched checkpoint throws and changes nothing).
  void restore(std::string_view checkpoint, std::string_view what);
  /// The learner at a round's start, kept in memory so that a round played again after a fault
  /// starts from it (StationAgent::keep_round_starts): a checkpoint() whose replay buffers hold
  /// only their fill level while each has room for a whole round (nothing is overwritten before
  /// the rewind), the whole checkpoint once one has not. Only between rounds.
  [[nodiscard]] std::string round_start() const;
  /// Back to a round_start() of this learner, taken since no buffer was overwritten.
  void rewind(std::string_view round_start);
  /// Hash of the state that determines future behaviour (all network parameters, replay
  /// buffers, RNG, counters): equal fingerprints mean identical learners.
  [[nodiscard]] std::uint64_t fingerprint() const;
  /// checkpoint() written atomically to a file, and restore() from one.
  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::agents
