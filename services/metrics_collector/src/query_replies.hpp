// The MetricsQuery RPCs' requests checked and their replies filled from the store: the
// filters' rules, a Query's rows under its limit (in SQL where the store can), the stored
// episode numbering of training and link records, a timeline's rows. Private to the
// metrics collector's node (metrics_collector_node.cpp).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "couav/control/control.pb.h"
#include "couav/metrics_collector/sample_records.hpp"
#include "couav/metrics_collector/store.hpp"

namespace couav::metrics_collector {

/// What is wrong with a request's optional filters (empty: not given), "" when nothing is.
std::string filter_problem(const std::string& run_id, const std::string& method,
                           const std::string& metric);
/// An optional phase that is set must be one (proto3 keeps any enum number it is sent).
std::string phase_problem(bool has_phase, int phase);
/// What is wrong with a Query request, "" when nothing is.
std::string query_problem(const control::QueryRequest& request);

// A Query's reply against its limit (0: no limit).
class QueryRows {
 public:
  QueryRows(const control::QueryRequest& request, control::QueryReply& reply)
      : limit_(request.limit() == 0 ? std::numeric_limits<std::uint32_t>::max() : request.limit()),
        reply_(reply) {}

  [[nodiscard]] bool full() const {
    return static_cast<std::uint32_t>(reply_.rows_size()) >= limit_;
  }
  // What is left of the limit, for the store to apply in SQL (a limit of 10 does not load
  // a million rows first).
  [[nodiscard]] std::size_t remaining() const {
    return limit_ - static_cast<std::uint32_t>(reply_.rows_size());
  }
  control::MetricRow* add() { return reply_.add_rows(); }

 private:
  std::uint32_t limit_;
  control::QueryReply& reply_;
};

// Training and link records number evaluation episodes from kEvalEpisodeOffset: a phase
// and an episode range are one range of stored episodes, which the store filters in SQL.
// Without a phase, a range is filtered after the store (and the limit too).
struct StoredEpisodes {
  std::optional<int> first;
  std::optional<int> last;
  bool filters_in_sql = false;
};

StoredEpisodes stored_episodes(const control::QueryRequest& request);

void query_rounds(const MetricsStore& store, const control::QueryRequest& request, QueryRows& rows);
void query_training(const MetricsStore& store, const control::QueryRequest& request,
                    const StoredEpisodes& stored, QueryRows& rows);
void query_links(const MetricsStore& store, const control::QueryRequest& request,
                 const StoredEpisodes& stored, QueryRows& rows);
/// One event of a run's timeline as the Timeline RPC returns it.
void fill_event_row(const EventRecord& e, control::RunEventRow& row);

}  // namespace couav::metrics_collector
