// What the metrics store's sources share: MetricsStore::Impl (the one SQLite connection, its
// prepared statements and the aggregates over the stored data) and the helpers of more than one
// source. store_schema.cpp opens the database and rebuilds the aggregates, store_ingest.cpp
// inserts batches, store_queries.cpp reads. Private to the metrics collector; every use of an
// Impl holds its mutex (the MetricsStore methods take it), so nothing here locks.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "couav/metrics_collector/store.hpp"
#include "sqlite.hpp"

namespace couav::metrics_collector {
namespace detail {

// `text` in double quotes, as the store's messages name values. Appended rather than
// "\"" + std::string(text) + "\"": GCC 12 warns falsely (-Wrestrict) on that form in a
// function that is not internal to one source.
inline std::string in_quotes(std::string_view text) {
  std::string out = "\"";
  out += text;
  out += '"';
  return out;
}

// The links table's latency_s column: latency samples as little-endian IEEE doubles, 8 bytes
// each, so that a stored record reads back bit for bit on any platform.
std::string encode(const std::vector<double>& values);
std::vector<double> decode(std::string_view bytes);

// SQLite integers are signed: unsigned values (seeds, counts) are stored as their bit pattern.
inline std::int64_t as_int64(std::uint64_t v) { return static_cast<std::int64_t>(v); }
inline std::uint64_t as_uint64(std::int64_t v) { return static_cast<std::uint64_t>(v); }

// The run_events table's facts column: "key=value" lines.
std::string encode_facts(const std::vector<std::pair<std::string, std::string>>& facts);
std::vector<std::pair<std::string, std::string>> decode_facts(std::string_view text);

inline constexpr const char* kRoundJoin = " FROM rounds r JOIN round_values v ON v.round_id = r.id";

}  // namespace detail

struct MetricsStore::Impl {
  // Aggregates over the stored data; "order" is the row id, so "last" means last stored.
  struct Aggregates {
    std::map<std::pair<std::string, std::string>, std::uint64_t> rounds;
    std::map<std::tuple<std::string, std::string, std::string>, std::pair<std::int64_t, double>>
        last_round;
    std::map<std::string, Snapshot::LinkTotals> links;
    std::map<std::tuple<std::string, int, std::string>, std::pair<std::int64_t, double>>
        last_training;
    std::set<std::string> link_runs;  // runs with link records
  };

  explicit Impl(StoreOptions opts);
  ~Impl() { close(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void close() {
    statements = {};
    if (db != nullptr) sqlite3_close(db);
    db = nullptr;
  }

  [[noreturn]] void fail(std::string_view what) const {
    detail::throw_sqlite(db, options.path + ": " + std::string(what));
  }

  void exec(const char* sql) {
    char* message = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string text = message != nullptr ? message : sqlite3_errmsg(db);
      sqlite3_free(message);
      throw std::runtime_error(options.path + ": " + text);
    }
  }

  std::int64_t pragma_int(const char* sql) {
    detail::Statement s(db, sql);
    return s.step() ? s.column_int64(0) : 0;
  }

  void open_schema();
  void prepare_statements();
  void rebuild();
  Snapshot::LinkTotals& link_totals(Aggregates& into, const std::string& direction) const {
    auto it = into.links.find(direction);
    if (it == into.links.end()) {
      Snapshot::LinkTotals totals;
      totals.latency_s = Histogram(options.latency_buckets_s);
      it = into.links.emplace(direction, std::move(totals)).first;
    }
    return it->second;
  }

  // What put() made of a record it did not refuse.
  enum class Stored : std::uint8_t {
    kNew,         // at least one new value stored
    kAlready,     // every value already stored, identically (a duplicate)
    kSuperseded,  // of an earlier attempt of an episode whose later attempt is stored (links)
  };
  // One record inside the batch transaction (and its savepoint); returns "" or the conflict
  // message. Adds the record's effect to `next` only when it returns "" (a conflict leaves
  // `next` untouched); `stored` says what became of it.
  std::string put(const RoundRecord& r, Aggregates& next, Stored& stored);
  std::string put(const TrainingRecord& r, Aggregates& next, Stored& stored);
  std::string put(const LinkRecord& r, Aggregates& next, Stored& stored);
  std::string put(const EventRecord& r, Aggregates& next, Stored& stored);

  template <typename Record>
  InsertResult insert_batch(std::span<const Record> records, KindCounters& kind);
  template <typename Record>
  InsertResult insert_batch_once(std::span<const Record> records, KindCounters& kind);

  StoreOptions options;
  sqlite3* db = nullptr;
  mutable std::mutex mutex;
  Aggregates agg;
  Counters counters;
  // runs()' last answer and what it was computed from: the records of each kind that it
  // depends on stored so far (Counters' inserted) and the runs with link records.
  struct RunsCache {
    std::vector<RunInfo> runs;
    std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, std::size_t> basis;
    bool valid = false;
  };
  mutable RunsCache runs_cache;
  [[nodiscard]] std::vector<RunInfo> list_runs() const;

  struct Statements {
    detail::Statement begin, commit, savepoint, release, rollback_to;
    detail::Statement find_round, insert_round, insert_round_value, find_round_value;
    detail::Statement insert_training, find_training;
    detail::Statement insert_link, find_link, latest_link_attempt, earlier_link_attempts,
        drop_link_attempts;
    detail::Statement insert_event, find_event;
  } statements;
};

}  // namespace couav::metrics_collector
