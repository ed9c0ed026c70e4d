// The records the metrics collector stores: plain structs, one per metrics topic. The DDS adapter
// converts samples to these; the core never sees middleware types. docs/METRICS.md gives each
// record's natural key and the exactly-once rule.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace couav::metrics_collector {

/// One named value. Names are snake_case, e.g. couav::world::metric_names() for rounds.
struct Metric {
  std::string name;
  double value = 0.0;

  friend bool operator==(const Metric&, const Metric&) = default;
};

/// Phases of a round.
inline constexpr const char* kTrainPhase = "train";
inline constexpr const char* kEvalPhase = "eval";

/// Metrics of one round (= episode) of one method, from the fleet simulator (and any a station
/// adds for the same round, e.g. "missed_decisions").
/// Key of each value: (run_id, method, scale, seed, phase, episode, metric name).
struct RoundRecord {
  std::string run_id;
  std::string method;      // e.g. "couav_pro", "masac", "greedy"
  int scale = 0;           // |Tk|, number of tasks
  std::uint64_t seed = 0;  // the run's seed
  int episode = 0;         // >= 0
  std::string phase;       // "train" or "eval"
  std::vector<Metric> metrics;
};

/// Learning statistics of one update (or one episode) of one learner.
/// Key of each value: (run_id, method, station, episode, step, metric name).
struct TrainingRecord {
  std::string run_id;
  std::string method;
  int station = -1;             // ground station, -1 for the central learner
  int episode = 0;              // >= 0
  int step = 0;                 // update counter (>= 0)
  std::vector<Metric> metrics;  // e.g. "critic_loss", "actor_loss", "alpha", "entropy"
};

/// What one direction of one station's satellite link carried during one simulated step
/// (counts are for that step, not cumulative). Key: (run_id, episode, step, direction, station).
struct LinkRecord {
  std::string run_id;
  int episode = 0;        // round the step belongs to (0 if the emulator counts steps globally)
  int step = 0;           // simulated step (>= 0)
  std::string direction;  // "uplink" (station -> satellite) or "downlink" (satellite -> station)
  int station = 0;        // >= 0
  std::uint64_t messages = 0;     // messages offered to the link in this step
  std::uint64_t bytes = 0;        // bytes of those messages
  double cost = 0.0;              // link cost (per byte + per message), in the config's cost unit
  std::uint64_t lost = 0;         // messages the link dropped
  std::vector<double> latency_s;  // one-way latency of each delivered message, seconds
  // The attempt of the episode (0, +1 at each replay after a fault): the store keeps one
  // attempt of each episode, the latest it has received.
  std::uint32_t attempt = 0;

  friend bool operator==(const LinkRecord&, const LinkRecord&) = default;
};

/// Something that happened to a run while it ran, for its provenance (a RunEvent,
/// docs/SERVICES.md "Provenance"). Key: (run_id, source, sequence).
struct EventRecord {
  std::string run_id;
  std::string source;  // the participant that wrote it
  std::uint32_t sequence = 0;
  std::string phase;  // "train" or "eval": where it took effect
  int episode = 0;
  int step = 0;
  std::string kind;  // one of service::kRunEventKinds
  std::string detail;
  std::vector<std::pair<std::string, std::string>> facts;  // names: letters, digits, . _ -

  friend bool operator==(const EventRecord&, const EventRecord&) = default;
};

}  // namespace couav::metrics_collector
