#include "couav/cli/embedded.hpp"

#include <iostream>
#include <thread>

#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim_node.hpp"
#include "couav/methods/methods.hpp"
#include "couav/metrics_collector/metrics_collector_node.hpp"
#include "couav/satellite_link/satellite_link_node.hpp"
#include "couav/station_agent/station_agent_node.hpp"
#include "couav/transport/dds.hpp"

namespace couav::cli {
namespace {

std::string loopback(int port) { return "127.0.0.1:" + std::to_string(port); }

}  // namespace

struct EmbeddedSystem::Impl {
  std::unique_ptr<metrics_collector::MetricsCollectorNode> collector;
  std::unique_ptr<satellite_link::SatelliteLinkNode> link;
  std::vector<std::unique_ptr<station_agent::StationAgentNode>> agents;
  std::unique_ptr<fleet_sim::FleetSimNode> fleet;
  std::optional<ControlClient> fleet_client, link_client, metrics_client;
  std::vector<ControlClient> station_clients;
  std::vector<int> station_roles;  // of the agents (0-3, -1 central)

  ~Impl() {
    // Stop in the reverse order of the data flow; each node's destructor also stops it.
    if (fleet) fleet->stop();
    for (auto& a : agents) a->stop();
    if (link) link->stop();
    if (collector) collector->stop();
  }
};

// Off the network unless asked: every participant is in this process (docs/SECURITY.md).
std::string embedded_participant_profile() {
  return transport::default_participant_profile(transport::profiles::kParticipantLocal);
}

namespace {

// Every node started, configured and activated.
std::unique_ptr<EmbeddedSystem::Impl> start_nodes(const config::Config& cfg,
                                                  const EmbeddedOptions& options) {
  auto impl = std::make_unique<EmbeddedSystem::Impl>();
  const auto& info = methods::method_info(options.method);
  const std::string profile = options.participant_profile.empty() ? embedded_participant_profile()
                                                                  : options.participant_profile;
  // Every service of the lockstep is in this process: its topics need no RELIABLE protocol.
  const std::string in_process{transport::profiles::kInProcessKeepAll};
  impl->collector = std::make_unique<metrics_collector::MetricsCollectorNode>(
      metrics_collector::NodeOptions{.domain_id = options.domain_id,
                                     .grpc_address = "127.0.0.1:0",
                                     .participant_profile = profile,
                                     .keystore = options.keystore,
                                     .tls = options.tls,
                                     .database_path = options.database_path,
                                     .http_address = options.http_address,
                                     .data_dir = options.collector_data_dir});
  impl->link = std::make_unique<satellite_link::SatelliteLinkNode>(
      satellite_link::NodeOptions{.domain_id = options.domain_id,
                                  .grpc_address = "127.0.0.1:0",
                                  .participant_profile = profile,
                                  .keystore = options.keystore,
                                  .tls = options.tls,
                                  .lockstep_profile = in_process});
  std::vector<int> stations;
  if (!options.station_agents) {
    // none: the caller's own participants answer the observations
  } else if (info.distributed) {
    for (int g = 0; g < cfg.world.num_stations; ++g) stations.push_back(g);
  } else {
    stations.push_back(-1);
  }
  impl->station_roles = stations;
  for (int g : stations) {
    impl->agents.push_back(std::make_unique<station_agent::StationAgentNode>(
        station_agent::NodeOptions{.domain_id = options.domain_id,
                                   .grpc_address = "127.0.0.1:0",
                                   .method = info.name,
                                   .station = g,
                                   .participant_profile = profile,
                                   .keystore = options.keystore,
                                   .tls = options.tls,
                                   .checkpoint_path = {},
                                   .keep_round_starts = false,  // no service is lost alone
                                   .data_dir = options.station_data_dir,
                                   .lockstep_profile = in_process}));
  }
  impl->fleet = std::make_unique<fleet_sim::FleetSimNode>(
      fleet_sim::NodeOptions{.domain_id = options.domain_id,
                             .grpc_address = "127.0.0.1:0",
                             .step_deadline = options.step_deadline,
                             .startup_timeout = std::chrono::milliseconds(30000),
                             .rejoin_timeout = std::chrono::milliseconds(120000),
                             .data_dir = {},  // no service is lost alone: no run record
                             .participant_profile = profile,
                             .keystore = options.keystore,
                             .tls = options.tls,
                             .lockstep_profile = in_process});
  // The driver is the operator's client: the "ctl" identity when the servers speak TLS.
  const transport::GrpcSecurity driver =
      transport::client_tls(options.tls, transport::kControlClientIdentity);
  impl->metrics_client.emplace(loopback(impl->collector->grpc_port()), driver);
  impl->link_client.emplace(loopback(impl->link->grpc_port()), driver);
  impl->fleet_client.emplace(loopback(impl->fleet->grpc_port()), driver);
  for (const auto& a : impl->agents) {
    impl->station_clients.emplace_back(loopback(a->grpc_port()), driver);
  }

  // The same configuration for every service, through Lifecycle configure + activate.
  const std::string yaml = config::dump_yaml(cfg);
  std::vector<const ControlClient*> all = {&*impl->metrics_client, &*impl->link_client};
  for (const auto& c : impl->station_clients) all.push_back(&c);
  all.push_back(&*impl->fleet_client);
  for (const ControlClient* c : all) {
    c->wait_until_serving(std::chrono::seconds(10));
    c->change_state(control::TRANSITION_CONFIGURE, yaml);
    c->change_state(control::TRANSITION_ACTIVATE);
  }
  return impl;
}

// fleet_sim waits for its own endpoints at Start; the peers' side of each match is waited for
// here (the lockstep topics are best effort in one process: in_process_keep_all), and so are
// the collector's metrics readers (with DDS Security, a handshake stalled between fleet_sim and
// the collector once lost a whole run's metrics). The names of the nodes whose endpoints did
// not match within `timeout` ("" when all did).
std::string unmatched_nodes(const EmbeddedSystem::Impl& impl, std::chrono::milliseconds timeout) {
  std::string unmatched = impl.link->wait_for_peers(timeout) ? "" : " satellite_link";
  if (!impl.collector->wait_for_peers(impl.station_roles, timeout)) {
    unmatched += " metrics_collector";
  }
  for (const auto& a : impl.agents) {
    if (!a->wait_for_peers(timeout)) unmatched.append(" ").append(a->participant_name());
  }
  return unmatched;
}

}  // namespace

EmbeddedSystem::EmbeddedSystem(const config::Config& cfg, const EmbeddedOptions& options) {
  // With DDS Security, Fast DDS 2.9.1 now and then never ends the handshake of a pair of
  // participants that start together (docs/SECURITY.md, "A handshake that never ends"); new
  // participants get past it, so the nodes are started again. A secured start here takes
  // 1-4 s. Nothing of a run has happened yet, so the results are those of a first start.
  const bool secured = !options.keystore.empty();
  constexpr int kSecuredAttempts = 5;
  const auto timeout = std::chrono::milliseconds(secured ? 12000 : 30000);
  for (int attempt = 1;; ++attempt) {
    impl_ = start_nodes(cfg, options);
    const std::string unmatched = unmatched_nodes(*impl_, timeout);
    if (unmatched.empty()) return;
    if (!secured || attempt == kSecuredAttempts) {
      throw std::runtime_error("embedded: the DDS endpoints of" + unmatched +
                               " did not match within " + std::to_string(timeout.count() / 1000) +
                               " s (DDS domain " + std::to_string(options.domain_id) +
                               (secured ? ", attempt " + std::to_string(attempt) : "") + ")");
    }
    std::cerr << "embedded: the DDS endpoints of" << unmatched << " did not match within "
              << timeout.count() / 1000
              << " s (with DDS Security: a Fast DDS 2.9.1 handshake stall, docs/SECURITY.md); "
                 "starting the services again (attempt "
              << attempt + 1 << " of " << kSecuredAttempts << ")\n";
    impl_.reset();
  }
}

EmbeddedSystem::~EmbeddedSystem() = default;

const ControlClient& EmbeddedSystem::fleet() const { return *impl_->fleet_client; }
const ControlClient& EmbeddedSystem::satellite() const { return *impl_->link_client; }
const ControlClient& EmbeddedSystem::metrics() const { return *impl_->metrics_client; }
const std::vector<ControlClient>& EmbeddedSystem::stations() const {
  return impl_->station_clients;
}
int EmbeddedSystem::metrics_http_port() const { return impl_->collector->http_port(); }

control::StatusReply EmbeddedSystem::run(
    const control::StartRequest& request,
    const std::function<void(const control::StatusReply&)>& progress) {
  const std::string run_id = fleet().start(request).run_id();
  return wait_for_run(fleet(), progress, run_id);
}

}  // namespace couav::cli
