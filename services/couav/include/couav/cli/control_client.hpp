// A gRPC client for every control API of couav (couav.control.*), with a deadline on every
// call: what `couav ctl` and the embedded runner (`couav run`) drive the services through.
#pragma once

#include <chrono>
#include <functional>
#include <iosfwd>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/control/control.grpc.pb.h"
#include "couav/transport/grpc_tls.hpp"

namespace couav::cli {

class ControlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// RunControl.Start's request: `episodes` training then `eval_episodes` evaluation episodes of
/// `method`, with `seed` (0: the configuration's) and `run_id` (empty: fleet_sim picks one).
control::StartRequest start_request(const std::string& run_id, const std::string& method,
                                    int episodes, int eval_episodes, std::uint64_t seed);

/// One service's control endpoint ("host:port"), reached in plaintext or with mutual TLS as
/// `security` says (transport/grpc_tls.hpp). Every call throws ControlError naming the RPC,
/// the target and the server's status message when it does not succeed.
class ControlClient {
 public:
  explicit ControlClient(std::string target, const transport::GrpcSecurity& security = {});

  [[nodiscard]] const std::string& target() const { return target_; }
  /// Waits until the server answers grpc.health.v1 with SERVING; throws on timeout.
  void wait_until_serving(std::chrono::milliseconds timeout) const;

  control::ChangeStateReply change_state(control::Transition transition,
                                         const std::string& config_yaml = {},
                                         const std::vector<std::string>& overrides = {}) const;
  control::GetStateReply get_state() const;

  control::StartReply start(const control::StartRequest& request) const;
  control::StopReply stop(const std::string& run_id) const;
  control::StatusReply status() const;
  /// RunControl.WatchStatus of `run_id` ("" the current run): `on_status` with each status
  /// streamed, until the run is over; returns its last status. Each stream lasts at most a
  /// minute and is opened again (the server sends the current status first), so a server that
  /// is gone is noticed within one.
  control::StatusReply watch_status(
      const std::string& run_id, std::chrono::milliseconds min_interval,
      const std::function<void(const control::StatusReply&)>& on_status) const;
  /// What watch_status does against a fleet_sim without WatchStatus (UNIMPLEMENTED): Status
  /// polled every `interval` until the run is over.
  control::StatusReply poll_status(
      const std::string& run_id, std::chrono::milliseconds interval,
      const std::function<void(const control::StatusReply&)>& on_status) const;

  control::ListImpairmentsReply list_impairments() const;
  control::ImpairmentsReply set_impairments(const control::SetImpairmentsRequest& request) const;
  control::ImpairmentsReply reset_impairments() const;
  control::LinkStats link_stats() const;
  control::RecordEventReply record_event(const control::RecordEventRequest& request) const;

  control::CheckpointReply checkpoint(const std::string& path) const;
  control::RestoreReply restore(const std::string& path) const;
  control::StationStatus set_mode(control::Phase mode) const;
  control::StationStatus station_status() const;

  control::QueryReply query(const control::QueryRequest& request) const;
  control::ListRunsReply list_runs() const;
  control::TimelineReply timeline(const std::string& run_id) const;
  control::CountReply count(const control::CountRequest& request) const;
  control::ExportCsvReply export_csv(const control::ExportCsvRequest& request) const;

 private:
  std::string target_;
  std::shared_ptr<grpc::Channel> channel_;
};

/// Watches `fleet`'s run `run_id` ("" the current) until it is done (or failed, or idle after a
/// stop), `progress` called with every status streamed; throws ControlError if it failed.
control::StatusReply wait_for_run(const ControlClient& fleet,
                                  const std::function<void(const control::StatusReply&)>& progress,
                                  const std::string& run_id = {});

}  // namespace couav::cli
