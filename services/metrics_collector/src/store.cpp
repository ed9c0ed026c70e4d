#include "couav/metrics_collector/store.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <variant>

#include "couav/metrics_collector/export.hpp"
#include "couav/util/wire.hpp"
#include "sqlite.hpp"

namespace couav::metrics_collector {
namespace {

using detail::Statement;
using detail::throw_sqlite;

// 'couv' as a big-endian integer; identifies a couav metrics database.
constexpr std::int64_t kApplicationId = 0x636F7576;
constexpr std::int64_t kSchemaVersion = 1;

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
  UNIQUE (run_id, episode, step, direction, station)
);
)sql";

std::string in_quotes(std::string_view text) { return "\"" + std::string(text) + "\""; }

std::string number(double value) { return format_number(value); }

std::string describe(const RoundRecord& r) {
  return "round (run_id=" + in_quotes(r.run_id) + ", method=" + in_quotes(r.method) +
         ", scale=" + std::to_string(r.scale) + ", seed=" + std::to_string(r.seed) +
         ", phase=" + in_quotes(r.phase) + ", episode=" + std::to_string(r.episode) + ")";
}

std::string describe(const TrainingRecord& r) {
  return "training (run_id=" + in_quotes(r.run_id) + ", method=" + in_quotes(r.method) +
         ", station=" + std::to_string(r.station) + ", episode=" + std::to_string(r.episode) +
         ", step=" + std::to_string(r.step) + ")";
}

std::string describe(const LinkRecord& r) {
  return "link (run_id=" + in_quotes(r.run_id) + ", episode=" + std::to_string(r.episode) +
         ", step=" + std::to_string(r.step) + ", direction=" + in_quotes(r.direction) +
         ", station=" + std::to_string(r.station) + ")";
}

// Validation: the first defect as "field: reason", or "" when the record is valid.
std::string check_metrics(const std::vector<Metric>& metrics) {
  if (metrics.empty()) return "metrics: empty";
  std::set<std::string_view> names;
  for (const Metric& m : metrics) {
    if (m.name.empty()) return "metrics: a metric has an empty name";
    if (auto problem = util::name_problem(m.name, "metrics: a metric name"); !problem.empty()) {
      return problem;
    }
    if (!names.insert(m.name).second) return "metrics: " + in_quotes(m.name) + " appears twice";
    if (std::isnan(m.value)) return "metrics: " + in_quotes(m.name) + " is NaN";
  }
  return {};
}

std::string check(const RoundRecord& r) {
  if (auto problem = util::run_id_problem(r.run_id); !problem.empty()) return problem;
  if (auto problem = util::name_problem(r.method, "method"); !problem.empty()) return problem;
  if (r.scale < 0) return "scale: negative";
  if (r.episode < 0) return "episode: negative";
  if (r.phase != kTrainPhase && r.phase != kEvalPhase) {
    return "phase: must be \"train\" or \"eval\", got " + in_quotes(r.phase);
  }
  return check_metrics(r.metrics);
}

std::string check(const TrainingRecord& r) {
  if (auto problem = util::run_id_problem(r.run_id); !problem.empty()) return problem;
  if (auto problem = util::name_problem(r.method, "method"); !problem.empty()) return problem;
  if (r.station < -1) return "station: must be >= -1 (-1 = central)";
  if (r.episode < 0) return "episode: negative";
  if (r.step < 0) return "step: negative";
  return check_metrics(r.metrics);
}

std::string check(const LinkRecord& r) {
  if (auto problem = util::run_id_problem(r.run_id); !problem.empty()) return problem;
  if (r.episode < 0) return "episode: negative";
  if (r.step < 0) return "step: negative";
  if (r.direction != "uplink" && r.direction != "downlink") {
    return "direction: must be \"uplink\" or \"downlink\", got " + in_quotes(r.direction);
  }
  if (r.station < 0) return "station: negative";
  if (!(r.cost >= 0.0) || std::isinf(r.cost)) return "cost: must be finite and >= 0";
  for (double latency : r.latency_s) {
    if (!(latency >= 0.0) || std::isinf(latency)) return "latency_s: must be finite and >= 0";
  }
  return {};
}

// Latency samples as little-endian IEEE doubles, 8 bytes each.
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

