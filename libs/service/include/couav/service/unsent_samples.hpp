// A node's record of the metrics samples it could not hand to DDS: a metrics writer (profiles
// `metrics`, `link_metrics`) keeps its newest samples until every matched reader acknowledges
// them (docs/INTERFACES.md, "QoS profiles"); a collector that is matched but acknowledges
// nothing (paused, or its database stalled) fills that history, and a write then waits only the
// profile's max_blocking_time (200 ms). write() drops such a sample and counts it per topic
// instead of holding up the run (docs/RELIABILITY.md, "A paused collector"), and then drops the
// topic's samples without trying for kRetryAfter, so that a silent collector costs the run one
// wait a second at most; the first write after that tries again. What the collector misses is
// visible (GetStateReply.unsent_samples, one log line when a topic starts dropping and one when
// it writes again).
// Thread-safe: a node's loops write while gRPC handlers read the counts.
#pragma once

#include <google/protobuf/map.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

#include "couav/transport/dds.hpp"

namespace couav::service {

class UnsentSamples {
 public:
  /// Where a log line goes (one call per line, without the newline); the default is stderr.
  using Log = std::function<void(const std::string& line)>;

  /// After a write that found its history full, the topic's samples are dropped untried for
  /// this long.
  static constexpr std::chrono::milliseconds kRetryAfter{1000};

  /// `node`: the name each log line starts with ("fleet_sim", "station_agent/2").
  explicit UnsentSamples(std::string node, Log log = {});

  /// Makes `topic` appear in counts() at 0 before anything of it is dropped.
  void track(std::string_view topic);

  /// Writes `sample`; false (and counted) if the writer's history stayed full. Any other
  /// failure of the write throws, as Writer::write does.
  template <class T, class PubSubT>
  bool write(transport::Writer<T, PubSubT>& writer, const T& sample) {
    if (!should_try(writer.topic())) return false;
    const bool written = writer.try_write(sample);
    note(writer.topic(), written);
    return written;
  }

  [[nodiscard]] std::map<std::string, std::uint64_t> counts() const;
  [[nodiscard]] std::uint64_t count(std::string_view topic) const;
  /// Copies the counts into a reply's unsent_samples map.
  void put(google::protobuf::Map<std::string, std::uint64_t>& out) const;

 private:
  struct Topic {
    std::uint64_t dropped = 0;                        // since the node started
    std::uint64_t in_this_burst = 0;                  // since the last sample written
    std::chrono::steady_clock::time_point failed_at;  // the burst's last write that timed out
  };
  // False (the sample counted as dropped) while the topic is within kRetryAfter of a write
  // that found its history full.
  bool should_try(const std::string& topic);
  void note(const std::string& topic, bool written);

  std::string node_;
  Log log_;
  mutable std::mutex mutex_;
  std::map<std::string, Topic, std::less<>> topics_;
};

}  // namespace couav::service
