// Knowledge sharing over the satellite (World::Impl, world_impl.hpp): the sync that merges every
// station's knowledge into every other's, the news a station sends over an external link
// (WorldOptions::external_satellite) and the merge of the link's deliveries, and the contact
// query of U2U encounters. The encounters themselves are physics and stay with the dynamics
// (world.cpp detect_encounters).
#include <algorithm>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/world/world.hpp"
#include "world_impl.hpp"

namespace couav::world {

inline double World::Impl::knowledge_payload_bytes() const {
  return options.knowledge_bytes_per_task * num_tasks() +
         options.knowledge_bytes_per_uav * scenario.uavs_per_station;
}

// Every station learns everything (satellite sync, or the centralised methods' global view).
void World::Impl::share_globally() {
  const int g = num_stations();
  // Merge through a common view so the result does not depend on the order of stations (only
  // the collections are read from the others' knowledge; the rest comes from the UAVs).
  std::vector<std::vector<int>> before(static_cast<std::size_t>(g));
  for (int from = 0; from < g; ++from) {
    before[static_cast<std::size_t>(from)] =
        knowledge[static_cast<std::size_t>(from)].collected_since;
  }
  for (int to = 0; to < g; ++to) {
    StationKnowledge& dst = knowledge[static_cast<std::size_t>(to)];
    for (int from = 0; from < g; ++from) {
      if (from == to) continue;
      const std::vector<int>& collected = before[static_cast<std::size_t>(from)];
      for (std::size_t m = 0; m < dst.collected_since.size(); ++m) {
        if (collected[m] >= 0 && dst.collected_since[m] < 0) dst.collected_since[m] = step;
      }
      dst.last_heard_step[static_cast<std::size_t>(from)] = step;
    }
  }
  for (const UavState& u : uavs) {
    const bool claims = u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting;
    const HeardUav heard{step, reported(u)};
    for (int to = 0; to < g; ++to) {
      if (to == u.station) continue;
      StationKnowledge& dst = knowledge[static_cast<std::size_t>(to)];
      if (claims) dst.claimed_since[static_cast<std::size_t>(u.target_task)] = step;
      dst.uavs[static_cast<std::size_t>(u.id)] = heard;
    }
  }
  // Each station uploads its news once; the satellite relays one copy to each other station
  // (as the satellite_link service counts them).
  satellite_messages += g + g * (g - 1);
  satellite_bytes += static_cast<double>(g + g * (g - 1)) * knowledge_payload_bytes();
}

inline std::vector<StationNews> World::Impl::news() const {
  std::vector<StationNews> all(static_cast<std::size_t>(num_stations()));
  for (int g = 0; g < num_stations(); ++g) {
    StationNews& n = all[static_cast<std::size_t>(g)];
    n.from_station = g;
    n.sent_step = step;
    n.payload_bytes = knowledge_payload_bytes();
    const StationKnowledge& k = knowledge[static_cast<std::size_t>(g)];
    for (int m = 0; m < num_tasks(); ++m) {
      if (k.collected_since[static_cast<std::size_t>(m)] >= 0) n.collected.push_back(m);
    }
    for (const UavState& u : uavs) {
      if (u.station != g) continue;
      if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
        n.claimed.push_back(u.target_task);
      }
      n.uavs.push_back(reported(u));
    }
  }
  return all;
}

// std::invalid_argument naming the report unless each of `news`'s UAV reports is of a distinct
// UAV of its sending station and a state the world can hold.
inline void World::Impl::check_reports(const StationNews& news, const std::string& where) const {
  std::vector<std::uint8_t> seen(uavs.size(), 0);
  for (std::size_t i = 0; i < news.uavs.size(); ++i) {
    const UavState& u = news.uavs[i];
    const std::string field = where + "news.uavs[" + std::to_string(i) + "]";
    if (u.id < 0 || u.id >= scenario.num_uavs() || scenario.station_of(u.id) != news.from_station ||
        u.station != news.from_station) {
      throw std::invalid_argument(field + " (UAV " + std::to_string(u.id) + " of station " +
                                  std::to_string(u.station) + ") is not a UAV of station " +
                                  std::to_string(news.from_station));
    }
    if (seen[static_cast<std::size_t>(u.id)]++ != 0) {
      throw std::invalid_argument(field + " reports UAV " + std::to_string(u.id) + " twice");
    }
    if (const std::string problem = uav_state_problem(u, cfg, num_tasks()); !problem.empty()) {
      throw std::invalid_argument(field + " is a UAV " += problem);
    }
  }
}

