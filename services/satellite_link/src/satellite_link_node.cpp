#include "couav/satellite_link/satellite_link_node.hpp"

#include <atomic>
#include <iostream>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "couav/satellite_link/request_checks.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/service/run_events.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/util/rng.hpp"
#include "couav/util/wire.hpp"

namespace couav::satellite_link {
namespace {

namespace tp = transport::topics;
namespace pr = transport::profiles;

constexpr const char* kProfiles[] = {"ideal", "geo", "meo", "leo"};

void fill_fields(const std::vector<ImpairmentInfo>& infos,
                 google::protobuf::RepeatedPtrField<control::ImpairmentField>* out) {
  for (const auto& info : infos) {
    auto* f = out->Add();
    f->set_name(info.name);
    f->set_value(info.value);
    f->set_unit(info.unit);
    f->set_description(info.meaning);
  }
}

// Messages on either hop between two readings of the stats.
std::uint64_t messages_sent(const LinkStats& before, const LinkStats& after) {
  return (after.uplink.submitted - before.uplink.submitted) +
         (after.downlink.submitted - before.downlink.submitted);
}

// The answer to a request: its deliveries and the traffic of its step (all but idle).
msg::LinkResponse response_to(const msg::LinkRequest& request,
                              const std::vector<Delivery>& deliveries, const LinkStats& before,
                              const LinkStats& after) {
  if (deliveries.size() > msg::kMaxDeliveries) {
    // More than the type holds (idl/couav.idl): fleet_sim's step deadline then fails the run.
    throw std::length_error(std::to_string(deliveries.size()) + " deliveries due at step " +
                            std::to_string(request.step()) + ", more than a LinkResponse holds (" +
                            std::to_string(msg::kMaxDeliveries) + ", kMaxDeliveries in couav.idl)");
  }
  msg::LinkResponse response;
  response.run_id(request.run_id());
  response.episode(request.episode());
  response.attempt(request.attempt());
  response.phase(request.phase());
  response.step(request.step());
  for (const auto& d : deliveries) {
    msg::Delivery out;
    out.to_station(d.receiver);
    out.delivery_step(request.step());
    out.news(*std::static_pointer_cast<const msg::News>(d.payload));
    response.deliveries().push_back(out);
  }
  response.messages(static_cast<std::uint32_t>(messages_sent(before, after)));
  response.bytes(
      static_cast<double>((after.uplink.bytes_submitted - before.uplink.bytes_submitted) +
                          (after.downlink.bytes_submitted - before.downlink.bytes_submitted)));
  response.cost(after.end_to_end.cost - before.end_to_end.cost);
  response.lost(static_cast<std::uint32_t>(after.end_to_end.lost() - before.end_to_end.lost()));
  return response;
}

// The step's traffic by direction and the latency of each delivery, for the metrics collector.
msg::LinkMetrics link_metrics_of(const msg::LinkRequest& request,
                                 const std::vector<Delivery>& deliveries, const LinkStats& before,
                                 const LinkStats& after) {
  msg::LinkMetrics m;
  m.run_id(request.run_id());
  m.episode(request.episode());
  m.attempt(request.attempt());
  m.phase(request.phase());
  m.step(request.step());
  auto add = [&m](const char* name, double value) {
    msg::Metric metric;
    metric.name(name);
    metric.value(value);
    m.metrics().push_back(metric);
  };
  add("uplink_messages", static_cast<double>(after.uplink.submitted - before.uplink.submitted));
  add("uplink_bytes",
      static_cast<double>(after.uplink.bytes_submitted - before.uplink.bytes_submitted));
  add("uplink_cost", after.uplink.cost - before.uplink.cost);
  add("uplink_lost", static_cast<double>(after.uplink.lost() - before.uplink.lost()));
  add("downlink_messages",
      static_cast<double>(after.downlink.submitted - before.downlink.submitted));
  add("downlink_bytes",
      static_cast<double>(after.downlink.bytes_submitted - before.downlink.bytes_submitted));
  add("downlink_cost", after.downlink.cost - before.downlink.cost);
  add("downlink_lost", static_cast<double>(after.downlink.lost() - before.downlink.lost()));
  for (const auto& d : deliveries) add("latency_s", d.delay_s());
  return m;
}

// The impairments whose effective value differs between `from` and `to` (both as
// list_impairments gives them, in one order): "name from -> to", joined by "; ".
std::string changes_between(const std::vector<ImpairmentInfo>& from,
                            const std::vector<ImpairmentInfo>& to) {
  std::string out;
  for (std::size_t i = 0; i < from.size() && i < to.size(); ++i) {
    if (from[i].value == to[i].value) continue;
    if (!out.empty()) out += "; ";
    out.append(to[i].name).append(" ").append(from[i].value).append(" -> ").append(to[i].value);
  }
  return out;
}

}  // namespace

struct SatelliteLinkNode::Impl final : service::ManagedNode {
  NodeOptions options;
  transport::Reader<msg::LinkRequest> request_reader;
  transport::Writer<msg::LinkResponse> response_writer;
  transport::Writer<msg::LinkMetrics> metrics_writer;

