// Reading a Config: a YAML file or text (load_config_file, load_config_string) and one --set
// override (apply_override). Every key is looked up in the schema table and parsed by
// set_field; an unknown or duplicate key, a wrong type, an out-of-range value or a failed
// validate() throws ConfigError "<where>: <key>: <problem>" (see loader_internal.hpp).
#include "couav/config/loader.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "loader_internal.hpp"
#include "schema.hpp"

namespace couav::config {
namespace {

using detail::Context;
using detail::describe;
using detail::fail;
using detail::Origin;
using detail::quote;
using detail::set_field;
using detail::unknown_key_message;
using detail::ValidationError;
using schema::Field;

// --- Loading a document. ---

class Loader {
 public:
  explicit Loader(Origin origin) : origin_(std::move(origin)) {}

  Config load(const YAML::Node& root) {
    Config config;
    if (!root.IsDefined() || root.IsNull()) return config;
    if (!root.IsMap()) {
      fail(origin_.at(root.Mark()), "",
           "expected a map of sections at the top level, got " + describe(root));
    }
    for (const auto& entry : root) {
      const std::string name = key_name(entry.first, "");
      const YAML::Node& value = entry.second;
      if (const Field* field = schema::find(name); field && schema::section_of(name).empty()) {
        set(config, *field, entry.first, value);
      } else if (schema::is_section(name)) {
        load_section(config, name, entry.first, value);
      } else if (field != nullptr) {
        fail(origin_.at(entry.first.Mark()), name,
             "dotted keys are for --set; nest it as " + std::string(schema::section_of(name)) +
                 ": { " + std::string(schema::leaf_of(name)) + ": ... }");
      } else {
        fail(origin_.at(entry.first.Mark()), name, unknown_key_message(name));
      }
    }
    return config;
  }

  /// The line where `key` was given, or 0.
  [[nodiscard]] int line_of(const std::string& key) const {
    const auto it = seen_.find(key);
    return it == seen_.end() ? 0 : it->second;
  }

 private:
  void load_section(Config& config, const std::string& section, const YAML::Node& key,
                    const YAML::Node& value) {
    if (value.IsNull()) return;  // "world:" with nothing under it
    if (!value.IsMap()) {
      const Context ctx{origin_, key.Mark()};
      fail(ctx.at(value), section,
           "expected a map of " + section + ".* keys, got " + describe(value));
    }
    for (const auto& entry : value) {
      const std::string full = section + "." + key_name(entry.first, section);
      const Field* field = schema::find(full);
      if (field == nullptr) fail(origin_.at(entry.first.Mark()), full, unknown_key_message(full));
      set(config, *field, entry.first, entry.second);
    }
  }

  // The key's text; also rejects non-scalar and duplicate keys.
  std::string key_name(const YAML::Node& key, std::string_view section) {
    const std::string prefix = section.empty() ? "" : std::string(section) + ".";
    if (!key.IsScalar()) {
      fail(origin_.at(key.Mark()), section, "expected a plain key, got " + describe(key));
    }
    const std::string full = prefix + key.Scalar();
    const int line = key.Mark().line + 1;
    const auto [it, inserted] = seen_.emplace(full, line);
    if (!inserted) {
      fail(origin_.at(key.Mark()), full,
           "duplicate key (first given on line " + std::to_string(it->second) + ")");
    }
    return key.Scalar();
  }

  void set(Config& config, const Field& field, const YAML::Node& key, const YAML::Node& value) {
    set_field(config, field, value, Context{origin_, key.Mark()});
  }

  Origin origin_;
  std::map<std::string, int> seen_;  // dotted key -> 1-based line
};

// Debian's yaml-cpp 0.7 never returns from LoadAll on a document whose first token is ','
// (found by the config_loader fuzz target: a Configure RPC's text held a server thread and grew
// its memory without end). No configuration starts so: refuse it before yaml-cpp sees it.
void refuse_what_yaml_cpp_cannot_parse(const std::string& text, const Origin& origin) {
  bool document_start = true;
  std::size_t line_begin = 0;
  for (int line = 1; line_begin <= text.size(); ++line) {
    const std::size_t end = std::min(text.find('\n', line_begin), text.size());
    const std::string_view row = std::string_view(text).substr(line_begin, end - line_begin);
    line_begin = end + 1;
    const std::size_t first = row.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || row[first] == '#') continue;
    if (row.substr(first, 3) == "---") {
      document_start = true;
      continue;
    }
    if (document_start && row[first] == ',') {
      fail(origin.name + ":" + std::to_string(line), "",
           "YAML syntax error: a document cannot begin with ','");
    }
    document_start = false;
  }
}

Config load_text(const std::string& text, const std::string& name) {
  const Origin origin{name, false};
  refuse_what_yaml_cpp_cannot_parse(text, origin);
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    fail(origin.at(e.mark), "", "YAML syntax error: " + e.msg);
  }
  if (documents.size() > 1) {
    fail(name, "", "expected one YAML document, got " + std::to_string(documents.size()));
  }
  Loader loader(origin);
  Config config = documents.empty() ? Config{} : loader.load(documents.front());
  try {
    validate(config);
  } catch (const ValidationError& e) {
    // Point at the first of the involved keys that the text sets.
    std::string where = name;
    for (const std::string& key : e.keys()) {
      if (const int line = loader.line_of(key); line > 0) {
        where += ":" + std::to_string(line);
        break;
      }
    }
    throw ConfigError(where + ": " + e.what());
  }
  return config;
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

}  // namespace

Config load_config_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(name, "", "cannot open config file: not found");
  if (std::filesystem::is_directory(path, ec)) {
    fail(name, "", "cannot open config file: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(name, "", "cannot open config file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) fail(name, "", "cannot read config file");
  return load_text(text.str(), name);
}

Config load_config_string(std::string_view yaml, std::string_view source_name) {
  return load_text(std::string(yaml), std::string(source_name));
}

void apply_override(Config& config, std::string_view assignment) {
  const Origin origin{"", true};
  const std::string where = origin.at(YAML::Mark::null_mark());  // "(command line)"
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos) {
    fail(where, "", "expected dotted.key=value, got " + quote(assignment));
  }
  const std::string key(trim(assignment.substr(0, eq)));
  const std::string text(assignment.substr(eq + 1));
  if (key.empty()) fail(where, "", "expected dotted.key=value, got " + quote(assignment));
  const Field* field = schema::find(key);
  if (field == nullptr) {
    if (schema::is_section(key)) {
      fail(where, key, "is a section; set one of its keys, e.g. " + key + ".<key>=value");
    }
    fail(where, key, unknown_key_message(key));
  }
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail(where, key, "cannot parse value " + quote(text) + ": " + e.msg);
  }
  set_field(config, *field, value, Context{origin, YAML::Mark::null_mark()});
}

}  // namespace couav::config
