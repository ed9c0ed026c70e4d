#include "couav/service/managed_node.hpp"

#include <chrono>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include "couav/config/loader.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/transport/topics.hpp"
#include "couav/util/files.hpp"

namespace couav::service {

ManagedNode::ManagedNode(std::string name, std::string role, const NodeEndpoints& endpoints)
    : name_(std::move(name)),
      security_mode_(std::string(endpoints.keystore.empty() ? "dds-open" : "dds-security") +
                     (endpoints.tls.empty() ? "+grpc-plaintext" : "+grpc-mtls")),
      rejected_(name_),
      unsent_(name_),
      lifecycle_(
          name_, std::move(role),
          {.on_configure = [this](const config::Config& cfg) { on_configure(cfg); },
           .on_activate = [this] { on_activate(); },
           .on_deactivate = [this] { on_deactivate(); },
           .on_cleanup = [this] { on_cleanup(); },
           .on_shutdown = [this] { on_shutdown(); },
           .on_changed = [this](State state, const config::Config& cfg) { announce(state, cfg); }}),
      participant_(endpoints.domain_id,
                   endpoints.participant_profile.empty() ? transport::default_participant_profile()
                                                         : endpoints.participant_profile,
                   transport::default_profiles_file(), name_, endpoints.keystore),
      info_writer_(participant_, transport::topics::kParticipantInfo,
                   transport::profiles::kLatestState),
      grpc_address_(endpoints.grpc_address),
      grpc_security_{
          .keystore = endpoints.tls,
          .identity = transport::identity_of(name_),
          .allowed_clients = {transport::kControlClientIdentity, transport::identity_of(name_)},
          .insecure = endpoints.insecure},
      handshake_stall_(endpoints.handshake_stall) {}

ManagedNode::~ManagedNode() {
  if (!stopped_ && port_ != 0) {
    // The derived destructor must stop the node while its members exist (the header's
    // contract); here only the base's on_stop runs, after the derived services are gone.
    std::cerr << "ManagedNode: " << name_ << " destroyed without stop() in its destructor\n";
  }
  stop();
}

void ManagedNode::on_configure(const config::Config& cfg) { log_effective_config(name_, cfg); }

std::string announced_value(const std::string& value) {
  if (value.size() <= kMaxAnnouncedValue) return value;
  std::ostringstream hashed;
  hashed << "fnv1a64:" << std::hex << util::fnv1a64(value);
  return hashed.str();
}

msg::ParticipantInfo announcement_of(const std::string& participant, const std::string& role,
                                     State state, const std::string& method,
                                     const config::Config& cfg) {
  msg::ParticipantInfo info;
  info.participant(participant);
  info.role(role);
  info.state(static_cast<std::uint8_t>(state));
  info.method(method);
  if (state != State::kUnconfigured && state != State::kFinalized) {
    info.config_fingerprint(util::fnv1a64(config::dump_yaml(cfg)));
    for (const auto& key : config::describe_keys(cfg)) {
      msg::ConfigEntry entry;
      entry.key(key.key);
      entry.value(announced_value(key.value));
      info.config().push_back(std::move(entry));
    }
  }
  return info;
}

void ManagedNode::announce(State state, const config::Config& cfg) {
  const std::lock_guard lock(announce_mutex_);
  try {
    info_writer_.write(announcement_of(name_, lifecycle_.role(), state, announced_method(), cfg));
  } catch (const std::exception& e) {
    // The transition has happened; a run's Start then misses this node's announcement and
    // says so. Not a reason to undo the transition.
    std::cerr << name_ << ": cannot announce its state on DDS: " << e.what() << "\n";
  }
}

void ManagedNode::start_serving(std::initializer_list<grpc::Service*> services) {
  lifecycle_service_ = std::make_unique<LifecycleService>(lifecycle_, &rejected_, &unsent_);
  std::vector<grpc::Service*> all(services);
  all.push_back(lifecycle_service_.get());
  const std::lock_guard lock(server_mutex_);
  server_.emplace(transport::start_server(grpc_address_, all, grpc_security_));
  port_ = server_->port();
  lifecycle_.notify();  // the state before any transition
  if (handshake_stall_.count() > 0 || !participant_.left_out_peers().empty()) {
    watchdog_.start([this] { watch_peers(); }, worker_failure_handler());
  }
}

std::vector<std::string> ManagedNode::stalled_peers(std::chrono::milliseconds age) {
  return participant_.stalled_peers(age);
}

std::vector<std::string> ManagedNode::unreached_peers() { return participant_.unreached_peers(); }

void ManagedNode::watch_peers() {
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> unreached_since;  // the first check that found one
  while (watchdog_.running()) {
    const auto stalled =
        handshake_stall_.count() > 0 ? stalled_peers(handshake_stall_) : std::vector<std::string>{};
    if (!stalled.empty() && peers_missing()) {
      std::cerr << name_ << ": the DDS Security handshake with participant " << stalled.front()
                << " has been pending for over " << handshake_stall_.count()
                << " ms while a peer this node needs is missing (the Fast DDS 2.9.1 stall, "
                   "docs/SECURITY.md): starting the node again with a new participant\n";
      restart_requested_ = true;
      return;
    }
    // A peer left out of the initial peers whose name now resolves, and that has still not
    // announced itself after kUnreachedPeerGrace, was made before this node's name resolved
    // too: neither knows the other, and only a participant made anew gets it as a peer.
    const auto unreached = unreached_peers();
    if (unreached.empty()) {
      unreached_since.reset();
    } else if (!unreached_since) {
      unreached_since = Clock::now();
    } else if (Clock::now() - *unreached_since >= kUnreachedPeerGrace) {
      std::cerr << name_ << ": peer '" << unreached.front()
                << "' resolves now but has not announced itself (each was made before the other's "
                   "name resolved): starting the node again with it as an initial peer\n";
      restart_requested_ = true;
      return;
    }
    for (int i = 0; i < 10 && watchdog_.running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));  // polls Fast DDS's state
    }
  }
}

void ManagedNode::worker_failed(const std::string& what) {
  std::cerr << name_ << ": a worker thread ended by an error: " << what
            << "; the node reports NOT_SERVING\n";
  const std::lock_guard lock(server_mutex_);
  worker_failure_ = what;
  if (server_) server_->set_serving(false);
}

std::string ManagedNode::worker_failure() const {
  const std::lock_guard lock(server_mutex_);
  return worker_failure_;
}

void ManagedNode::stop() {
  std::call_once(stop_once_, [this] {
    watchdog_.stop();
    on_stop();
    // Gone, as fleet_sim's checked starts should see it (a node killed outright cannot say so:
    // its last announcement stays until a new node of its name replaces it).
    announce(State::kFinalized, config::Config{});
    // Shut down, wait for the handlers and join the server's threads before the derived
    // node's services are destroyed (ThreadSanitizer saw a handler's last virtual call race
    // with a service's destructor while the threads were only shut down).
    const std::lock_guard lock(server_mutex_);
    server_.reset();
    stopped_ = true;
  });
}

void ManagedNode::wait() const {
  // Polled: a Lifecycle shutdown arrives on a gRPC thread.
  while (!stopped_ && !restart_requested_ && lifecycle_.state() != State::kFinalized) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace couav::service
