// Writing a Config out, from the schema table: dump_yaml (every key with its unit, range and
// source as a comment; it loads back to the same Config), the key table of
// docs/CONFIGURATION.md, and describe_keys. Every key in schema order, sections in one block.
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "loader_internal.hpp"

namespace couav::config {
namespace {

using schema::Field;

std::string comment(const Field& field) {
  std::string text = "# ";
  text.append(field.unit).append(", ");
  const bool named = std::holds_alternative<schema::DensityRef>(field.access) ||
                     std::holds_alternative<schema::ChoiceRef>(field.access);
  text += named ? "one of " : "range ";
  text += schema::range_text(field);
  text.append(", ").append(field.source).append(". ").append(field.meaning);
  return text;
}

std::string pad(std::string line, std::size_t column) {
  if (line.size() + 2 < column) line.resize(column - 2, ' ');
  return line + "  ";
}

}  // namespace

std::string dump_yaml(const Config& config) {
  constexpr std::size_t kCommentColumn = 44;
  Config copy = config;  // the bindings take a mutable Config
  std::string out =
      "# couav run configuration: every key with its unit, allowed range and source.\n"
      "# Written by couav::config::dump_yaml; see docs/CONFIGURATION.md. Units are SI.\n"
      "# Per-type sequences are ordered [UAV video, edge video, sensor].\n";
  std::string_view section;
  for (const Field& f : schema::fields()) {
    const std::string_view s = schema::section_of(f.key);
    if (s != section) {
      section = s;
      out += pad(std::string(s) + ":", kCommentColumn);
      out.append("# ").append(schema::section_meaning(s)).append("\n");
    }
    std::string line = s.empty() ? "" : "  ";
    line.append(schema::leaf_of(f.key)).append(": ").append(schema::value_text(f, copy));
    out += pad(std::move(line), kCommentColumn) + comment(f) + "\n";
  }
  return out;
}

std::string keys_markdown_table() {
  Config defaults;
  auto cell = [](std::string_view text) {
    std::string escaped;
    for (char ch : text) {
      if (ch == '|') escaped += '\\';
      escaped += ch;
    }
    return escaped;
  };
  std::string out =
      "| Key | Type | Default | Unit | Range | Source | Meaning |\n|---|---|---|---|---|---|---|\n";
  for (const Field& f : schema::fields()) {
    out.append("| `").append(f.key).append("` | ").append(schema::type_name(f)).append(" | `");
    out.append(schema::value_text(f, defaults)).append("` | ").append(cell(f.unit));
    out.append(" | ").append(cell(schema::range_text(f))).append(" | ").append(cell(f.source));
    out.append(" | ").append(cell(f.meaning)).append(" |\n");
  }
  return out;
}

std::vector<KeyInfo> describe_keys(const Config& config, std::string_view section) {
  Config copy = config;  // the bindings take a mutable Config
  std::vector<KeyInfo> keys;
  for (const Field& f : schema::fields()) {
    if (!section.empty() && schema::section_of(f.key) != section) continue;
    keys.push_back({std::string(f.key), std::string(schema::type_name(f)),
                    schema::value_text(f, copy), std::string(f.unit), schema::range_text(f),
                    std::string(f.source), std::string(f.meaning)});
  }
  return keys;
}

}  // namespace couav::config
