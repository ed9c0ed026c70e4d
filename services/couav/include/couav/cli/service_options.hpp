// The command-line options of the service commands (`couav run`, `couav fleet_sim`, ...) and of
// `couav ctl` / `couavctl`, and the CLI11 helpers that add the ones they share to an App.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "couav/cli/command_line.hpp"
#include "couav/config/config.hpp"
#include "couav/transport/grpc_tls.hpp"

namespace couav::cli {

struct ServiceOptions {
  std::string config_file;
  std::vector<std::string> overrides;
  std::optional<std::uint32_t> domain;
  std::string dds_profile;
  std::string security;          // a keystore folder (`couav security init`): DDS Security on
  std::string tls;               // a keystore folder: mutual TLS on the control API (and for ctl)
  bool insecure = false;         // a service: plaintext gRPC on a non-loopback address allowed
  std::string identity = "ctl";  // ctl: the client identity (enclave) it presents with --tls
  std::string grpc = "127.0.0.1:0";
  std::string method;  // run: couav-pro when not given
  int episodes = -1;
  int eval_episodes = -1;
  std::optional<std::uint64_t> seed;
  std::string db;
  std::string csv;
  std::string http = "127.0.0.1:9464";
  bool quiet = false;
  bool serve = false;  // run: serve the embedded system's control APIs, start no run
  int station = -1;    // station_agent: -1 when not given
  bool central = false;
  std::string checkpoint;
  std::string data_dir;  // station_agent, metrics_collector: the folder of files named over RPC
  int step_deadline_ms = 10000;
  int startup_timeout_ms = 30000;
  int rejoin_timeout_ms = 120000;
  // ctl
  std::string target;
  std::string verb;
  // checkpoint FILE, restore FILE, mode train|eval, export FILE, event DETAIL
  std::string verb_argument;
  std::string run_id;
  std::string profile;
  std::vector<std::string> fields;
  std::string metric;
  std::string phase;
  std::string source;
  std::string event_kind = "note";  // event --kind
  std::string event_by;             // event --by
  int scale = 0;
};

/// What `couav run` and every service share: --config, --set, --domain, --dds-profile,
/// --security.
void add_participant_options(CLI::App& app, ServiceOptions& o);
/// --tls DIR ($COUAV_TLS_DIR): mutual TLS on the control APIs, `what` saying for whom.
void add_tls_option(CLI::App& app, ServiceOptions& o, const std::string& what);
/// The options of every service: the participant's, --grpc HOST:PORT, --tls and --insecure.
void add_service_options(CLI::App& app, ServiceOptions& o);
/// The client side of --tls: ctl's identity (o.identity) with o.tls's keystore, or plaintext.
[[nodiscard]] transport::GrpcSecurity client_security(const ServiceOptions& o);
/// --method NAME, with what it means to the command.
void add_method_option(CLI::App& app, ServiceOptions& o, const std::string& description);
/// --episodes N and --eval-episodes N (0..10^7), with their meaning to the command.
void add_episode_options(CLI::App& app, ServiceOptions& o, const std::string& episodes,
                         const std::string& eval_episodes);
/// --seed N (1 or more), with its meaning to the command.
void add_seed_option(CLI::App& app, ServiceOptions& o, const std::string& description);

config::Config load(const ServiceOptions& o);
std::uint32_t domain_of(const ServiceOptions& o);

}  // namespace couav::cli
