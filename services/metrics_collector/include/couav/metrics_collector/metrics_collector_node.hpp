// The metrics collector as a service: MetricsStore fed from the three metrics topics (RELIABLE,
// KEEP_ALL, TRANSIENT_LOCAL, so a collector that starts late still gets every sample), the
// Prometheus text on HTTP /metrics, and queries over gRPC (couav.control.MetricsQuery and
// Lifecycle). Samples are queued by the DDS reader and stored in batches by one thread: one
// SQLite transaction per batch keeps a durable insert cheap.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace couav::metrics_collector {

struct NodeOptions {
  std::uint32_t domain_id = 0;
  std::string grpc_address = "127.0.0.1:0";
  std::string participant_profile;  // empty: $COUAV_DDS_PROFILE or couav_participant
  std::string keystore;             // empty: no DDS Security; else `couav security init`'s folder
  std::string tls;        // empty: plaintext gRPC; else mutual TLS with that keystore's enclave
  bool insecure = false;  // plaintext gRPC allowed on a non-loopback address
  /// With DDS Security: restart when a handshake with a needed peer stalls this long (0: never;
  /// service::NodeEndpoints::handshake_stall).
  std::chrono::milliseconds handshake_stall{0};
  std::string database_path = ":memory:";
  /// How long one insert waits for another connection's lock before the batch is retried
  /// with back-off (StoreOptions::busy_timeout_ms).
  int database_busy_timeout_ms = 5000;
  std::string http_address = "127.0.0.1:0";  // host:port of /metrics; port 0 = pick
  /// Where ExportCsv's paths are resolved (util::file_inside: relative names inside it only);
  /// empty: the database file's folder, and none for an in-memory store (exports refused).
  std::string data_dir;
};

class MetricsCollectorNode {
 public:
  explicit MetricsCollectorNode(NodeOptions options);
  ~MetricsCollectorNode();
  MetricsCollectorNode(const MetricsCollectorNode&) = delete;
  MetricsCollectorNode& operator=(const MetricsCollectorNode&) = delete;

  [[nodiscard]] int grpc_port() const;
  [[nodiscard]] int http_port() const;
  /// Waits until its metrics readers are matched with fleet_sim's and satellite_link's writers
  /// and with the training writers of the station agents `stations` (0-3, -1 central): how a
  /// caller knows the DDS Security handshakes are done. False on timeout.
  [[nodiscard]] bool wait_for_peers(const std::vector<int>& stations,
                                    std::chrono::milliseconds timeout) const;
  void wait();
  /// Whether wait() returned because the node asked to be made anew (a stalled DDS Security
  /// handshake, NodeOptions::handshake_stall): stop it and make a new one.
  [[nodiscard]] bool restart_requested() const;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::metrics_collector
