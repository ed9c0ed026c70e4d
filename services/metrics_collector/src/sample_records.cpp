// The metrics samples as store records, checked where the store cannot check them
// (sample_records.hpp).
#include "couav/metrics_collector/sample_records.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "couav/service/run_events.hpp"
#include "couav/util/wire.hpp"

namespace couav::metrics_collector {
namespace {

std::vector<Metric> metrics_of(const std::vector<msg::Metric>& in) {
  std::vector<Metric> out;
  out.reserve(in.size());
  for (const auto& m : in) out.push_back({m.name(), m.value()});
  return out;
}

// std::invalid_argument naming the field unless `phase` is 0 (train) or 1 (eval): any other
// value used to be stored as an evaluation round.
void check_phase(const char* field, std::uint8_t phase) {
  if (phase > 1) {
    throw std::invalid_argument(std::string(field) + ".phase " + std::to_string(phase) +
                                " is not a phase (0 train, 1 eval)");
  }
}

// std::invalid_argument naming the field unless `episode` is below `limit` (the store numbers
// episodes as ints, evaluation ones of training and link records from kEvalEpisodeOffset).
void check_episode(const char* field, std::uint32_t episode, std::uint32_t limit) {
  if (episode >= limit) {
    throw std::invalid_argument(std::string(field) + ".episode " + std::to_string(episode) +
                                " is not below " + std::to_string(limit));
  }
}

}  // namespace

RoundRecord to_record(const msg::EpisodeMetrics& m) {
  check_phase("episode_metrics", m.phase());
  check_episode("episode_metrics", m.episode(), kEvalEpisodeOffset);
  if (m.scale() < 1 || m.scale() > static_cast<std::int32_t>(msg::kMaxTasks)) {
    throw std::invalid_argument("episode_metrics.scale " + std::to_string(m.scale()) +
                                " is not a number of tasks (1 to " +
                                std::to_string(msg::kMaxTasks) + ")");
  }
  return {m.run_id(),
          m.method(),
          m.scale(),
          m.seed(),
          static_cast<int>(m.episode()),
          m.phase() == 0 ? kTrainPhase : kEvalPhase,
          metrics_of(m.metrics())};
}

TrainingRecord to_record(const msg::TrainingMetrics& m) {
  check_episode("training_metrics", m.episode(), 2U * kEvalEpisodeOffset);
  if (m.station() < -1 || m.station() >= static_cast<std::int32_t>(msg::kMaxStations)) {
    throw std::invalid_argument("training_metrics.station " + std::to_string(m.station()) +
                                " is not a station (-1 for the central agent, else 0 to " +
                                std::to_string(msg::kMaxStations - 1) + ")");
  }
  return {m.run_id(),
          m.method(),
          m.station(),
          static_cast<int>(m.episode()),
          static_cast<int>(std::min<std::uint64_t>(m.updates(), 1U << 30U)),
          metrics_of(m.metrics())};
}

std::vector<LinkRecord> to_records(const msg::LinkMetrics& m) {
  check_phase("link_metrics", m.phase());
  check_episode("link_metrics", m.episode(), kEvalEpisodeOffset);  // then offset: no overflow
  LinkRecord up;
  up.run_id = m.run_id();
  up.episode = static_cast<int>(m.episode()) + (m.phase() == 0 ? 0 : kEvalEpisodeOffset);
  up.step = m.step();
  up.attempt = m.attempt();
  up.direction = "uplink";
  LinkRecord down = up;
  down.direction = "downlink";
  for (const auto& x : m.metrics()) {
    auto count = [&x] {
      const auto n = util::as_count(x.value());
      if (!n) {
        throw std::invalid_argument("link metrics: " + x.name() + " = " +
                                    std::to_string(x.value()) + " is not a count");
      }
      return *n;
    };
    const bool is_count = x.name().ends_with("_messages") || x.name().ends_with("_bytes") ||
                          x.name().ends_with("_lost");
    const std::uint64_t n = is_count ? count() : 0;
    if (x.name() == "uplink_messages") up.messages = n;
    if (x.name() == "uplink_bytes") up.bytes = n;
    if (x.name() == "uplink_cost") up.cost = x.value();
    if (x.name() == "uplink_lost") up.lost = n;
    if (x.name() == "downlink_messages") down.messages = n;
    if (x.name() == "downlink_bytes") down.bytes = n;
    if (x.name() == "downlink_cost") down.cost = x.value();
    if (x.name() == "downlink_lost") down.lost = n;
    if (x.name() == "latency_s") down.latency_s.push_back(x.value());
  }
  return {up, down};
}

EventRecord to_record(const msg::RunEvent& m) {
  if (auto problem = service::run_event_problem(m); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  check_episode("run_event", m.episode(), kEvalEpisodeOffset);
  EventRecord e{m.run_id(),
                m.source(),
                m.ordinal(),
                m.phase() == 0 ? kTrainPhase : kEvalPhase,
                static_cast<int>(m.episode()),
                m.step(),
                m.kind(),
                m.detail(),
                {}};
  for (const auto& fact : m.facts()) e.facts.emplace_back(fact.key(), fact.value());
  return e;
}

}  // namespace couav::metrics_collector
