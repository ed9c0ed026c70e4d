#include "couav/util/record_file.hpp"

#include <charconv>
#include <sstream>
#include <stdexcept>

namespace couav::util {

std::string record_text(std::string_view header,
                        const std::vector<std::pair<std::string, std::string>>& fields) {
  std::string out(header);
  out += '\n';
  for (const auto& [name, value] : fields) {
    out += name;
    out += ' ';
    out += value;
    out += '\n';
  }
  return out;
}

RecordFields::RecordFields(std::string_view text, std::string_view header, std::string_view what,
                           std::size_t max_bytes)
    : what_(what) {
  if (text.size() > max_bytes) {
    throw std::invalid_argument(what_ + ": " + std::to_string(text.size()) + " bytes, more than " +
                                std::to_string(max_bytes));
  }
  std::istringstream in{std::string(text)};
  std::string line;
  if (!std::getline(in, line) || line != header) {
    throw std::invalid_argument(what_ + ": the first line is not '" + std::string(header) + "'");
  }
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    const std::string name = line.substr(0, space);
    if (space == std::string::npos || !fields_.emplace(name, line.substr(space + 1)).second) {
      throw std::invalid_argument(what_ + ": line '" + line.substr(0, 32) +
                                  "' is not a 'name value' line of a field given once");
    }
  }
}

const std::string& RecordFields::text(const std::string& name) const {
  const auto it = fields_.find(name);
  if (it == fields_.end()) throw std::invalid_argument(what_ + ": no " + name);
  return it->second;
}

std::int64_t RecordFields::number(const std::string& name, std::int64_t lo, std::int64_t hi) const {
  const std::string& value = text(name);
  std::int64_t out = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (error != std::errc() || end != value.data() + value.size() || out < lo || out > hi) {
    throw std::invalid_argument(what_ + ": " + name + " '" + value.substr(0, 32) +
                                "' is not a number in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
  return out;
}

std::uint64_t RecordFields::unsigned_number(const std::string& name) const {
  const std::string& value = text(name);
  std::uint64_t out = 0;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (error != std::errc() || end != value.data() + value.size()) {
    throw std::invalid_argument(what_ + ": " + name + " '" + value.substr(0, 32) +
                                "' is not a whole number");
  }
  return out;
}

void RecordFields::expect_count(std::size_t count) const {
  if (fields_.size() != count) {
    throw std::invalid_argument(what_ + ": " + std::to_string(fields_.size()) + " fields, " +
                                std::to_string(count) + " expected (one it does not know)");
  }
}

}  // namespace couav::util
