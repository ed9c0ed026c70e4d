// The words of the loader's error messages: failing with a located message, quoting, describing
// a YAML node, ranges, and the "did you mean" suggestion for an unknown key. Pure functions of
// their arguments and the schema table; `fail` always throws ConfigError.
#include <algorithm>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "loader_internal.hpp"

namespace couav::config::detail {
namespace {

using schema::Field;

// --- Did you mean: optimal string alignment distance (edits + adjacent transpositions). ---

std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

// The closest known key or section to `unknown` (a dotted key or a top-level name), if close.
std::string suggestion(std::string_view unknown) {
  const bool top_level = unknown.find('.') == std::string_view::npos;
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  const auto consider = [&](std::string_view candidate, std::size_t distance) {
    if (distance < best_distance) {
      best_distance = distance;
      best = std::string(candidate);
    }
  };
  const std::string_view leaf = schema::leaf_of(unknown);
  for (const Field& f : schema::fields()) {
    consider(f.key, edit_distance(unknown, f.key));
    // A leaf written at the top level, or under the wrong section.
    consider(f.key, edit_distance(leaf, schema::leaf_of(f.key)) + (top_level ? 0 : 1));
    if (top_level) {
      const std::string_view section = schema::section_of(f.key);
      if (!section.empty()) consider(section, edit_distance(unknown, section));
    }
  }
  const std::size_t allowed = std::clamp<std::size_t>(leaf.size() / 3, 1, 3);
  return best_distance <= allowed ? best : std::string{};
}

}  // namespace

[[noreturn]] void fail(const std::string& where, std::string_view key, const std::string& what) {
  std::string message = where + ": ";
  if (!key.empty()) message.append(key).append(": ");
  throw ConfigError(message + what);
}

std::string quote(std::string_view text) {
  std::string out = "\"";
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

bool is_quoted(const YAML::Node& node) { return node.Tag() == "!"; }

std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Scalar:
      return is_quoted(node) ? "the quoted string " + quote(node.Scalar()) : quote(node.Scalar());
    case YAML::NodeType::Sequence: return "a sequence";
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Undefined: break;
  }
  return "an undefined value";
}

std::string range_of(double min, double max) {
  // Appended, not "[" + ...: out of line, g++ 12 warns falsely (-Wrestrict) about operator+.
  std::string text = "[";
  text.append(schema::pretty_number(min)).append(", ").append(schema::pretty_number(max));
  text += "]";
  return text;
}

std::string unknown_key_message(std::string_view key) {
  const std::string guess = suggestion(key);
  return guess.empty() ? "unknown key" : "unknown key (did you mean " + guess + "?)";
}

}  // namespace couav::config::detail
