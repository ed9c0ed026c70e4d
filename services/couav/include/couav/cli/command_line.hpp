// What every couav command line shares (`couav` and its commands, `couavctl`, the benchmark
// programs): the one usage error, couav's conventions on a CLI11 App, the options of a number in
// a range and of the configuration, and parsing with generated help.
//
// Contract: a usage error (an unknown option or command, a missing or bad value, a missing
// required option or command, a conflict between options) is a UsageError; the program prints
// it as one line naming the option (usage_error_exit) and exits 2. `-h` / `--help` prints the
// generated help on stdout and exits 0.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace couav::cli {

/// A command line that does not parse, or options that do not go together.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The exit status of a usage error.
inline constexpr int kUsageExitStatus = 2;

/// `text` as a base-10 integer in [min, max]; otherwise a UsageError naming `flag`.
template <class T>
T parse_number(std::string_view text, std::string_view flag, T min, T max);

/// couav's conventions on `app`, to call before adding its options and subcommands (which
/// inherit them): a repeated option keeps its last value, `-h, --help`, and the help's layout.
void use_conventions(CLI::App& app);

/// An option (or a positional, for a name without dashes) taking a base-10 integer in
/// [min, max] into `value`; a bad one is a UsageError naming it.
CLI::Option* add_number_option(CLI::App& app, const std::string& name, int& value, int min, int max,
                               const std::string& description);
CLI::Option* add_number_option(CLI::App& app, const std::string& name,
                               std::optional<std::uint32_t>& value, std::uint32_t min,
                               std::uint32_t max, const std::string& description);
CLI::Option* add_number_option(CLI::App& app, const std::string& name,
                               std::optional<std::uint64_t>& value, std::uint64_t min,
                               std::uint64_t max, const std::string& description);

/// `--config FILE` and `--set KEY=VALUE` (repeatable): the configuration a command starts from.
void add_config_options(CLI::App& app, std::string& config_file,
                        std::vector<std::string>& overrides);

/// Parses `args` (without the program name) into `app`. Returns the exit status to end with
/// when the program should not go on: 0 after `--help` (the help written to `out`), 2 after a
/// usage error (reported on `err`); nullopt when the command line parsed.
std::optional<int> parse_or_exit(CLI::App& app, std::span<const std::string_view> args,
                                 std::ostream& out, std::ostream& err);

/// Writes "<command>: <message> (see '<command> --help')" to `err`; returns 2.
int usage_error_exit(std::string_view command, std::string_view message, std::ostream& err);

/// Runs `body`, the command `name` once its options are parsed: a UsageError it throws exits 2
/// (usage_error_exit), any other exception prints "<name>: <what>" and exits 1.
int run_reporting_errors(std::string_view name, std::ostream& err,
                         const std::function<int()>& body);

/// A subcommand of `couav`, and what runs it once the command line has parsed into its options.
struct Command {
  CLI::App* app = nullptr;
  std::function<int(std::ostream& out, std::ostream& err)> run;
};

}  // namespace couav::cli
