// `couav ctl` / `couavctl`: one control RPC of one service per call, with a deadline. A small
// client: couavctl links no torch, so a container healthcheck starts in milliseconds.
#pragma once

#include <iosfwd>
#include <span>
#include <string_view>

#include "couav/cli/command_line.hpp"

namespace couav::cli {

/// The verbs of `couav ctl`, for its help and for `couav run --help`.
inline constexpr std::string_view kCtlVerbsHelp =
    R"(ctl verbs (--target HOST:PORT of the service):
  health | state | configure [--config F] [--set K=V] (reconfigure and activate) | activate |
  deactivate | cleanup | shutdown
  start --method M [--episodes N] [--eval-episodes N] [--seed N] [--run-id ID] [--scale T]
  stop [--run-id ID] | status | wait                                     (fleet_sim)
  event DETAIL [--kind netem|fault|note] [--by WHO]   (recorded in the run's timeline)
  impairments | impair [--profile P] [--field NAME=VALUE]... | reset-impairments | link-stats
  checkpoint FILE | restore FILE | mode train|eval | station-status      (station_agent)
  query [--run-id ID] [--method M] [--metric NAME] [--phase train|eval] [--source S]
  runs | count [--run-id ID] [--phase P] | export FILE [--run-id ID] [--source S]
  timeline --run-id ID                                         (metrics_collector)
)";

/// args[0] is "ctl" (or the program name); returns the exit code.
int ctl_main(std::span<const std::string_view> args, std::ostream& out, std::ostream& err);

/// Adds `ctl` to the `couav` command line.
Command add_ctl_command(CLI::App& couav);

}  // namespace couav::cli
