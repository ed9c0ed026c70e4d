// What the fuzz targets share: bytes decoded as a service's reader decodes them (through
// transport::detail::CheckedType), inputs of several samples in a row, a check that aborts
// (libFuzzer reports an abort as a crash, with its input) and the small configuration the
// targets run on.
#pragma once

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/transport/checked_type.hpp"
#include "couav/world/world.hpp"

namespace couav::fuzz {

/// Aborts with `what` unless `ok`: a broken contract is a crash for libFuzzer.
inline void require(bool ok, std::string_view what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz: contract broken: %.*s\n", static_cast<int>(what.size()), what.data());
  std::abort();
}

/// `data` decoded into `sample` as a reader of T's topic decodes it: false if refused.
template <class PubSubT, class T>
bool decode(const std::uint8_t* data, std::size_t size, T& sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  for (std::size_t i = 0; i < size; ++i) payload.data[i] = data[i];
  payload.length = static_cast<std::uint32_t>(size);
  transport::detail::CheckedType<PubSubT> type;
  return type.deserialize(&payload, &sample);
}

/// `sample` as the bytes a writer puts on the wire (the seed writer's use).
template <class PubSubT, class T>
std::string encode(const T& sample) {
  PubSubT type;
  T copy = sample;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  require(type.serialize(&copy, &payload), "a sample serialises");
  return {reinterpret_cast<const char*>(payload.data), payload.length};
}

/// The inputs of the targets that take several samples in a row (a round's steps): each sample
/// is a 2-byte little-endian length and that many bytes. A last chunk cut short is dropped.
inline void for_each_chunk(const std::uint8_t* data, std::size_t size,
                           const std::function<void(const std::uint8_t*, std::size_t)>& take) {
  std::size_t at = 0;
  while (at + 2 <= size) {
    const std::size_t length = data[at] | (static_cast<std::size_t>(data[at + 1]) << 8U);
    at += 2;
    if (length > size - at) return;
    take(data + at, length);
    at += length;
  }
}

/// Chunks joined in for_each_chunk's format.
inline std::string join_chunks(const std::vector<std::string>& chunks) {
  std::string out;
  for (const std::string& c : chunks) {
    require(c.size() <= 0xffffU, "a chunk fits its 2-byte length");
    out += static_cast<char>(c.size() & 0xffU);
    out += static_cast<char>((c.size() >> 8U) & 0xffU);
    out += c;
  }
  return out;
}

/// One choice per deciding UAV of `obs`: the first task its mask allows that no UAV in `taken`
/// has this step (added to it), else "return" (`return_action`), which is always allowed.
inline std::vector<world::Action> first_feasible(const world::StationObservation& obs,
                                                 int return_action, std::set<int>& taken) {
  std::vector<world::Action> actions;
  for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
    int choice = return_action;
    for (int m = 0; m < return_action; ++m) {
      if (obs.masks[i][static_cast<std::size_t>(m)] != 0 && taken.insert(m).second) {
        choice = m;
        break;
      }
    }
    actions.push_back({obs.deciding_uavs[i], choice});
  }
  return actions;
}

/// A world small enough that one input runs in microseconds: 6 tasks, 1 UAV per station.
inline config::Config small_config() {
  config::Config cfg;
  cfg.world.num_tasks = 6;
  cfg.world.uavs_per_station = 1;
  cfg.world.max_steps = 40;
  return cfg;
}

}  // namespace couav::fuzz
