#include "couav/cli/embedded.hpp"

#include <thread>

#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim_node.hpp"
#include "couav/methods/methods.hpp"
#include "couav/metrics_collector/metrics_collector_node.hpp"
#include "couav/satellite_link/satellite_link_node.hpp"
#include "couav/station_agent/station_agent_node.hpp"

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

  ~Impl() {
    // Stop in the reverse order of the data flow; each node's destructor also stops it.
    if (fleet) fleet->stop();
    for (auto& a : agents) a->stop();
    if (link) link->stop();
    if (collector) collector->stop();
  }
};

EmbeddedSystem::EmbeddedSystem(const config::Config& cfg, const EmbeddedOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const auto& info = methods::method_info(options.method);
  // Every service of the lockstep is in this process: its topics need no RELIABLE protocol.
  const std::string in_process{transport::profiles::kInProcessKeepAll};
  impl_->collector = std::make_unique<metrics_collector::MetricsCollectorNode>(
      metrics_collector::NodeOptions{.domain_id = options.domain_id,
                                     .grpc_address = "127.0.0.1:0",
                                     .participant_profile = options.participant_profile,
                                     .database_path = options.database_path,
                                     .http_address = options.http_address,
                                     .data_dir = options.collector_data_dir});
  impl_->link = std::make_unique<satellite_link::SatelliteLinkNode>(
      satellite_link::NodeOptions{.domain_id = options.domain_id,
                                  .grpc_address = "127.0.0.1:0",
                                  .participant_profile = options.participant_profile,
                                  .lockstep_profile = in_process});
  std::vector<int> stations;
  if (!options.station_agents) {
    // none: the caller's own participants answer the observations
  } else if (info.distributed) {
    for (int g = 0; g < cfg.world.num_stations; ++g) stations.push_back(g);
  } else {
    stations.push_back(-1);
  }
  for (int g : stations) {
    impl_->agents.push_back(std::make_unique<station_agent::StationAgentNode>(
        station_agent::NodeOptions{.domain_id = options.domain_id,
                                   .grpc_address = "127.0.0.1:0",
                                   .method = info.name,
                                   .station = g,
                                   .participant_profile = options.participant_profile,
                                   .checkpoint_path = {},
                                   .data_dir = options.station_data_dir,
                                   .lockstep_profile = in_process}));
  }
  impl_->fleet = std::make_unique<fleet_sim::FleetSimNode>(
      fleet_sim::NodeOptions{.domain_id = options.domain_id,
                             .grpc_address = "127.0.0.1:0",
                             .step_deadline = options.step_deadline,
                             .startup_timeout = std::chrono::milliseconds(30000),
                             .participant_profile = options.participant_profile,
                             .lockstep_profile = in_process});
  impl_->metrics_client.emplace(loopback(impl_->collector->grpc_port()));
  impl_->link_client.emplace(loopback(impl_->link->grpc_port()));
  impl_->fleet_client.emplace(loopback(impl_->fleet->grpc_port()));
  for (const auto& a : impl_->agents) impl_->station_clients.emplace_back(loopback(a->grpc_port()));

  // The same configuration for every service, through Lifecycle configure + activate.
  const std::string yaml = config::dump_yaml(cfg);
  std::vector<const ControlClient*> all = {&*impl_->metrics_client, &*impl_->link_client};
  for (const auto& c : impl_->station_clients) all.push_back(&c);
  all.push_back(&*impl_->fleet_client);
  for (const ControlClient* c : all) {
    c->wait_until_serving(std::chrono::seconds(10));
    c->change_state(control::TRANSITION_CONFIGURE, yaml);
    c->change_state(control::TRANSITION_ACTIVATE);
  }
  // fleet_sim waits for its own endpoints at Start; the peers' side of each match is waited
  // for here (the lockstep topics are best effort in one process: in_process_keep_all).
  const auto peers_timeout = std::chrono::milliseconds(30000);
  bool matched = impl_->link->wait_for_peers(peers_timeout);
  for (const auto& a : impl_->agents) matched = matched && a->wait_for_peers(peers_timeout);
  if (!matched) {
    throw std::runtime_error(
        "embedded: the services' DDS endpoints did not match within 30 s (DDS domain " +
        std::to_string(options.domain_id) + ")");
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
  fleet().start(request);
  return wait_for_run(fleet(), progress);
}

}  // namespace couav::cli
