// The record of a node's dropped DDS samples (rejected_samples.hpp): counts and the log of
// the first rejection of each (topic, writer), under one mutex; the line is written outside it.
#include "couav/service/rejected_samples.hpp"

#include <cstdio>
#include <iostream>

namespace couav::service {
namespace {

// `what` as a log line may hold it: a reason can quote the wire (a station's failure text), and
// a newline or an escape sequence in it would forge or hide log lines.
std::string printable(std::string_view what) {
  std::string out;
  for (const char c : what.substr(0, RejectedSamples::kMaxReasonBytes)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7f) {
      out += c;
    } else {
      char code[8];
      std::snprintf(code, sizeof code, "\\x%02x", byte);
      out += code;
    }
  }
  if (what.size() > RejectedSamples::kMaxReasonBytes) out += "...";
  return out;
}

}  // namespace

RejectedSamples::RejectedSamples(std::string node, Log log)
    : node_(std::move(node)), log_(std::move(log)) {
  if (!log_) {
    // One write per line: the nodes of one process log at the same time.
    log_ = [](const std::string& line) { std::cerr << line + "\n" << std::flush; };
  }
}

void RejectedSamples::track(std::string_view topic) {
  const std::lock_guard lock(mutex_);
  counts_.try_emplace(std::string(topic), 0);
}

void RejectedSamples::reject(std::string_view topic, const transport::WriterGuid& writer,
                             std::string_view what, std::uint64_t samples) {
  std::string line;
  {
    const std::lock_guard lock(mutex_);
    auto it = counts_.find(topic);
    if (it == counts_.end()) it = counts_.emplace(std::string(topic), 0).first;
    it->second += samples;
    const std::pair<std::string, transport::WriterGuid> key{it->first, writer};
    if (logged_.count(key) != 0) return;
    if (logged_.size() >= kMaxLoggedWriters) {
      if (said_limit_) return;
      said_limit_ = true;
      line = node_ + ": rejected samples of " + std::to_string(kMaxLoggedWriters) +
             " writers logged; the rejections of further writers are only counted";
    } else {
      logged_.insert(key);
      line = node_ + ": rejected a " + it->first + " sample of writer " + writer.to_string() +
             ": " + printable(what) + " (its later rejections on this topic are only counted)";
    }
  }
  log_(line);  // outside the lock: a slow log must not hold up the counts' readers
}

std::map<std::string, std::uint64_t> RejectedSamples::counts() const {
  const std::lock_guard lock(mutex_);
  return {counts_.begin(), counts_.end()};
}

std::uint64_t RejectedSamples::count(std::string_view topic) const {
  const std::lock_guard lock(mutex_);
  const auto it = counts_.find(topic);
  return it == counts_.end() ? 0 : it->second;
}

void RejectedSamples::put(google::protobuf::Map<std::string, std::uint64_t>& out) const {
  const std::lock_guard lock(mutex_);
  for (const auto& [topic, n] : counts_) out[topic] = n;
}

}  // namespace couav::service
