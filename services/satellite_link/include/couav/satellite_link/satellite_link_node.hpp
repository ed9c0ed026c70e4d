// The satellite link as a service: SatelliteLink over Fast DDS (LinkRequest in, LinkResponse
// and LinkMetrics out) with live impairments over gRPC (couav.control.SatelliteControl and
// Lifecycle). For every LinkRequest of step t it sends the request's news (one uplink each,
// relayed to every other station) and answers with every copy delivered at step t — in
// simulated time, so the answer depends on the step, never on when the request arrived.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "couav/transport/topics.hpp"

namespace couav::satellite_link {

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
  /// The writer/reader profile of the lockstep topics: reliable_keep_all between processes,
  /// in_process_keep_all when every service is in this process (EmbeddedSystem).
  std::string lockstep_profile{transport::profiles::kReliableKeepAll};
};

class SatelliteLinkNode {
 public:
  explicit SatelliteLinkNode(NodeOptions options);
  ~SatelliteLinkNode();
  SatelliteLinkNode(const SatelliteLinkNode&) = delete;
  SatelliteLinkNode& operator=(const SatelliteLinkNode&) = delete;

  [[nodiscard]] int grpc_port() const;
  /// True once this node's lockstep reader and writer each see their peer (fleet_sim), false on
  /// timeout. A best-effort profile (in_process_keep_all) cannot repair a sample written in the
  /// moment between one side matching and the other, so EmbeddedSystem waits for this on every
  /// node before a run starts.
  [[nodiscard]] bool wait_for_peers(std::chrono::milliseconds timeout) const;
  void wait();
  /// Whether wait() returned because the node asked to be made anew (a stalled DDS Security
  /// handshake, NodeOptions::handshake_stall): stop it and make a new one.
  [[nodiscard]] bool restart_requested() const;
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::satellite_link
