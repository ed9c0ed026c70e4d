// The `couav` command line: sub-commands and their options.
#pragma once

#include <iosfwd>
#include <span>
#include <string_view>

namespace couav::cli {

/// Runs the command line `args` (without the program name); returns the exit code.
int run_command_line(std::span<const std::string_view> args, std::ostream& out, std::ostream& err);

}  // namespace couav::cli
