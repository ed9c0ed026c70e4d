// The CLI11 side of command_line.hpp: conventions, number options, and CLI11's parse errors
// turned into couav's one-line usage errors.
#include "couav/cli/command_line.hpp"

#include <CLI/CLI.hpp>
#include <charconv>
#include <ostream>

namespace couav::cli {

template <class T>
T parse_number(std::string_view text, std::string_view flag, T min, T max) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || value < min || value > max) {
    throw UsageError(std::string(flag) + ": expected a number in [" + std::to_string(min) + ", " +
                     std::to_string(max) + "], got '" + std::string(text) + "'");
  }
  return value;
}

template std::uint32_t parse_number<std::uint32_t>(std::string_view, std::string_view,
                                                   std::uint32_t, std::uint32_t);
template int parse_number<int>(std::string_view, std::string_view, int, int);
template std::uint64_t parse_number<std::uint64_t>(std::string_view, std::string_view,
                                                   std::uint64_t, std::uint64_t);

namespace {

// The number is read by parse_number, not by CLI11 (which would take "010" as octal and "-1"
// as the largest unsigned number).
template <class T, class Target>
CLI::Option* add_number(CLI::App& app, const std::string& name, Target& target, T min, T max,
                        const std::string& description) {
  auto store = [&target, name, min, max](const std::string& text) {
    target = parse_number<T>(text, name, min, max);
  };
  return app.add_option_function<std::string>(name, store, description)->type_name("N");
}

// The apps from `app` down through the subcommands the command line chose.
std::vector<const CLI::App*> chosen_apps(const CLI::App& app) {
  std::vector<const CLI::App*> chain = {&app};
  while (!chain.back()->get_subcommands().empty()) {
    chain.push_back(chain.back()->get_subcommands().front());
  }
  return chain;
}

std::string command_name(const CLI::App& app) {
  std::string name;
  for (const CLI::App* a : chosen_apps(app)) name += (name.empty() ? "" : " ") + a->get_name();
  return name;
}

// One line naming the option, from what CLI11 reports.
std::string usage_message(const CLI::App& app, const CLI::ParseError& e) {
  for (const CLI::App* a : chosen_apps(app)) {
    const auto extras = a->remaining();
    if (extras.empty()) continue;
    const std::string& first = extras.front();
    if (first.size() > 1 && first[0] == '-') return "unknown option '" + first + "'";
    if (a->get_subcommands().empty() && a->get_require_subcommand_min() > 0) {
      return "unknown command '" + first + "'";
    }
    return "unexpected argument '" + first + "'";
  }
  std::string what = e.what();
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr && what.ends_with(" missing")) {
    return what.substr(0, what.find(": ")) + ": missing value";
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr &&
      what == "A subcommand is required") {
    return "missing command";
  }
  return what;
}

}  // namespace

void use_conventions(CLI::App& app) {
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.set_help_flag("-h,--help", "print this help and exit");
  app.get_formatter()->column_width(32);
  app.get_formatter()->label("REQUIRED", "(required)");
}

CLI::Option* add_number_option(CLI::App& app, const std::string& name, int& value, int min, int max,
                               const std::string& description) {
  return add_number<int>(app, name, value, min, max, description);
}

CLI::Option* add_number_option(CLI::App& app, const std::string& name,
                               std::optional<std::uint32_t>& value, std::uint32_t min,
                               std::uint32_t max, const std::string& description) {
  return add_number<std::uint32_t>(app, name, value, min, max, description);
}

CLI::Option* add_number_option(CLI::App& app, const std::string& name,
                               std::optional<std::uint64_t>& value, std::uint64_t min,
                               std::uint64_t max, const std::string& description) {
  return add_number<std::uint64_t>(app, name, value, min, max, description);
}

void add_config_options(CLI::App& app, std::string& config_file,
                        std::vector<std::string>& overrides) {
  app.add_option("--config", config_file,
                 "YAML configuration (docs/CONFIGURATION.md); default: Table I")
      ->type_name("FILE");
  app.add_option("--set", overrides, "override one key, e.g. world.num_tasks=150 (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
}

std::optional<int> parse_or_exit(CLI::App& app, std::span<const std::string_view> args,
                                 std::ostream& out, std::ostream& err) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 pops from the back
  try {
    app.parse(reversed);
    return std::nullopt;
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    return usage_error_exit(command_name(app), usage_message(app, e), err);
  } catch (const UsageError& e) {
    return usage_error_exit(command_name(app), e.what(), err);
  }
}

int usage_error_exit(std::string_view command, std::string_view message, std::ostream& err) {
  err << command << ": " << message << " (see '" << command << " --help')\n";
  return kUsageExitStatus;
}

int run_reporting_errors(std::string_view name, std::ostream& err,
                         const std::function<int()>& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    return usage_error_exit(name, e.what(), err);
  } catch (const std::exception& e) {
    err << name << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace couav::cli
