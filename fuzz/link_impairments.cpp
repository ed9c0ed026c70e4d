// The satellite link's impairment fields, as SetImpairments sets them: the input is one
// `name=value` per line ("profile=geo" for a whole profile). A refused field throws
// std::invalid_argument and changes nothing; whatever is accepted then carries a round of
// broadcasts (delays, loss, bandwidth, outages) without undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "couav/satellite_link/satellite_link.hpp"
#include "fuzz_support.hpp"

namespace {

std::vector<std::string> values_of(const couav::satellite_link::SatelliteLink& link) {
  std::vector<std::string> values;
  for (const auto& info : link.list_impairments()) values.push_back(info.value + info.setting);
  return values;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const couav::config::Config cfg = couav::fuzz::small_config();
  couav::satellite_link::SatelliteLink link(cfg);
  std::string_view lines(reinterpret_cast<const char*>(data), size);
  while (!lines.empty()) {
    const std::size_t end = lines.find('\n');
    const std::string_view line = lines.substr(0, end);
    lines = end == std::string_view::npos ? "" : lines.substr(end + 1);
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    const std::vector<std::string> before = values_of(link);
    try {
      if (line.substr(0, eq) == "profile") {
        link.set_profile(line.substr(eq + 1));
      } else {
        link.set_impairment(line.substr(0, eq), line.substr(eq + 1));
      }
    } catch (const std::invalid_argument&) {
      couav::fuzz::require(values_of(link) == before, "a refused field changes nothing");
    }
  }
  link.begin_round(7);
  for (std::int64_t step = 0; step < 30; ++step) {
    couav::satellite_link::Outgoing message;
    message.sender = static_cast<int>(step % cfg.world.num_stations);
    message.bytes = 64 + static_cast<std::uint64_t>(step) * 100;
    link.broadcast(message, step);
    (void)link.collect(step);
  }
  (void)link.stats();
  return 0;
}
