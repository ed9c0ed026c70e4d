// The message path inside the link: a hop on one direction's channel (FIFO serialisation,
// propagation with jitter, loss by the configured model or an outage, cost), a message's
// submission up, and the relay at the satellite that queues one copy down per receiver in
// (arrival, send) order. Every time is integer nanoseconds (link_impl.hpp).
#include "link_impl.hpp"

namespace couav::satellite_link {

using detail::add_ns;
using detail::ceil_div;
using detail::Channel;
using detail::count_loss;
using detail::duration_ns;
using detail::Falling;
using detail::FallingKey;
using detail::Hop;
using detail::number;
using detail::Rising;
using detail::RisingKey;
using detail::seconds;

void SatelliteLink::Impl::seed_channels(std::uint64_t seed) {
  const std::uint64_t base = util::stream_seed(seed, settings.seed_stream);
  up.assign(static_cast<std::size_t>(num_stations), Channel{});
  down.assign(static_cast<std::size_t>(num_stations), Channel{});
  for (int s = 0; s < num_stations; ++s) {
    const auto station = static_cast<std::uint64_t>(s);
    up[static_cast<std::size_t>(s)].rng = util::Rng(base, 2 * station);
    down[static_cast<std::size_t>(s)].rng = util::Rng(base, 2 * station + 1);
  }
  next_sequence.assign(static_cast<std::size_t>(num_stations), 0);
}

Hop SatelliteLink::Impl::transmit(Channel& channel, const DirectionImpairments& d,
                                  std::int64_t ready_ns, std::uint64_t bytes, TrafficStats& dir) {
  // Three draws per message whatever the settings, so that changing one impairment does not
  // shift the random numbers another one sees.
  const double u_jitter = channel.rng.uniform();
  const double u_loss = channel.rng.uniform();
  const double u_state = channel.rng.uniform();

  const std::int64_t start = std::max(ready_ns, channel.free_ns);
  const double size_bits = static_cast<double>(bytes) * 8.0;
  const std::int64_t serialisation =
      d.bandwidth_bps > 0.0 ? duration_ns(size_bits / d.bandwidth_bps) : 0;
  const std::int64_t end = add_ns(start, serialisation);
  channel.free_ns = end;
  const double propagation_s = d.latency_s + d.jitter_s * (2.0 * u_jitter - 1.0);
  Hop hop;
  hop.arrival_ns = std::max(add_ns(end, duration_ns(propagation_s)), channel.last_arrival_ns);
  channel.last_arrival_ns = hop.arrival_ns;

  const double cost = static_cast<double>(bytes) * d.cost_per_byte + d.cost_per_message;
  ++dir.submitted;
  dir.bytes_submitted += bytes;
  dir.cost += cost;
  stats.end_to_end.cost += cost;

  bool model_lost = false;
  switch (d.loss_model) {
    case config::LossModel::kNone: break;
    case config::LossModel::kRandom: model_lost = u_loss < d.loss_probability; break;
    case config::LossModel::kGilbertElliott:
      model_lost = u_loss < (channel.bad ? d.ge_loss_bad : d.ge_loss_good);
      if (channel.bad) {
        channel.bad = !(u_state < d.ge_p_bad_to_good);
      } else {
        channel.bad = u_state < d.ge_p_good_to_bad;
      }
      break;
  }
  // On the air over [start, arrival) (a zero-length hop occupies its instant).
  const std::int64_t on_air_end = std::max(hop.arrival_ns, add_ns(start, 1));
  const bool outage = std::any_of(d.outages.begin(), d.outages.end(), [&](const auto& w) {
    return start < duration_ns(w.end_s) && duration_ns(w.start_s) < on_air_end;
  });
  if (outage) {
    hop.lost = true;
    hop.cause = LossCause::kOutage;
  } else if (model_lost) {
    hop.lost = true;
    hop.cause = d.loss_model == config::LossModel::kRandom ? LossCause::kRandom : LossCause::kBurst;
  }
  if (hop.lost) count_loss(dir, hop.cause, 1);
  return hop;
}

void SatelliteLink::Impl::check_receivers(int sender, std::span<const int> receivers) const {
  if (sender < 0 || sender >= num_stations) {
    throw std::invalid_argument("sender: " + std::to_string(sender) + " is not a station [0, " +
                                std::to_string(num_stations - 1) + "]");
  }
  for (std::size_t i = 0; i < receivers.size(); ++i) {
    const int r = receivers[i];
    if (r < 0 || r >= num_stations) {
      throw std::invalid_argument("receiver: " + std::to_string(r) + " is not a station [0, " +
                                  std::to_string(num_stations - 1) + "]");
    }
    if (r == sender) {
      throw std::invalid_argument("receiver: " + std::to_string(r) + " is the sender");
    }
    if (std::find(receivers.begin(), receivers.begin() + static_cast<std::ptrdiff_t>(i), r) !=
        receivers.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw std::invalid_argument("receiver: " + std::to_string(r) + " is given twice");
    }
  }
}

MessageId SatelliteLink::Impl::submit(const Outgoing& m, std::span<const int> receivers,
                                      std::int64_t send_ns, std::int64_t send_step) {
  check_receivers(m.sender, receivers);
  if (send_ns < horizon_ns) {
    throw std::invalid_argument(std::string(simulated() ? "step" : "now") +
                                ": before the last collect (time " + number(seconds(send_ns)) +
                                " s < " + number(seconds(horizon_ns)) + " s)");
  }
  const auto sender = static_cast<std::size_t>(m.sender);
  const MessageId id{m.sender, next_sequence[sender]++};
  const auto copies = static_cast<std::uint64_t>(receivers.size());
  stats.end_to_end.submitted += copies;
  stats.end_to_end.bytes_submitted += copies * m.bytes;
  const Hop hop = transmit(up[sender], imp.uplink, send_ns, m.bytes, stats.uplink);
  if (hop.lost) {
    count_loss(stats.end_to_end, hop.cause, copies);
    return id;
  }
  std::vector<int> sorted(receivers.begin(), receivers.end());
  std::sort(sorted.begin(), sorted.end());
  rising.emplace(RisingKey{hop.arrival_ns, send_ns, id.sender, id.sequence},
                 Rising{id, send_ns, send_step, std::move(sorted), m.bytes, m.tag, m.payload});
  return id;
}

void SatelliteLink::Impl::relay_until(std::int64_t h) {
  while (!rising.empty()) {
    const auto it = rising.begin();
    const auto [arrival, send, sender, sequence] = it->first;
    if (arrival > h) break;  // arrived by h (a zero delay arrives at its send instant)
    Rising& r = it->second;
    ++stats.uplink.delivered;
    stats.uplink.bytes_delivered += r.bytes;
    stats.uplink.latency.observe(seconds(arrival - send));
    for (const int receiver : r.receivers) {
      const Hop hop = transmit(down[static_cast<std::size_t>(receiver)], imp.downlink, arrival,
                               r.bytes, stats.downlink);
      if (hop.lost) {
        count_loss(stats.end_to_end, hop.cause, 1);
        continue;
      }
      Falling f;
      Delivery& d = f.delivery;
      d.id = r.id;
      d.receiver = receiver;
      d.send_time_s = seconds(send);
      d.arrival_time_s = seconds(hop.arrival_ns);
      d.bytes = r.bytes;
      d.tag = r.tag;
      d.payload = r.payload;
      f.downlink_delay_s = seconds(hop.arrival_ns - arrival);
      std::int64_t primary = hop.arrival_ns;
      if (simulated()) {
        d.send_step = r.send_step;
        d.delivery_step = std::max(r.send_step, ceil_div(hop.arrival_ns, dt_ns));
        primary = d.delivery_step;
      }
      falling.emplace(FallingKey{primary, send, sender, sequence, receiver}, std::move(f));
    }
    rising.erase(it);
  }
}

std::int64_t SatelliteLink::Impl::step_ns(std::int64_t step, std::string_view what) const {
  if (step < 0) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(step) + " is negative");
  }
  if (step > std::numeric_limits<std::int64_t>::max() / dt_ns) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(step) + " is too large");
  }
  return step * dt_ns;
}

std::int64_t SatelliteLink::Impl::wall_ns(Clock::time_point now) {
  if (!epoch) epoch = now;
  if (now < *epoch) throw std::invalid_argument("now: before the link's epoch");
  return std::chrono::duration_cast<std::chrono::nanoseconds>(now - *epoch).count();
}

}  // namespace couav::satellite_link
