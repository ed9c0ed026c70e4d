#include "couav/cli/services_cli.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/cli/ctl.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/cli/progress.hpp"
#include "couav/cli/serve.hpp"
#include "couav/cli/service_options.hpp"
#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim_node.hpp"
#include "couav/methods/methods.hpp"
#include "couav/metrics_collector/metrics_collector_node.hpp"
#include "couav/satellite_link/satellite_link_node.hpp"
#include "couav/service/lifecycle.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/station_agent/station_agent_node.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/transport/topics.hpp"
#include "couav/util/table.hpp"

namespace couav::cli {

namespace fs = std::filesystem;
namespace {

// The footer of `couav run --help`: the other service commands and the verbs of `couav ctl`.
constexpr std::string_view kServicesHelp =
    R"(service commands (`couav <command> --help` for their options):
  run                the embedded default: every service in this process (each with its own DDS
                     participant and gRPC server on loopback), driven through the control APIs;
                     a progress bar, then the evaluation results table
  fleet_sim          the world and the lockstep clock          (RunControl, Lifecycle)
  station_agent      one station's agent, or --central          (StationControl, Lifecycle)
  satellite_link     the satellite link emulator                (SatelliteControl, Lifecycle)
  metrics_collector  metrics store, /metrics over HTTP          (MetricsQuery, Lifecycle)
  ctl                call a control RPC: couav ctl --target HOST:PORT <verb> [options]

A service configures itself with --config and --set and activates; ctl configure replaces it.

)";

// --- A service in the foreground -------------------------------------------------------------

int fleet_sim_command(const ServiceOptions& o, std::ostream& out, std::ostream& /*err*/) {
  // No handshake watch: fleet_sim holds the run; a peer whose handshake with it stalls starts
  // itself again.
  const auto make = [&o](const std::string& grpc) {
    return std::make_unique<fleet_sim::FleetSimNode>(
        fleet_sim::NodeOptions{.domain_id = domain_of(o),
                               .grpc_address = grpc,
                               .step_deadline = std::chrono::milliseconds(o.step_deadline_ms),
                               .startup_timeout = std::chrono::milliseconds(o.startup_timeout_ms),
                               .rejoin_timeout = std::chrono::milliseconds(o.rejoin_timeout_ms),
                               .data_dir = o.data_dir,
                               .participant_profile = o.dds_profile,
                               .keystore = o.security,
                               .tls = o.tls,
                               .insecure = o.insecure});
  };
  return serve(make, o, "fleet_sim", out);
}

int station_agent_command(const ServiceOptions& o, std::ostream& out, std::ostream& /*err*/) {
  if ((o.station >= 0) == o.central) {
    throw UsageError(o.central ? "give --station N or --central, not both"
                               : "give --station N or --central");
  }
  const auto make = [&o](const std::string& grpc) {
    return std::make_unique<station_agent::StationAgentNode>(station_agent::NodeOptions{
        .domain_id = domain_of(o),
        .grpc_address = grpc,
        .method = methods::method_info(o.method.empty() ? "couav-pro" : o.method).name,
        .station = o.central ? -1 : o.station,
        .participant_profile = o.dds_profile,
        .keystore = o.security,
        .tls = o.tls,
        .insecure = o.insecure,
        .handshake_stall = service::kHandshakeStallAge,
        .checkpoint_path = o.checkpoint,
        .data_dir = o.data_dir});
  };
  return serve(make, o, station_agent::participant_name_of(o.central ? -1 : o.station), out);
}

int satellite_link_command(const ServiceOptions& o, std::ostream& out, std::ostream& /*err*/) {
  const auto make = [&o](const std::string& grpc) {
    return std::make_unique<satellite_link::SatelliteLinkNode>(
        satellite_link::NodeOptions{.domain_id = domain_of(o),
                                    .grpc_address = grpc,
                                    .participant_profile = o.dds_profile,
                                    .keystore = o.security,
                                    .tls = o.tls,
                                    .insecure = o.insecure,
                                    .handshake_stall = service::kHandshakeStallAge});
  };
  return serve(make, o, "satellite_link", out);
}

int metrics_collector_command(const ServiceOptions& o, std::ostream& out, std::ostream& /*err*/) {
  std::string http = o.http;  // after the first node: the port it bound, kept by a restart
  bool first = true;
  const auto make = [&o, &out, &first, &http](const std::string& grpc) {
    auto node =
        std::make_unique<metrics_collector::MetricsCollectorNode>(metrics_collector::NodeOptions{
            .domain_id = domain_of(o),
            .grpc_address = grpc,
            .participant_profile = o.dds_profile,
            .keystore = o.security,
            .tls = o.tls,
            .insecure = o.insecure,
            .handshake_stall = service::kHandshakeStallAge,
            .database_path = o.db.empty() ? "couav-metrics.sqlite" : o.db,
            .http_address = http,
            .data_dir = o.data_dir});
    if (first) out << "metrics_collector: /metrics on port " << node->http_port() << std::endl;
    first = false;
    http = http.substr(0, http.rfind(':') + 1) + std::to_string(node->http_port());
    return node;
  };
  return serve(make, o, "metrics_collector", out);
}

// --- couav run ------------------------------------------------------------------------------

// `couav run --serve`: the embedded system's control addresses, one "<participant> HOST:PORT"
// line each after a header, then served until SIGINT or SIGTERM.
int serve_embedded(const EmbeddedSystem& system, const std::string& method, std::ostream& out) {
  std::mutex mutex;
  std::condition_variable signalled;
  bool terminating = false;
  service::on_termination_signal([&] {
    const std::lock_guard lock(mutex);
    terminating = true;
    signalled.notify_all();
  });
  out << "couav run --serve: " << method << "; SIGINT or SIGTERM ends it\n"
      << "fleet_sim " << system.fleet().target() << "\n"
      << "satellite_link " << system.satellite().target() << "\n"
      << "metrics_collector " << system.metrics().target() << "\n";
  const auto& stations = system.stations();
  for (std::size_t g = 0; g < stations.size(); ++g) {
    // One agent: the central one; else station g's.
    out << transport::topics::station_participant(stations.size() == 1 ? -1 : static_cast<int>(g))
        << " " << stations[g].target() << "\n";
  }
  out << "serving" << std::endl;
  std::unique_lock lock(mutex);
  signalled.wait(lock, [&] { return terminating; });
  out << "couav run --serve: stopped" << std::endl;
  return 0;
}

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
  e.keystore = o.security;
  e.tls = o.tls;
  EmbeddedSystem system(cfg, e);
  if (o.serve) return serve_embedded(system, info.name, out);
  const control::StartRequest request =
      start_request(o.run_id.empty() ? info.name + "-" + std::to_string(cfg.seed) : o.run_id,
                    info.name, info.learns ? (o.episodes < 0 ? 20 : o.episodes) : 0,
                    o.eval_episodes < 0 ? 5 : o.eval_episodes, cfg.seed);
  out << "couav run: " << info.name << ", " << cfg.world.num_tasks << " tasks, "
      << request.episodes() << " training + " << request.eval_episodes()
      << " evaluation episodes, seed " << cfg.seed << ", DDS domain " << e.domain_id << "\n"
      << std::flush;
  ProgressLine progress(err, stderr_is_terminal());
  const auto status = system.run(request, [&](const control::StatusReply& s) {
    if (!o.quiet) progress.update(s);
  });
  progress.finish();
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
    for (double x : train_last[name]) {
      train_mean += x / static_cast<double>(train_last[name].size());
    }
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

// --- Their command lines --------------------------------------------------------------------

using ServiceBody = int (*)(const ServiceOptions&, std::ostream& out, std::ostream& err);

// `name` on the `couav` command line: its App, with options bound to a ServiceOptions of its
// own that `body` gets once parsed.
std::pair<Command, ServiceOptions*> service_command(CLI::App& couav, const std::string& name,
                                                    const std::string& description,
                                                    ServiceBody body) {
  auto o = std::make_shared<ServiceOptions>();
  CLI::App* app = couav.add_subcommand(name, description);
  const std::string command = "couav " + name;
  auto run = [o, body, command](std::ostream& out, std::ostream& err) {
    return run_reporting_errors(command, err, [&] { return body(*o, out, err); });
  };
  return {Command{app, run}, o.get()};
}

void add_step_deadline_option(CLI::App& app, ServiceOptions& o) {
  add_number_option(app, "--step-deadline-ms", o.step_deadline_ms, 1, 86'400'000,
                    "how long a step waits for the stations' actions and the link\n"
                    "(default 10000)");
}

void add_data_dir_option(CLI::App& app, ServiceOptions& o, const std::string& description) {
  app.add_option("--data-dir", o.data_dir, description)->type_name("DIR");
}

Command add_run_command(CLI::App& couav) {
  auto [command, o] =
      service_command(couav, "run",
                      "the embedded default: every service in one process, a training\n"
                      "and evaluation run of a method, then its results table",
                      run_command);
  CLI::App& app = *command.app;
  add_participant_options(app, *o);
  add_tls_option(app, *o, "every service's control API on loopback,\ndriven with the ctl identity");
  add_method_option(app, *o, "couav-pro (default), masac, sac, dqn, ga, rnd, greedy, alns");
  add_episode_options(app, *o, "training episodes (default 20; planners: none)",
                      "evaluation episodes on unseen scenarios (default 5)");
  add_seed_option(app, *o, "the run's seed (default: the config's)");
  app.add_option("--run-id", o->run_id, "the run's id (default <method>-<seed>)")->type_name("ID");
  app.add_option("--db", o->db, "the collector's SQLite database (default in memory)")
      ->type_name("FILE");
  app.add_option("--csv", o->csv, "also export the run's metrics as CSV (long format)")
      ->type_name("FILE");
  app.add_flag("--quiet", o->quiet, "no progress bar");
  app.add_flag("--serve", o->serve,
               "start no run: print every service's control address, then serve them until\n"
               "SIGINT or SIGTERM (for a client that drives the embedded system: clients/python)");
  add_step_deadline_option(app, *o);
  app.footer(std::string(kServicesHelp) + std::string(kCtlVerbsHelp));
  return command;
}

Command add_fleet_sim_command(CLI::App& couav) {
  auto [command, o] = service_command(couav, "fleet_sim",
                                      "start the fleet simulator: the world and the lockstep clock",
                                      fleet_sim_command);
  add_service_options(*command.app, *o);
  add_step_deadline_option(*command.app, *o);
  add_number_option(*command.app, "--startup-timeout-ms", o->startup_timeout_ms, 1, 86'400'000,
                    "how long a run waits, after start, for every participant\n"
                    "(default 30000)");
  add_number_option(*command.app, "--rejoin-timeout-ms", o->rejoin_timeout_ms, 1, 86'400'000,
                    "how long a lost participant is waited for before its episode\n"
                    "is played again without it (default 120000; docs/RELIABILITY.md)");
  add_data_dir_option(*command.app, *o,
                      "where the run record is kept: fleet_sim started again resumes\n"
                      "the run it finds there (docs/RELIABILITY.md)");
  return command;
}

Command add_station_agent_command(CLI::App& couav) {
  auto [command, o] = service_command(couav, "station_agent",
                                      "start one station's agent (--station N) or the central one",
                                      station_agent_command);
  CLI::App& app = *command.app;
  add_service_options(app, *o);
  add_number_option(app, "--station", o->station, 0, 255,
                    "the station of a distributed method (0..3)");
  app.add_flag("--central", o->central, "the agent of a centralised method");
  add_method_option(app, *o, "the method the run starts (default couav-pro)");
  app.add_option("--checkpoint", o->checkpoint,
                 "save the learner here after every training episode")
      ->type_name("FILE");
  add_data_dir_option(app, *o,
                      "where ctl checkpoint and restore name their files (without it\n"
                      "they are refused)");
  return command;
}

Command add_satellite_link_command(CLI::App& couav) {
  auto [command, o] = service_command(
      couav, "satellite_link", "start the satellite link emulator (settings: satellite.* keys)",
      satellite_link_command);
  add_service_options(*command.app, *o);
  return command;
}

Command add_metrics_collector_command(CLI::App& couav) {
  auto [command, o] = service_command(
      couav, "metrics_collector", "start the metrics collector: its store and /metrics over HTTP",
      metrics_collector_command);
  CLI::App& app = *command.app;
  add_service_options(app, *o);
  app.add_option("--db", o->db, "the SQLite database (default couav-metrics.sqlite; :memory:)")
      ->type_name("FILE");
  app.add_option("--http", o->http, "Prometheus /metrics (default 127.0.0.1:9464; port 0 = any)")
      ->type_name("HOST:PORT");
  add_data_dir_option(app, *o, "where ctl export names its files (default: the database's folder)");
  return command;
}

}  // namespace

std::vector<Command> add_service_commands(CLI::App& couav) {
  return {add_run_command(couav), add_fleet_sim_command(couav), add_station_agent_command(couav),
          add_satellite_link_command(couav), add_metrics_collector_command(couav)};
}

}  // namespace couav::cli
