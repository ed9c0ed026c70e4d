#include "couav/util/wire.hpp"

#include <cstdio>

namespace couav::util {

std::string run_id_problem(std::string_view id, std::string_view field) {
  const std::string name(field);
  if (id.empty()) return name + ": empty";
  if (id.size() > kMaxRunIdBytes) {
    return name + ": " + std::to_string(id.size()) + " bytes, at most " +
           std::to_string(kMaxRunIdBytes);
  }
  for (std::size_t i = 0; i < id.size(); ++i) {
    const auto c = static_cast<unsigned char>(id[i]);
    if (c <= 0x20 || c >= 0x7f) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      return name + ": byte " + std::to_string(i) + " is " + code +
             ", not printable ASCII (letters, digits and punctuation, no spaces)";
    }
  }
  return {};
}

}  // namespace couav::util
