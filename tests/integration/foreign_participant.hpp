// A participant of the test on a run's DDS domain that is none of the run's services: writers
// on the real topics with the real QoS profiles, publishing malformed samples of every type the
// services read. It reads the observations fleet_sim publishes and answers each with a burst
// stamped with the run's clock where a stamp gets a sample past the filters to the checks of
// its fields (out-of-range ids and task indices, inconsistent sizes, NaN and inf), and with
// stamps that do not follow the clock (another run, skipped or replayed steps and episodes).
// Every sample it writes is malformed whatever the timing: none may change a run.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/transport/dds.hpp"

namespace couav::test {

class ForeignParticipant {
 public:
  /// `centralised`: the run has a central agent (GlobalObservation) instead of station agents
  /// (an Observation topic per station).
  ForeignParticipant(std::uint32_t domain, bool centralised, const config::Config& cfg);
  ~ForeignParticipant();
  ForeignParticipant(const ForeignParticipant&) = delete;
  ForeignParticipant& operator=(const ForeignParticipant&) = delete;

  /// Waits until each of its writers and readers matched the services' (false on timeout).
  [[nodiscard]] bool wait_for_services(std::chrono::milliseconds timeout);
  /// Publishes malformed samples on the three metrics topics; true once the collector has
  /// acknowledged every one.
  [[nodiscard]] bool publish_metrics(std::chrono::milliseconds timeout);
  /// Answers every observation fleet_sim publishes with a burst, on a thread of its own.
  void start();
  void stop();
  /// Bursts published so far.
  [[nodiscard]] std::uint64_t bursts() const { return bursts_; }
  /// The observation topic it attacks for the run's participant `index` (station `index`, or
  /// the central agent).
  [[nodiscard]] std::string observation_topic(std::size_t index) const;
  /// The Actions topic it attacks: station 1's, or the central agent's.
  [[nodiscard]] std::string actions_topic() const;
  /// The training metrics topic it attacks, of the same station.
  [[nodiscard]] std::string training_topic() const;

  /// The (run, phase, episode, step) of a lockstep sample.
  struct Stamp {
    std::string run_id;
    std::uint8_t phase = 0;
    std::uint32_t episode = 0;
    std::int32_t step = 0;
  };

 private:
  void loop();
  void attack_observation(int station, const msg::Observation& real);
  void attack_global(const msg::GlobalObservation& real);
  void attack_actions(const Stamp& now);
  void attack_link(const Stamp& next);

  bool centralised_;
  int tasks_;
  int uavs_per_station_;
  transport::Participant participant_;
  std::vector<std::unique_ptr<transport::Reader<msg::Observation>>> observation_readers_;
  std::vector<std::unique_ptr<transport::Writer<msg::Observation>>> observation_writers_;
  std::optional<transport::Reader<msg::GlobalObservation>> global_reader_;
  std::optional<transport::Writer<msg::GlobalObservation>> global_writer_;
  transport::Writer<msg::Actions> actions_writer_;
  transport::Writer<msg::LinkRequest> request_writer_;
  transport::Writer<msg::LinkResponse> response_writer_;
  transport::Writer<msg::EpisodeMetrics> episode_writer_;
  transport::Writer<msg::TrainingMetrics> training_writer_;
  transport::Writer<msg::LinkMetrics> link_metrics_writer_;
  std::vector<std::optional<msg::Observation>> latest_;  // per station, the last real one
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> bursts_{0};
  std::thread thread_;
};

}  // namespace couav::test
