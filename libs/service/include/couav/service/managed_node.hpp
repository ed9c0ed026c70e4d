// The one base of every service node (ROS 2 rclcpp_lifecycle style): a DDS participant, the
// managed-node lifecycle served over gRPC with the node's own services, an idempotent stop and
// a wait. A node overrides the lifecycle hooks it needs and on_stop(); everything a node adds
// to every service (validation, security, fault handling) goes here once.
//
// Construction and destruction order (the contract a derived node keeps):
//   - the base constructor creates the participant; the derived constructor creates its
//     readers, writers and services from participant(), then calls start_serving() last;
//   - the derived destructor calls stop() first, while its members still exist (the base
//     destructor's stop() is then a no-op).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "couav/service/lifecycle.hpp"
#include "couav/service/rejected_samples.hpp"
#include "couav/service/unsent_samples.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/transport/msgs.hpp"

namespace couav::service {

/// What every node is given: where its participant and its gRPC server live.
struct NodeEndpoints {
  std::uint32_t domain_id = 0;
  std::string grpc_address = "127.0.0.1:0";  // port 0: pick one (grpc_port() tells)
  std::string participant_profile;           // empty: $COUAV_DDS_PROFILE or couav_participant
  /// A keystore folder (`couav security init`): DDS Security with the enclave of the node's
  /// participant name (docs/SECURITY.md). Empty: off.
  std::string keystore;
  /// A keystore folder: the gRPC server speaks mutual TLS with the same enclave and lets in only
  /// the operator's client identity ("ctl") and the node itself. Empty: plaintext, which a
  /// non-loopback grpc_address refuses unless `insecure` (docs/SECURITY.md, "Control APIs").
  std::string tls;
  bool insecure = false;
  /// A node whose DDS Security handshake with a peer has stayed pending this long while
  /// it misses a peer it needs (peers_missing) asks to be made anew (restart_requested), the
  /// way past the Fast DDS 2.9.1 handshake stall (docs/SECURITY.md). 0: never for a stall
  /// (EmbeddedSystem restarts its nodes itself; a peer left out of $COUAV_DDS_PEERS still
  /// counts, unreached_peers). A service in its own process: kHandshakeStallAge.
  std::chrono::milliseconds handshake_stall{0};
};

/// A handshake here takes well under 2 s; one pending after this long has stalled.
inline constexpr std::chrono::milliseconds kHandshakeStallAge{10000};
/// A peer whose name resolves announces itself within a second of it (its participant exists
/// before its healthcheck passes); one still silent after this long never had this node as a
/// peer.
inline constexpr std::chrono::milliseconds kUnreachedPeerGrace{3000};

class ManagedNode {
 public:
  /// `name`: the participant's name ("station_agent/2"); `role`: the service ("station_agent").
  ManagedNode(std::string name, std::string role, const NodeEndpoints& endpoints);
  virtual ~ManagedNode();
  ManagedNode(const ManagedNode&) = delete;
  ManagedNode& operator=(const ManagedNode&) = delete;

  [[nodiscard]] const std::string& name() const { return name_; }
  /// The bound port (0 before start_serving); it stays readable after stop().
  [[nodiscard]] int grpc_port() const { return port_; }
  /// Idempotent and callable from any thread but a gRPC handler's; a second caller waits for
  /// the first. Runs on_stop(), then shuts the gRPC server down and joins its threads.
  void stop();
  /// Blocks until the node is stopped or its lifecycle shut down (over gRPC).
  void wait() const;
  [[nodiscard]] bool stopped() const { return stopped_; }
  /// Whether the node asked to be stopped and made anew (NodeEndpoints::handshake_stall,
  /// unreached_peers): its
  /// wait() has returned; the caller stops it and makes a new node (a new DDS participant).
  [[nodiscard]] bool restart_requested() const { return restart_requested_; }
  /// Where the node reports every DDS sample it drops (malformed, or not of the run in
  /// progress) instead of printing it: counted per topic (its Lifecycle GetState reply has the
  /// counts), logged once per writer.
  [[nodiscard]] RejectedSamples& rejected_samples() { return rejected_; }
  [[nodiscard]] const RejectedSamples& rejected_samples() const { return rejected_; }
  /// Where the node's metrics writes go (UnsentSamples::write): a sample a paused collector
  /// leaves no room for is dropped and counted (GetState's unsent_samples), never waited for.
  [[nodiscard]] UnsentSamples& unsent_samples() { return unsent_; }
  /// How the node is secured, for a run's provenance: "dds-security" or "dds-open", then
  /// "+grpc-mtls" or "+grpc-plaintext" (NodeEndpoints::keystore, tls).
  [[nodiscard]] const std::string& security_mode() const { return security_mode_; }

