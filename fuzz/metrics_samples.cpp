// The metrics topics' samples as the collector takes them: each chunk of the input
// (fuzz_support.hpp) is one sample, its first byte choosing the topic (240 and above: RunEvent,
// else modulo 3 — 0: EpisodeMetrics, 1: TrainingMetrics, 2: LinkMetrics), the rest its CDR bytes;
// decoded as the reader decodes it, converted to records (sample_records.hpp: std::invalid_argument
// naming the field) and inserted into an in-memory store, whose result names every record it
// refuses. A new store for every input.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "couav/metrics_collector/sample_records.hpp"
#include "couav/metrics_collector/store.hpp"
#include "couav/msg/couavPubSubTypes.h"
#include "fuzz_support.hpp"

namespace mc = couav::metrics_collector;

namespace {

// Above the three metrics topics' tags (the corpus' seeds start with 0, 1 or 2).
constexpr std::uint8_t kRunEventTag = 240;

template <class Record>
void insert(mc::MetricsStore& store, const std::vector<Record>& records) {
  const mc::InsertResult result = store.insert(std::span<const Record>(records));
  couav::fuzz::require(result.errors.size() == result.conflicts + result.invalid,
                       "every refused record is named");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mc::MetricsStore store;
  couav::fuzz::for_each_chunk(data, size, [&](const std::uint8_t* chunk, std::size_t length) {
    if (length == 0) return;
    const std::uint8_t* bytes = chunk + 1;
    const std::size_t n = length - 1;
    try {
      if (chunk[0] >= kRunEventTag) {
        couav::msg::RunEvent m;
        if (couav::fuzz::decode<couav::msg::RunEventPubSubType>(bytes, n, m)) {
          insert(store, std::vector{mc::to_record(m)});
          (void)store.events(m.run_id());
        }
      } else if (chunk[0] % 3 == 0) {
        couav::msg::EpisodeMetrics m;
        if (couav::fuzz::decode<couav::msg::EpisodeMetricsPubSubType>(bytes, n, m)) {
          insert(store, std::vector{mc::to_record(m)});
        }
      } else if (chunk[0] % 3 == 1) {
        couav::msg::TrainingMetrics m;
        if (couav::fuzz::decode<couav::msg::TrainingMetricsPubSubType>(bytes, n, m)) {
          insert(store, std::vector{mc::to_record(m)});
        }
      } else {
        couav::msg::LinkMetrics m;
        if (couav::fuzz::decode<couav::msg::LinkMetricsPubSubType>(bytes, n, m)) {
          insert(store, mc::to_records(m));
        }
      }
    } catch (const std::invalid_argument&) {
      // refused by the conversion, naming the field
    }
  });
  (void)store.snapshot();
  return 0;
}