// The merge of share_globally(), from news that crossed an external link.
inline void World::Impl::receive(std::span<const NewsDelivery> deliveries) {
  const int g = num_stations();
  for (std::size_t i = 0; i < deliveries.size(); ++i) {
    const NewsDelivery& d = deliveries[i];
    const std::string where = "delivery " + std::to_string(i) + ": ";
    if (d.to_station < 0 || d.to_station >= g) {
      throw std::invalid_argument(where + "to_station " + std::to_string(d.to_station) +
                                  " is not a station");
    }
    if (d.news.from_station < 0 || d.news.from_station >= g ||
        d.news.from_station == d.to_station) {
      throw std::invalid_argument(where + "news.from_station " +
                                  std::to_string(d.news.from_station) + " is invalid");
    }
    if (d.news.sent_step < 0 || d.news.sent_step > step) {
      throw std::invalid_argument(where + "news.sent_step " + std::to_string(d.news.sent_step) +
                                  " is not in [0, " + std::to_string(step) + "]");
    }
    for (const std::vector<int>* list : {&d.news.collected, &d.news.claimed}) {
      for (int m : *list) {
        if (m < 0 || m >= num_tasks()) {
          throw std::invalid_argument(where + "news task " + std::to_string(m) +
                                      " is out of range");
        }
      }
    }
    check_reports(d.news, where);
  }
  for (const NewsDelivery& d : deliveries) {
    StationKnowledge& dst = knowledge[static_cast<std::size_t>(d.to_station)];
    for (int m : d.news.collected) {
      if (dst.collected_since[static_cast<std::size_t>(m)] < 0) {
        dst.collected_since[static_cast<std::size_t>(m)] = step;
      }
    }
    for (int m : d.news.claimed) dst.claimed_since[static_cast<std::size_t>(m)] = step;
    int& heard = dst.last_heard_step[static_cast<std::size_t>(d.news.from_station)];
    heard = std::max(heard, d.news.sent_step);
    // A report older than the one held (news overtaken by an encounter) does not replace it.
    for (const UavState& u : d.news.uavs) {
      HeardUav& held = dst.uavs[static_cast<std::size_t>(u.id)];
      if (d.news.sent_step >= held.heard_step) held = {d.news.sent_step, reported(u)};
    }
  }
  build_observations();
}

// --- World ---------------------------------------------------------------------------------

UavState reported(const UavState& u) {
  UavState r;
  r.id = u.id;
  r.station = u.station;
  r.phase = u.phase;
  r.position = u.position;
  r.last_task = u.last_task;
  r.target_task = u.target_task;
  r.battery_flight_j = u.battery_flight_j;
  r.battery_process_j = u.battery_process_j;
  r.storage_free_bytes = u.storage_free_bytes;
  return r;
}

bool World::stations_in_contact(int a, int b) const {
  const Impl& m = *impl_;
  const int n = m.scenario.num_uavs();
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const int si = m.uavs[static_cast<std::size_t>(i)].station;
      const int sj = m.uavs[static_cast<std::size_t>(j)].station;
      if (((si == a && sj == b) || (si == b && sj == a)) &&
          m.in_range[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                     static_cast<std::size_t>(j)] != 0) {
        return true;
      }
    }
  }
  return false;
}

bool World::satellite_sync_due() const { return impl_->sync_due(); }
std::vector<StationNews> World::satellite_news() const { return impl_->news(); }
void World::receive_news(std::span<const NewsDelivery> deliveries) { impl_->receive(deliveries); }
void World::add_satellite_traffic(int messages, double bytes) {
  impl_->satellite_messages += messages;
  impl_->satellite_bytes += bytes;
}

}  // namespace couav::world
