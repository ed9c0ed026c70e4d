// The metrics store: an SQLite database (WAL journal, one transaction per batch) holding every
// record exactly once under its natural key. Inserting a record already stored is a counted
// no-op; inserting another value under a stored key is rejected and reported. Thread-safe: DDS
// listener threads insert while the HTTP server and gRPC handlers read. See docs/METRICS.md.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "couav/metrics_collector/records.hpp"

namespace couav::metrics_collector {

/// SQLite `PRAGMA synchronous` in WAL mode. full: every committed batch survives power loss
/// (one fsync of the WAL per batch). normal: survives a crash of the process, the last batches
/// may roll back on power loss or a kernel crash; the database stays consistent either way.
enum class Synchronous { normal, full };

/// Prometheus' default histogram buckets, seconds.
inline constexpr std::array<double, 11> kDefaultLatencyBucketsS = {
    0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};

/// Another connection held the database's lock for longer than busy_timeout_ms (SQLITE_BUSY or
/// SQLITE_LOCKED): the batch changed nothing and can be inserted again later.
class StoreBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The database could not grow (SQLITE_FULL: its disk is full, or it reached
/// StoreOptions::max_page_count): the batch changed nothing and can be inserted again once
/// there is room.
class StoreFull : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StoreOptions {
  std::string path = ":memory:";  // database file (created if missing) or ":memory:"
  Synchronous synchronous = Synchronous::full;
  int busy_timeout_ms = 5000;  // wait this long for another process holding the database lock
  /// A cap on the database's size in pages (SQLite's max_page_count; 0: none). A batch past it
  /// is refused as on a full disk (StoreFull).
  std::int64_t max_page_count = 0;
  std::vector<double> latency_buckets_s{kDefaultLatencyBucketsS.begin(),
                                        kDefaultLatencyBucketsS.end()};  // increasing
};

/// Outcome of one insert call (a batch): each record is counted under exactly one outcome.
struct InsertResult {
  std::size_t inserted = 0;         // records that stored at least one new value
  std::size_t duplicates = 0;       // records whose every value was already stored, identically
  std::size_t superseded = 0;       // link records of an earlier attempt of an episode whose later
                                    // attempt is stored: kept out (docs/RELIABILITY.md)
  std::size_t conflicts = 0;        // rejected: a key already stored with a different value
  std::size_t invalid = 0;          // rejected: a field out of range (empty id, bad phase, NaN...)
  std::vector<std::string> errors;  // one message per rejected record, naming key and field
  std::vector<std::size_t> rejected;  // the index in the batch of the record of each error

  bool ok() const { return conflicts == 0 && invalid == 0; }
};

/// Record outcomes since the store was opened (not persisted; the data are).
struct KindCounters {
  std::uint64_t inserted = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t conflicts = 0;
  std::uint64_t invalid = 0;
  std::uint64_t superseded = 0;

  friend bool operator==(const KindCounters&, const KindCounters&) = default;
};

struct Counters {
  KindCounters rounds;
  KindCounters training;
  KindCounters links;
  KindCounters events;
  std::uint64_t busy = 0;  // batches refused with StoreBusy (each changed nothing)
  std::uint64_t full = 0;  // batches refused with StoreFull (each changed nothing)

  /// Records of every kind that were already stored and changed nothing.
  std::uint64_t duplicates_ignored() const {
    return rounds.duplicates + training.duplicates + links.duplicates + events.duplicates;
  }
};

/// Filters: an unset field matches everything; episode bounds are inclusive.
struct RoundQuery {
  std::optional<std::string> run_id;
  std::optional<std::string> method;
  std::optional<int> scale;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> phase;
  std::optional<std::string> metric;
  std::optional<int> first_episode;
  std::optional<int> last_episode;
  std::optional<std::size_t> limit;  // at most this many rows, in SQL (LIMIT)
};

/// One stored round value (the long format of the CSV export).
struct RoundRow {
  std::string run_id;
  std::string method;
  int scale = 0;
  std::uint64_t seed = 0;
  int episode = 0;
  std::string phase;
  std::string metric;
  double value = 0.0;

  friend bool operator==(const RoundRow&, const RoundRow&) = default;
};

struct RoundCounts {
  std::uint64_t rounds = 0;  // distinct (run_id, method, scale, seed, phase, episode)
  std::uint64_t values = 0;  // stored (round, metric) values
};

struct TrainingQuery {
  std::optional<std::string> run_id;
  std::optional<std::string> method;
  std::optional<int> station;
  std::optional<std::string> metric;
  std::optional<int> first_episode;
  std::optional<int> last_episode;
  std::optional<std::size_t> limit;  // at most this many rows, in SQL (LIMIT)
};

struct TrainingRow {
  std::string run_id;
  std::string method;
  int station = -1;
  int episode = 0;
  int step = 0;
  std::string metric;
  double value = 0.0;

  friend bool operator==(const TrainingRow&, const TrainingRow&) = default;
};

struct LinkQuery {
  std::optional<std::string> run_id;
  std::optional<std::string> direction;
  std::optional<int> station;
  std::optional<int> first_episode;
  std::optional<int> last_episode;
  std::optional<std::size_t> limit;  // at most this many records, in SQL (LIMIT)
};

/// A run as MetricsQuery.ListRuns reports it.
struct RunInfo {
  std::string run_id;
  std::vector<std::string> methods;  // sorted, from round and training records
  int scale = 0;                     // of its first round by (method, scale, seed); 0: none
  std::uint64_t seed = 0;            // of the same round
  std::uint64_t train_rounds = 0;    // round records of its training episodes
  std::uint64_t eval_rounds = 0;     // and of its evaluation episodes
  std::uint64_t events = 0;          // EventRecords of the run
  /// The facts of fleet_sim's start event (the run's provenance); empty without one.
  std::vector<std::pair<std::string, std::string>> provenance;

  friend bool operator==(const RunInfo&, const RunInfo&) = default;
};

/// A Prometheus-style histogram: counts[i] observations <= upper_bounds[i] and > the bound
/// before (not cumulative); counts.back() counts those above every bound (+Inf).
struct Histogram {
  std::vector<double> upper_bounds;
  std::vector<std::uint64_t> counts;
  double sum = 0.0;
  std::uint64_t count = 0;

  explicit Histogram(std::vector<double> bounds = {});
  void observe(double value);
  /// Takes back one observe(value) (a stored record replaced).
  void forget(double value);
};

/// Aggregates for the Prometheus exposition and status RPCs, over everything stored (rebuilt
/// from the database when it is opened) plus the counters since opening.
struct Snapshot {
  struct LinkTotals {
    std::uint64_t messages = 0;
    std::uint64_t bytes = 0;
    std::uint64_t lost = 0;
    double cost = 0.0;
    Histogram latency_s;
  };
  /// (method, phase) -> rounds stored.
  std::map<std::pair<std::string, std::string>, std::uint64_t> rounds;
  /// (method, phase, metric) -> value of the metric in the latest stored round that has it
  /// (rounds are ordered by their first arrival).
  std::map<std::tuple<std::string, std::string, std::string>, double> last_round;
  /// direction -> link totals.
  std::map<std::string, LinkTotals> links;
  /// (method, station, metric) -> training value that reached the store last.
  std::map<std::tuple<std::string, int, std::string>, double> last_training;
  Counters counters;
  std::vector<double> latency_buckets_s;  // bounds of every latency histogram
};

class MetricsStore {
 public:
  /// Opens (or creates) the database and rebuilds the aggregates. Throws std::runtime_error
  /// naming the path if it cannot be opened, is not a couav metrics database of this schema
  /// version, or refuses the WAL journal; std::invalid_argument for bad options.
  explicit MetricsStore(StoreOptions options = {});
  ~MetricsStore();
  MetricsStore(const MetricsStore&) = delete;
  MetricsStore& operator=(const MetricsStore&) = delete;

  /// Stores a batch in one transaction (each record all-or-nothing). Rejected records are
  /// reported in the result, the others stored. Throws StoreBusy when another connection holds
  /// the database past busy_timeout_ms, StoreFull when it cannot grow (a full disk),
  /// std::runtime_error on another database failure (an I/O error): then nothing of the batch
  /// is stored.
  InsertResult insert(std::span<const RoundRecord> records);
  InsertResult insert(std::span<const TrainingRecord> records);
  InsertResult insert(std::span<const LinkRecord> records);
  InsertResult insert(std::span<const EventRecord> records);
  InsertResult insert(const RoundRecord& record) { return insert(std::span(&record, 1)); }
  InsertResult insert(const TrainingRecord& record) { return insert(std::span(&record, 1)); }
  InsertResult insert(const LinkRecord& record) { return insert(std::span(&record, 1)); }
  InsertResult insert(const EventRecord& record) { return insert(std::span(&record, 1)); }

  /// Round values ordered by run_id, method, scale, seed, phase, episode, metric.
  std::vector<RoundRow> rounds(const RoundQuery& query = {}) const;
  RoundCounts count_rounds(const RoundQuery& query = {}) const;
  /// Distinct episodes with at least one matching value, ascending.
  std::vector<int> episodes(const RoundQuery& query = {}) const;
  /// Training values ordered by run_id, method, station, episode, step, metric.
  std::vector<TrainingRow> training(const TrainingQuery& query = {}) const;
  /// Link records ordered by run_id, episode, step, direction, station.
  std::vector<LinkRecord> links(const LinkQuery& query = {}) const;
  /// The timeline of `run_id`: its events ordered by phase (train first), episode, step, source
  /// and sequence.
  std::vector<EventRecord> events(const std::string& run_id) const;
  /// Every run with anything stored, ordered by run_id. Kept from one call to the next until
  /// a batch stores something it depends on (rounds, training values, events, or link records
  /// of a run not yet listed): a dashboard polling it does not cost a scan of the database
  /// per call.
  std::vector<RunInfo> runs() const;

  Snapshot snapshot() const;
  Counters counters() const;
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::metrics_collector