  std::mutex mutex;  // the core is not thread-safe: DDS worker and gRPC handlers share it
  config::Config cfg;
  std::unique_ptr<SatelliteLink> link;
  // (run, phase, episode, attempt): an episode played again after a fault is a round of its
  // own, with the same random streams (docs/RELIABILITY.md).
  using RoundKey = std::tuple<std::string, int, std::uint32_t, std::uint32_t>;
  RoundKey round{"", -1, 0, 0};
  int last_step = -1;
  // Provenance (docs/SERVICES.md): an impairment change is recorded in the run at the first
  // request it applies to, from the settings before the first change still pending; a run
  // that starts with settings other than the configured ones records them at its step 0.
  service::RunEventWriter run_events;
  std::vector<ImpairmentInfo> configured_impairments;
  std::optional<std::vector<ImpairmentInfo>> pending_from;
  std::string events_run;  // the run of the last request
  service::WorkerThread worker;

  class ControlService;
  std::unique_ptr<ControlService> control_service;

  explicit Impl(NodeOptions o);
  ~Impl() override { stop(); }

  // fleet_sim's requests and response reader, and the collector's link metrics reader.
  [[nodiscard]] bool peers_missing() const override {
    return request_reader.matched() == 0 || response_writer.matched() == 0 ||
           metrics_writer.matched() == 0;
  }

  void on_configure(const config::Config& c) override {
    auto fresh = std::make_unique<SatelliteLink>(c);
    ManagedNode::on_configure(c);
    const std::lock_guard lock(mutex);
    cfg = c;
    link = std::move(fresh);
    round = {"", -1, 0, 0};
    configured_impairments = link->list_impairments();
    pending_from.reset();
  }

  // Before the first change of a batch of them (under `mutex`).
  void note_change() {
    if (!pending_from) pending_from = link->list_impairments();
  }

  // Records the impairments that changed since the last request of the run, at `request`
  // (the first they apply to); under `mutex`.
  void record_impairments(const msg::LinkRequest& request) {
    const service::RunPoint at{request.run_id(), request.phase(), request.episode(),
                               request.step()};
    if (request.run_id() != events_run) {
      events_run = request.run_id();
      pending_from.reset();
      const std::string differs = changes_between(configured_impairments, link->list_impairments());
      if (!differs.empty()) {
        run_events.record(at, "impairment",
                          "in effect from the start (configured -> set): " + differs);
      }
      return;
    }
    if (!pending_from) return;
    const std::string changed = changes_between(*pending_from, link->list_impairments());
    pending_from.reset();
    if (!changed.empty()) run_events.record(at, "impairment", changed);
  }

  void on_activate() override {
    worker.start([this] { serve(); }, worker_failure_handler());
  }
  void on_deactivate() override { worker.stop(); }
  void on_shutdown() override { worker.request_stop(); }
  void on_stop() override { worker.stop(); }

  // The answer to a request; none when the request is dropped (malformed, or a step that does
  // not follow the round's: counted, and the link's state is left as it was).
  std::optional<msg::LinkResponse> handle(const transport::FromWriter<msg::LinkRequest>& in) {
    const msg::LinkRequest& request = in.sample;
    const std::lock_guard lock(mutex);
    std::string problem = request_problem(request, cfg);
    if (problem.empty()) problem = sequence_problem(request);
    if (!problem.empty()) {
      rejected_samples().reject(request_reader.topic(), in.writer, problem);
      return std::nullopt;
    }
    begin_round_of(request);
    record_impairments(request);
    last_step = request.step();
    const LinkStats before = link->stats();
    const bool wall = link->mode() == config::LinkMode::kWallClock;
    const std::vector<Delivery> deliveries = relay(request, wall);
    const LinkStats& after = link->stats();
    msg::LinkResponse response = response_to(request, deliveries, before, after);
    response.idle(!wall && !link->next_delivery_step().has_value());
    if (messages_sent(before, after) > 0 || !deliveries.empty()) {
      unsent_samples().write(metrics_writer, link_metrics_of(request, deliveries, before, after));
    }
    return response;
  }

