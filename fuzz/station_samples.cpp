// Observations and global observations as a station agent takes them: each chunk of the input
// (fuzz_support.hpp) is one sample, its first byte choosing the topic (even: station 0's
// Observation, odd: the central agent's GlobalObservation), the rest its CDR bytes. A sample is
// decoded as the reader decodes it, converted as the node converts it, and handed to the
// agents' cores (a MASAC station with small networks, a greedy central agent, new for every
// input so that a crash reproduces from its input alone). What they refuse throws
// std::invalid_argument; nothing may crash, leak or read out of bounds.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "couav/msg/couavPubSubTypes.h"
#include "couav/station_agent/observation_msgs.hpp"
#include "couav/station_agent/station_agent.hpp"
#include "fuzz_support.hpp"

namespace sa = couav::station_agent;

namespace {

couav::config::Config agent_config() {
  couav::config::Config cfg = couav::fuzz::small_config();
  cfg.rl.hidden_units = 8;
  // No learning update: an update is a backward pass, thousands of times the checks' cost, and
  // the learner's arithmetic is not input from the wire.
  cfg.rl.warmup_transitions = 1000000;
  cfg.rl.replay_capacity = 64;  // the default 100000 transitions are allocated by every agent
  return cfg;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const couav::config::Config cfg = agent_config();
  sa::StationAgent station(cfg, "masac", 0, 1);
  sa::StationAgent central(cfg, "greedy", sa::kCentral, 1);
  couav::fuzz::for_each_chunk(data, size, [&](const std::uint8_t* chunk, std::size_t length) {
    if (length == 0) return;
    try {
      if (chunk[0] % 2 == 0) {
        couav::msg::Observation obs;
        if (!couav::fuzz::decode<couav::msg::ObservationPubSubType>(chunk + 1, length - 1, obs)) {
          return;
        }
        (void)station.on_observation(sa::from_msg(obs));
      } else {
        couav::msg::GlobalObservation obs;
        if (!couav::fuzz::decode<couav::msg::GlobalObservationPubSubType>(chunk + 1, length - 1,
                                                                          obs)) {
          return;
        }
        (void)central.on_global_observation(sa::from_msg(obs));
      }
    } catch (const std::invalid_argument&) {
      // refused, naming the field
    }
  });
  return 0;
}
