// The embedded default: every service in this one process, each with its own DDS participant
// and gRPC server on loopback, driven through the same control APIs as a deployment
// (`couav run`, the integration tests and the lockstep benchmark use it).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/config/config.hpp"

namespace couav::cli {

struct EmbeddedOptions {
  std::uint32_t domain_id = 0;
  std::string method = "couav-pro";
  std::string database_path = ":memory:";    // the metrics collector's SQLite file
  std::string http_address = "127.0.0.1:0";  // the collector's /metrics endpoint
  std::string collector_data_dir;  // the collector's ExportCsv folder (empty: the database's)
  std::string station_data_dir;    // the station agents' Checkpoint/Restore folder
  std::chrono::milliseconds step_deadline{10000};
  std::string participant_profile;  // empty: $COUAV_DDS_PROFILE or couav_participant_local
  std::string keystore;  // empty: no DDS Security; else each node uses its own enclave of it
  std::string tls;       // empty: plaintext gRPC on loopback; else mutual TLS with this keystore
  /// false: no station agent nodes; the caller runs its own participants on the Observation
  /// and Actions topics (the lockstep benchmark's trivial stations).
  bool station_agents = true;
};

/// The participant profile of an EmbeddedSystem's nodes when EmbeddedOptions::participant_profile
/// is empty: $COUAV_DDS_PROFILE, else couav_participant_local (shared memory only: off the
/// network). A participant that joins an EmbeddedSystem (a test's, the lockstep benchmark's
/// stations) takes the same, or it does not discover the nodes.
[[nodiscard]] std::string embedded_participant_profile();

/// Every node of one run, started in process, configured (Lifecycle configure with the same
/// YAML for every service) and activated.
class EmbeddedSystem {
 public:
  EmbeddedSystem(const config::Config& cfg, const EmbeddedOptions& options);
  ~EmbeddedSystem();
  EmbeddedSystem(const EmbeddedSystem&) = delete;
  EmbeddedSystem& operator=(const EmbeddedSystem&) = delete;

  [[nodiscard]] const ControlClient& fleet() const;
  [[nodiscard]] const ControlClient& satellite() const;
  [[nodiscard]] const ControlClient& metrics() const;
  [[nodiscard]] const std::vector<ControlClient>& stations() const;
  [[nodiscard]] int metrics_http_port() const;

  /// Starts a run and watches it (WatchStatus) until it ends; `progress` gets every status.
  /// Returns the final status; throws ControlError if the run failed.
  control::StatusReply run(const control::StartRequest& request,
                           const std::function<void(const control::StatusReply&)>& progress = {});

  struct Impl;  // the nodes and their clients (embedded.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::cli