  // What is wrong with where a request stands in the link's rounds ("" when nothing; under
  // `mutex`): fleet_sim asks at step 0 of every round, then at later steps in order. Another
  // run's round begins only at its step 0, so a stray request cannot end the round in progress.
  [[nodiscard]] std::string sequence_problem(const msg::LinkRequest& request) const {
    const RoundKey key{request.run_id(), request.phase(), request.episode(), request.attempt()};
    if (key == round) {
      if (request.step() > last_step) return {};
      return "link_request.step " + std::to_string(request.step()) + " does not follow step " +
             std::to_string(last_step) + " of its round";
    }
    if (request.step() == 0) return {};
    return "link_request.step " + std::to_string(request.step()) +
           " of a round the link has not seen begin (a round begins at step 0)";
  }

  // Starts the link's round when the request is of another round than the last one (under
  // `mutex`).
  void begin_round_of(const msg::LinkRequest& request) {
    const RoundKey key{request.run_id(), request.phase(), request.episode(), request.attempt()};
    if (key == round) return;
    // Each round's random streams come from the run's seed and the round, so a round's
    // impairments do not depend on what the link carried before it.
    round = key;
    link->begin_round(util::stream_seed(
        cfg.seed, (static_cast<std::uint64_t>(request.phase()) << 32U) + request.episode()));
    if (link->mode() == config::LinkMode::kWallClock) link->start_clock(Clock::now());
  }

  // The request's uplinks broadcast, then what the link delivers at its step (or now, on the
  // wall clock); under `mutex`.
  std::vector<Delivery> relay(const msg::LinkRequest& request, bool wall) {
    for (const auto& news : request.uplinks()) {
      Outgoing out;
      out.sender = news.from_station();
      out.bytes = *util::as_count(news.payload_bytes());
      out.payload = std::make_shared<const msg::News>(news);
      if (wall) {
        link->broadcast(out, Clock::now());
      } else {
        link->broadcast(out, request.step());
      }
    }
    return wall ? link->collect(Clock::now()) : link->collect(request.step());
  }

  void serve() {
    std::vector<transport::FromWriter<msg::LinkRequest>> requests;
    while (worker.running()) {
      if (!request_reader.wait_for_data(std::chrono::milliseconds(100))) continue;
      requests.clear();
      request_reader.take_all_with_writers(requests);
      for (const auto& r : requests) {
        try {
          if (auto response = handle(r)) response_writer.write(*response);
        } catch (const std::exception& e) {
          // The link's own failure (a write refused); the simulator's deadline reports it.
          std::cerr << "satellite_link: request of step " << r.sample.step() << ": " << e.what()
                    << "\n";
        }
      }
    }
  }
};

class SatelliteLinkNode::Impl::ControlService final : public control::SatelliteControl::Service {
 public:
  explicit ControlService(Impl& impl) : impl_(impl) {}

  grpc::Status ListImpairments(grpc::ServerContext* /*context*/,
                               const control::ListImpairmentsRequest* /*request*/,
                               control::ListImpairmentsReply* reply) override {
    const std::lock_guard lock(impl_.mutex);
    if (!impl_.link) return {grpc::StatusCode::FAILED_PRECONDITION, "not configured"};
    reply->set_profile(config::to_string(impl_.link->settings().profile));
    fill_fields(impl_.link->list_impairments(), reply->mutable_current());
    for (const char* name : kProfiles) {
      SatelliteLink probe(impl_.cfg);
      probe.set_profile(name);
      auto* p = reply->add_profiles();
      p->set_name(name);
      fill_fields(probe.list_impairments(), p->mutable_fields());
    }
    return grpc::Status::OK;
  }

