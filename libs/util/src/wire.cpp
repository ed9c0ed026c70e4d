#include "couav/util/wire.hpp"

#include <cmath>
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
    const bool allowed =
        (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
        std::string_view("._-:@/+").find(static_cast<char>(c)) != std::string_view::npos;
    if (!allowed) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      return name + ": byte " + std::to_string(i) + " is " + code +
             ", not one of the letters, digits and . _ - : @ / + a run id is made of";
    }
  }
  return {};
}

std::string name_problem(std::string_view name, std::string_view field) {
  const std::string what(field);
  if (name.empty()) return what + ": empty";
  if (name.size() > kMaxNameBytes) {
    return what + ": " + std::to_string(name.size()) + " bytes, at most " +
           std::to_string(kMaxNameBytes);
  }
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    const bool allowed = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') ||
                         (c >= 'A' && c <= 'Z') || c == '.' || c == '_' || c == '-';
    if (!allowed) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      return what + ": byte " + std::to_string(i) + " is " + code +
             ", not one of the letters, digits and . _ - a name is made of";
    }
  }
  return {};
}

std::optional<std::uint64_t> as_count(double value) {
  if (!std::isfinite(value) || value < 0.0 || value > kMaxCount) return std::nullopt;
  return static_cast<std::uint64_t>(value);
}

}  // namespace couav::util
