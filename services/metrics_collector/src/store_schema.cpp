// Opening a metrics database: the schema (created in an empty file, else checked by its
// application id and version), the connection's pragmas (WAL journal, synchronous level), the
// prepared statements, and the aggregates rebuilt from what is stored. Also the latency_s
// column codec and Histogram, which the aggregates use. Throws as MetricsStore's constructor
// documents (store.hpp); a failure leaves no connection open.
#include <algorithm>
#include <bit>
#include <stdexcept>

#include "store_impl.hpp"

namespace couav::metrics_collector {
namespace {

using detail::as_uint64;
using detail::decode;
using detail::in_quotes;
using detail::kRoundJoin;
using detail::Statement;

// 'couv' as a big-endian integer; identifies a couav metrics database.
constexpr std::int64_t kApplicationId = 0x636F7576;
// 2 added run_events, 3 the links' attempt; an older database is brought to 3 when it is
// opened (the table and the column are added, at attempt 0; nothing else changes).
constexpr std::int64_t kSchemaVersion = 3;

constexpr const char* kSchema = R"sql(
CREATE TABLE rounds (
  id INTEGER PRIMARY KEY,
  run_id TEXT NOT NULL,
  method TEXT NOT NULL,
  scale INTEGER NOT NULL,
  seed INTEGER NOT NULL,
  phase TEXT NOT NULL,
  episode INTEGER NOT NULL,
  UNIQUE (run_id, method, scale, seed, phase, episode)
);
CREATE TABLE round_values (
  round_id INTEGER NOT NULL REFERENCES rounds (id),
  metric TEXT NOT NULL,
  value REAL NOT NULL,
  PRIMARY KEY (round_id, metric)
) WITHOUT ROWID;
CREATE TABLE training_values (
  id INTEGER PRIMARY KEY,
  run_id TEXT NOT NULL,
  method TEXT NOT NULL,
  station INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  step INTEGER NOT NULL,
  metric TEXT NOT NULL,
  value REAL NOT NULL,
  UNIQUE (run_id, method, station, episode, step, metric)
);
CREATE TABLE links (
  id INTEGER PRIMARY KEY,
  run_id TEXT NOT NULL,
  episode INTEGER NOT NULL,
  step INTEGER NOT NULL,
  direction TEXT NOT NULL,
  station INTEGER NOT NULL,
  messages INTEGER NOT NULL,
  bytes INTEGER NOT NULL,
  cost REAL NOT NULL,
  lost INTEGER NOT NULL,
  latency_s BLOB NOT NULL,
  attempt INTEGER NOT NULL DEFAULT 0,
  UNIQUE (run_id, episode, step, direction, station)
);
CREATE INDEX links_by_attempt ON links (run_id, episode, attempt);
)sql";

// A run's provenance (EventRecord): facts as "key=value" lines (keys have no '=', values no
// newline: the store checks both).
constexpr const char* kEventsSchema = R"sql(
CREATE TABLE run_events (
  id INTEGER PRIMARY KEY,
  run_id TEXT NOT NULL,
  source TEXT NOT NULL,
  sequence INTEGER NOT NULL,
  phase TEXT NOT NULL,
  episode INTEGER NOT NULL,
  step INTEGER NOT NULL,
  kind TEXT NOT NULL,
  detail TEXT NOT NULL,
  facts TEXT NOT NULL,
  UNIQUE (run_id, source, sequence)
);
)sql";

// Version 3: the attempt of the episode each link record is of (LinkRecord::attempt), and the
// index each link record's look-up of its episode's latest attempt goes through.
constexpr const char* kLinkAttemptColumn =
    "ALTER TABLE links ADD COLUMN attempt INTEGER NOT NULL DEFAULT 0;"
    " CREATE INDEX links_by_attempt ON links (run_id, episode, attempt)";

}  // namespace

namespace detail {

std::string encode(const std::vector<double>& values) {
  std::string out;
  out.reserve(values.size() * 8);
  for (double v : values) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (unsigned i = 0; i < 8; ++i) out.push_back(static_cast<char>((bits >> (8U * i)) & 0xFFU));
  }
  return out;
}

std::vector<double> decode(std::string_view bytes) {
  std::vector<double> out(bytes.size() / 8);
  for (std::size_t k = 0; k < out.size(); ++k) {
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < 8; ++i) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[8 * k + i])) << (8U * i);
    }
    out[k] = std::bit_cast<double>(bits);
  }
  return out;
}

}  // namespace detail

