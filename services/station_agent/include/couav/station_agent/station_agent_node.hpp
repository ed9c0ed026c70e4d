// The station agent as a service: StationAgent over Fast DDS (its Observation topic, or the
// GlobalObservation topic for the central role, in; Actions and TrainingMetrics out),
// controlled over gRPC (couav.control.StationControl and Lifecycle). Configure builds the
// agent from the configuration; activate starts answering observations.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "couav/transport/topics.hpp"

namespace couav::station_agent {

struct NodeOptions {
  std::uint32_t domain_id = 0;
  std::string grpc_address = "127.0.0.1:0";
  std::string method = "couav-pro";
  int station = -1;                 // 0..3, or -1 (kCentral) for a centralised method
  std::string participant_profile;  // empty: $COUAV_DDS_PROFILE or couav_participant
  std::string keystore;             // empty: no DDS Security; else `couav security init`'s folder
  std::string tls;        // empty: plaintext gRPC; else mutual TLS with that keystore's enclave
  bool insecure = false;  // plaintext gRPC allowed on a non-loopback address
  /// With DDS Security: restart when a handshake with a needed peer stalls this long (0: never;
  /// service::NodeEndpoints::handshake_stall).
  std::chrono::milliseconds handshake_stall{0};
  /// If set: the learner saved atomically to it after every training episode, and where the
  /// run stands to FILE.round after every episode; at the first configure, a record of the same
  /// configuration is taken up with its checkpoint (a restart rejoins its run:
  /// docs/RELIABILITY.md).
  std::string checkpoint_path;
  /// Keep the learner's state at each episode's start, so that an episode fleet_sim plays again
  /// after a fault starts from it (StationAgent::keep_round_starts). Off in the embedded system.
  bool keep_round_starts = true;
  /// Where the Checkpoint and Restore RPCs' paths are resolved (util::file_inside: relative
  /// names inside it only); empty: those RPCs are refused (FAILED_PRECONDITION).
  std::string data_dir;
  /// The writer/reader profile of the lockstep topics: reliable_keep_all between processes,
  /// in_process_keep_all when every service is in this process (EmbeddedSystem).
  std::string lockstep_profile{transport::profiles::kReliableKeepAll};
};

/// The participant name of the agent of `station` (-1: the central one): "station_agent/2",
/// "station_agent/central".
[[nodiscard]] std::string participant_name_of(int station);

class StationAgentNode {
 public:
  explicit StationAgentNode(NodeOptions options);
  ~StationAgentNode();
  StationAgentNode(const StationAgentNode&) = delete;
  StationAgentNode& operator=(const StationAgentNode&) = delete;

  [[nodiscard]] int grpc_port() const;
  [[nodiscard]] std::string participant_name() const;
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

}  // namespace couav::station_agent
