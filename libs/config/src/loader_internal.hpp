// What the loader's sources share (private to couav::config): where a value came from, the
// error helpers, and the parser of one field's YAML value. loader.cpp reads documents and --set
// overrides, parse.cpp parses one value, messages.cpp words what went wrong, validate.cpp checks
// a whole Config and dump.cpp writes one out; all of them are driven by the schema table.
//
// Error messages have the form
//   <where>: <key>: <problem>
// where <where> is "file:line" (1-based line of the offending YAML node), just "file" when no
// line applies, or "(command line)" for apply_override.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "couav/config/loader.hpp"
#include "schema.hpp"

namespace couav::config::detail {

// Where a value came from: a named YAML text or the command line.
struct Origin {
  std::string name;
  bool command_line = false;

  [[nodiscard]] std::string at(const YAML::Mark& mark) const {
    if (command_line) return "(command line)";
    if (mark.is_null() || mark.line < 0) return name;
    return name + ":" + std::to_string(mark.line + 1);
  }
};

/// Throws ConfigError "<where>: <key>: <what>" (no key part when `key` is empty).
[[noreturn]] void fail(const std::string& where, std::string_view key, const std::string& what);

// A failed cross-field check, with the keys involved so a loader can point at a line.
class ValidationError : public ConfigError {
 public:
  ValidationError(std::vector<std::string> keys, const std::string& what)
      : ConfigError(what), keys_(std::move(keys)) {}
  [[nodiscard]] const std::vector<std::string>& keys() const { return keys_; }

 private:
  std::vector<std::string> keys_;
};

// --- Words for messages (messages.cpp). ---

/// `text` in double quotes, with '"' and '\' escaped.
std::string quote(std::string_view text);

/// True for a scalar the YAML text quoted (yaml-cpp tags those "!").
bool is_quoted(const YAML::Node& node);

/// What the node holds, for "expected ..., got <describe>".
std::string describe(const YAML::Node& node);

/// "[min, max]" with pretty numbers.
std::string range_of(double min, double max);

/// "unknown key", with "(did you mean <closest key or section>?)" when one is close.
std::string unknown_key_message(std::string_view key);

// --- Parsing one value (parse.cpp). ---

// Locates a value in its origin. `fallback` locates null values, whose own mark is unreliable.
struct Context {
  const Origin& origin;
  YAML::Mark fallback;

  [[nodiscard]] std::string at(const YAML::Node& node) const {
    if (node.IsNull() || node.Mark().is_null()) return origin.at(fallback);
    return origin.at(node.Mark());
  }
};

/// Parses `value` for `field` and, only if it is valid, stores it in `config`; throws
/// ConfigError (located by `ctx`) otherwise.
void set_field(Config& config, const schema::Field& field, const YAML::Node& value,
               const Context& ctx);

}  // namespace couav::config::detail