Histogram::Histogram(std::vector<double> bounds)
    : upper_bounds(std::move(bounds)), counts(upper_bounds.size() + 1, 0) {}

void Histogram::observe(double value) {
  const auto it = std::lower_bound(upper_bounds.begin(), upper_bounds.end(), value);
  ++counts[static_cast<std::size_t>(it - upper_bounds.begin())];
  sum += value;
  ++count;
}

void Histogram::forget(double value) {
  const auto it = std::lower_bound(upper_bounds.begin(), upper_bounds.end(), value);
  --counts[static_cast<std::size_t>(it - upper_bounds.begin())];
  sum -= value;
  --count;
}

namespace {

// std::invalid_argument naming the option that is wrong.
void check_options(const StoreOptions& options) {
  if (options.path.empty()) throw std::invalid_argument("metrics store: path: empty");
  if (options.max_page_count < 0) {
    throw std::invalid_argument("metrics store: max_page_count: negative");
  }
  if (!std::is_sorted(options.latency_buckets_s.begin(), options.latency_buckets_s.end()) ||
      std::adjacent_find(options.latency_buckets_s.begin(), options.latency_buckets_s.end()) !=
          options.latency_buckets_s.end()) {
    throw std::invalid_argument("metrics store: latency_buckets_s: must be strictly increasing");
  }
}

}  // namespace

