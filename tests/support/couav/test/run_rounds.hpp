// A run's per-round metrics as the collector stores them, read back over its control API: what
// tests compare between deployments (embedded, processes, secured or not).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <utility>

#include "couav/cli/control_client.hpp"

namespace couav::test {

using Rounds = std::map<std::pair<int, int>, std::map<std::string, double>>;  // (phase, episode)

inline Rounds rounds_of(const cli::ControlClient& metrics, const std::string& run_id) {
  control::QueryRequest q;
  q.set_run_id(run_id);
  q.set_source(control::METRIC_SOURCE_EPISODE);
  Rounds rounds;
  const auto reply = metrics.query(q);
  for (const auto& row : reply.rows()) {
    rounds[{row.phase(), static_cast<int>(row.episode())}][row.metric()] = row.value();
  }
  return rounds;
}

// The metrics reach the collector asynchronously after the run ends: wait until all are in.
inline void wait_for_samples(const cli::ControlClient& metrics, const std::string& run_id,
                             std::uint64_t expected) {
  control::CountRequest c;
  c.set_run_id(run_id);
  for (int i = 0; i < 200 && metrics.count(c).episode_samples() < expected; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // polling an RPC, not DDS
  }
}

}  // namespace couav::test
