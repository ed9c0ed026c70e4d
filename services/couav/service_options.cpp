#include "service_options.hpp"

#include <charconv>
#include <cstdlib>

#include "couav/config/loader.hpp"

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

ServiceOptions parse_service_options(std::span<const std::string_view> args) {
  ServiceOptions o;
  o.command = args[0];
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string_view flag = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) throw UsageError(std::string(flag) + ": missing value");
      return args[++i];
    };
    if (flag == "-h" || flag == "--help") {
      o.help = true;
    } else if (flag == "--config") {
      o.config_file = value();
    } else if (flag == "--set") {
      o.overrides.emplace_back(value());
    } else if (flag == "--domain") {
      o.domain = parse_number<std::uint32_t>(value(), flag, 0, 232);
    } else if (flag == "--dds-profile") {
      o.dds_profile = value();
    } else if (flag == "--grpc") {
      o.grpc = value();
    } else if (flag == "--method") {
      o.method = value();
    } else if (flag == "--episodes") {
      o.episodes = parse_number<int>(value(), flag, 0, 10'000'000);
    } else if (flag == "--eval-episodes") {
      o.eval_episodes = parse_number<int>(value(), flag, 0, 10'000'000);
    } else if (flag == "--seed") {
      o.seed = parse_number<std::uint64_t>(value(), flag, 1, UINT64_MAX);
    } else if (flag == "--db") {
      o.db = value();
    } else if (flag == "--csv") {
      o.csv = value();
    } else if (flag == "--http") {
      o.http = value();
    } else if (flag == "--quiet") {
      o.quiet = true;
    } else if (flag == "--station") {
      o.station = parse_number<int>(value(), flag, 0, 255);
    } else if (flag == "--central") {
      o.station = -1;
    } else if (flag == "--checkpoint") {
      o.checkpoint = value();
    } else if (flag == "--data-dir") {
      o.data_dir = value();
    } else if (flag == "--step-deadline-ms") {
      o.step_deadline_ms = parse_number<int>(value(), flag, 1, 86'400'000);
    } else if (flag == "--startup-timeout-ms") {
      o.startup_timeout_ms = parse_number<int>(value(), flag, 1, 86'400'000);
    } else if (flag == "--target") {
      o.target = value();
    } else if (flag == "--run-id") {
      o.run_id = value();
    } else if (flag == "--profile") {
      o.profile = value();
    } else if (flag == "--field") {
      o.fields.emplace_back(value());
    } else if (flag == "--metric") {
      o.metric = value();
    } else if (flag == "--phase") {
      o.phase = value();
    } else if (flag == "--source") {
      o.source = value();
    } else if (flag == "--scale") {
      o.scale = parse_number<int>(value(), flag, 1, 100000);
    } else if (!flag.empty() && flag[0] != '-') {
      o.positional.emplace_back(flag);
    } else {
      throw UsageError("unknown option '" + std::string(flag) + "'");
    }
  }
  return o;
}

config::Config load(const ServiceOptions& o) {
  config::Config cfg =
      o.config_file.empty() ? config::Config{} : config::load_config_file(o.config_file);
  for (const auto& assignment : o.overrides) config::apply_override(cfg, assignment);
  config::validate(cfg);
  return cfg;
}

std::uint32_t domain_of(const ServiceOptions& o) {
  if (o.domain) return *o.domain;
  if (const char* env = std::getenv("COUAV_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    return parse_number<std::uint32_t>(env, "COUAV_DDS_DOMAIN", 0, 232);
  }
  return 0;
}

template std::uint32_t parse_number<std::uint32_t>(std::string_view, std::string_view,
                                                   std::uint32_t, std::uint32_t);
template int parse_number<int>(std::string_view, std::string_view, int, int);
template std::uint64_t parse_number<std::uint64_t>(std::string_view, std::string_view,
                                                   std::uint64_t, std::uint64_t);

}  // namespace couav::cli
