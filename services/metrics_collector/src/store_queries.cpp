// Reading the store: the filtered, ordered queries of store.hpp (each one SQL statement whose
// WHERE clause binds the filters given, with the row limit in SQL), the per-run summary, and
// the snapshot of the aggregates for the Prometheus exposition.
#include <algorithm>
#include <variant>

#include "store_impl.hpp"

namespace couav::metrics_collector {
namespace {

using detail::as_int64;
using detail::as_uint64;
using detail::decode;
using detail::kRoundJoin;
using detail::Statement;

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

}  // namespace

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
              " latency_s, attempt FROM links" +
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
    r.attempt = static_cast<std::uint32_t>(s.column_int64(10));
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<EventRecord> MetricsStore::events(const std::string& run_id) const {
  const std::lock_guard lock(impl_->mutex);
  // "train" sorts before "eval" only by name's reverse: a CASE keeps training first.
  Statement s(impl_->db,
              "SELECT source, sequence, phase, episode, step, kind, detail, facts FROM run_events"
              " WHERE run_id = ?1 ORDER BY CASE phase WHEN 'train' THEN 0 ELSE 1 END, episode,"
              " step, source, sequence");
  s.bind_text(1, run_id);
  std::vector<EventRecord> out;
  while (s.step()) {
    EventRecord& e = out.emplace_back();
    e.run_id = run_id;
    e.source = s.column_text(0);
    e.sequence = static_cast<std::uint32_t>(s.column_int64(1));
    e.phase = s.column_text(2);
    e.episode = static_cast<int>(s.column_int64(3));
    e.step = static_cast<int>(s.column_int64(4));
    e.kind = s.column_text(5);
    e.detail = s.column_text(6);
    e.facts = detail::decode_facts(s.column_text(7));
  }
  return out;
}

std::vector<RunInfo> MetricsStore::runs() const {
  const std::lock_guard lock(impl_->mutex);
  auto& cache = impl_->runs_cache;
  const auto& c = impl_->counters;
  const auto basis = std::tuple(c.rounds.inserted, c.training.inserted, c.events.inserted,
                                impl_->agg.link_runs.size());
  if (!cache.valid || cache.basis != basis) {
    cache.runs = impl_->list_runs();
    cache.basis = basis;
    cache.valid = true;
  }
  return cache.runs;
}

// The runs, read from the database (under the mutex): a scan of the rounds (one row per
// episode) and of the training values' run and method index, and the events.
std::vector<RunInfo> MetricsStore::Impl::list_runs() const {
  std::map<std::string, RunInfo> by_run;
  auto info = [&](const std::string& run_id) -> RunInfo& {
    RunInfo& r = by_run[run_id];
    r.run_id = run_id;
    return r;
  };
  {
    // In (method, scale, seed) order: a run's first group gives its scale and seed.
    Statement s(
        db,
        "SELECT run_id, method, scale, seed, phase, COUNT(*) FROM rounds"
        " GROUP BY run_id, method, scale, seed, phase ORDER BY run_id, method, scale, seed");
    while (s.step()) {
      const bool first = !by_run.contains(s.column_text(0));
      RunInfo& r = info(s.column_text(0));
      if (first) {
        r.scale = static_cast<int>(s.column_int64(2));
        r.seed = as_uint64(s.column_int64(3));
      }
      (s.column_text(4) == kEvalPhase ? r.eval_rounds : r.train_rounds) +=
          as_uint64(s.column_int64(5));
      r.methods.push_back(s.column_text(1));
    }
  }
  {
    Statement s(db, "SELECT DISTINCT run_id, method FROM training_values");
    while (s.step()) info(s.column_text(0)).methods.push_back(s.column_text(1));
  }
  for (const std::string& run_id : agg.link_runs) info(run_id);
  {
    Statement s(db, "SELECT run_id, COUNT(*) FROM run_events GROUP BY run_id");
    while (s.step()) info(s.column_text(0)).events = as_uint64(s.column_int64(1));
  }
  {
    // The first start event fleet_sim wrote for the run: its facts are the run's provenance.
    Statement s(db,
                "SELECT run_id, facts FROM run_events WHERE kind = 'start' AND source ="
                " 'fleet_sim' ORDER BY run_id, sequence DESC");
    while (s.step()) info(s.column_text(0)).provenance = detail::decode_facts(s.column_text(1));
  }
  std::vector<RunInfo> out;
  out.reserve(by_run.size());
  for (auto& [id, r] : by_run) {
    std::sort(r.methods.begin(), r.methods.end());
    r.methods.erase(std::unique(r.methods.begin(), r.methods.end()), r.methods.end());
    out.push_back(std::move(r));
  }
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

}  // namespace couav::metrics_collector
