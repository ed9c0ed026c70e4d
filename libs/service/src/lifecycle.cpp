#include "couav/service/lifecycle.hpp"

#include <atomic>
#include <csignal>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "couav/config/loader.hpp"
#include "couav/service/rejected_samples.hpp"
#include "couav/service/unsent_samples.hpp"
#include "couav/util/files.hpp"

namespace couav::service {

std::string to_string(State state) {
  switch (state) {
    case State::kUnconfigured: return "unconfigured";
    case State::kInactive: return "inactive";
    case State::kActive: return "active";
    case State::kFinalized: return "finalized";
  }
  return "unknown";
}

Lifecycle::Lifecycle(std::string participant, std::string role, LifecycleHooks hooks)
    : participant_(std::move(participant)), role_(std::move(role)), hooks_(std::move(hooks)) {}

State Lifecycle::state() const {
  const std::lock_guard lock(mutex_);
  return state_;
}

config::Config Lifecycle::config() const {
  const std::lock_guard lock(mutex_);
  return config_;
}

void Lifecycle::require(State from, std::string_view transition) const {
  if (state_ != from) {
    throw std::logic_error(std::string(transition) + " needs state " + to_string(from) + ", " +
                           participant_ + " is " + to_string(state_));
  }
}

void Lifecycle::enter(State state) {
  state_ = state;
  if (hooks_.on_changed) hooks_.on_changed(state_, config_);
}

void Lifecycle::notify() {
  const std::lock_guard lock(mutex_);
  if (hooks_.on_changed) hooks_.on_changed(state_, config_);
}

config::Config Lifecycle::parse(std::string_view yaml, const std::vector<std::string>& overrides) {
  try {
    config::Config cfg =
        yaml.empty() ? config::Config{} : config::load_config_string(yaml, "config_yaml");
    for (const auto& o : overrides) config::apply_override(cfg, o);
    config::validate(cfg);
    return cfg;
  } catch (const config::ConfigError& e) {
    throw std::invalid_argument(e.what());
  }
}

void Lifecycle::configure(std::string_view yaml, const std::vector<std::string>& overrides) {
  configure(parse(yaml, overrides));
}

void Lifecycle::configure(const config::Config& cfg) {
  const std::lock_guard lock(mutex_);
  require(State::kUnconfigured, "configure");
  if (hooks_.on_configure) hooks_.on_configure(cfg);
  config_ = cfg;
  enter(State::kInactive);
}

void Lifecycle::activate() {
  const std::lock_guard lock(mutex_);
  require(State::kInactive, "activate");
  if (hooks_.on_activate) hooks_.on_activate();
  enter(State::kActive);
}

void Lifecycle::deactivate() {
  const std::lock_guard lock(mutex_);
  require(State::kActive, "deactivate");
  if (hooks_.on_deactivate) hooks_.on_deactivate();
  enter(State::kInactive);
}

void Lifecycle::cleanup() {
  const std::lock_guard lock(mutex_);
  require(State::kInactive, "cleanup");
  if (hooks_.on_cleanup) hooks_.on_cleanup();
  enter(State::kUnconfigured);
}

void Lifecycle::shutdown() {
  const std::lock_guard lock(mutex_);
  if (state_ == State::kFinalized) return;
  if (state_ == State::kActive && hooks_.on_deactivate) hooks_.on_deactivate();
  if (hooks_.on_shutdown) hooks_.on_shutdown();
  enter(State::kFinalized);
}

void WorkerThread::start(std::function<void()> loop, FailureHandler on_failure) {
  std::thread previous;
  {
    const std::lock_guard lock(mutex_);
    previous = std::move(thread_);
  }
  if (previous.joinable()) previous.join();
  if (!on_failure) {
    on_failure = [](const std::string& what) {
      std::cerr << "worker thread ended by an error: " << what << "\n";
    };
  }
  const std::lock_guard lock(mutex_);
  running_ = true;
  thread_ = std::thread([loop = std::move(loop), on_failure = std::move(on_failure)] {
    try {
      loop();
    } catch (const std::exception& e) {
      on_failure(e.what());
    } catch (...) {
      on_failure("an exception that is not a std::exception");
    }
  });
}

void WorkerThread::stop() {
  std::thread worker;
  {
    // Cleared under the lock: a start() racing with this stop either comes before (its thread
    // is taken here, already told to end) or after (it runs until the next stop). Cleared
    // before the lock, a start in between would set it again and the join below never returns.
    std::unique_lock lock(mutex_);
    running_ = false;
    if (thread_.joinable() && thread_.get_id() == std::this_thread::get_id()) return;  // itself
    if (!thread_.joinable()) {
      joined_.wait(lock, [this] { return !joining_; });  // another stop() is joining it
      return;
    }
    worker = std::move(thread_);
    joining_ = true;
  }
  worker.join();
  const std::lock_guard lock(mutex_);
  joining_ = false;
  joined_.notify_all();
}

bool WorkerThread::running() const {
  const std::lock_guard lock(mutex_);
  return running_ && thread_.get_id() == std::this_thread::get_id();
}

grpc::Status status_of(const std::exception& error) {
  if (dynamic_cast<const std::invalid_argument*>(&error) != nullptr) {
    return {grpc::StatusCode::INVALID_ARGUMENT, error.what()};
  }
  if (dynamic_cast<const std::logic_error*>(&error) != nullptr) {
    return {grpc::StatusCode::FAILED_PRECONDITION, error.what()};
  }
  if (dynamic_cast<const AlreadyExistsError*>(&error) != nullptr) {
    return {grpc::StatusCode::ALREADY_EXISTS, error.what()};
  }
  return {grpc::StatusCode::INTERNAL, error.what()};
}

grpc::Status LifecycleService::ChangeState(grpc::ServerContext* /*context*/,
                                           const control::ChangeStateRequest* request,
                                           control::ChangeStateReply* reply) {
  try {
    switch (request->transition()) {
      case control::TRANSITION_CONFIGURE:
        lifecycle_.configure(request->config_yaml(),
                             {request->overrides().begin(), request->overrides().end()});
        break;
      case control::TRANSITION_ACTIVATE: lifecycle_.activate(); break;
      case control::TRANSITION_DEACTIVATE: lifecycle_.deactivate(); break;
      case control::TRANSITION_CLEANUP: lifecycle_.cleanup(); break;
      case control::TRANSITION_SHUTDOWN: lifecycle_.shutdown(); break;
      default:
        return {grpc::StatusCode::INVALID_ARGUMENT,
                "transition: " + std::to_string(request->transition()) + " is not a transition"};
    }
  } catch (const std::exception& e) {
    return status_of(e);
  }
  reply->set_state(static_cast<control::State>(lifecycle_.state()));
  reply->set_message(lifecycle_.participant() + " is " + to_string(lifecycle_.state()));
  return grpc::Status::OK;
}

grpc::Status LifecycleService::GetState(grpc::ServerContext* /*context*/,
                                        const control::GetStateRequest* /*request*/,
                                        control::GetStateReply* reply) {
  reply->set_state(static_cast<control::State>(lifecycle_.state()));
  reply->set_participant(lifecycle_.participant());
  reply->set_role(lifecycle_.role());
  if (rejected_ != nullptr) rejected_->put(*reply->mutable_rejected_samples());
  if (unsent_ != nullptr) unsent_->put(*reply->mutable_unsent_samples());
  return grpc::Status::OK;
}

namespace {

std::atomic<int> g_signal{0};

extern "C" void record_signal(int signal) { g_signal.store(signal); }

}  // namespace

void on_termination_signal(std::function<void()> on_signal) {
  std::signal(SIGINT, record_signal);
  std::signal(SIGTERM, record_signal);
  // A detached watcher: the handler itself may only touch the atomic.
  std::thread([callback = std::move(on_signal)] {
    while (g_signal.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    callback();
  }).detach();
}

void log_effective_config(std::string_view participant, const config::Config& cfg) {
  // Once per configuration: its fingerprint and the keys that differ from the defaults (the
  // whole document is `couav config` with the same file and overrides).
  const std::string yaml = config::dump_yaml(cfg);
  std::istringstream mine(yaml);
  std::istringstream defaults(config::dump_yaml(config::Config{}));
  std::string line;
  std::string other;
  std::string section;
  std::string changed;
  while (std::getline(mine, line) && std::getline(defaults, other)) {
    if (!line.empty() && line[0] != ' ') section = line.substr(0, line.find(':'));
    if (line == other) continue;
    const auto start = line.find_first_not_of(' ');
    const auto hash = line.find(" #");
    std::string key_value =
        line.substr(start, hash == std::string::npos ? std::string::npos : hash - start);
    while (!key_value.empty() && key_value.back() == ' ') key_value.pop_back();
    changed += "\n  ";
    if (start > 0) changed += section + ".";
    changed += key_value;
  }
  // Formatted apart and written in one call: the services of one process log at the same time,
  // and std::hex on std::cerr itself would change its flags under another thread's feet.
  std::ostringstream text;
  text << participant << ": effective configuration fnv1a64=" << std::hex << util::fnv1a64(yaml)
       << std::dec
       << (changed.empty() ? " (the defaults)" : ", differs from the defaults in:" + changed)
       << "\n";
  std::cerr << text.str() << std::flush;
}

}  // namespace couav::service
