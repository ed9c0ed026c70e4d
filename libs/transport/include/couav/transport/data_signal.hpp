// A wake-up shared by several DDS readers, for a thread that waits on all of them at once
// (fleet_sim waits for the actions of every station, each on a topic of its own): every reader
// given to Reader::signal_to raises it when a sample arrives. Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace couav::transport {

class DataSignal {
 public:
  using Mark = std::uint64_t;

  /// The raises so far. Read it, take from the readers, then wait_since(mark): a sample that
  /// arrived after the mark, taken or not, ends the wait at once, so none is slept through.
  [[nodiscard]] Mark mark() const {
    const std::lock_guard lock(mutex_);
    return raised_;
  }
  /// Called by the readers' listeners.
  void raise() {
    {
      const std::lock_guard lock(mutex_);
      ++raised_;
    }
    changed_.notify_all();
  }
  /// Waits until raised after `mark` was read; false on timeout.
  bool wait_since(Mark mark, std::chrono::nanoseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return raised_ != mark; });
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  Mark raised_ = 0;
};

}  // namespace couav::transport
