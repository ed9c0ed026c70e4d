// A cache of MetricsQuery.Query replies for the metrics collector's node: dashboards and
// scripts poll the same query of the run in progress many times a second, while its rows
// change once an episode.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include "couav/control/control.pb.h"
#include "couav/metrics_collector/store.hpp"

namespace couav::metrics_collector {

/// Replies of recent Query calls, each kept while the store holds the same records of the
/// kinds it reads (Counters' inserted of rounds, training values, link records): a dashboard
/// polling the run in progress costs a read of the database per episode, not per call. A
/// reply is at least as new as what it is kept for (the counters are read before the query),
/// so none is served stale. Thread-safe; at most kEntries replies, of at most kMaxRows rows.
class QueryCache {
 public:
  static constexpr std::size_t kEntries = 8;
  static constexpr int kMaxRows = 20000;

  /// The reply of an earlier call of `request`, current at `now`, copied into `reply`; false
  /// if there is none.
  bool find(const control::QueryRequest& request, const Counters& now,
            control::QueryReply& reply) const;
  /// Keeps `reply` of `request`, read from the store at `before` (or later).
  void keep(const control::QueryRequest& request, const Counters& before,
            const control::QueryReply& reply);

 private:
  struct Entry {
    std::string request;  // serialised
    std::array<std::uint64_t, 3> basis{};
    control::QueryReply reply;
  };
  static std::array<std::uint64_t, 3> basis_of(const control::QueryRequest& request,
                                               const Counters& counters);
  mutable std::mutex mutex_;
  std::deque<Entry> entries_;  // newest first
};

}  // namespace couav::metrics_collector
