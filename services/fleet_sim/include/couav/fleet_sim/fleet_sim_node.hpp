// The fleet simulator as a service: FleetSim over Fast DDS in lockstep, controlled over gRPC
// (couav.control.RunControl and Lifecycle). One step of a run:
//   1. LinkRequest(step) with the sync's news -> satellite_link; wait for its LinkResponse.
//   2. Observation(step) to each station agent (or GlobalObservation to the central agent).
//   3. Wait for every live participant's Actions(step), at most the step deadline; a silent
//      one is counted as missed (its deciding UAVs return home) and not waited for again in
//      that episode unless it answers in time; at each episode's first step every participant
//      is waited for again, so one that was only slow rejoins (a dead one costs a deadline per
//      episode).
//   4. Advance the world. At the end of an episode, the final observations (done) and the
//      EpisodeMetrics for the metrics collector.
// Deliveries and actions are matched by (run, phase, episode, step), never by arrival order.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "couav/transport/topics.hpp"

namespace couav::fleet_sim {

struct NodeOptions {
  std::uint32_t domain_id = 0;
  std::string grpc_address = "127.0.0.1:0";  // port 0: pick one (grpc_port() tells)
  std::chrono::milliseconds step_deadline{10000};
  std::chrono::milliseconds startup_timeout{30000};  // for the participants to be matched
  /// How long a lost participant is waited for before its episode is played again without it
  /// (docs/RELIABILITY.md; satellite_link: the run fails).
  std::chrono::milliseconds rejoin_timeout{120000};
  /// If set: the run record (DIR/run.record, docs/RELIABILITY.md), so that fleet_sim started
  /// again after a crash resumes its run.
  std::string data_dir;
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

class FleetSimNode {
 public:
  explicit FleetSimNode(NodeOptions options);
  ~FleetSimNode();
  FleetSimNode(const FleetSimNode&) = delete;
  FleetSimNode& operator=(const FleetSimNode&) = delete;

  [[nodiscard]] int grpc_port() const;
  /// Blocks until the node is shut down (Lifecycle shutdown, or stop()).
  void wait();
  /// Whether wait() returned because the node asked to be made anew (a stalled DDS Security
  /// handshake, NodeOptions::handshake_stall): stop it and make a new one.
  [[nodiscard]] bool restart_requested() const;
  /// Stops a run in progress and shuts the node down. Idempotent; callable from any thread.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace couav::fleet_sim
