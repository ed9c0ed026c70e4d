// Inserting batches: each record is validated, then stored inside the batch's transaction
// under its own savepoint, so a rejected record (invalid, or a conflict with a stored value)
// leaves the others stored; the aggregates change only when the batch commits. Exactly once:
// a record already stored identically is a counted duplicate (store.hpp).
#include <cmath>
#include <set>

#include "couav/metrics_collector/export.hpp"
#include "couav/util/wire.hpp"
#include "store_impl.hpp"

namespace couav::metrics_collector {
namespace {

using detail::as_int64;
using detail::as_uint64;
using detail::decode;
using detail::encode;
using detail::in_quotes;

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

std::string describe(const EventRecord& r) {
  return "event (run_id=" + in_quotes(r.run_id) + ", source=" + in_quotes(r.source) +
         ", sequence=" + std::to_string(r.sequence) + ")";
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

std::string check(const EventRecord& r) {
  if (auto problem = util::run_id_problem(r.run_id); !problem.empty()) return problem;
  if (auto problem = util::run_id_problem(r.source, "source"); !problem.empty()) return problem;
  if (r.phase != kTrainPhase && r.phase != kEvalPhase) {
    return "phase: must be \"train\" or \"eval\", got " + in_quotes(r.phase);
  }
  if (r.episode < 0) return "episode: negative";
  if (r.step < 0) return "step: negative";
  if (auto problem = util::name_problem(r.kind, "kind"); !problem.empty()) return problem;
  if (r.detail.find('\n') != std::string::npos) return "detail: a newline";
  for (const auto& [key, value] : r.facts) {
    if (auto problem = util::name_problem(key, "facts: a key"); !problem.empty()) return problem;
    if (value.find('\n') != std::string::npos) return "facts: " + in_quotes(key) + ": a newline";
  }
  return {};
}

}  // namespace

std::string detail::encode_facts(const std::vector<std::pair<std::string, std::string>>& facts) {
  std::string out;
  for (const auto& [key, value] : facts) out.append(key).append("=").append(value).append("\n");
  return out;
}

std::vector<std::pair<std::string, std::string>> detail::decode_facts(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> out;
  while (!text.empty()) {
    const auto end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    const auto eq = line.find('=');
    out.emplace_back(std::string(line.substr(0, eq)), eq == std::string_view::npos
                                                          ? std::string()
                                                          : std::string(line.substr(eq + 1)));
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return out;
}

std::string MetricsStore::Impl::put(const RoundRecord& r, Aggregates& next, Stored& stored) {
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
    const double kept = s.find_round_value.step() ? s.find_round_value.column_double(0) : m.value;
    s.find_round_value.reset();
    if (kept != m.value) {
      return describe(r) + ": metric " + in_quotes(m.name) + ": stored " + number(kept) +
             ", received " + number(m.value);
    }
  }
  stored = added.empty() ? Stored::kAlready : Stored::kNew;
  if (new_round) ++next.rounds[{r.method, r.phase}];
  for (const Metric* m : added) {
    auto& last = next.last_round[{r.method, r.phase, m->name}];
    if (round_id >= last.first) last = {round_id, m->value};
  }
  return {};
}

std::string MetricsStore::Impl::put(const TrainingRecord& r, Aggregates& next, Stored& stored) {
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
    const double kept = s.find_training.step() ? s.find_training.column_double(0) : m.value;
    s.find_training.reset();
    if (kept != m.value) {
      return describe(r) + ": metric " + in_quotes(m.name) + ": stored " + number(kept) +
             ", received " + number(m.value);
    }
  }
  stored = added.empty() ? Stored::kAlready : Stored::kNew;
  for (const auto& [id, m] : added) {
    auto& last = next.last_training[{r.method, r.station, m->name}];
    if (id >= last.first) last = {id, m->value};
  }
  return {};
}

std::string MetricsStore::Impl::put(const LinkRecord& r, Aggregates& next, Stored& stored) {
  auto& s = statements;
  // One attempt of an episode is kept (docs/RELIABILITY.md, "Link metrics of an abandoned
  // attempt"): the latest. An earlier attempt's record is kept out once a later one is stored;
  // a later attempt's first record removes the earlier attempt's rows of that episode.
  s.latest_link_attempt.reset();
  s.latest_link_attempt.bind_text(1, r.run_id).bind_int64(2, r.episode);
  const bool any = s.latest_link_attempt.step();
  const std::int64_t latest = any ? s.latest_link_attempt.column_int64(0) : 0;
  s.latest_link_attempt.reset();
  if (any && latest > r.attempt) {
    stored = Stored::kSuperseded;
    return {};
  }
  if (any && latest < r.attempt) {
    // The totals are of what is stored (as when they are rebuilt at opening): the rows going
    // are taken out of them.
    s.earlier_link_attempts.reset();
    s.earlier_link_attempts.bind_text(1, r.run_id).bind_int64(2, r.episode);
    s.earlier_link_attempts.bind_int64(3, r.attempt);
    while (s.earlier_link_attempts.step()) {
      Snapshot::LinkTotals& totals = link_totals(next, s.earlier_link_attempts.column_text(0));
      totals.messages -= as_uint64(s.earlier_link_attempts.column_int64(1));
      totals.bytes -= as_uint64(s.earlier_link_attempts.column_int64(2));
      totals.cost -= s.earlier_link_attempts.column_double(3);
      totals.lost -= as_uint64(s.earlier_link_attempts.column_int64(4));
      for (double v : decode(s.earlier_link_attempts.column_blob(5))) totals.latency_s.forget(v);
    }
    s.earlier_link_attempts.reset();
    s.drop_link_attempts.reset();
    s.drop_link_attempts.bind_text(1, r.run_id).bind_int64(2, r.episode).bind_int64(3, r.attempt);
    s.drop_link_attempts.run();
  }
  const std::string latency = encode(r.latency_s);
  s.insert_link.reset();
  s.insert_link.bind_text(1, r.run_id).bind_int64(2, r.episode).bind_int64(3, r.step);
  s.insert_link.bind_text(4, r.direction).bind_int64(5, r.station);
  s.insert_link.bind_int64(6, as_int64(r.messages)).bind_int64(7, as_int64(r.bytes));
  s.insert_link.bind_double(8, r.cost).bind_int64(9, as_int64(r.lost)).bind_blob(10, latency);
  s.insert_link.bind_int64(11, r.attempt);
  s.insert_link.run();
  if (sqlite3_changes(db) == 1) {
    stored = Stored::kNew;
    Snapshot::LinkTotals& totals = link_totals(next, r.direction);
    totals.messages += r.messages;
    totals.bytes += r.bytes;
    totals.cost += r.cost;
    totals.lost += r.lost;
    for (double v : r.latency_s) totals.latency_s.observe(v);
    if (!next.link_runs.contains(r.run_id)) next.link_runs.insert(r.run_id);
    return {};
  }
  s.find_link.reset();
  s.find_link.bind_text(1, r.run_id).bind_int64(2, r.episode).bind_int64(3, r.step);
  s.find_link.bind_text(4, r.direction).bind_int64(5, r.station);
  if (!s.find_link.step()) fail("link record vanished during insert");
  LinkRecord kept = r;
  kept.messages = as_uint64(s.find_link.column_int64(0));
  kept.bytes = as_uint64(s.find_link.column_int64(1));
  kept.cost = s.find_link.column_double(2);
  kept.lost = as_uint64(s.find_link.column_int64(3));
  const bool same_latency = s.find_link.column_blob(4) == latency;
  s.find_link.reset();
  stored = Stored::kAlready;
  if (kept.messages != r.messages || kept.bytes != r.bytes || kept.cost != r.cost ||
      kept.lost != r.lost || !same_latency) {
    return describe(r) + ": stored messages=" + std::to_string(kept.messages) +
           " bytes=" + std::to_string(kept.bytes) + " cost=" + number(kept.cost) +
           " lost=" + std::to_string(kept.lost) + (same_latency ? "" : " and other latencies") +
           ", received messages=" + std::to_string(r.messages) +
           " bytes=" + std::to_string(r.bytes) + " cost=" + number(r.cost) +
           " lost=" + std::to_string(r.lost);
  }
  return {};
}

std::string MetricsStore::Impl::put(const EventRecord& r, Aggregates& /*next*/, Stored& stored) {
  auto& s = statements;
  const std::string facts = detail::encode_facts(r.facts);
  s.insert_event.reset();
  s.insert_event.bind_text(1, r.run_id).bind_text(2, r.source).bind_int64(3, r.sequence);
  s.insert_event.bind_text(4, r.phase).bind_int64(5, r.episode).bind_int64(6, r.step);
  s.insert_event.bind_text(7, r.kind).bind_text(8, r.detail).bind_text(9, facts);
  s.insert_event.run();
  const bool inserted = sqlite3_changes(db) == 1;
  stored = inserted ? Stored::kNew : Stored::kAlready;
  if (inserted) return {};
  s.find_event.reset();
  s.find_event.bind_text(1, r.run_id).bind_text(2, r.source).bind_int64(3, r.sequence);
  if (!s.find_event.step()) fail("event record vanished during insert");
  const bool same =
      s.find_event.column_text(0) == r.phase && s.find_event.column_int64(1) == r.episode &&
      s.find_event.column_int64(2) == r.step && s.find_event.column_text(3) == r.kind &&
      s.find_event.column_text(4) == r.detail && s.find_event.column_text(5) == facts;
  s.find_event.reset();
  if (!same) return describe(r) + ": another event is stored under its key";
  return {};
}

template <typename Record>
InsertResult MetricsStore::Impl::insert_batch(std::span<const Record> records, KindCounters& kind) {
  try {
    return insert_batch_once(records, kind);
  } catch (const StoreBusy&) {
    ++counters.busy;
    throw;
  } catch (const StoreFull&) {
    ++counters.full;
    throw;
  }
}

template <typename Record>
InsertResult MetricsStore::Impl::insert_batch_once(std::span<const Record> records,
                                                   KindCounters& kind) {
  InsertResult result;
  if (records.empty()) return result;
  auto& s = statements;
  Aggregates next = agg;
  s.begin.reset();
  s.begin.run();
  try {
    for (std::size_t index = 0; index < records.size(); ++index) {
      const Record& record = records[index];
      if (std::string defect = check(record); !defect.empty()) {
        ++result.invalid;
        result.errors.push_back(describe(record) + ": invalid: " + defect);
        result.rejected.push_back(index);
        continue;
      }
      s.savepoint.reset();
      s.savepoint.run();
      Stored stored = Stored::kAlready;
      std::string conflict = put(record, next, stored);
      if (conflict.empty()) {
        s.release.reset();
        s.release.run();
        ++(stored == Stored::kNew       ? result.inserted
           : stored == Stored::kAlready ? result.duplicates
                                        : result.superseded);
      } else {
        s.rollback_to.reset();
        s.rollback_to.run();
        s.release.reset();
        s.release.run();
        ++result.conflicts;
        result.errors.push_back(std::move(conflict) + " (conflict: record rejected)");
        result.rejected.push_back(index);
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
  kind.superseded += result.superseded;
  kind.conflicts += result.conflicts;
  kind.invalid += result.invalid;
  return result;
}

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

InsertResult MetricsStore::insert(std::span<const EventRecord> records) {
  const std::lock_guard lock(impl_->mutex);
  return impl_->insert_batch(records, impl_->counters.events);
}

}  // namespace couav::metrics_collector
