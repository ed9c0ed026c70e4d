// The record of a node's metrics samples dropped at a full writer history (unsent_samples.hpp).
#include "couav/service/unsent_samples.hpp"

#include <iostream>

namespace couav::service {

UnsentSamples::UnsentSamples(std::string node, Log log)
    : node_(std::move(node)), log_(std::move(log)) {
  if (!log_) {
    // One write per line: the nodes of one process log at the same time.
    log_ = [](const std::string& line) { std::cerr << line + "\n" << std::flush; };
  }
}

void UnsentSamples::track(std::string_view topic) {
  const std::lock_guard lock(mutex_);
  topics_.try_emplace(std::string(topic));
}

bool UnsentSamples::should_try(const std::string& topic) {
  const std::lock_guard lock(mutex_);
  Topic& t = topics_[topic];
  if (t.in_this_burst == 0 || std::chrono::steady_clock::now() - t.failed_at >= kRetryAfter) {
    return true;
  }
  ++t.dropped;
  ++t.in_this_burst;
  return false;
}

void UnsentSamples::note(const std::string& topic, bool written) {
  std::string line;
  {
    const std::lock_guard lock(mutex_);
    Topic& t = topics_[topic];
    if (written) {
      if (t.in_this_burst == 0) return;
      line = node_ + ": " + topic + ": a reader acknowledges again; " +
             std::to_string(t.in_this_burst) + " samples were dropped (" +
             std::to_string(t.dropped) + " since the start)";
      t.in_this_burst = 0;
    } else {
      ++t.dropped;
      t.failed_at = std::chrono::steady_clock::now();
      if (t.in_this_burst++ != 0) return;
      line = node_ + ": " + topic +
             ": the writer's history is full (a matched reader, a paused or stalled metrics "
             "collector, acknowledges none of it): this sample and the next ones are dropped "
             "and counted (GetState's unsent_samples) until it acknowledges again";
    }
  }
  log_(line);  // outside the lock: a slow log must not hold up the writers
}

std::map<std::string, std::uint64_t> UnsentSamples::counts() const {
  const std::lock_guard lock(mutex_);
  std::map<std::string, std::uint64_t> out;
  for (const auto& [topic, t] : topics_) out.emplace(topic, t.dropped);
  return out;
}

std::uint64_t UnsentSamples::count(std::string_view topic) const {
  const std::lock_guard lock(mutex_);
  const auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.dropped;
}

void UnsentSamples::put(google::protobuf::Map<std::string, std::uint64_t>& out) const {
  const std::lock_guard lock(mutex_);
  for (const auto& [topic, t] : topics_) out[topic] = t.dropped;
}

}  // namespace couav::service