std::int64_t as_int64(std::uint64_t v) { return static_cast<std::int64_t>(v); }
std::uint64_t as_uint64(std::int64_t v) { return static_cast<std::uint64_t>(v); }

// A WHERE clause built from optional filters, bound in order.
class Where {
 public:
  void text(std::string_view column, const std::optional<std::string>& value) {
    if (value) add(column, " = ?", *value);
  }
  void integer(std::string_view column, const std::optional<std::int64_t>& value,
               std::string_view op = " = ?") {
    if (value) add(column, op, *value);
  }
  std::string sql() const { return clauses_.empty() ? "" : " WHERE " + clauses_; }
  void bind(Statement& statement) const {
    int index = 1;
    for (const auto& arg : args_) {
      if (const auto* s = std::get_if<std::string>(&arg)) {
        statement.bind_text(index++, *s);
      } else {
        statement.bind_int64(index++, std::get<std::int64_t>(arg));
      }
    }
  }

 private:
  void add(std::string_view column, std::string_view op,
           std::variant<std::string, std::int64_t> v) {
    if (!clauses_.empty()) clauses_ += " AND ";
    clauses_ += std::string(column) + std::string(op);
    args_.push_back(std::move(v));
  }
  std::string clauses_;
  std::vector<std::variant<std::string, std::int64_t>> args_;
};

// " LIMIT n" for a query's row limit (a number of ours, not text from the wire).
std::string limit_sql(const std::optional<std::size_t>& limit) {
  return limit ? " LIMIT " + std::to_string(*limit) : std::string();
}

template <typename T>
std::optional<std::int64_t> widen(const std::optional<T>& v) {
  if (!v) return std::nullopt;
  return static_cast<std::int64_t>(*v);
}

Where round_where(const RoundQuery& q) {
  Where w;
  w.text("r.run_id", q.run_id);
  w.text("r.method", q.method);
  w.integer("r.scale", widen(q.scale));
  if (q.seed) w.integer("r.seed", as_int64(*q.seed));
  w.text("r.phase", q.phase);
  w.text("v.metric", q.metric);
  w.integer("r.episode", widen(q.first_episode), " >= ?");
  w.integer("r.episode", widen(q.last_episode), " <= ?");
  return w;
}

constexpr const char* kRoundJoin = " FROM rounds r JOIN round_values v ON v.round_id = r.id";

}  // namespace

Histogram::Histogram(std::vector<double> bounds)
    : upper_bounds(std::move(bounds)), counts(upper_bounds.size() + 1, 0) {}

void Histogram::observe(double value) {
  const auto it = std::lower_bound(upper_bounds.begin(), upper_bounds.end(), value);
  ++counts[static_cast<std::size_t>(it - upper_bounds.begin())];
  sum += value;
  ++count;
}

struct MetricsStore::Impl {
  // Aggregates over the stored data; "order" is the row id, so "last" means last stored.
  struct Aggregates {
    std::map<std::pair<std::string, std::string>, std::uint64_t> rounds;
    std::map<std::tuple<std::string, std::string, std::string>, std::pair<std::int64_t, double>>
        last_round;
    std::map<std::string, Snapshot::LinkTotals> links;
    std::map<std::tuple<std::string, int, std::string>, std::pair<std::int64_t, double>>
        last_training;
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
    throw_sqlite(db, options.path + ": " + std::string(what));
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
    Statement s(db, sql);
    return s.step() ? s.column_int64(0) : 0;
  }

  void open_schema();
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

  // One record inside the batch transaction (and its savepoint); returns "" or the conflict
  // message. Adds the record's effect to `next` only when it returns "" (a conflict leaves
  // `next` untouched). `inserted` tells a new record from a duplicate.
  std::string put(const RoundRecord& r, Aggregates& next, bool& inserted);
  std::string put(const TrainingRecord& r, Aggregates& next, bool& inserted);
  std::string put(const LinkRecord& r, Aggregates& next, bool& inserted);

  template <typename Record>
  InsertResult insert_batch(std::span<const Record> records, KindCounters& kind);

  StoreOptions options;
  sqlite3* db = nullptr;
  mutable std::mutex mutex;
  Aggregates agg;
  Counters counters;

