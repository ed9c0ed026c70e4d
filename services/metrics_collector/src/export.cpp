#include "couav/metrics_collector/export.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include "couav/util/files.hpp"

namespace couav::metrics_collector {
namespace {

// Prometheus spells the special values NaN, +Inf and -Inf.
std::string prometheus_number(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  return format_number(value);
}

std::string help_text(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

class Exposition {
 public:
  void family(std::string_view name, std::string_view type, std::string_view help) {
    text_ += "# HELP " + std::string(name) + " " + help_text(help) + "\n";
    text_ += "# TYPE " + std::string(name) + " " + std::string(type) + "\n";
  }

  using Labels = std::initializer_list<std::pair<std::string_view, std::string_view>>;
  void sample(std::string_view name, Labels labels, const std::string& value) {
    text_ += name;
    if (labels.size() > 0) {
      text_ += '{';
      bool first = true;
      for (const auto& [key, label] : labels) {
        if (!first) text_ += ',';
        first = false;
        text_ += std::string(key) + "=\"" + prometheus_label_value(label) + "\"";
      }
      text_ += '}';
    }
    text_ += ' ' + value + '\n';
  }

  std::string take() { return std::move(text_); }

 private:
  std::string text_;
};

constexpr std::array<RoundGauge, 17> kRoundGauges = {{
    {"average_reward", "couav_last_round_average_reward",
     "Average reward per station (total reward / stations) of the last stored round."},
    {"collection_rate", "couav_last_round_collection_ratio",
     "Task collection rate (unique tasks collected / |Tk|) of the last stored round."},
    {"completion_rate", "couav_last_round_completion_ratio",
     "Task completion rate (tasks fully processed / |Tk|) of the last stored round."},
    {"processing_time_s", "couav_last_round_processing_time_seconds",
     "Take-off of the first UAV to landing of the last, simulated seconds, last stored round."},
    {"energy_per_uav_j", "couav_last_round_energy_per_uav_joules",
     "Mean flight + processing energy per UAV of the last stored round, joules."},
    {"uav_utilisation", "couav_last_round_uav_utilisation_ratio",
     "Airborne time / (|U| x processing time) of the last stored round."},
    {"tasks_collected", "couav_last_round_tasks_collected",
     "Unique tasks collected in the last stored round."},
    {"tasks_completed", "couav_last_round_tasks_completed",
     "Tasks fully processed onboard in the last stored round."},
    {"duplicate_visits", "couav_last_round_duplicate_visits",
     "Arrivals at a task another station's UAV already took, last stored round."},
    {"encounters", "couav_last_round_encounters",
     "Pairs of UAVs of different stations coming into U2U range, last stored round."},
    {"satellite_messages", "couav_last_round_satellite_messages",
     "Satellite sync messages the world counted in the last stored round."},
    {"satellite_bytes", "couav_last_round_satellite_bytes",
     "Satellite sync bytes the world counted in the last stored round."},
    {"steps", "couav_last_round_steps", "Simulated steps of the last stored round."},
    {"decisions", "couav_last_round_decisions", "Decisions taken in the last stored round."},
    {"objective", "couav_last_round_objective",
     "Objective of paper section IV (task values minus weighted energies), last stored round."},
    {"total_reward", "couav_last_round_total_reward",
     "Reward summed over all stations and steps of the last stored round."},
    {"missed_decisions", "couav_last_round_missed_decisions",
     "Decisions missed by stations silent past the lockstep deadline, last stored round."},
}};

// Both directions are always exposed, so the counters exist (at 0) before any link traffic.
constexpr std::array<std::string_view, 2> kDirections = {"downlink", "uplink"};

// The rounds stored, then one gauge per metric of kRoundGauges: its last stored value.
void add_round_families(Exposition& e, const Snapshot& snap) {
  e.family("couav_rounds_total", "counter",
           "Rounds (episodes) whose metrics are stored, by method and phase.");
  for (const auto& [key, count] : snap.rounds) {
    e.sample("couav_rounds_total", {{"method", key.first}, {"phase", key.second}},
             std::to_string(count));
  }

  for (const RoundGauge& g : kRoundGauges) {
    e.family(g.name, "gauge", g.help);
    for (const auto& [key, value] : snap.last_round) {
      const auto& [method, phase, metric] = key;
      if (metric != g.metric) continue;
      e.sample(g.name, {{"method", method}, {"phase", phase}}, prometheus_number(value));
    }
  }
}

// The satellite link's counters and latency histogram, by direction: both directions always.
void add_link_families(Exposition& e, const Snapshot& snap) {
  const Snapshot::LinkTotals none{0, 0, 0, 0.0, Histogram(snap.latency_buckets_s)};
  auto totals = [&](std::string_view direction) -> const Snapshot::LinkTotals& {
    const auto it = snap.links.find(std::string(direction));
    return it == snap.links.end() ? none : it->second;
  };
  e.family("couav_satellite_messages_total", "counter",
           "Messages offered to the satellite link, by direction.");
  for (auto d : kDirections) {
    e.sample("couav_satellite_messages_total", {{"direction", d}},
             std::to_string(totals(d).messages));
  }
  e.family("couav_satellite_bytes_total", "counter",
           "Bytes offered to the satellite link, by direction.");
  for (auto d : kDirections) {
    e.sample("couav_satellite_bytes_total", {{"direction", d}}, std::to_string(totals(d).bytes));
  }
  e.family("couav_satellite_cost_total", "counter",
           "Satellite link cost (per byte and per message), in the configured cost unit.");
  for (auto d : kDirections) {
    e.sample("couav_satellite_cost_total", {{"direction", d}}, prometheus_number(totals(d).cost));
  }
  e.family("couav_satellite_lost_messages_total", "counter",
           "Messages the satellite link dropped, by direction.");
  for (auto d : kDirections) {
    e.sample("couav_satellite_lost_messages_total", {{"direction", d}},
             std::to_string(totals(d).lost));
  }
  e.family("couav_satellite_latency_seconds", "histogram",
           "One-way latency of delivered satellite messages, simulated seconds.");
  for (auto d : kDirections) {
    const Histogram& h = totals(d).latency_s;
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < h.upper_bounds.size(); ++i) {
      cumulative += h.counts[i];
      e.sample("couav_satellite_latency_seconds_bucket",
               {{"direction", d}, {"le", prometheus_number(h.upper_bounds[i])}},
               std::to_string(cumulative));
    }
    e.sample("couav_satellite_latency_seconds_bucket", {{"direction", d}, {"le", "+Inf"}},
             std::to_string(h.count));
    e.sample("couav_satellite_latency_seconds_sum", {{"direction", d}}, prometheus_number(h.sum));
    e.sample("couav_satellite_latency_seconds_count", {{"direction", d}}, std::to_string(h.count));
  }
}

void add_training_family(Exposition& e, const Snapshot& snap) {
  e.family("couav_training_last_value", "gauge",
           "Training statistic (critic loss, alpha, ...) stored last, by method, station "
           "(-1 central) and metric.");
  for (const auto& [key, value] : snap.last_training) {
    const auto& [method, station, metric] = key;
    const std::string station_text = std::to_string(station);
    e.sample("couav_training_last_value",
             {{"method", method}, {"station", station_text}, {"metric", metric}},
             prometheus_number(value));
  }
}

// The collector's own counters: every (kind, outcome) pair, at 0 until it happens.
void add_record_counters(Exposition& e, const Snapshot& snap) {
  e.family("couav_collector_records_total", "counter",
           "Records received since the collector started, by kind and outcome (duplicate: "
           "already stored, ignored; superseded: of an episode's attempt a later one replaced).");
  const std::array<std::pair<std::string_view, const KindCounters*>, 3> kinds = {{
      {"link", &snap.counters.links},
      {"round", &snap.counters.rounds},
      {"training", &snap.counters.training},
  }};
  for (const auto& [kind, c] : kinds) {
    const std::array<std::pair<std::string_view, std::uint64_t>, 5> outcomes = {{
        {"conflict", c->conflicts},
        {"duplicate", c->duplicates},
        {"inserted", c->inserted},
        {"invalid", c->invalid},
        {"superseded", c->superseded},
    }};
    for (const auto& [outcome, n] : outcomes) {
      e.sample("couav_collector_records_total", {{"kind", kind}, {"outcome", outcome}},
               std::to_string(n));
    }
  }
}

// The DDS samples the collector dropped as malformed, by topic (its own topic names).
void add_rejected_samples(Exposition& e, const std::map<std::string, std::uint64_t>& rejected) {
  e.family("couav_rejected_samples_total", "counter",
           "DDS samples the collector dropped as malformed since it started, by topic.");
  for (const auto& [topic, n] : rejected) {
    e.sample("couav_rejected_samples_total", {{"topic", topic}}, std::to_string(n));
  }
}

}  // namespace

std::span<const RoundGauge> prometheus_round_gauges() { return kRoundGauges; }

std::string format_number(double value) {
  std::array<char, 64> buffer{};
  const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return ec == std::errc() ? std::string(buffer.data(), end) : std::string("nan");
}

std::string csv_field(std::string_view text) {
  const bool needs_quotes = text.find_first_of(",\"\r\n") != std::string_view::npos ||
                            (!text.empty() && (text.front() == ' ' || text.back() == ' '));
  if (!needs_quotes) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string rounds_csv(const std::vector<RoundRow>& rows) {
  std::string out = "run_id,method,scale,seed,episode,phase,metric,value\n";
  for (const RoundRow& r : rows) {
    out += csv_field(r.run_id) + ',' + csv_field(r.method) + ',' + std::to_string(r.scale) + ',' +
           std::to_string(r.seed) + ',' + std::to_string(r.episode) + ',' + csv_field(r.phase) +
           ',' + csv_field(r.metric) + ',' + format_number(r.value) + '\n';
  }
  return out;
}

std::string training_csv(const std::vector<TrainingRow>& rows) {
  std::string out = "run_id,method,station,episode,step,metric,value\n";
  for (const TrainingRow& r : rows) {
    out += csv_field(r.run_id) + ',' + csv_field(r.method) + ',' + std::to_string(r.station) + ',' +
           std::to_string(r.episode) + ',' + std::to_string(r.step) + ',' + csv_field(r.metric) +
           ',' + format_number(r.value) + '\n';
  }
  return out;
}

std::size_t export_rounds_csv(const MetricsStore& store, const std::filesystem::path& path,
                              const RoundQuery& query) {
  const std::vector<RoundRow> rows = store.rounds(query);
  util::write_file_atomically(path, rounds_csv(rows));
  return rows.size();
}

std::size_t export_training_csv(const MetricsStore& store, const std::filesystem::path& path,
                                const TrainingQuery& query) {
  const std::vector<TrainingRow> rows = store.training(query);
  util::write_file_atomically(path, training_csv(rows));
  return rows.size();
}

std::string prometheus_label_value(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string render_prometheus(const Snapshot& snap,
                              const std::map<std::string, std::uint64_t>& rejected_samples) {
  Exposition e;
  add_round_families(e, snap);
  add_link_families(e, snap);
  add_training_family(e, snap);
  add_record_counters(e, snap);
  e.family("couav_collector_store_busy_total", "counter",
           "Batches the database refused because another connection held its lock; each is "
           "retried with back-off and changed nothing.");
  e.sample("couav_collector_store_busy_total", {}, std::to_string(snap.counters.busy));
  e.family("couav_collector_store_full_total", "counter",
           "Batches the database refused because it could not grow (a full disk); each is "
           "retried with back-off and changed nothing.");
  e.sample("couav_collector_store_full_total", {}, std::to_string(snap.counters.full));
  add_rejected_samples(e, rejected_samples);
  return e.take();
}

}  // namespace couav::metrics_collector
