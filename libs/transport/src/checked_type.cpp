#include "couav/transport/checked_type.hpp"

#include <string>
#include <utility>

namespace couav::transport::detail {

DecodeRefusals& decode_refusals() {
  thread_local DecodeRefusals refusals;
  return refusals;
}

void refuse_payload(std::string reason) {
  DecodeRefusals& refusals = decode_refusals();
  ++refusals.count;
  refusals.last_reason = std::move(reason);
}

std::string oversized_payload(std::uint32_t length, std::uint32_t max_length) {
  return "payload of " + std::to_string(length) + " bytes, more than the type's maximum of " +
         std::to_string(max_length);
}

}  // namespace couav::transport::detail
