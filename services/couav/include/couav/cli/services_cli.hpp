// The service commands of `couav`: `run` (the embedded default) and one command per service
// (`fleet_sim`, `station_agent`, `satellite_link`, `metrics_collector`). `ctl`, the gRPC
// client of every control RPC, is in ctl.hpp.
#pragma once

#include <vector>

#include "couav/cli/command_line.hpp"

namespace couav::cli {

/// Adds `run` and the four services to the `couav` command line, each with its options.
std::vector<Command> add_service_commands(CLI::App& couav);

}  // namespace couav::cli
