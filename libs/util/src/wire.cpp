#include "couav/util/wire.hpp"

#include <cmath>
#include <cstdio>

namespace couav::util {
namespace {

// The one shape of the name rules: 1 to `max_bytes` bytes of letters, digits and `punctuation`;
// the message names `field`, the defect, and (for a bad byte) what `kind` is made of.
std::string charset_problem(std::string_view value, std::string_view field, std::size_t max_bytes,
                            std::string_view punctuation, std::string_view kind) {
  const std::string name(field);
  if (value.empty()) return name + ": empty";
  if (value.size() > max_bytes) {
    return name + ": " + std::to_string(value.size()) + " bytes, at most " +
           std::to_string(max_bytes);
  }
  for (std::size_t i = 0; i < value.size(); ++i) {
    const auto c = static_cast<unsigned char>(value[i]);
    const bool allowed = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') ||
                         (c >= 'A' && c <= 'Z') ||
                         punctuation.find(static_cast<char>(c)) != std::string_view::npos;
    if (!allowed) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", c);
      std::string why = name + ": byte " + std::to_string(i) + " is " + code +
                        ", not one of the letters, digits and";
      for (const char p : punctuation) {
        why += ' ';
        why += p;
      }
      why += ' ';
      why += kind;
      why += " is made of";
      return why;
    }
  }
  return {};
}

}  // namespace

std::string run_id_problem(std::string_view id, std::string_view field) {
  return charset_problem(id, field, kMaxRunIdBytes, "._-:@/+", "a run id");
}

std::string name_problem(std::string_view name, std::string_view field) {
  return charset_problem(name, field, kMaxNameBytes, "._-", "a name");
}

std::optional<std::uint64_t> as_count(double value) {
  if (!std::isfinite(value) || value < 0.0 || value > kMaxCount) return std::nullopt;
  return static_cast<std::uint64_t>(value);
}

}  // namespace couav::util
