// The YAML configuration loader with overrides: the input is a YAML document, then after a line
// "%%" one `key=value` override per line (as `--set`). Anything it refuses is a ConfigError; what
// it accepts validates, and its dump loads back to the same configuration.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "couav/config/config.hpp"
#include "couav/config/loader.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace config = couav::config;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find("\n%%\n");
  const std::string_view yaml = input.substr(0, split);
  std::string_view overrides = split == std::string_view::npos ? "" : input.substr(split + 4);
  try {
    config::Config cfg = config::load_config_string(yaml, "fuzz");
    while (!overrides.empty()) {
      const std::size_t end = overrides.find('\n');
      config::apply_override(cfg, overrides.substr(0, end));
      overrides = end == std::string_view::npos ? "" : overrides.substr(end + 1);
    }
    config::validate(cfg);
    const std::string dumped = config::dump_yaml(cfg);
    const config::Config again = config::load_config_string(dumped, "dump");
    couav::fuzz::require(config::dump_yaml(again) == dumped,
                         "a dumped configuration loads back to itself");
  } catch (const config::ConfigError&) {
    // refused, naming the key: what the loader promises
  }
  return 0;
}
