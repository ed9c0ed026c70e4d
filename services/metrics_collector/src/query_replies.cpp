// The MetricsQuery RPCs' requests checked and their replies filled (query_replies.hpp).
#include "query_replies.hpp"

#include <utility>

#include "couav/util/wire.hpp"

namespace couav::metrics_collector {
namespace {

control::Phase phase_of(const std::string& phase) {
  return phase == kEvalPhase ? control::PHASE_EVAL : control::PHASE_TRAIN;
}

// A stored training or link episode as the request names it: (phase is eval, episode), or
// nullopt when the request's phase and episode range leave it out.
std::optional<std::pair<bool, int>> requested_episode(const control::QueryRequest& request,
                                                      int stored) {
  const bool eval = stored >= kEvalEpisodeOffset;
  const int episode = eval ? stored - kEvalEpisodeOffset : stored;
  if (request.has_phase() && (request.phase() == control::PHASE_EVAL) != eval) return std::nullopt;
  if (episode < static_cast<int>(request.episode_from())) return std::nullopt;
  if (request.has_episode_to() && episode > static_cast<int>(request.episode_to())) {
    return std::nullopt;
  }
  return std::pair(eval, episode);
}

}  // namespace

// What is wrong with a request's optional filters (empty: not given), "" when nothing is.
std::string filter_problem(const std::string& run_id, const std::string& method,
                           const std::string& metric) {
  if (!run_id.empty()) {
    if (auto problem = util::run_id_problem(run_id); !problem.empty()) return problem;
  }
  if (!method.empty()) {
    if (auto problem = util::name_problem(method, "method"); !problem.empty()) return problem;
  }
  if (!metric.empty()) {
    if (auto problem = util::name_problem(metric, "metric"); !problem.empty()) return problem;
  }
  return {};
}

// An optional phase that is set must be one (proto3 keeps any enum number it is sent).
std::string phase_problem(bool has_phase, int phase) {
  if (!has_phase || control::Phase_IsValid(phase)) return {};
  return "phase: " + std::to_string(phase) + " is not a phase (0: training, 1: evaluation)";
}

// What is wrong with a Query request, "" when nothing is.
std::string query_problem(const control::QueryRequest& request) {
  // The filters are names the store holds (util/wire.hpp): anything else matches nothing
  // and is refused as the mistake it is.
  if (auto problem = filter_problem(request.run_id(), request.method(), request.metric());
      !problem.empty()) {
    return problem;
  }
  if (auto problem = phase_problem(request.has_phase(), request.phase()); !problem.empty()) {
    return problem;
  }
  if (request.has_episode_to() && request.episode_to() < request.episode_from()) {
    return "episode_to: below episode_from";
  }
  if (request.source() < control::METRIC_SOURCE_ALL ||
      request.source() > control::METRIC_SOURCE_LINK) {
    return "source: not a metric source";
  }
  // Episode numbers fit below the evaluation offset of the stored training episodes.
  if (request.episode_from() >= static_cast<std::uint32_t>(kEvalEpisodeOffset) ||
      (request.has_episode_to() &&
       request.episode_to() >= static_cast<std::uint32_t>(kEvalEpisodeOffset))) {
    return "episode_from / episode_to: at most " + std::to_string(kEvalEpisodeOffset - 1);
  }
  return {};
}

StoredEpisodes stored_episodes(const control::QueryRequest& request) {
  const int from = static_cast<int>(request.episode_from());
  StoredEpisodes stored;
  stored.filters_in_sql = !request.has_episode_to() && from == 0;
  if (request.has_phase()) {
    const bool eval = request.phase() == control::PHASE_EVAL;
    const int base = eval ? kEvalEpisodeOffset : 0;
    stored.first = base + from;
    if (request.has_episode_to()) {
      stored.last = base + static_cast<int>(request.episode_to());
    } else if (!eval) {
      stored.last = kEvalEpisodeOffset - 1;
    }
    stored.filters_in_sql = true;
  }
  return stored;
}

void query_rounds(const MetricsStore& store, const control::QueryRequest& request,
                  QueryRows& rows) {
  RoundQuery q;
  if (!request.run_id().empty()) q.run_id = request.run_id();
  if (!request.method().empty()) q.method = request.method();
  if (!request.metric().empty()) q.metric = request.metric();
  if (request.has_phase()) {
    q.phase = request.phase() == control::PHASE_EVAL ? kEvalPhase : kTrainPhase;
  }
  q.first_episode = static_cast<int>(request.episode_from());
  if (request.has_episode_to()) q.last_episode = static_cast<int>(request.episode_to());
  q.limit = rows.remaining();
  for (const auto& row : store.rounds(q)) {
    if (rows.full()) break;
    auto* out = rows.add();
    out->set_source(control::METRIC_SOURCE_EPISODE);
    out->set_run_id(row.run_id);
    out->set_method(row.method);
    out->set_scale(row.scale);
    out->set_seed(row.seed);
    out->set_episode(static_cast<std::uint32_t>(row.episode));
    out->set_phase(phase_of(row.phase));
    out->set_station(-1);
    out->set_step(-1);
    out->set_metric(row.metric);
    out->set_value(row.value);
  }
}

void query_training(const MetricsStore& store, const control::QueryRequest& request,
                    const StoredEpisodes& stored, QueryRows& rows) {
  TrainingQuery q;
  if (!request.run_id().empty()) q.run_id = request.run_id();
  if (!request.method().empty()) q.method = request.method();
  if (!request.metric().empty()) q.metric = request.metric();
  if (stored.filters_in_sql) {
    q.first_episode = stored.first;
    q.last_episode = stored.last;
    q.limit = rows.remaining();
  }
  for (const auto& row : store.training(q)) {
    if (rows.full()) break;
    const auto episode = requested_episode(request, row.episode);
    if (!episode) continue;
    auto* out = rows.add();
    out->set_source(control::METRIC_SOURCE_TRAINING);
    out->set_run_id(row.run_id);
    out->set_method(row.method);
    out->set_episode(static_cast<std::uint32_t>(episode->second));
    out->set_phase(episode->first ? control::PHASE_EVAL : control::PHASE_TRAIN);
    out->set_station(row.station);
    out->set_step(-1);
    out->set_metric(row.metric);
    out->set_value(row.value);
  }
}

void query_links(const MetricsStore& store, const control::QueryRequest& request,
                 const StoredEpisodes& stored, QueryRows& rows) {
  LinkQuery q;
  if (!request.run_id().empty()) q.run_id = request.run_id();
  const auto& wanted = request.metric();
  // A link metric is "<direction>_<name>": only that direction's records can match.
  if (!wanted.empty()) q.direction = wanted.substr(0, wanted.find('_'));
  if (stored.filters_in_sql) {
    q.first_episode = stored.first;
    q.last_episode = stored.last;
    q.limit = rows.remaining();  // a record gives at most four rows, one with a metric
  }
  for (const auto& rec : store.links(q)) {
    const auto episode = requested_episode(request, rec.episode);
    if (!episode) continue;
    const std::pair<const char*, double> values[] = {
        {"messages", static_cast<double>(rec.messages)},
        {"bytes", static_cast<double>(rec.bytes)},
        {"cost", rec.cost},
        {"lost", static_cast<double>(rec.lost)}};
    for (const auto& [name, value] : values) {
      if (rows.full()) break;
      const std::string metric = rec.direction + "_" + name;
      if (!request.metric().empty() && request.metric() != metric) continue;
      auto* out = rows.add();
      out->set_source(control::METRIC_SOURCE_LINK);
      out->set_run_id(rec.run_id);
      out->set_episode(static_cast<std::uint32_t>(episode->second));
      out->set_phase(episode->first ? control::PHASE_EVAL : control::PHASE_TRAIN);
      out->set_station(-1);
      out->set_step(rec.step);
      out->set_metric(metric);
      out->set_value(value);
    }
  }
}

// One event of a run's timeline as the Timeline RPC returns it.
void fill_event_row(const EventRecord& e, control::RunEventRow& row) {
  row.set_run_id(e.run_id);
  row.set_source(e.source);
  row.set_sequence(e.sequence);
  row.set_phase(e.phase == kEvalPhase ? control::PHASE_EVAL : control::PHASE_TRAIN);
  row.set_episode(static_cast<std::uint32_t>(e.episode));
  row.set_step(e.step);
  row.set_kind(e.kind);
  row.set_detail(e.detail);
  for (const auto& [key, value] : e.facts) (*row.mutable_facts())[key] = value;
}

}  // namespace couav::metrics_collector
