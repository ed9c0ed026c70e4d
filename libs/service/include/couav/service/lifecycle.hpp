// What every service shares, apart from its own core: the lifecycle of ROS 2 managed nodes
// (unconfigured -> inactive -> active, and back; shutdown from anywhere), served over gRPC as
// couav.control.Lifecycle; and SIGINT/SIGTERM turned into a stop request (Fast DDS
// hello_world style: the signal handler only records the signal, a thread acts on it).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/control/control.grpc.pb.h"

namespace couav::service {

enum class State { kUnconfigured = 1, kInactive = 2, kActive = 3, kFinalized = 4 };
std::string to_string(State state);

/// The hooks a service gives its lifecycle; each may throw std::invalid_argument (a bad
/// request: INVALID_ARGUMENT) or std::exception (FAILED_PRECONDITION); the state then stays.
struct LifecycleHooks {
  std::function<void(const config::Config&)> on_configure;
  std::function<void()> on_activate;
  std::function<void()> on_deactivate;
  std::function<void()> on_cleanup;
  std::function<void()> on_shutdown;  // must not block; the process ends after it
  /// After every transition, with the new state and the configuration (under the lifecycle's
  /// lock: it must not call back into the lifecycle). What a node announces on DDS.
  std::function<void(State, const config::Config&)> on_changed;
};

/// The state machine, thread-safe. Transitions not allowed from the current state throw
/// std::logic_error naming both.
class Lifecycle {
 public:
  Lifecycle(std::string participant, std::string role, LifecycleHooks hooks);

  [[nodiscard]] State state() const;
  [[nodiscard]] const std::string& participant() const { return participant_; }
  [[nodiscard]] const std::string& role() const { return role_; }
  /// The configuration of the last configure (defaults before).
  [[nodiscard]] config::Config config() const;

  /// The configuration of `yaml` (empty: the defaults) with the "key=value" overrides, validated;
  /// errors name the key and line (std::invalid_argument). Changes nothing: a request that
  /// reconfigures a service parses with this before any transition.
  [[nodiscard]] static config::Config parse(std::string_view yaml,
                                            const std::vector<std::string>& overrides);
  /// configure(parse(yaml, overrides)).
  void configure(std::string_view yaml, const std::vector<std::string>& overrides);
  void configure(const config::Config& cfg);
  void activate();
  void deactivate();
  void cleanup();
  void shutdown();
  /// Calls the on_changed hook with the current state, under the lock as a transition does.
  void notify();

 private:
  void require(State from, std::string_view transition) const;
  void enter(State state);  // under mutex_

  std::string participant_;
  std::string role_;
  LifecycleHooks hooks_;
  mutable std::mutex mutex_;
  State state_ = State::kUnconfigured;
  config::Config config_;
};

class RejectedSamples;
class UnsentSamples;

/// couav.control.Lifecycle over a Lifecycle; GetState also reports `rejected`'s and `unsent`'s
/// counts (none when null).
class LifecycleService final : public control::Lifecycle::Service {
 public:
  explicit LifecycleService(Lifecycle& lifecycle, const RejectedSamples* rejected = nullptr,
                            const UnsentSamples* unsent = nullptr)
      : lifecycle_(lifecycle), rejected_(rejected), unsent_(unsent) {}
  grpc::Status ChangeState(grpc::ServerContext* context, const control::ChangeStateRequest* request,
                           control::ChangeStateReply* reply) override;
  grpc::Status GetState(grpc::ServerContext* context, const control::GetStateRequest* request,
                        control::GetStateReply* reply) override;

 private:
  Lifecycle& lifecycle_;
  const RejectedSamples* rejected_;
  const UnsentSamples* unsent_;
};

/// The thread of an active node: start() runs `loop`, which polls running(), until stop().
/// running() is true only for the loop of the latest start() until a stop: a loop that a stop
/// took ends even if another start() has begun since.
class WorkerThread {
 public:
  WorkerThread() = default;
  ~WorkerThread() { stop(); }
  WorkerThread(const WorkerThread&) = delete;
  WorkerThread& operator=(const WorkerThread&) = delete;

  /// What a loop that ends by an exception is reported to (its what(), or "an exception that
  /// is not a std::exception"); the default writes it to stderr.
  using FailureHandler = std::function<void(const std::string& what)>;

  /// Joins a previous loop that has ended, then starts `loop` on a new thread. A loop that
  /// throws ends there (never std::terminate): `on_failure` is told why, on the loop's thread.
  void start(std::function<void()> loop, FailureHandler on_failure = {});
  /// Asks the loop to end without waiting (safe under any lock the loop does not take).
  void request_stop() { running_ = false; }
  /// Asks the loop to end and waits for it to have ended (unless called from the loop itself),
  /// also when another caller is the one joining it.
  void stop();
  /// For the loop: whether it should go on (false for a loop a stop has taken).
  [[nodiscard]] bool running() const;

 private:
  std::atomic<bool> running_{false};
  mutable std::mutex mutex_;  // thread_: started by an RPC's thread, stopped by a signal's
  std::condition_variable joined_;
  bool joining_ = false;  // a stop() is joining a loop it took
  std::thread thread_;
};

/// A request that would create what exists already (a run id of another run's request).
class AlreadyExistsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Maps an exception to a gRPC status: std::invalid_argument -> INVALID_ARGUMENT,
/// std::logic_error -> FAILED_PRECONDITION, AlreadyExistsError -> ALREADY_EXISTS, others ->
/// INTERNAL; the message is kept.
grpc::Status status_of(const std::exception& error);

/// Installs SIGINT/SIGTERM handlers that call `on_signal` once, from a helper thread.
void on_termination_signal(std::function<void()> on_signal);

/// Logs the effective configuration once at start, as YAML, to stderr.
void log_effective_config(std::string_view participant, const config::Config& cfg);

}  // namespace couav::service
