// The collector's /metrics request parser (metrics_collector::http_answer) on any request head:
// every answer is a whole HTTP/1.1 response, and only a GET or HEAD of the path renders.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "couav/metrics_collector/http_server.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view request(reinterpret_cast<const char*>(data), size);
  bool rendered = false;
  const std::string answer = couav::metrics_collector::http_answer(request, "/metrics", [&] {
    rendered = true;
    return std::string("couav_up 1\n");
  });
  couav::fuzz::require(answer.rfind("HTTP/1.1 ", 0) == 0, "an answer starts with its status");
  couav::fuzz::require(answer.find("\r\n\r\n") != std::string::npos, "an answer has a head");
  couav::fuzz::require(!rendered || answer.rfind("HTTP/1.1 200 ", 0) == 0,
                       "only an answered request renders");
  return 0;
}
