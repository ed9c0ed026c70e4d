// What the satellite link's sources share: SatelliteLink::Impl (the channels, the messages in
// flight, the settings and the stats) and its types. satellite_link.cpp holds the public calls
// of both modes, link_transit.cpp the message path (a hop on a channel, the relay at the
// satellite), link_control.cpp the impairment settings. Private to the link; not thread-safe,
// as SatelliteLink is not.
#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/satellite_link/impairments.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/util/rng.hpp"

namespace couav::satellite_link {
namespace detail {

// Time inside the link is integer nanoseconds (since the round's step 0, or since the epoch in
// wall-clock mode): exact FIFO comparisons and step arithmetic, the same on every platform.
inline constexpr double kNsPerS = 1e9;
inline constexpr std::int64_t kMaxDurationNs = 4'000'000'000'000'000'000;  // 4e18 ns, ~127 years

inline std::int64_t duration_ns(double seconds) {
  const double ns = std::round(seconds * kNsPerS);
  if (!(ns > 0.0)) return 0;
  if (ns >= static_cast<double>(kMaxDurationNs)) return kMaxDurationNs;
  return static_cast<std::int64_t>(ns);
}

inline std::int64_t add_ns(std::int64_t a, std::int64_t b) {
  return a > std::numeric_limits<std::int64_t>::max() - b ? std::numeric_limits<std::int64_t>::max()
                                                          : a + b;
}

inline std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  return a / b + (a % b != 0 ? 1 : 0);
}

inline double seconds(std::int64_t ns) { return static_cast<double>(ns) / kNsPerS; }

inline std::string number(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// One direction of one station: its serialiser, FIFO order, Gilbert-Elliott state and stream.
struct Channel {
  util::Rng rng{0};
  std::int64_t free_ns = 0;          // when the serialiser is free again
  std::int64_t last_arrival_ns = 0;  // no message overtakes an earlier one on the channel
  bool bad = false;                  // Gilbert-Elliott state; starts good
};

struct Hop {
  std::int64_t arrival_ns = 0;
  bool lost = false;
  LossCause cause = LossCause::kRandom;
};

// A message on its way up, keyed by (arrival at the satellite, send time, sender, sequence).
struct Rising {
  MessageId id;
  std::int64_t send_ns = 0;
  std::int64_t send_step = -1;
  std::vector<int> receivers;
  std::uint64_t bytes = 0;
  std::uint64_t tag = 0;
  Payload payload;
};
using RisingKey = std::tuple<std::int64_t, std::int64_t, int, std::uint64_t>;

// A copy on its way down, keyed by (delivery step or arrival ns, send ns, sender, sequence,
// receiver): the delivery order.
struct Falling {
  Delivery delivery;
  double downlink_delay_s = 0.0;
};
using FallingKey = std::tuple<std::int64_t, std::int64_t, int, std::uint64_t, int>;

inline void count_loss(TrafficStats& stats, LossCause cause, std::uint64_t n) {
  switch (cause) {
    case LossCause::kRandom: stats.lost_random += n; break;
    case LossCause::kBurst: stats.lost_burst += n; break;
    case LossCause::kOutage: stats.lost_outage += n; break;
  }
}

}  // namespace detail

struct SatelliteLink::Impl {
  config::SatelliteParams configured;
  config::SatelliteParams settings;
  LinkImpairments imp;
  int num_stations = 0;
  double dt_s = 0.0;
  std::int64_t dt_ns = 0;
  std::vector<detail::Channel> up;
  std::vector<detail::Channel> down;
  std::vector<std::uint64_t> next_sequence;
  std::map<detail::RisingKey, detail::Rising> rising;
  std::map<detail::FallingKey, detail::Falling> falling;
  std::int64_t horizon_ns = 0;  // of the last collect; nothing may be sent before it
  std::optional<Clock::time_point> epoch;
  LinkStats stats;

  [[nodiscard]] bool simulated() const { return settings.mode == config::LinkMode::kSimulated; }

  void require(config::LinkMode wanted) const {
    if (settings.mode != wanted) {
      throw std::logic_error("satellite link: this call is for " + config::to_string(wanted) +
                             " mode, the link runs in " + config::to_string(settings.mode) +
                             " mode (satellite.mode)");
    }
  }

  // The channels and sequence numbers of a new round, each channel's stream from `seed`.
  void seed_channels(std::uint64_t seed);

  // Sends `bytes` on `channel` once it is ready at `ready_ns`; accounts the hop in `dir`.
  detail::Hop transmit(detail::Channel& channel, const DirectionImpairments& d,
                       std::int64_t ready_ns, std::uint64_t bytes, TrafficStats& dir);

  // std::invalid_argument unless `receivers` are distinct stations other than `sender`.
  void check_receivers(int sender, std::span<const int> receivers) const;

  // A message up at `send_ns` (`send_step` in simulated mode, -1 in wall-clock mode).
  MessageId submit(const Outgoing& m, std::span<const int> receivers, std::int64_t send_ns,
                   std::int64_t send_step);

  // Relays every message that reached the satellite before the horizon (h, h) in (arrival,
  // send) order: a message sent at or after h can never come before, so the downlink queues
  // see the same order whatever the order of calls.
  void relay_until(std::int64_t h);

  // The copies on their way down whose key is `due`, in delivery order, counted as delivered.
  template <class Due>
  std::vector<Delivery> take(Due due) {
    std::vector<Delivery> out;
    while (!falling.empty() && due(falling.begin()->first)) {
      detail::Falling& f = falling.begin()->second;
      ++stats.downlink.delivered;
      stats.downlink.bytes_delivered += f.delivery.bytes;
      stats.downlink.latency.observe(f.downlink_delay_s);
      ++stats.end_to_end.delivered;
      stats.end_to_end.bytes_delivered += f.delivery.bytes;
      stats.end_to_end.latency.observe(f.delivery.delay_s());
      out.push_back(std::move(f.delivery));
      falling.erase(falling.begin());
    }
    return out;
  }

  // A step's time; std::invalid_argument naming `what` for a negative or too large step.
  std::int64_t step_ns(std::int64_t step, std::string_view what) const;
  // An instant's time since the epoch (the first instant seen, unless start_clock() set it).
  std::int64_t wall_ns(Clock::time_point now);

  // Validates `next` (std::invalid_argument naming the field), then makes it the settings.
  void apply(config::SatelliteParams next);
};

}  // namespace couav::satellite_link
