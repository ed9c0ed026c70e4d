// Small durable records of a service's progress (a station's place in a run, fleet_sim's run
// record: docs/RELIABILITY.md): a header line naming the format, then one "name value" line per
// field. Read back as untrusted input: every problem throws std::invalid_argument naming the
// file and the field.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace couav::util {

/// The record's text: `header`, then each field as "name value" (values without a newline).
[[nodiscard]] std::string record_text(
    std::string_view header, const std::vector<std::pair<std::string, std::string>>& fields);

class RecordFields {
 public:
  /// The fields of `text`, which must start with the line `header`, be at most `max_bytes`
  /// long and hold each field once; `what` names the file in errors.
  RecordFields(std::string_view text, std::string_view header, std::string_view what,
               std::size_t max_bytes = 65536);

  /// The value of `name`; std::invalid_argument if the record has none.
  [[nodiscard]] const std::string& text(const std::string& name) const;
  /// The value of `name` as a whole number in [lo, hi].
  [[nodiscard]] std::int64_t number(const std::string& name, std::int64_t lo,
                                    std::int64_t hi) const;
  /// The value of `name` as a whole number in [0, 2^64).
  [[nodiscard]] std::uint64_t unsigned_number(const std::string& name) const;
  /// Throws unless the record has exactly `count` fields (one it does not know).
  void expect_count(std::size_t count) const;

 private:
  std::string what_;
  std::map<std::string, std::string> fields_;
};

}  // namespace couav::util
