// Exports of the metrics store: CSV in the long format (RFC 4180 quoting, written atomically)
// and the Prometheus text exposition format 0.0.4. See docs/METRICS.md for every name.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/metrics_collector/store.hpp"

namespace couav::metrics_collector {

/// Shortest text that reads back as the same double ("0.1", "3", "1e-07", "inf", "-inf").
std::string format_number(double value);

/// One CSV field: quoted (inner quotes doubled) when it holds a comma, quote, CR or LF, or
/// starts or ends with a space; as is otherwise.
std::string csv_field(std::string_view text);

/// Header `run_id,method,scale,seed,episode,phase,metric,value` and one line per row, "\n"
/// line ends.
std::string rounds_csv(const std::vector<RoundRow>& rows);
/// Header `run_id,method,station,episode,step,metric,value` and one line per row.
std::string training_csv(const std::vector<TrainingRow>& rows);

/// Writes the rounds matching `query` to `path` atomically; returns the number of rows.
std::size_t export_rounds_csv(const MetricsStore& store, const std::filesystem::path& path,
                              const RoundQuery& query = {});
std::size_t export_training_csv(const MetricsStore& store, const std::filesystem::path& path,
                                const TrainingQuery& query = {});

/// Content-Type of the exposition text.
inline constexpr const char* kPrometheusContentType = "text/plain; version=0.0.4; charset=utf-8";

/// A round metric exposed as a gauge of its value in the last stored round per (method, phase).
struct RoundGauge {
  std::string_view metric;  // round metric name, e.g. "collection_rate"
  std::string_view name;    // Prometheus name, e.g. "couav_last_round_collection_ratio"
  std::string_view help;
};
/// Every round metric with a Prometheus name (couav::world::metric_names() and the station's
/// additions), in exposition order. Round metrics not listed are stored and exported to CSV,
/// not exposed.
std::span<const RoundGauge> prometheus_round_gauges();

/// A label value escaped for the exposition format: backslash, double quote and line feed.
std::string prometheus_label_value(std::string_view text);

/// The exposition text of a snapshot and of the DDS samples the collector dropped, by topic
/// (couav_rejected_samples_total): families in a fixed order, samples sorted by labels.
std::string render_prometheus(const Snapshot& snapshot,
                              const std::map<std::string, std::uint64_t>& rejected_samples = {});
inline std::string render_prometheus(
    const MetricsStore& store, const std::map<std::string, std::uint64_t>& rejected_samples = {}) {
  return render_prometheus(store.snapshot(), rejected_samples);
}

}  // namespace couav::metrics_collector