 protected:
  /// The lifecycle's hooks (docs/SERVICES.md); each may throw std::invalid_argument (the
  /// request was bad) or another std::exception (the state then stays as it was).
  /// on_configure's default logs the effective configuration.
  virtual void on_configure(const config::Config& cfg);
  virtual void on_activate() {}
  virtual void on_deactivate() {}
  virtual void on_cleanup() {}
  /// Must not block: it runs on a gRPC thread, and the process ends after it.
  virtual void on_shutdown() {}
  /// What stop() does before the server shuts down (end a run, join threads). Called once.
  virtual void on_stop() {}
  /// Whether a DDS peer this node needs for its part of a run is not matched yet (a station
  /// without fleet_sim's observations, say). The default, false, never restarts the node:
  /// fleet_sim's, whose peers restart instead. Called on the watchdog's thread.
  [[nodiscard]] virtual bool peers_missing() const { return false; }
  /// The method a station agent runs (canonical name), announced in its ParticipantInfo;
  /// "" (the default) for a service that runs none.
  [[nodiscard]] virtual std::string announced_method() const { return {}; }
  /// The remote participants whose handshake has been pending at least `age` (the
  /// participant's; a test overrides it).
  [[nodiscard]] virtual std::vector<std::string> stalled_peers(std::chrono::milliseconds age);
  /// The peers left out of the participant's initial peers that resolve now and have not
  /// announced themselves (the participant's; a test overrides it). Checked only while the
  /// participant left some out: one that stays unreached kUnreachedPeerGrace makes the node ask
  /// to be made anew (restart_requested).
  [[nodiscard]] virtual std::vector<std::string> unreached_peers();

  /// Starts the gRPC server with `services` and the Lifecycle service. Call once, last in the
  /// derived constructor.
  void start_serving(std::initializer_list<grpc::Service*> services);

  /// For a worker loop's WorkerThread::FailureHandler: a node whose loop died cannot do its
  /// job, so this logs why with the node's name and marks the node's gRPC health NOT_SERVING
  /// (what a healthcheck or an orchestrator sees); the lifecycle state is left for an operator.
  void worker_failed(const std::string& what);
  [[nodiscard]] WorkerThread::FailureHandler worker_failure_handler() {
    return [this](const std::string& what) { worker_failed(what); };
  }
  /// The last worker failure ("" while there is none).
  [[nodiscard]] std::string worker_failure() const;

  [[nodiscard]] transport::Participant& participant() { return participant_; }
  [[nodiscard]] Lifecycle& lifecycle() { return lifecycle_; }
  [[nodiscard]] const Lifecycle& lifecycle() const { return lifecycle_; }

 private:
  std::string name_;
  std::string security_mode_;
  RejectedSamples rejected_;
  UnsentSamples unsent_;
  Lifecycle lifecycle_;
  transport::Participant participant_;
  // What the node is and how it is configured, written at each transition (announce), one at
  // a time: stop()'s announcement is not under the lifecycle's lock, and the generated type's
  // key computation shares one buffer.
  std::mutex announce_mutex_;
  transport::Writer<msg::ParticipantInfo> info_writer_;
  std::unique_ptr<LifecycleService> lifecycle_service_;
  std::string grpc_address_;
  transport::GrpcSecurity grpc_security_;
  mutable std::mutex server_mutex_;  // server_ and worker_failure_: a worker's thread reports
  std::optional<transport::GrpcServer> server_;
  std::string worker_failure_;
  int port_ = 0;
  std::once_flag stop_once_;
  std::atomic<bool> stopped_{false};
  std::atomic<bool> restart_requested_{false};
  std::chrono::milliseconds handshake_stall_;
  // Checks the handshakes (handshake_stall > 0) and the peers left out of the initial peers
  // (the participant's left_out_peers) once a second.
  WorkerThread watchdog_;
  void watch_peers();
  void announce(State state, const config::Config& cfg);
};

/// A configuration value as a ParticipantInfo carries it: as it is up to kMaxAnnouncedValue
/// bytes, else "fnv1a64:<hex>" of it (a long list of outage windows), so that two announced
/// values are equal exactly when the values are (but for a hash collision).
inline constexpr std::size_t kMaxAnnouncedValue = 200;
[[nodiscard]] std::string announced_value(const std::string& value);

/// What a node announces on DDS at each lifecycle transition (topics::kParticipantInfo): its
/// name, role, state and method, and, once configured, its configuration's fingerprint and
/// every key's value in schema order.
[[nodiscard]] msg::ParticipantInfo announcement_of(const std::string& participant,
                                                   const std::string& role, State state,
                                                   const std::string& method,
                                                   const config::Config& cfg);

/// An RPC's body with what it throws mapped to a gRPC status (status_of), the one place where
/// an exception becomes a status; anything not a std::exception is INTERNAL.
template <class Body>
grpc::Status guarded(Body&& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    return status_of(e);
  } catch (...) {
    return {grpc::StatusCode::INTERNAL, "unknown exception"};
  }
}

}  // namespace couav::service
