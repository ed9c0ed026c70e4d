// The command-line options shared by the service commands and `couav ctl` / `couavctl`.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"

namespace couav::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServiceOptions {
  std::string command;
  std::vector<std::string> positional;
  std::string config_file;
  std::vector<std::string> overrides;
  std::optional<std::uint32_t> domain;
  std::string dds_profile;
  std::string grpc = "127.0.0.1:0";
  std::string method;  // run: couav-pro when not given
  int episodes = -1;
  int eval_episodes = -1;
  std::optional<std::uint64_t> seed;
  std::string db;
  std::string csv;
  std::string http = "127.0.0.1:9464";
  bool quiet = false;
  int station = -2;  // -2: not given
  std::string checkpoint;
  std::string data_dir;  // station_agent, metrics_collector: the folder of files named over RPC
  int step_deadline_ms = 10000;
  int startup_timeout_ms = 30000;
  // ctl
  std::string target;
  std::string run_id;
  std::string profile;
  std::vector<std::string> fields;
  std::string metric;
  std::string phase;
  std::string source;
  int scale = 0;
  bool help = false;
};

template <class T>
T parse_number(std::string_view text, std::string_view flag, T min, T max);
ServiceOptions parse_service_options(std::span<const std::string_view> args);
config::Config load(const ServiceOptions& o);
std::uint32_t domain_of(const ServiceOptions& o);

}  // namespace couav::cli
