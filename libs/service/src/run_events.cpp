// RunEvents: their rules (run_event_problem) and the writer that numbers them (run_events.hpp).
#include "couav/service/run_events.hpp"

#include <algorithm>
#include <iostream>
#include <string_view>

#include "couav/transport/topics.hpp"
#include "couav/util/wire.hpp"

namespace couav::service {
namespace {

bool is_kind(std::string_view kind) {
  return std::any_of(std::begin(kRunEventKinds), std::end(kRunEventKinds),
                     [&](const char* k) { return kind == k; });
}

}  // namespace

std::string event_text_problem(std::string_view text, std::string_view field) {
  if (text.size() > kMaxEventDetail) {
    return std::string(field) + ": " + std::to_string(text.size()) + " bytes, more than " +
           std::to_string(kMaxEventDetail);
  }
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7F) {
      return std::string(field) + ": control character " + std::to_string(c) + " at byte " +
             std::to_string(i);
    }
  }
  return {};
}

std::string run_event_problem(const msg::RunEvent& event) {
  if (auto p = util::run_id_problem(event.run_id(), "run_event.run_id"); !p.empty()) return p;
  if (auto p = util::run_id_problem(event.source(), "run_event.source"); !p.empty()) return p;
  if (event.phase() > 1) {
    return "run_event.phase " + std::to_string(event.phase()) + " is not a phase (0 train, 1 eval)";
  }
  if (event.step() < 0) return "run_event.step " + std::to_string(event.step()) + " is negative";
  if (!is_kind(event.kind())) {
    std::string kinds;
    for (const char* k : kRunEventKinds) kinds += std::string(kinds.empty() ? "" : "|") + k;
    return "run_event.kind: not one of " + kinds;
  }
  // Who writes what (the grants let fleet_sim and satellite_link publish the topic): the
  // link its impairment changes, fleet_sim the rest.
  const bool link = event.source() == "satellite_link";
  if (!link && event.source() != "fleet_sim") {
    return "run_event.source: neither fleet_sim nor satellite_link";
  }
  if (link != (event.kind() == "impairment")) {
    return "run_event.kind " + event.kind() + " is not written by " + event.source();
  }
  if (auto p = event_text_problem(event.detail(), "run_event.detail"); !p.empty()) return p;
  for (std::size_t i = 0; i < event.facts().size(); ++i) {
    const msg::ConfigEntry& fact = event.facts()[i];
    const std::string field = "run_event.facts[" + std::to_string(i) + "]";
    if (auto p = util::name_problem(fact.key(), field + ".key"); !p.empty()) return p;
    if (auto p = event_text_problem(fact.value(), field + ".value"); !p.empty()) return p;
  }
  return {};
}

RunEventWriter::RunEventWriter(transport::Participant& participant, std::string source,
                               UnsentSamples* unsent)
    : source_(std::move(source)),
      writer_(participant, transport::topics::kRunEvents, transport::profiles::kMetrics),
      unsent_(unsent) {
  if (unsent_ != nullptr) unsent_->track(writer_.topic());
}

void RunEventWriter::record(const RunPoint& where, const std::string& kind, std::string detail,
                            const RunFacts& facts) noexcept {
  try {
    write(where, kind, std::move(detail), facts);
  } catch (const std::exception& e) {
    const std::lock_guard lock(mutex_);
    if (failures_++ == 0) {
      std::cerr << source_ << ": a run event (" << kind << ") was not written: " << e.what()
                << " (further failures are only counted)\n";
    }
  }
}

std::uint32_t RunEventWriter::next_ordinal(const std::string& run_id) const {
  const std::lock_guard lock(mutex_);
  const auto it = next_sequence_.find(run_id);
  return it != next_sequence_.end() ? it->second : 0;
}

void RunEventWriter::continue_run(const std::string& run_id, std::uint32_t next) {
  const std::lock_guard lock(mutex_);
  auto& n = next_sequence_[run_id];
  n = std::max(n, next);
}

std::uint64_t RunEventWriter::failures() const {
  const std::lock_guard lock(mutex_);
  return failures_;
}

void RunEventWriter::write(const RunPoint& where, const std::string& kind, std::string detail,
                           const RunFacts& facts) {
  if (detail.size() > kMaxEventDetail) detail.resize(kMaxEventDetail);
  msg::RunEvent event;
  event.run_id(where.run_id);
  event.source(source_);
  event.phase(where.phase);
  event.episode(where.episode);
  event.step(where.step);
  event.kind(kind);
  event.detail(std::move(detail));
  for (const auto& [key, value] : facts) {
    msg::ConfigEntry fact;
    fact.key(key);
    fact.value(value.size() > kMaxEventDetail ? value.substr(0, kMaxEventDetail) : value);
    event.facts().push_back(std::move(fact));
  }
  const std::lock_guard lock(mutex_);
  event.ordinal(next_sequence_[where.run_id]++);
  if (unsent_ == nullptr) {
    writer_.write(event);
  } else if (!unsent_->write(writer_, event)) {
    ++failures_;  // counted there too, and said once a burst
  }
}

}  // namespace couav::service
