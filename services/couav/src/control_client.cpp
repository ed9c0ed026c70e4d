#include "couav/cli/control_client.hpp"

#include <algorithm>
#include <chrono>
#include <ostream>
#include <string>
#include <thread>

#include "couav/transport/grpc.hpp"

namespace couav::cli {
namespace {

template <class Stub, class Request, class Reply, class Method>
Reply call(const std::shared_ptr<grpc::Channel>& channel, const std::string& target,
           const char* rpc, Method method, const Request& request,
           std::chrono::system_clock::time_point deadline = transport::default_deadline()) {
  auto stub = Stub(channel);
  grpc::ClientContext context;
  context.set_deadline(deadline);
  Reply reply;
  const grpc::Status status = (stub.*method)(&context, request, &reply);
  if (!status.ok()) {
    throw ControlError(std::string(rpc) + " on " + target + ": " + status.error_message() +
                       " (gRPC code " + std::to_string(status.error_code()) + ")");
  }
  return reply;
}

// Checkpoint and Restore wait for the station's learner to finish what it is doing (the
// updates of an episode's end can take seconds on a loaded machine), then write or read a
// model: they get ten minutes, or the configured deadline if it is longer.
std::chrono::system_clock::time_point model_io_deadline() {
  return std::chrono::system_clock::now() +
         std::max<std::chrono::milliseconds>(transport::default_timeout(),
                                             std::chrono::minutes(10));
}

// Start waits for the run's participants to announce themselves and checks them (fleet_sim's
// startup timeout, 30 s by default, or until shortly before this deadline): it gets 45 s, or
// the configured deadline if it is longer.
std::chrono::system_clock::time_point start_deadline() {
  return std::chrono::system_clock::now() +
         std::max<std::chrono::milliseconds>(transport::default_timeout(),
                                             std::chrono::seconds(45));
}

}  // namespace

control::StartRequest start_request(const std::string& run_id, const std::string& method,
                                    int episodes, int eval_episodes, std::uint64_t seed) {
  control::StartRequest r;
  r.set_run_id(run_id);
  r.set_method(method);
  r.set_episodes(static_cast<std::uint32_t>(std::max(episodes, 0)));
  r.set_eval_episodes(static_cast<std::uint32_t>(std::max(eval_episodes, 0)));
  r.set_seed(seed);
  return r;
}

ControlClient::ControlClient(std::string target, const transport::GrpcSecurity& security)
    : target_(std::move(target)), channel_(transport::make_channel(target_, security)) {}

void ControlClient::wait_until_serving(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::system_clock::now() + timeout;
  transport::ServingStatus status = transport::ServingStatus::kUnknown;
  for (;;) {
    const auto call_deadline =
        std::min(deadline, std::chrono::system_clock::now() + std::chrono::seconds(1));
    const grpc::Status rpc = transport::health_check(channel_, "", status, call_deadline);
    if (rpc.ok() && status == transport::ServingStatus::kServing) return;
    // A server that answers with a refusal will not change its mind by being asked again.
    if (rpc.error_code() == grpc::StatusCode::PERMISSION_DENIED ||
        rpc.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
      throw ControlError("Health.Check on " + target_ + ": " + rpc.error_message() +
                         " (gRPC code " + std::to_string(rpc.error_code()) + ")");
    }
    if (std::chrono::system_clock::now() >= deadline) {
      throw ControlError(target_ + " is not serving after " + std::to_string(timeout.count()) +
                         " ms" + (rpc.ok() ? "" : " (last: " + rpc.error_message() + ")"));
    }
    // A refused connection returns at once: wait for the channel to change state instead.
    channel_->WaitForStateChange(channel_->GetState(true), call_deadline);
  }
}

control::ChangeStateReply ControlClient::change_state(
    control::Transition transition, const std::string& config_yaml,
    const std::vector<std::string>& overrides) const {
  control::ChangeStateRequest request;
  request.set_transition(transition);
  request.set_config_yaml(config_yaml);
  for (const auto& o : overrides) request.add_overrides(o);
  return call<control::Lifecycle::Stub, control::ChangeStateRequest, control::ChangeStateReply>(
      channel_, target_, "Lifecycle.ChangeState", &control::Lifecycle::Stub::ChangeState, request);
}

control::GetStateReply ControlClient::get_state() const {
  return call<control::Lifecycle::Stub, control::GetStateRequest, control::GetStateReply>(
      channel_, target_, "Lifecycle.GetState", &control::Lifecycle::Stub::GetState,
      control::GetStateRequest{});
}

control::StartReply ControlClient::start(const control::StartRequest& request) const {
  return call<control::RunControl::Stub, control::StartRequest, control::StartReply>(
      channel_, target_, "RunControl.Start", &control::RunControl::Stub::Start, request,
      start_deadline());
}

control::StopReply ControlClient::stop(const std::string& run_id) const {
  control::StopRequest request;
  request.set_run_id(run_id);
  return call<control::RunControl::Stub, control::StopRequest, control::StopReply>(
      channel_, target_, "RunControl.Stop", &control::RunControl::Stub::Stop, request);
}

control::StatusReply ControlClient::status() const {
  return call<control::RunControl::Stub, control::StatusRequest, control::StatusReply>(
      channel_, target_, "RunControl.Status", &control::RunControl::Stub::Status,
      control::StatusRequest{});
}

control::ListImpairmentsReply ControlClient::list_impairments() const {
  return call<control::SatelliteControl::Stub, control::ListImpairmentsRequest,
              control::ListImpairmentsReply>(channel_, target_, "SatelliteControl.ListImpairments",
                                             &control::SatelliteControl::Stub::ListImpairments,
                                             control::ListImpairmentsRequest{});
}

control::ImpairmentsReply ControlClient::set_impairments(
    const control::SetImpairmentsRequest& request) const {
  return call<control::SatelliteControl::Stub, control::SetImpairmentsRequest,
              control::ImpairmentsReply>(channel_, target_, "SatelliteControl.SetImpairments",
                                         &control::SatelliteControl::Stub::SetImpairments, request);
}

control::ImpairmentsReply ControlClient::reset_impairments() const {
  return call<control::SatelliteControl::Stub, control::ResetImpairmentsRequest,
              control::ImpairmentsReply>(channel_, target_, "SatelliteControl.ResetImpairments",
                                         &control::SatelliteControl::Stub::ResetImpairments,
                                         control::ResetImpairmentsRequest{});
}

control::LinkStats ControlClient::link_stats() const {
  return call<control::SatelliteControl::Stub, control::GetStatsRequest, control::LinkStats>(
      channel_, target_, "SatelliteControl.GetStats", &control::SatelliteControl::Stub::GetStats,
      control::GetStatsRequest{});
}

control::CheckpointReply ControlClient::checkpoint(const std::string& path) const {
  control::CheckpointRequest request;
  request.set_path(path);
  return call<control::StationControl::Stub, control::CheckpointRequest, control::CheckpointReply>(
      channel_, target_, "StationControl.Checkpoint", &control::StationControl::Stub::Checkpoint,
      request, model_io_deadline());
}

control::RestoreReply ControlClient::restore(const std::string& path) const {
  control::RestoreRequest request;
  request.set_path(path);
  return call<control::StationControl::Stub, control::RestoreRequest, control::RestoreReply>(
      channel_, target_, "StationControl.Restore", &control::StationControl::Stub::Restore, request,
      model_io_deadline());
}

control::StationStatus ControlClient::set_mode(control::Phase mode) const {
  control::SetModeRequest request;
  request.set_mode(mode);
  return call<control::StationControl::Stub, control::SetModeRequest, control::StationStatus>(
      channel_, target_, "StationControl.SetMode", &control::StationControl::Stub::SetMode,
      request);
}

control::StationStatus ControlClient::station_status() const {
  return call<control::StationControl::Stub, control::GetStatusRequest, control::StationStatus>(
      channel_, target_, "StationControl.GetStatus", &control::StationControl::Stub::GetStatus,
      control::GetStatusRequest{});
}

control::QueryReply ControlClient::query(const control::QueryRequest& request) const {
  return call<control::MetricsQuery::Stub, control::QueryRequest, control::QueryReply>(
      channel_, target_, "MetricsQuery.Query", &control::MetricsQuery::Stub::Query, request);
}

control::ListRunsReply ControlClient::list_runs() const {
  return call<control::MetricsQuery::Stub, control::ListRunsRequest, control::ListRunsReply>(
      channel_, target_, "MetricsQuery.ListRuns", &control::MetricsQuery::Stub::ListRuns,
      control::ListRunsRequest{});
}

control::TimelineReply ControlClient::timeline(const std::string& run_id) const {
  control::TimelineRequest request;
  request.set_run_id(run_id);
  return call<control::MetricsQuery::Stub, control::TimelineRequest, control::TimelineReply>(
      channel_, target_, "MetricsQuery.Timeline", &control::MetricsQuery::Stub::Timeline, request);
}

control::RecordEventReply ControlClient::record_event(
    const control::RecordEventRequest& request) const {
  return call<control::RunControl::Stub, control::RecordEventRequest, control::RecordEventReply>(
      channel_, target_, "RunControl.RecordEvent", &control::RunControl::Stub::RecordEvent,
      request);
}

control::CountReply ControlClient::count(const control::CountRequest& request) const {
  return call<control::MetricsQuery::Stub, control::CountRequest, control::CountReply>(
      channel_, target_, "MetricsQuery.Count", &control::MetricsQuery::Stub::Count, request);
}

control::ExportCsvReply ControlClient::export_csv(const control::ExportCsvRequest& request) const {
  return call<control::MetricsQuery::Stub, control::ExportCsvRequest, control::ExportCsvReply>(
      channel_, target_, "MetricsQuery.ExportCsv", &control::MetricsQuery::Stub::ExportCsv,
      request);
}

control::StatusReply ControlClient::poll_status(
    const std::string& run_id, std::chrono::milliseconds interval,
    const std::function<void(const control::StatusReply&)>& on_status) const {
  for (;;) {
    control::StatusReply s = status();
    if (on_status) on_status(s);
    const bool over = s.state() == control::RUN_STATE_DONE ||
                      s.state() == control::RUN_STATE_FAILED ||
                      s.state() == control::RUN_STATE_IDLE;
    if (over && (run_id.empty() || s.run_id() == run_id)) return s;
    std::this_thread::sleep_for(interval);
  }
}

control::StatusReply ControlClient::watch_status(
    const std::string& run_id, std::chrono::milliseconds min_interval,
    const std::function<void(const control::StatusReply&)>& on_status) const {
  control::WatchStatusRequest request;
  request.set_run_id(run_id);
  request.set_min_interval_ms(static_cast<std::uint32_t>(min_interval.count()));
  control::RunControl::Stub stub(channel_);
  for (;;) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(1));
    auto stream = stub.WatchStatus(&context, request);
    control::StatusReply status;
    control::StatusReply last;
    bool any = false;
    while (stream->Read(&status)) {
      if (on_status) on_status(status);
      last = status;
      any = true;
    }
    const grpc::Status end = stream->Finish();
    if (end.ok() && any) return last;
    if (end.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) continue;  // open it again
    if (end.error_code() == grpc::StatusCode::UNIMPLEMENTED && !any) {
      return poll_status(run_id, min_interval, on_status);  // a fleet_sim from before the stream
    }
    throw ControlError(
        "RunControl.WatchStatus on " + target_ + ": " +
        (end.ok() ? std::string("the stream ended without a status") : end.error_message()) +
        " (gRPC code " + std::to_string(end.error_code()) + ")");
  }
}

control::StatusReply wait_for_run(const ControlClient& fleet,
                                  const std::function<void(const control::StatusReply&)>& progress,
                                  const std::string& run_id) {
  // Four updates a second at most: plenty for a progress bar.
  control::StatusReply status =
      fleet.watch_status(run_id, std::chrono::milliseconds(250), progress);
  if (status.state() == control::RUN_STATE_FAILED) {
    throw ControlError("run " + status.run_id() + " failed: " + status.message());
  }
  return status;
}

}  // namespace couav::cli