  struct Statements {
    Statement begin, commit, savepoint, release, rollback_to;
    Statement find_round, insert_round, insert_round_value, find_round_value;
    Statement insert_training, find_training;
    Statement insert_link, find_link;
  } statements;
};

MetricsStore::Impl::Impl(StoreOptions opts) : options(std::move(opts)) {
  if (options.path.empty()) throw std::invalid_argument("metrics store: path: empty");
  if (!std::is_sorted(options.latency_buckets_s.begin(), options.latency_buckets_s.end()) ||
      std::adjacent_find(options.latency_buckets_s.begin(), options.latency_buckets_s.end()) !=
          options.latency_buckets_s.end()) {
    throw std::invalid_argument("metrics store: latency_buckets_s: must be strictly increasing");
  }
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
    auto& s = statements;
    s.begin = Statement(db, "BEGIN IMMEDIATE");
    s.commit = Statement(db, "COMMIT");
    s.savepoint = Statement(db, "SAVEPOINT record");
    s.release = Statement(db, "RELEASE record");
    s.rollback_to = Statement(db, "ROLLBACK TO record");
    s.find_round =
        Statement(db,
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
                              " messages, bytes, cost, lost, latency_s) VALUES (?1, ?2, ?3, ?4,"
                              " ?5, ?6, ?7, ?8, ?9, ?10) ON CONFLICT DO NOTHING");
    s.find_link = Statement(db,
                            "SELECT messages, bytes, cost, lost, latency_s FROM links WHERE"
                            " run_id = ?1 AND episode = ?2 AND step = ?3 AND direction = ?4 AND"
                            " station = ?5");
    rebuild();
  } catch (...) {
    close();
    throw;
  }
}