  grpc::Status SetImpairments(grpc::ServerContext* /*context*/,
                              const control::SetImpairmentsRequest* request,
                              control::ImpairmentsReply* reply) override {
    const std::lock_guard lock(impl_.mutex);
    if (!impl_.link) return {grpc::StatusCode::FAILED_PRECONDITION, "not configured"};
    const config::SatelliteParams before = impl_.link->settings();
    impl_.note_change();
    try {
      if (!request->profile().empty()) {
        try {
          impl_.link->set_profile(request->profile());
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(std::string("profile: ") + e.what());
        }
      }
      // Sorted by name, so the result does not depend on the map's order.
      std::map<std::string, std::string> fields(request->fields().begin(), request->fields().end());
      for (const auto& [name, value] : fields) {
        try {
          impl_.link->set_impairment(name, value);
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument("fields[" + name + "]: " + e.what());
        }
      }
    } catch (const std::invalid_argument& e) {
      impl_.link->set_settings(before);  // all or nothing
      return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
    }
    reply->set_profile(config::to_string(impl_.link->settings().profile));
    fill_fields(impl_.link->list_impairments(), reply->mutable_current());
    return grpc::Status::OK;
  }

  grpc::Status ResetImpairments(grpc::ServerContext* /*context*/,
                                const control::ResetImpairmentsRequest* /*request*/,
                                control::ImpairmentsReply* reply) override {
    const std::lock_guard lock(impl_.mutex);
    if (!impl_.link) return {grpc::StatusCode::FAILED_PRECONDITION, "not configured"};
    impl_.note_change();
    impl_.link->reset_impairments();
    reply->set_profile(config::to_string(impl_.link->settings().profile));
    fill_fields(impl_.link->list_impairments(), reply->mutable_current());
    return grpc::Status::OK;
  }

  grpc::Status GetStats(grpc::ServerContext* /*context*/,
                        const control::GetStatsRequest* /*request*/,
                        control::LinkStats* reply) override {
    const std::lock_guard lock(impl_.mutex);
    if (!impl_.link) return {grpc::StatusCode::FAILED_PRECONDITION, "not configured"};
    const LinkStats& s = impl_.link->stats();
    reply->set_messages(s.uplink.submitted);
    reply->set_delivered(s.end_to_end.delivered);
    reply->set_lost(s.end_to_end.lost());
    reply->set_bytes(static_cast<double>(s.uplink.bytes_submitted + s.downlink.bytes_submitted));
    reply->set_cost(s.end_to_end.cost);
    reply->set_mean_latency_s(s.end_to_end.latency.mean_s());
    reply->set_step(impl_.last_step);
    auto& c = *reply->mutable_counters();
    c["uplink_lost_random"] = static_cast<double>(s.uplink.lost_random);
    c["uplink_lost_burst"] = static_cast<double>(s.uplink.lost_burst);
    c["uplink_lost_outage"] = static_cast<double>(s.uplink.lost_outage);
    c["downlink_lost_random"] = static_cast<double>(s.downlink.lost_random);
    c["downlink_lost_burst"] = static_cast<double>(s.downlink.lost_burst);
    c["downlink_lost_outage"] = static_cast<double>(s.downlink.lost_outage);
    c["downlink_messages"] = static_cast<double>(s.downlink.submitted);
    c["max_latency_s"] = s.end_to_end.latency.max_s;
    c["in_flight"] = static_cast<double>(impl_.link->in_flight());
    return grpc::Status::OK;
  }

 private:
  Impl& impl_;
};

SatelliteLinkNode::Impl::Impl(NodeOptions o)
    : ManagedNode("satellite_link", "satellite_link",
                  {o.domain_id, o.grpc_address, o.participant_profile, o.keystore, o.tls,
                   o.insecure, o.handshake_stall}),
      options(std::move(o)),
      request_reader(participant(), tp::kLinkRequest, options.lockstep_profile),
      response_writer(participant(), tp::kLinkResponse, options.lockstep_profile),
      metrics_writer(participant(), tp::kLinkMetrics, pr::kLinkMetrics),
      run_events(participant(), "satellite_link", &unsent_samples()) {
  rejected_samples().track(request_reader);
  unsent_samples().track(metrics_writer.topic());
  control_service = std::make_unique<ControlService>(*this);
  start_serving({control_service.get()});
}

SatelliteLinkNode::SatelliteLinkNode(NodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
SatelliteLinkNode::~SatelliteLinkNode() = default;
int SatelliteLinkNode::grpc_port() const { return impl_->grpc_port(); }
bool SatelliteLinkNode::wait_for_peers(std::chrono::milliseconds timeout) const {
  return impl_->request_reader.wait_for_matched(1, timeout) &&
         impl_->response_writer.wait_for_matched(1, timeout);
}
void SatelliteLinkNode::stop() { impl_->stop(); }
void SatelliteLinkNode::wait() { impl_->wait(); }
bool SatelliteLinkNode::restart_requested() const { return impl_->restart_requested(); }

}  // namespace couav::satellite_link
