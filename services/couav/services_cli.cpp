#include "services_cli.hpp"

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "control_client.hpp"
#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim_node.hpp"
#include "couav/methods/methods.hpp"
#include "couav/metrics_collector/node.hpp"
#include "couav/satellite_link/node.hpp"
#include "couav/service/lifecycle.hpp"
#include "couav/station_agent/station_agent_node.hpp"
#include "couav/transport/dds.hpp"
#include "couav/util/table.hpp"
#include "ctl.hpp"
#include "embedded.hpp"
#include "service_options.hpp"

namespace couav::cli {

namespace fs = std::filesystem;
namespace {

constexpr std::string_view kServicesUsage = R"(service commands:
  run                the embedded default: every service in this process (each with its own DDS
                     participant and gRPC server on loopback), driven through the control APIs;
                     a progress bar, then the evaluation results table
  fleet_sim          the world and the lockstep clock          (RunControl, Lifecycle)
  station_agent      one station's agent, or --central          (StationControl, Lifecycle)
  satellite_link     the satellite link emulator                (SatelliteControl, Lifecycle)
  metrics_collector  metrics store, /metrics over HTTP          (MetricsQuery, Lifecycle)
  ctl                call a control RPC: couav ctl --target HOST:PORT <verb> [options]

options (run and the services):
  --config FILE, --set KEY=VALUE   configuration (a service configures itself with it and
                                   activates; ctl configure replaces it later)
  --domain N                       DDS domain id (default $COUAV_DDS_DOMAIN, else 0; run: a
                                   domain of its own, the first free from 100)
  --dds-profile NAME               participant profile (default $COUAV_DDS_PROFILE)
  --grpc HOST:PORT                 gRPC address of the service (default 127.0.0.1:0 = any port;
                                   the bound address is printed)
options (run):
  --method NAME        couav-pro (default), masac, sac, dqn, ga, rnd, greedy, alns
  --episodes N         training episodes (default 20; planners: none)
  --eval-episodes N    evaluation episodes on unseen scenarios (default 5)
  --seed N             the run's seed (default: the config's)
  --db FILE            the collector's SQLite database (default in memory)
  --csv FILE           also export the run's metrics as CSV (long format)
  --quiet              no progress bar
options (fleet_sim):  --step-deadline-ms N (default 10000), --startup-timeout-ms N (30000)
options (station_agent): --station N | --central, --method NAME, --checkpoint FILE (saved after
                     every training episode), --data-dir DIR (where ctl checkpoint / restore
                     names its files; without it those calls are refused)
options (metrics_collector): --db FILE (default couav-metrics.sqlite), --http HOST:PORT
                     (default 127.0.0.1:9464), --data-dir DIR (where ctl export names its
                     files; default the database's folder)

)";

// --- A service in the foreground -------------------------------------------------------------

// Configures the node with the command line's configuration through its own Lifecycle API and
// activates it, then waits until it is shut down (SIGINT/SIGTERM or Lifecycle shutdown).
template <class Node>
int serve(Node& node, const ServiceOptions& o, const std::string& name, std::ostream& out) {
  // The node's own address: the host it binds, or loopback for a wildcard.
  std::string host = o.grpc.substr(0, o.grpc.rfind(':'));
  if (host.empty() || host == "0.0.0.0" || host == "[::]" || host == o.grpc) host = "127.0.0.1";
  const std::string target = host + ":" + std::to_string(node.grpc_port());
  ControlClient self(target);
  self.change_state(control::TRANSITION_CONFIGURE, config::dump_yaml(load(o)));
  self.change_state(control::TRANSITION_ACTIVATE);
  out << name << ": gRPC on port " << node.grpc_port() << ", DDS domain " << domain_of(o)
      << std::endl;
  service::on_termination_signal([&node] { node.stop(); });
  node.wait();
  node.stop();
  out << name << ": stopped" << std::endl;
  return 0;
}

int fleet_sim_command(const ServiceOptions& o, std::ostream& out) {
  fleet_sim::FleetSimNode node({.domain_id = domain_of(o),
                                .grpc_address = o.grpc,
                                .step_deadline = std::chrono::milliseconds(o.step_deadline_ms),
                                .startup_timeout = std::chrono::milliseconds(o.startup_timeout_ms),
                                .participant_profile = o.dds_profile});
  return serve(node, o, "fleet_sim", out);
}

int station_agent_command(const ServiceOptions& o, std::ostream& out) {
  if (o.station == -2) throw UsageError("station_agent: give --station N or --central");
  station_agent::StationAgentNode node(
      {.domain_id = domain_of(o),
       .grpc_address = o.grpc,
       .method = methods::method_info(o.method.empty() ? "couav-pro" : o.method).name,
       .station = o.station,
       .participant_profile = o.dds_profile,
       .checkpoint_path = o.checkpoint,
       .data_dir = o.data_dir});
  return serve(node, o, node.participant_name(), out);
}

int satellite_link_command(const ServiceOptions& o, std::ostream& out) {
  satellite_link::SatelliteLinkNode node(
      {.domain_id = domain_of(o), .grpc_address = o.grpc, .participant_profile = o.dds_profile});
  return serve(node, o, "satellite_link", out);
}

int metrics_collector_command(const ServiceOptions& o, std::ostream& out) {
  metrics_collector::MetricsCollectorNode node(
      {.domain_id = domain_of(o),
       .grpc_address = o.grpc,
       .participant_profile = o.dds_profile,
       .database_path = o.db.empty() ? "couav-metrics.sqlite" : o.db,
       .http_address = o.http,
       .data_dir = o.data_dir});
  out << "metrics_collector: /metrics on port " << node.http_port() << std::endl;
  return serve(node, o, "metrics_collector", out);
}

// --- couav run ------------------------------------------------------------------------------

int run_command(const ServiceOptions& o, std::ostream& out, std::ostream& err) {
  config::Config cfg = load(o);
  if (o.seed) cfg.seed = *o.seed;
  const auto& info = methods::method_info(o.method.empty() ? "couav-pro" : o.method);
  EmbeddedOptions e;
  // A domain of its own, so two embedded runs on one machine do not meet.
  e.domain_id = o.domain ? *o.domain : transport::reserve_free_domain(100);
  e.method = info.name;
  e.database_path = o.db.empty() ? ":memory:" : o.db;
  // --csv is this command's own option: its folder is the collector's export directory.
  if (!o.csv.empty()) e.collector_data_dir = fs::absolute(o.csv).parent_path().string();
  e.step_deadline = std::chrono::milliseconds(o.step_deadline_ms);
  e.participant_profile = o.dds_profile;
  EmbeddedSystem system(cfg, e);
  const control::StartRequest request =
      start_request(o.run_id.empty() ? info.name + "-" + std::to_string(cfg.seed) : o.run_id,
                    info.name, info.learns ? (o.episodes < 0 ? 20 : o.episodes) : 0,
                    o.eval_episodes < 0 ? 5 : o.eval_episodes, cfg.seed);
  out << "couav run: " << info.name << ", " << cfg.world.num_tasks << " tasks, "
      << request.episodes() << " training + " << request.eval_episodes()
      << " evaluation episodes, seed " << cfg.seed << ", DDS domain " << e.domain_id << "\n"
      << std::flush;
  const auto status = system.run(request, [&](const control::StatusReply& s) {
    if (!o.quiet) print_progress(s, err);
  });
  if (!o.quiet) err << "\n";
  // The results come back from the metrics collector, as they would from a deployment.
  control::CountRequest count;
  count.set_run_id(status.run_id());
  control::QueryRequest query;
  query.set_run_id(status.run_id());
  query.set_source(control::METRIC_SOURCE_EPISODE);
  const std::size_t expected = request.episodes() + request.eval_episodes();
  for (int attempt = 0; system.metrics().count(count).episode_samples() < expected; ++attempt) {
    if (attempt > 100) throw ControlError("the metrics collector did not get every episode");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::map<std::string, std::vector<double>> eval, train_last;
  const auto rows = system.metrics().query(query);
  const std::uint32_t last_from = request.episodes() > 5 ? request.episodes() - 5 : 0;
  for (const auto& row : rows.rows()) {
    if (row.phase() == control::PHASE_EVAL) eval[row.metric()].push_back(row.value());
    if (row.phase() == control::PHASE_TRAIN && row.episode() >= last_from) {
      train_last[row.metric()].push_back(row.value());
    }
  }
  util::TextTable table({"metric", "eval mean", "eval sd", "last training episodes mean"});
  for (const auto& name : world::metric_names()) {
    const auto& v = eval[name];
    double mean = 0.0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    double var = 0.0;
    for (double x : v) var += (x - mean) * (x - mean);
    const double sd = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : 0.0;
    double train_mean = 0.0;
    for (double x : train_last[name])
      train_mean += x / static_cast<double>(train_last[name].size());
    table.add_row({name, util::format_fixed(mean, 4), util::format_fixed(sd, 4),
                   train_last[name].empty() ? "-" : util::format_fixed(train_mean, 4)});
  }
  out << table.render();
  out << "missed decisions: " << status.missed_decisions() << ", run " << status.run_id() << "\n";
  if (!o.csv.empty()) {
    control::ExportCsvRequest csv;
    csv.set_path(fs::path(o.csv).filename().string());
    csv.set_run_id(status.run_id());
    const auto reply = system.metrics().export_csv(csv);
    out << "metrics: " << reply.rows() << " rows in " << reply.path() << "\n";
  }
  return 0;
}

}  // namespace

bool is_service_command(std::string_view command) {
  return command == "run" || command == "fleet_sim" || command == "station_agent" ||
         command == "satellite_link" || command == "metrics_collector" || command == "ctl";
}

int run_service_command(std::span<const std::string_view> args, std::ostream& out,
                        std::ostream& err) {
  try {
    if (args[0] == "ctl") return ctl_main(args, out, err);
    const ServiceOptions o = parse_service_options(args);
    if (o.help) {
      out << kServicesUsage << kCtlVerbsHelp;
      return 0;
    }
    if (o.command == "run") return run_command(o, out, err);
    if (o.command == "fleet_sim") return fleet_sim_command(o, out);
    if (o.command == "station_agent") return station_agent_command(o, out);
    if (o.command == "satellite_link") return satellite_link_command(o, out);
    if (o.command == "metrics_collector") return metrics_collector_command(o, out);
    return ctl_main(args, out, err);
  } catch (const UsageError& e) {
    err << "couav " << args[0] << ": " << e.what() << "\n\n" << kServicesUsage << kCtlVerbsHelp;
    return 2;
  } catch (const std::exception& e) {
    err << "couav " << args[0] << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace couav::cli