MetricsStore::Impl::Impl(StoreOptions opts) : options(std::move(opts)) {
  check_options(options);
  // One connection serialised by `mutex`: SQLite's own mutexes are not needed.
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  if (sqlite3_open_v2(options.path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    const std::string message = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    close();
    throw std::runtime_error(options.path + ": cannot open metrics database: " + message);
  }
  try {
    sqlite3_extended_result_codes(db, 1);
    sqlite3_busy_timeout(db, options.busy_timeout_ms);
    {
      Statement journal(db, "PRAGMA journal_mode = WAL");
      const std::string mode = journal.step() ? journal.column_text(0) : "";
      if (options.path != ":memory:" && mode != "wal") {
        throw std::runtime_error(options.path + ": the WAL journal is unavailable (mode " +
                                 in_quotes(mode) + ")");
      }
    }
    exec(options.synchronous == Synchronous::full ? "PRAGMA synchronous = FULL"
                                                  : "PRAGMA synchronous = NORMAL");
    exec("PRAGMA foreign_keys = ON");
    open_schema();
    if (options.max_page_count > 0) {
      // Set after the schema is there, so that the cap cannot refuse the database itself.
      Statement cap(db, "PRAGMA max_page_count = " + std::to_string(options.max_page_count));
      (void)cap.step();
    }
    prepare_statements();
    rebuild();
  } catch (...) {
    close();
    throw;
  }
}

void MetricsStore::Impl::prepare_statements() {
  auto& s = statements;
  s.begin = Statement(db, "BEGIN IMMEDIATE");
  s.commit = Statement(db, "COMMIT");
  s.savepoint = Statement(db, "SAVEPOINT record");
  s.release = Statement(db, "RELEASE record");
  s.rollback_to = Statement(db, "ROLLBACK TO record");
  s.find_round = Statement(db,
                           "SELECT id FROM rounds WHERE run_id = ?1 AND method = ?2 AND scale = ?3"
                           " AND seed = ?4 AND phase = ?5 AND episode = ?6");
  s.insert_round = Statement(
      db,
      "INSERT INTO rounds (run_id, method, scale, seed, phase, episode) VALUES (?1, ?2, ?3,"
      " ?4, ?5, ?6)");
  s.insert_round_value = Statement(db,
                                   "INSERT INTO round_values (round_id, metric, value) VALUES"
                                   " (?1, ?2, ?3) ON CONFLICT DO NOTHING");
  s.find_round_value =
      Statement(db, "SELECT value FROM round_values WHERE round_id = ?1 AND metric = ?2");
  s.insert_training = Statement(db,
                                "INSERT INTO training_values (run_id, method, station, episode,"
                                " step, metric, value) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"
                                " ON CONFLICT DO NOTHING");
  s.find_training = Statement(db,
                              "SELECT value FROM training_values WHERE run_id = ?1 AND method ="
                              " ?2 AND station = ?3 AND episode = ?4 AND step = ?5 AND metric"
                              " = ?6");
  s.insert_link = Statement(db,
                            "INSERT INTO links (run_id, episode, step, direction, station,"
                            " messages, bytes, cost, lost, latency_s, attempt) VALUES (?1, ?2,"
                            " ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) ON CONFLICT DO NOTHING");
  s.latest_link_attempt = Statement(db,
                                    "SELECT attempt FROM links WHERE run_id = ?1 AND episode ="
                                    " ?2 ORDER BY attempt DESC LIMIT 1");
  s.earlier_link_attempts = Statement(db,
                                      "SELECT direction, messages, bytes, cost, lost, latency_s"
                                      " FROM links WHERE run_id = ?1 AND episode = ?2 AND"
                                      " attempt < ?3");
  s.drop_link_attempts = Statement(db,
                                   "DELETE FROM links WHERE run_id = ?1 AND episode = ?2 AND"
                                   " attempt < ?3");
  s.find_link = Statement(db,
                          "SELECT messages, bytes, cost, lost, latency_s FROM links WHERE"
                          " run_id = ?1 AND episode = ?2 AND step = ?3 AND direction = ?4 AND"
                          " station = ?5");
  s.insert_event = Statement(db,
                             "INSERT INTO run_events (run_id, source, sequence, phase, episode,"
                             " step, kind, detail, facts) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7,"
                             " ?8, ?9) ON CONFLICT DO NOTHING");
  s.find_event = Statement(db,
                           "SELECT phase, episode, step, kind, detail, facts FROM run_events"
                           " WHERE run_id = ?1 AND source = ?2 AND sequence = ?3");
}

void MetricsStore::Impl::open_schema() {
  exec("BEGIN IMMEDIATE");
  try {
    const std::int64_t app = pragma_int("PRAGMA application_id");
    const std::int64_t version = pragma_int("PRAGMA user_version");
    const std::int64_t objects = pragma_int("SELECT COUNT(*) FROM sqlite_master");
    if (app == 0 && version == 0 && objects == 0) {
      exec(kSchema);
      exec(kEventsSchema);
      exec(("PRAGMA application_id = " + std::to_string(kApplicationId)).c_str());
      exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
    } else if (app != kApplicationId) {
      throw std::runtime_error(options.path + ": not a couav metrics database");
    } else if (version == 1 || version == 2) {
      if (version == 1) exec(kEventsSchema);
      exec(kLinkAttemptColumn);
      exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
    } else if (version != kSchemaVersion) {
      throw std::runtime_error(options.path + ": metrics schema version " +
                               std::to_string(version) + ", this build reads version " +
                               std::to_string(kSchemaVersion));
    }
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

void MetricsStore::Impl::rebuild() {
  agg = {};
  {
    Statement s(db, "SELECT method, phase, COUNT(*) FROM rounds GROUP BY method, phase");
    while (s.step()) {
      agg.rounds[{s.column_text(0), s.column_text(1)}] = as_uint64(s.column_int64(2));
    }
  }
  {
    // SQLite takes the bare column `v.value` from the row holding MAX(r.id).
    Statement s(db, "SELECT r.method, r.phase, v.metric, MAX(r.id), v.value" +
                        std::string(kRoundJoin) + " GROUP BY r.method, r.phase, v.metric");
    while (s.step()) {
      agg.last_round[{s.column_text(0), s.column_text(1), s.column_text(2)}] = {s.column_int64(3),
                                                                                s.column_double(4)};
    }
  }
  {
    Statement s(db,
                "SELECT method, station, metric, MAX(id), value FROM training_values"
                " GROUP BY method, station, metric");
    while (s.step()) {
      agg.last_training[{s.column_text(0), static_cast<int>(s.column_int64(1)), s.column_text(2)}] =
          {s.column_int64(3), s.column_double(4)};
    }
  }
  {
    Statement s(db, "SELECT DISTINCT run_id FROM links");
    while (s.step()) agg.link_runs.insert(s.column_text(0));
  }
  {
    Statement s(db, "SELECT direction, messages, bytes, cost, lost, latency_s FROM links");
    while (s.step()) {
      Snapshot::LinkTotals& totals = link_totals(agg, s.column_text(0));
      totals.messages += as_uint64(s.column_int64(1));
      totals.bytes += as_uint64(s.column_int64(2));
      totals.cost += s.column_double(3);
      totals.lost += as_uint64(s.column_int64(4));
      for (double latency : decode(s.column_blob(5))) totals.latency_s.observe(latency);
    }
  }
}

MetricsStore::MetricsStore(StoreOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}

MetricsStore::~MetricsStore() = default;

const std::string& MetricsStore::path() const { return impl_->options.path; }

}  // namespace couav::metrics_collector
