// Link requests as satellite_link takes them: each chunk of the input (fuzz_support.hpp) is one
// LinkRequest's CDR bytes, decoded as the reader decodes it and checked by the node's
// request_problem before the link core relays its uplinks and collects the step's deliveries.
// A new link for every input.
#include <cstddef>
#include <cstdint>
#include <memory>

#include "couav/msg/couavPubSubTypes.h"
#include "couav/satellite_link/request_checks.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/util/wire.hpp"
#include "fuzz_support.hpp"

namespace sl = couav::satellite_link;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const couav::config::Config cfg = couav::fuzz::small_config();
  sl::SatelliteLink link(cfg);
  link.begin_round(1);
  std::int64_t last_step = -1;
  couav::fuzz::for_each_chunk(data, size, [&](const std::uint8_t* chunk, std::size_t length) {
    couav::msg::LinkRequest request;
    if (!couav::fuzz::decode<couav::msg::LinkRequestPubSubType>(chunk, length, request)) return;
    if (!sl::request_problem(request, cfg).empty()) return;
    if (request.step() <= last_step) return;  // the node's round order (sequence_problem)
    last_step = request.step();
    for (const auto& news : request.uplinks()) {
      sl::Outgoing out;
      out.sender = news.from_station();
      out.bytes = *couav::util::as_count(news.payload_bytes());
      out.payload = std::make_shared<const couav::msg::News>(news);
      link.broadcast(out, request.step());
    }
    (void)link.collect(request.step());
  });
  return 0;
}