void MetricsStore::Impl::open_schema() {
  exec("BEGIN IMMEDIATE");
  try {
    const std::int64_t app = pragma_int("PRAGMA application_id");
    const std::int64_t version = pragma_int("PRAGMA user_version");
    const std::int64_t objects = pragma_int("SELECT COUNT(*) FROM sqlite_master");
    if (app == 0 && version == 0 && objects == 0) {
      exec(kSchema);
      exec(("PRAGMA application_id = " + std::to_string(kApplicationId)).c_str());
      exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
    } else if (app != kApplicationId) {
      throw std::runtime_error(options.path + ": not a couav metrics database");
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

std::string MetricsStore::Impl::put(const RoundRecord& r, Aggregates& next, bool& inserted) {
  auto& s = statements;
  s.find_round.reset();
  s.find_round.bind_text(1, r.run_id).bind_text(2, r.method).bind_int64(3, r.scale);
  s.find_round.bind_int64(4, as_int64(r.seed)).bind_text(5, r.phase).bind_int64(6, r.episode);
  std::int64_t round_id = 0;
  bool new_round = false;
  if (s.find_round.step()) {
    round_id = s.find_round.column_int64(0);
  } else {
    s.insert_round.reset();
    s.insert_round.bind_text(1, r.run_id).bind_text(2, r.method).bind_int64(3, r.scale);
    s.insert_round.bind_int64(4, as_int64(r.seed)).bind_text(5, r.phase).bind_int64(6, r.episode);
    s.insert_round.run();
    round_id = sqlite3_last_insert_rowid(db);
    new_round = true;
  }
  s.find_round.reset();

  std::vector<const Metric*> added;
  for (const Metric& m : r.metrics) {
    s.insert_round_value.reset();
    s.insert_round_value.bind_int64(1, round_id).bind_text(2, m.name).bind_double(3, m.value);
    s.insert_round_value.run();
    if (sqlite3_changes(db) == 1) {
      added.push_back(&m);
      continue;
    }
    s.find_round_value.reset();
    s.find_round_value.bind_int64(1, round_id).bind_text(2, m.name);
    const double stored = s.find_round_value.step() ? s.find_round_value.column_double(0) : m.value;
    s.find_round_value.reset();
    if (stored != m.value) {
      return describe(r) + ": metric " + in_quotes(m.name) + ": stored " + number(stored) +
             ", received " + number(m.value);
    }
  }
  inserted = !added.empty();
  if (new_round) ++next.rounds[{r.method, r.phase}];
  for (const Metric* m : added) {
    auto& last = next.last_round[{r.method, r.phase, m->name}];
    if (round_id >= last.first) last = {round_id, m->value};
  }
  return {};
}

std::string MetricsStore::Impl::put(const TrainingRecord& r, Aggregates& next, bool& inserted) {
  auto& s = statements;
  std::vector<std::pair<std::int64_t, const Metric*>> added;
  for (const Metric& m : r.metrics) {
    s.insert_training.reset();
    s.insert_training.bind_text(1, r.run_id).bind_text(2, r.method).bind_int64(3, r.station);
    s.insert_training.bind_int64(4, r.episode).bind_int64(5, r.step).bind_text(6, m.name);
    s.insert_training.bind_double(7, m.value);
    s.insert_training.run();
    if (sqlite3_changes(db) == 1) {
      added.emplace_back(sqlite3_last_insert_rowid(db), &m);
      continue;
    }
    s.find_training.reset();
    s.find_training.bind_text(1, r.run_id).bind_text(2, r.method).bind_int64(3, r.station);
    s.find_training.bind_int64(4, r.episode).bind_int64(5, r.step).bind_text(6, m.name);
    const double stored = s.find_training.step() ? s.find_training.column_double(0) : m.value;
    s.find_training.reset();
    if (stored != m.value) {
      return describe(r) + ": metric " + in_quotes(m.name) + ": stored " + number(stored) +
             ", received " + number(m.value);
    }
  }
  inserted = !added.empty();
  for (const auto& [id, m] : added) {
    auto& last = next.last_training[{r.method, r.station, m->name}];
    if (id >= last.first) last = {id, m->value};
  }
  return {};
}

std::string MetricsStore::Impl::put(const LinkRecord& r, Aggregates& next, bool& inserted) {
  auto& s = statements;
  const std::string latency = encode(r.latency_s);
  s.insert_link.reset();
  s.insert_link.bind_text(1, r.run_id).bind_int64(2, r.episode).bind_int64(3, r.step);
  s.insert_link.bind_text(4, r.direction).bind_int64(5, r.station);
  s.insert_link.bind_int64(6, as_int64(r.messages)).bind_int64(7, as_int64(r.bytes));
  s.insert_link.bind_double(8, r.cost).bind_int64(9, as_int64(r.lost)).bind_blob(10, latency);
  s.insert_link.run();
  if (sqlite3_changes(db) == 1) {
    inserted = true;
    Snapshot::LinkTotals& totals = link_totals(next, r.direction);
    totals.messages += r.messages;
    totals.bytes += r.bytes;
    totals.cost += r.cost;
    totals.lost += r.lost;
    for (double v : r.latency_s) totals.latency_s.observe(v);
    return {};
  }
  s.find_link.reset();
  s.find_link.bind_text(1, r.run_id).bind_int64(2, r.episode).bind_int64(3, r.step);
  s.find_link.bind_text(4, r.direction).bind_int64(5, r.station);
  if (!s.find_link.step()) fail("link record vanished during insert");
  LinkRecord stored = r;
  stored.messages = as_uint64(s.find_link.column_int64(0));
  stored.bytes = as_uint64(s.find_link.column_int64(1));
  stored.cost = s.find_link.column_double(2);
  stored.lost = as_uint64(s.find_link.column_int64(3));
  const bool same_latency = s.find_link.column_blob(4) == latency;
  s.find_link.reset();
  inserted = false;
  if (stored.messages != r.messages || stored.bytes != r.bytes || stored.cost != r.cost ||
      stored.lost != r.lost || !same_latency) {
    return describe(r) + ": stored messages=" + std::to_string(stored.messages) +
           " bytes=" + std::to_string(stored.bytes) + " cost=" + number(stored.cost) +
           " lost=" + std::to_string(stored.lost) + (same_latency ? "" : " and other latencies") +
           ", received messages=" + std::to_string(r.messages) +
           " bytes=" + std::to_string(r.bytes) + " cost=" + number(r.cost) +
           " lost=" + std::to_string(r.lost);
  }
  return {};
}

template <typename Record>
InsertResult MetricsStore::Impl::insert_batch(std::span<const Record> records, KindCounters& kind) {
  InsertResult result;
  if (records.empty()) return result;
  auto& s = statements;
  Aggregates next = agg;
  s.begin.reset();
  s.begin.run();
  try {
    for (const Record& record : records) {
      if (std::string defect = check(record); !defect.empty()) {
        ++result.invalid;
        result.errors.push_back(describe(record) + ": invalid: " + defect);
        continue;
      }
      s.savepoint.reset();
      s.savepoint.run();
      bool inserted = false;
      std::string conflict = put(record, next, inserted);
      if (conflict.empty()) {
        s.release.reset();
        s.release.run();
        ++(inserted ? result.inserted : result.duplicates);
      } else {
        s.rollback_to.reset();
        s.rollback_to.run();
        s.release.reset();
        s.release.run();
        ++result.conflicts;
        result.errors.push_back(std::move(conflict) + " (conflict: record rejected)");
      }
    }
    s.commit.reset();
    s.commit.run();
  } catch (...) {
    sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  agg = std::move(next);
  kind.inserted += result.inserted;
  kind.duplicates += result.duplicates;
  kind.conflicts += result.conflicts;
  kind.invalid += result.invalid;
  return result;
}

MetricsStore::MetricsStore(StoreOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}

MetricsStore::~MetricsStore() = default;

InsertResult MetricsStore::insert(std::span<const RoundRecord> records) {
  const std::lock_guard lock(impl_->mutex);
  return impl_->insert_batch(records, impl_->counters.rounds);
}

InsertResult MetricsStore::insert(std::span<const TrainingRecord> records) {
  const std::lock_guard lock(impl_->mutex);
  return impl_->insert_batch(records, impl_->counters.training);
}

InsertResult MetricsStore::insert(std::span<const LinkRecord> records) {
  const std::lock_guard lock(impl_->mutex);
  return impl_->insert_batch(records, impl_->counters.links);
}

std::vector<RoundRow> MetricsStore::rounds(const RoundQuery& query) const {
  const std::lock_guard lock(impl_->mutex);
  const Where where = round_where(query);
  Statement s(impl_->db,
              "SELECT r.run_id, r.method, r.scale, r.seed, r.episode, r.phase, v.metric, v.value" +
                  std::string(kRoundJoin) + where.sql() +
                  " ORDER BY r.run_id, r.method, r.scale, r.seed, r.phase, r.episode, v.metric" +
                  limit_sql(query.limit));
  where.bind(s);
  std::vector<RoundRow> rows;
  while (s.step()) {
    rows.push_back({s.column_text(0), s.column_text(1), static_cast<int>(s.column_int64(2)),
                    as_uint64(s.column_int64(3)), static_cast<int>(s.column_int64(4)),
                    s.column_text(5), s.column_text(6), s.column_double(7)});
  }
  return rows;
}

RoundCounts MetricsStore::count_rounds(const RoundQuery& query) const {
  const std::lock_guard lock(impl_->mutex);
  const Where where = round_where(query);
  Statement s(impl_->db,
              "SELECT COUNT(DISTINCT r.id), COUNT(*)" + std::string(kRoundJoin) + where.sql());
  where.bind(s);
  RoundCounts counts;
  if (s.step()) {
    counts.rounds = as_uint64(s.column_int64(0));
    counts.values = as_uint64(s.column_int64(1));
  }
  return counts;
}

std::vector<int> MetricsStore::episodes(const RoundQuery& query) const {
  const std::lock_guard lock(impl_->mutex);
  const Where where = round_where(query);
  Statement s(impl_->db, "SELECT DISTINCT r.episode" + std::string(kRoundJoin) + where.sql() +
                             " ORDER BY r.episode");
  where.bind(s);
  std::vector<int> out;
  while (s.step()) out.push_back(static_cast<int>(s.column_int64(0)));
  return out;
}

std::vector<TrainingRow> MetricsStore::training(const TrainingQuery& query) const {
  const std::lock_guard lock(impl_->mutex);
  Where where;
  where.text("run_id", query.run_id);
  where.text("method", query.method);
  where.integer("station", widen(query.station));
  where.text("metric", query.metric);
  where.integer("episode", widen(query.first_episode), " >= ?");
  where.integer("episode", widen(query.last_episode), " <= ?");
  Statement s(impl_->db,
              "SELECT run_id, method, station, episode, step, metric, value FROM training_values" +
                  where.sql() + " ORDER BY run_id, method, station, episode, step, metric" +
                  limit_sql(query.limit));
  where.bind(s);
  std::vector<TrainingRow> rows;
  while (s.step()) {
    rows.push_back({s.column_text(0), s.column_text(1), static_cast<int>(s.column_int64(2)),
                    static_cast<int>(s.column_int64(3)), static_cast<int>(s.column_int64(4)),
                    s.column_text(5), s.column_double(6)});
  }
  return rows;
}

std::vector<LinkRecord> MetricsStore::links(const LinkQuery& query) const {
  const std::lock_guard lock(impl_->mutex);
  Where where;
  where.text("run_id", query.run_id);
  where.text("direction", query.direction);
  where.integer("station", widen(query.station));
  where.integer("episode", widen(query.first_episode), " >= ?");
  where.integer("episode", widen(query.last_episode), " <= ?");
  Statement s(impl_->db,
              "SELECT run_id, episode, step, direction, station, messages, bytes, cost, lost,"
              " latency_s FROM links" +
                  where.sql() + " ORDER BY run_id, episode, step, direction, station" +
                  limit_sql(query.limit));
  where.bind(s);
  std::vector<LinkRecord> out;
  while (s.step()) {
    LinkRecord r;
    r.run_id = s.column_text(0);
    r.episode = static_cast<int>(s.column_int64(1));
    r.step = static_cast<int>(s.column_int64(2));
    r.direction = s.column_text(3);
    r.station = static_cast<int>(s.column_int64(4));
    r.messages = as_uint64(s.column_int64(5));
    r.bytes = as_uint64(s.column_int64(6));
    r.cost = s.column_double(7);
    r.lost = as_uint64(s.column_int64(8));
    r.latency_s = decode(s.column_blob(9));
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RunInfo> MetricsStore::runs() const {
  const std::lock_guard lock(impl_->mutex);
  std::map<std::string, RunInfo> by_run;
  auto info = [&](const std::string& run_id) -> RunInfo& {
    RunInfo& r = by_run[run_id];
    r.run_id = run_id;
    return r;
  };
  {
    Statement s(impl_->db, "SELECT r.run_id, COUNT(DISTINCT r.id), COUNT(*)" +
                               std::string(kRoundJoin) + " GROUP BY r.run_id");
    while (s.step()) {
      RunInfo& r = info(s.column_text(0));
      r.rounds = as_uint64(s.column_int64(1));
      r.round_values = as_uint64(s.column_int64(2));
    }
  }
  {
    Statement s(impl_->db, "SELECT run_id, COUNT(*) FROM training_values GROUP BY run_id");
    while (s.step()) info(s.column_text(0)).training_values = as_uint64(s.column_int64(1));
  }
  {
    Statement s(impl_->db, "SELECT run_id, COUNT(*) FROM links GROUP BY run_id");
    while (s.step()) info(s.column_text(0)).link_records = as_uint64(s.column_int64(1));
  }
  {
    Statement s(impl_->db,
                "SELECT run_id, method FROM rounds UNION SELECT run_id, method FROM"
                " training_values ORDER BY 1, 2");
    while (s.step()) info(s.column_text(0)).methods.push_back(s.column_text(1));
  }
  std::vector<RunInfo> out;
  out.reserve(by_run.size());
  for (auto& [id, r] : by_run) out.push_back(std::move(r));
  return out;
}

Snapshot MetricsStore::snapshot() const {
  const std::lock_guard lock(impl_->mutex);
  Snapshot snap;
  snap.rounds = impl_->agg.rounds;
  for (const auto& [key, last] : impl_->agg.last_round) snap.last_round[key] = last.second;
  snap.links = impl_->agg.links;
  for (const auto& [key, last] : impl_->agg.last_training) snap.last_training[key] = last.second;
  snap.counters = impl_->counters;
  snap.latency_buckets_s = impl_->options.latency_buckets_s;
  return snap;
}

Counters MetricsStore::counters() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

const std::string& MetricsStore::path() const { return impl_->options.path; }

}  // namespace couav::metrics_collector
