// A node's part of a run's provenance (docs/SERVICES.md, "Provenance"): the RunEvents it writes
// on topics::kRunEvents, each numbered per run from 0, which metrics_collector keeps. fleet_sim
// writes a run's start (with its facts), participants leaving or coming back, notes and stops;
// satellite_link its impairment changes at the step each took effect.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "couav/service/unsent_samples.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/msgs.hpp"

namespace couav::service {

/// The kinds of RunEvent (RunEvent::kind), in the order docs/SERVICES.md lists them.
inline constexpr const char* kRunEventKinds[] = {"start",       "impairment", "netem", "fault",
                                                 "participant", "note",       "stop"};
/// The kinds a client may record through RunControl.RecordEvent (the others are written by
/// the services themselves).
inline constexpr const char* kRecordableKinds[] = {"netem", "fault", "note"};
/// The longest detail a RunEvent carries (bytes; a longer one is cut by the writer, refused
/// by the collector).
inline constexpr std::size_t kMaxEventDetail = 255;

/// Where in a run an event took effect.
struct RunPoint {
  std::string run_id;
  std::uint8_t phase = 0;  // 0 train, 1 eval
  std::uint32_t episode = 0;
  std::int32_t step = 0;
};

using RunFacts = std::vector<std::pair<std::string, std::string>>;

/// What is wrong with `text` as a RunEvent's detail or fact value, naming `field` ("" when
/// nothing): at most kMaxEventDetail bytes, no control character (one line of a CSV or a log).
[[nodiscard]] std::string event_text_problem(std::string_view text, std::string_view field);

/// What is wrong with `event` as a RunEvent from the wire ("" when nothing): ids and names,
/// a known kind, the detail's size and characters, the facts' count and names.
[[nodiscard]] std::string run_event_problem(const msg::RunEvent& event);

class RunEventWriter {
 public:
  /// `source`: the writing participant's name, RunEvent::source. With `unsent`, an event its
  /// writer's history has no room for (a paused collector) is counted there, under the run
  /// events topic, as the node's other metrics are; `unsent` must outlive this writer.
  RunEventWriter(transport::Participant& participant, std::string source,
                 UnsentSamples* unsent = nullptr);

  /// Writes one event at `where` (its sequence: the next of its run). `detail` longer than
  /// kMaxEventDetail is cut there. Thread-safe. Never throws: events are provenance, not the
  /// run, so a write the middleware refuses is logged (the first of them) and counted.
  void record(const RunPoint& where, const std::string& kind, std::string detail,
              const RunFacts& facts = {}) noexcept;
  /// The ordinal the next event of `run_id` gets.
  [[nodiscard]] std::uint32_t next_ordinal(const std::string& run_id) const;
  /// A run taken up by a new process (docs/RELIABILITY.md): its events go on from `next`.
  void continue_run(const std::string& run_id, std::uint32_t next);
  /// Events not written (the middleware refused them, or their history had no room).
  [[nodiscard]] std::uint64_t failures() const;

  [[nodiscard]] int matched() const { return writer_.matched(); }

 private:
  void write(const RunPoint& where, const std::string& kind, std::string detail,
             const RunFacts& facts);

  std::string source_;
  mutable std::mutex mutex_;
  std::map<std::string, std::uint32_t> next_sequence_;  // by run id
  std::uint64_t failures_ = 0;
  transport::Writer<msg::RunEvent> writer_;
  UnsentSamples* unsent_ = nullptr;
};

}  // namespace couav::service
