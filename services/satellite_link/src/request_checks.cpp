// The checks of a LinkRequest before the link relays it (request_checks.hpp).
#include "couav/satellite_link/request_checks.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "couav/common/uav_report.hpp"
#include "couav/util/wire.hpp"

namespace couav::satellite_link {
namespace {

// What is wrong with an uplink's UAV reports ("" when nothing): each of a distinct UAV of the
// sending station, in a state a world can hold (world::uav_state_problem).
std::string reports_problem(const msg::News& news, const std::string& field,
                            const config::Config& cfg) {
  const int per_station = cfg.world.uavs_per_station;
  if (news.uavs().size() > static_cast<std::size_t>(per_station)) {
    return field + ".uavs: " + std::to_string(news.uavs().size()) + " entries, at most " +
           std::to_string(per_station);
  }
  std::vector<int> seen;
  for (std::size_t i = 0; i < news.uavs().size(); ++i) {
    const std::string name = field + ".uavs[" + std::to_string(i) + "]";
    world::UavState u;
    try {
      u = common::from_msg(news.uavs()[i], name);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    if (u.station != news.from_station() || u.id < u.station * per_station ||
        u.id >= (u.station + 1) * per_station ||
        std::find(seen.begin(), seen.end(), u.id) != seen.end()) {
      return name + " (UAV " + std::to_string(u.id) + " of station " + std::to_string(u.station) +
             ") is not a distinct UAV of station " + std::to_string(news.from_station());
    }
    seen.push_back(u.id);
    if (auto problem = world::uav_state_problem(u, cfg, cfg.world.num_tasks); !problem.empty()) {
      return name + " is a UAV " += problem;
    }
  }
  return {};
}

// What is wrong with one uplink of a request of step `step` ("" when nothing): a news of a
// configured station, sent by then, about configured tasks, with a byte count. The link relays
// it to fleet_sim, whose world would refuse the whole step's deliveries for one bad news.
std::string news_problem(const msg::News& news, const std::string& field, int step,
                         const config::Config& cfg) {
  const int stations = cfg.world.num_stations;
  const int tasks = cfg.world.num_tasks;
  if (news.from_station() < 0 || news.from_station() >= stations) {
    return field + ".from_station " + std::to_string(news.from_station()) + " is not a station";
  }
  if (news.sent_step() < 0 || news.sent_step() > step) {
    return field + ".sent_step " + std::to_string(news.sent_step()) + " is not in [0, " +
           std::to_string(step) + "]";
  }
  const auto uavs =
      static_cast<std::size_t>(stations) * static_cast<std::size_t>(cfg.world.uavs_per_station);
  for (const auto& [name, list, most] :
       {std::tuple{".collected", &news.collected(), static_cast<std::size_t>(tasks)},
        std::tuple{".claimed", &news.claimed(), uavs}}) {
    if (list->size() > most) {
      return field + name + ": " + std::to_string(list->size()) + " entries, at most " +
             std::to_string(most);
    }
    for (const std::int32_t task : *list) {
      if (task < 0 || task >= tasks) {
        return field + name + ": task " + std::to_string(task) + " is not in [0, " +
               std::to_string(tasks) + ")";
      }
    }
  }
  if (auto problem = reports_problem(news, field, cfg); !problem.empty()) return problem;
  if (!util::as_count(news.payload_bytes())) {
    return field + ".payload_bytes " + std::to_string(news.payload_bytes()) +
           " is not a byte count";
  }
  return {};
}

}  // namespace

// What is wrong with a request's own fields ("" when nothing), checked before anything changes:
// a bad request is refused whole.
std::string request_problem(const msg::LinkRequest& request, const config::Config& cfg) {
  if (auto problem = util::run_id_problem(request.run_id(), "link_request.run_id");
      !problem.empty()) {
    return problem;
  }
  if (request.phase() > 1) {
    return "link_request.phase " + std::to_string(request.phase()) + " is not a phase";
  }
  if (request.step() < 0 || request.step() > cfg.world.max_steps) {
    return "link_request.step " + std::to_string(request.step()) + " is not in [0, " +
           std::to_string(cfg.world.max_steps) + "]";
  }
  if (request.uplinks().size() > static_cast<std::size_t>(cfg.world.num_stations)) {
    return "link_request.uplinks: " + std::to_string(request.uplinks().size()) +
           ", more than the stations";
  }
  for (std::size_t i = 0; i < request.uplinks().size(); ++i) {
    auto problem =
        news_problem(request.uplinks()[i], "link_request.uplinks[" + std::to_string(i) + "]",
                     request.step(), cfg);
    if (!problem.empty()) return problem;
  }
  return {};
}

}  // namespace couav::satellite_link
