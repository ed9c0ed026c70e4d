// The satellite link emulator's core (docs/SATELLITE_LINK.md): plain C++, no
// middleware. Stations send messages up to the satellite, which relays one copy down to each
// receiver. Each direction of each station has its own channel (FIFO serialisation, latency,
// jitter, loss, outages, cost) and its own random stream, so a station's traffic does not
// depend on the order in which other stations send.
//
// Simulated mode: a message sent at step t (time t * dt) arrives at t * dt + delay and is
// delivered at the first step boundary at or after that (step t itself for a zero delay: the
// sync of step t happens before the stations act at t, as in the paper's ideal link); collect(s)
// returns what is delivered at s (the receiver has it before it acts at s), ordered by delivery
// step, send step, sender, sequence and receiver. Wall-clock mode: the same delays against
// std::chrono::steady_clock instants that the caller passes in.
//
// Not thread-safe: the adapter serialises calls (DDS callbacks, gRPC handlers, the clock).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/satellite_link/impairments.hpp"

namespace couav::satellite_link {

using Clock = std::chrono::steady_clock;

/// What a message carries, opaque to the link: shared by every copy of a broadcast and released
/// when the last copy is delivered, lost or discarded. May be null (accounting only).
using Payload = std::shared_ptr<const void>;

enum class LossCause { kRandom, kBurst, kOutage };  // kBurst: the Gilbert-Elliott model

/// A station's message, as handed to send() or broadcast().
struct Outgoing {
  int sender = 0;           // station, 0 .. num_stations - 1
  std::uint64_t bytes = 0;  // size on the wire: serialisation delay and cost
  std::uint64_t tag = 0;    // the caller's, returned with every copy
  Payload payload;
};

/// Assigned by the link: sequence numbers count each sender's messages from 0 in a round.
struct MessageId {
  int sender = 0;
  std::uint64_t sequence = 0;
  friend auto operator<=>(const MessageId&, const MessageId&) = default;
};

/// One copy of a message reaching its receiver.
struct Delivery {
  MessageId id;
  int receiver = 0;
  std::int64_t send_step = -1;      // simulated mode; -1 in wall-clock mode
  std::int64_t delivery_step = -1;  // simulated mode; -1 in wall-clock mode
  double send_time_s = 0.0;     // simulated: step * dt in the round; wall clock: since the epoch
  double arrival_time_s = 0.0;  // when its last bit reached the receiver, same clock
  std::uint64_t bytes = 0;
  std::uint64_t tag = 0;
  Payload payload;

  [[nodiscard]] double delay_s() const { return arrival_time_s - send_time_s; }
};

/// Latencies with fixed buckets (seconds), Prometheus style: cumulative[i] counts observations
/// <= kBoundsS[i]; the last entry is +Inf (every observation).
struct LatencyHistogram {
  static constexpr std::array<double, 16> kBoundsS = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                      0.1,   0.25,   0.5,   1.0,  2.5,   5.0,
                                                      10.0,  25.0,   50.0,  100.0};
  std::array<std::uint64_t, kBoundsS.size() + 1> cumulative{};
  std::uint64_t count = 0;
  double sum_s = 0.0;
  double max_s = 0.0;

  void observe(double seconds);
  [[nodiscard]] double mean_s() const;
};

/// Counters of one direction (per hop) or end to end (per receiver copy). A message is
/// submitted when it is handed to the hop, then delivered, lost (by cause) or discarded (still
/// in flight at begin_round); cost and bytes_submitted count every message sent, lost or not.
struct TrafficStats {
  std::uint64_t submitted = 0;
  std::uint64_t delivered = 0;
  std::uint64_t lost_random = 0;
  std::uint64_t lost_burst = 0;
  std::uint64_t lost_outage = 0;
  std::uint64_t discarded = 0;
  std::uint64_t bytes_submitted = 0;
  std::uint64_t bytes_delivered = 0;
  double cost = 0.0;
  LatencyHistogram latency;  // hop delay (queueing + serialisation + propagation) or end to end

  [[nodiscard]] std::uint64_t lost() const { return lost_random + lost_burst + lost_outage; }
  [[nodiscard]] std::uint64_t in_flight() const {
    return submitted - delivered - lost() - discarded;
  }
};

struct LinkStats {
  TrafficStats uplink;      // station -> satellite, one per message
  TrafficStats downlink;    // satellite -> station, one per copy that reached the satellite
  TrafficStats end_to_end;  // one per (message, receiver); cost = uplink + downlink cost
};

