// The link's public calls: construction, rounds, the simulated and the wall-clock modes, and
// the statistics. The message path is in link_transit.cpp, the impairments in
// link_control.cpp.
#include "couav/satellite_link/satellite_link.hpp"

#include "link_impl.hpp"

namespace couav::satellite_link {

using detail::add_ns;
using detail::ceil_div;
using detail::FallingKey;
using detail::kMaxDurationNs;
using detail::kNsPerS;
using detail::number;
using detail::RisingKey;

void LatencyHistogram::observe(double s) {
  ++count;
  sum_s += s;
  max_s = std::max(max_s, s);
  for (std::size_t i = 0; i < kBoundsS.size(); ++i) {
    if (s <= kBoundsS[i]) ++cumulative[i];
  }
  ++cumulative.back();
}

double LatencyHistogram::mean_s() const {
  return count == 0 ? 0.0 : sum_s / static_cast<double>(count);
}

std::string to_string(LossCause cause) {
  switch (cause) {
    case LossCause::kRandom: return "random";
    case LossCause::kBurst: return "burst";
    case LossCause::kOutage: return "outage";
  }
  return "unknown";
}

SatelliteLink::SatelliteLink(const config::SatelliteParams& params, LinkSetup setup)
    : impl_(std::make_unique<Impl>()) {
  if (setup.num_stations < 1 || setup.num_stations > 1 << 20) {
    throw std::invalid_argument("num_stations: " + std::to_string(setup.num_stations) +
                                " is out of range [1, 1048576]");
  }
  const double dt_ns = std::round(setup.dt_s * kNsPerS);
  if (!std::isfinite(setup.dt_s) || !(dt_ns >= 1.0) ||
      dt_ns > static_cast<double>(kMaxDurationNs)) {
    throw std::invalid_argument("dt_s: " + number(setup.dt_s) +
                                " must be a positive step length of at least 1 ns");
  }
  impl_->num_stations = setup.num_stations;
  impl_->dt_s = setup.dt_s;
  impl_->dt_ns = static_cast<std::int64_t>(dt_ns);
  impl_->apply(params);
  impl_->configured = params;
  impl_->seed_channels(setup.seed);
}

SatelliteLink::SatelliteLink(const config::Config& cfg)
    : SatelliteLink(cfg.satellite, LinkSetup{cfg.world.num_stations, cfg.world.dt_s, cfg.seed}) {}

SatelliteLink::~SatelliteLink() = default;
SatelliteLink::SatelliteLink(SatelliteLink&&) noexcept = default;
SatelliteLink& SatelliteLink::operator=(SatelliteLink&&) noexcept = default;

void SatelliteLink::begin_round(std::uint64_t seed) {
  Impl& m = *impl_;
  for (const auto& [key, r] : m.rising) {
    ++m.stats.uplink.discarded;
    m.stats.end_to_end.discarded += r.receivers.size();
  }
  m.stats.downlink.discarded += m.falling.size();
  m.stats.end_to_end.discarded += m.falling.size();
  m.rising.clear();
  m.falling.clear();
  m.seed_channels(seed);
  if (m.simulated()) m.horizon_ns = 0;
}

MessageId SatelliteLink::send(const Outgoing& message, int receiver, std::int64_t step) {
  const std::array<int, 1> receivers = {receiver};
  return send(message, receivers, step);
}

MessageId SatelliteLink::send(const Outgoing& message, std::span<const int> receivers,
                              std::int64_t step) {
  impl_->require(config::LinkMode::kSimulated);
  return impl_->submit(message, receivers, impl_->step_ns(step, "step"), step);
}

namespace {
std::vector<int> others(int sender, int num_stations) {
  std::vector<int> receivers;
  for (int s = 0; s < num_stations; ++s) {
    if (s != sender) receivers.push_back(s);
  }
  return receivers;
}
}  // namespace

MessageId SatelliteLink::broadcast(const Outgoing& message, std::int64_t step) {
  return send(message, others(message.sender, impl_->num_stations), step);
}

std::vector<Delivery> SatelliteLink::collect(std::int64_t step) {
  Impl& m = *impl_;
  m.require(config::LinkMode::kSimulated);
  const std::int64_t h = m.step_ns(step, "step");
  if (h < m.horizon_ns) {
    throw std::invalid_argument("step: " + std::to_string(step) +
                                " is before the last collected step " +
                                std::to_string(m.horizon_ns / m.dt_ns));
  }
  m.horizon_ns = h;
  m.relay_until(h);
  return m.take([step](const FallingKey& key) { return std::get<0>(key) <= step; });
}

std::optional<std::int64_t> SatelliteLink::next_delivery_step() const {
  const Impl& m = *impl_;
  m.require(config::LinkMode::kSimulated);
  std::optional<std::int64_t> best;
  if (!m.falling.empty()) best = std::get<0>(m.falling.begin()->first);
  for (const auto& [key, r] : m.rising) {
    const std::int64_t bound = std::max(r.send_step, ceil_div(std::get<0>(key), m.dt_ns));
    if (!best || bound < *best) best = bound;
  }
  return best;
}

void SatelliteLink::start_clock(Clock::time_point epoch) {
  impl_->require(config::LinkMode::kWallClock);
  if (impl_->epoch && (!impl_->rising.empty() || !impl_->falling.empty())) {
    throw std::logic_error("satellite link: start_clock() with messages in flight");
  }
  impl_->epoch = epoch;
  impl_->horizon_ns = 0;
}

MessageId SatelliteLink::send(const Outgoing& message, int receiver, Clock::time_point now) {
  const std::array<int, 1> receivers = {receiver};
  return send(message, receivers, now);
}

MessageId SatelliteLink::send(const Outgoing& message, std::span<const int> receivers,
                              Clock::time_point now) {
  impl_->require(config::LinkMode::kWallClock);
  return impl_->submit(message, receivers, impl_->wall_ns(now), -1);
}

MessageId SatelliteLink::broadcast(const Outgoing& message, Clock::time_point now) {
  return send(message, others(message.sender, impl_->num_stations), now);
}

std::vector<Delivery> SatelliteLink::collect(Clock::time_point now) {
  Impl& m = *impl_;
  m.require(config::LinkMode::kWallClock);
  const std::int64_t h = m.wall_ns(now);
  if (h < m.horizon_ns) throw std::invalid_argument("now: before the last collect");
  m.horizon_ns = h;
  m.relay_until(h);
  return m.take([h](const FallingKey& key) {
    return std::pair(std::get<0>(key), std::get<1>(key)) < std::pair(h, h);
  });
}

std::optional<Clock::time_point> SatelliteLink::next_due() const {
  const Impl& m = *impl_;
  m.require(config::LinkMode::kWallClock);
  // The first instant h with (arrival, send) < (h, h).
  const auto first_due = [](std::int64_t arrival, std::int64_t send) {
    return send < arrival ? arrival : add_ns(arrival, 1);
  };
  std::optional<std::int64_t> best;
  if (!m.falling.empty()) {
    const FallingKey& key = m.falling.begin()->first;
    best = first_due(std::get<0>(key), std::get<1>(key));
  }
  if (!m.rising.empty()) {
    const RisingKey& key = m.rising.begin()->first;
    const std::int64_t bound = first_due(std::get<0>(key), std::get<1>(key));
    if (!best || bound < *best) best = bound;
  }
  if (!best || !m.epoch) return std::nullopt;
  return *m.epoch + std::chrono::nanoseconds(*best);
}

const LinkStats& SatelliteLink::stats() const { return impl_->stats; }

void SatelliteLink::reset_stats() {
  Impl& m = *impl_;
  m.stats = LinkStats{};
  // Copies in flight stay counted as submitted, so that in_flight() stays right.
  m.stats.uplink.submitted = m.rising.size();
  m.stats.downlink.submitted = m.falling.size();
  m.stats.end_to_end.submitted = in_flight();
}

std::uint64_t SatelliteLink::in_flight() const {
  std::uint64_t n = impl_->falling.size();
  for (const auto& [key, r] : impl_->rising) n += r.receivers.size();
  return n;
}

config::LinkMode SatelliteLink::mode() const { return impl_->settings.mode; }

int SatelliteLink::num_stations() const { return impl_->num_stations; }

double SatelliteLink::dt_s() const { return impl_->dt_s; }

}  // namespace couav::satellite_link
