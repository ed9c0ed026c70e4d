// The metrics topics' DDS samples as the store's records, with the checks the store cannot make
// once a sample is converted (a phase that is 0 or 1, an episode that fits the store's
// numbering); each throws std::invalid_argument naming the field. Used by the node and the
// fuzz target metrics_samples (fuzz/).
#pragma once

#include <vector>

#include "couav/metrics_collector/records.hpp"
#include "couav/msg/couav.h"

namespace couav::metrics_collector {

/// Training and link records have no phase in their key: evaluation episodes are stored offset
/// by this much (as the station agents number them), so they never collide with training ones.
inline constexpr int kEvalEpisodeOffset = 1 << 24;

RoundRecord to_record(const msg::EpisodeMetrics& m);
TrainingRecord to_record(const msg::TrainingMetrics& m);
/// The satellite link's per-step totals, one record per direction (station 0: all stations).
std::vector<LinkRecord> to_records(const msg::LinkMetrics& m);
/// A run's provenance event, checked as service::run_event_problem says.
EventRecord to_record(const msg::RunEvent& m);

}  // namespace couav::metrics_collector