/// One impairment as listed by list_impairments().
struct ImpairmentInfo {
  std::string name;     // "uplink_latency_s": the config key satellite.<name>
  std::string value;    // effective value, as YAML ("0.125", "gilbert_elliott", "[[1.0, 2.0]]")
  std::string setting;  // as set: a value, or "profile" (taken from the profile)
  std::string type;
  std::string unit;
  std::string range;
  std::string meaning;
};

/// What the link needs from the run besides its own section.
struct LinkSetup {
  int num_stations = 4;
  double dt_s = 10.0;      // length of a simulated step
  std::uint64_t seed = 1;  // the first round's; begin_round() gives the next ones
};

class SatelliteLink {
 public:
  /// Throws std::invalid_argument naming the field if `params` or `setup` is invalid.
  SatelliteLink(const config::SatelliteParams& params, LinkSetup setup);
  /// cfg.satellite with world.num_stations, world.dt_s and seed.
  explicit SatelliteLink(const config::Config& cfg);
  ~SatelliteLink();
  SatelliteLink(const SatelliteLink&) = delete;
  SatelliteLink& operator=(const SatelliteLink&) = delete;
  SatelliteLink(SatelliteLink&&) noexcept;
  SatelliteLink& operator=(SatelliteLink&&) noexcept;

  /// Starts a round: messages in flight are discarded (counted), channels and sequence numbers
  /// restart, the random streams are re-seeded from `seed`. Impairments and stats are kept.
  void begin_round(std::uint64_t seed);

  // --- Simulated mode (std::logic_error in wall-clock mode). `step` must not be before the
  // last collected step (std::invalid_argument).
  MessageId send(const Outgoing& message, int receiver, std::int64_t step);
  MessageId send(const Outgoing& message, std::span<const int> receivers, std::int64_t step);
  /// To every other station: up once, one copy down per receiver.
  MessageId broadcast(const Outgoing& message, std::int64_t step);
  /// Every copy delivered at or before `step` not yet collected, in delivery order.
  std::vector<Delivery> collect(std::int64_t step);
  /// Earliest step a copy in flight can be delivered at (a lower bound while copies are still
  /// on their way up), or nullopt when nothing is in flight.
  [[nodiscard]] std::optional<std::int64_t> next_delivery_step() const;

  // --- Wall-clock mode (std::logic_error in simulated mode). Times are relative to the epoch:
  // start_clock(), else the first instant passed in. Instants must not go back.
  void start_clock(Clock::time_point epoch);
  MessageId send(const Outgoing& message, int receiver, Clock::time_point now);
  MessageId send(const Outgoing& message, std::span<const int> receivers, Clock::time_point now);
  MessageId broadcast(const Outgoing& message, Clock::time_point now);
  /// Every copy that arrived by `now`, in arrival order
  /// (then send time, sender, sequence, receiver).
  std::vector<Delivery> collect(Clock::time_point now);
  /// When to call collect() next (a lower bound while copies are on their way up).
  [[nodiscard]] std::optional<Clock::time_point> next_due() const;

  // --- Impairments, Toxiproxy style. Changes apply to hops that start after them: messages
  // sent later, and downlink copies of messages that reach the satellite later. Invalid values
  // throw std::invalid_argument naming the field and the value, and change nothing.
  [[nodiscard]] std::vector<ImpairmentInfo> list_impairments() const;
  /// One field by its name in list_impairments() ("profile" keeps the other overrides), with a
  /// value as in YAML: "0.3", "gilbert_elliott", "[[100, 120]]", or "profile".
  void set_impairment(std::string_view name, std::string_view value);
  /// A whole profile (ideal|geo|meo|leo): every per-direction value back to the profile's;
  /// outages are kept.
  void set_profile(std::string_view name);
  /// All settings at once; mode and seed_stream must stay as they are.
  void set_settings(const config::SatelliteParams& settings);
  /// Back to the settings the link was constructed with.
  void reset_impairments();
  [[nodiscard]] const config::SatelliteParams& settings() const;
  [[nodiscard]] const LinkImpairments& impairments() const;

  // --- Statistics, since construction or reset_stats().
  [[nodiscard]] const LinkStats& stats() const;
  void reset_stats();
  /// Copies (message, receiver) not yet delivered, lost or discarded.
  [[nodiscard]] std::uint64_t in_flight() const;

  [[nodiscard]] config::LinkMode mode() const;
  [[nodiscard]] int num_stations() const;
  [[nodiscard]] double dt_s() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string to_string(LossCause cause);

}  // namespace couav::satellite_link
