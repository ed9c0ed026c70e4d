#include "couav/test/interface_compat.hpp"

#include <map>
#include <regex>
#include <set>

namespace couav::test {
namespace {

namespace pb = google::protobuf;

std::string type_of(const pb::FieldDescriptorProto& f) {
  return f.has_type_name() ? f.type_name() : pb::FieldDescriptorProto::Type_Name(f.type());
}

bool reserved(const pb::DescriptorProto& m, int number) {
  for (const auto& r : m.reserved_range()) {
    if (number >= r.start() && number < r.end()) return true;
  }
  return false;
}

void enum_breaks(const std::string& scope, const pb::EnumDescriptorProto& before,
                 const std::map<std::string, const pb::EnumDescriptorProto*>& after,
                 std::vector<std::string>& out) {
  const std::string name = scope + before.name();
  const auto it = after.find(name);
  if (it == after.end()) {
    out.push_back("enum " + name + " removed");
    return;
  }
  std::map<int, std::string> now;
  for (const auto& v : it->second->value()) now[v.number()] = v.name();
  for (const auto& v : before.value()) {
    const auto n = now.find(v.number());
    if (n == now.end()) {
      out.push_back("enum value " + name + "." + v.name() + " = " + std::to_string(v.number()) +
                    " removed");
    } else if (n->second != v.name()) {
      out.push_back("enum value " + name + " " + std::to_string(v.number()) + " renamed " +
                    v.name() + " -> " + n->second);
    }
  }
}

// Every message and enum of a file by its dotted name (nested ones "Outer.Inner").
struct Index {
  std::map<std::string, const pb::DescriptorProto*> messages;
  std::map<std::string, const pb::EnumDescriptorProto*> enums;
  void add(const std::string& scope, const pb::DescriptorProto& m) {
    messages[scope + m.name()] = &m;
    for (const auto& e : m.enum_type()) enums[scope + m.name() + "." + e.name()] = &e;
    for (const auto& n : m.nested_type()) add(scope + m.name() + ".", n);
  }
  explicit Index(const pb::FileDescriptorProto& f) {
    for (const auto& m : f.message_type()) add("", m);
    for (const auto& e : f.enum_type()) enums[e.name()] = &e;
  }
};

void field_breaks(const std::string& message, const pb::DescriptorProto& before,
                  const pb::DescriptorProto& after, std::vector<std::string>& out) {
  std::map<int, const pb::FieldDescriptorProto*> by_number;
  std::map<std::string, int> number_of;
  for (const auto& f : after.field()) {
    by_number[f.number()] = &f;
    number_of[f.name()] = f.number();
  }
  for (const auto& f : before.field()) {
    const std::string name = message + "." + f.name();
    const auto it = by_number.find(f.number());
    if (it == by_number.end()) {
      const auto moved = number_of.find(f.name());
      if (moved != number_of.end()) {
        out.push_back("field " + name + " renumbered " + std::to_string(f.number()) + " -> " +
                      std::to_string(moved->second));
      } else if (!reserved(after, f.number())) {
        out.push_back("field " + name + " = " + std::to_string(f.number()) +
                      " removed without reserving its number");
      }
      continue;
    }
    const auto& now = *it->second;
    if (now.name() != f.name()) {
      out.push_back("field " + name + " = " + std::to_string(f.number()) + " renamed to " +
                    now.name() + " (JSON and the text format break)");
    }
    if (type_of(now) != type_of(f)) {
      out.push_back("field " + name + " retyped " + type_of(f) + " -> " + type_of(now));
    }
    if (now.label() != f.label() || now.proto3_optional() != f.proto3_optional()) {
      out.push_back("field " + name + " relabelled (repeated, optional or singular changed)");
    }
  }
}

}  // namespace

std::vector<std::string> proto_breaks(const pb::FileDescriptorProto& before,
                                      const pb::FileDescriptorProto& after) {
  std::vector<std::string> out;
  const Index old_index(before);
  const Index new_index(after);
  for (const auto& [name, message] : old_index.messages) {
    const auto it = new_index.messages.find(name);
    if (it == new_index.messages.end()) {
      out.push_back("message " + name + " removed");
      continue;
    }
    field_breaks(name, *message, *it->second, out);
  }
  for (const auto& [name, e] : old_index.enums) {
    const auto dot = name.rfind('.');
    enum_breaks(dot == std::string::npos ? "" : name.substr(0, dot + 1), *e, new_index.enums, out);
  }
  std::map<std::string, const pb::ServiceDescriptorProto*> services;
  for (const auto& s : after.service()) services[s.name()] = &s;
  for (const auto& s : before.service()) {
    const auto it = services.find(s.name());
    if (it == services.end()) {
      out.push_back("service " + s.name() + " removed");
      continue;
    }
    std::map<std::string, const pb::MethodDescriptorProto*> methods;
    for (const auto& m : it->second->method()) methods[m.name()] = &m;
    for (const auto& m : s.method()) {
      const std::string name = s.name() + "." + m.name();
      const auto found = methods.find(m.name());
      if (found == methods.end()) {
        out.push_back("method " + name + " removed");
        continue;
      }
      const auto& now = *found->second;
      if (now.input_type() != m.input_type() || now.output_type() != m.output_type()) {
        out.push_back("method " + name + " changed its request or reply type");
      }
      if (now.client_streaming() != m.client_streaming() ||
          now.server_streaming() != m.server_streaming()) {
        out.push_back("method " + name + " changed its streaming");
      }
    }
  }
  return out;
}

std::vector<std::string> idl_listing(const std::string& idl) {
  const std::string text = std::regex_replace(idl, std::regex("//[^\n]*"), "");
  const std::regex module_open(R"(^\s*module\s+(\w+)\s*\{)");
  const std::regex structure(R"(^\s*struct\s+(\w+)\s*\{([^}]*)\}\s*;)");
  const std::regex constant(R"(^\s*const\s+[^=;]+?\s+(\w+)\s*=\s*([^;]+);)");
  const std::regex module_close(R"(^\s*\}\s*;)");
  const auto squeeze = [](const std::string& s) {
    std::string t = std::regex_replace(s, std::regex(R"(\s+)"), " ");
    t = std::regex_replace(t, std::regex(R"(\s*([;,<>])\s*)"), "$1");
    return std::regex_replace(t, std::regex(R"(^ | $)"), "");
  };
  std::vector<std::string> lines;
  std::vector<std::string> modules;
  const auto scope = [&] {
    std::string s;
    for (const auto& m : modules) s += m + "::";
    return s;
  };
  auto at = text.cbegin();
  std::smatch m;
  const auto flags = std::regex_constants::match_continuous;
  while (at != text.cend()) {
    if (std::regex_search(at, text.cend(), m, module_open, flags)) {
      modules.push_back(m[1]);
    } else if (std::regex_search(at, text.cend(), m, structure, flags)) {
      lines.push_back("struct " + scope() + m[1].str() + " { " + squeeze(m[2]) + " }");
    } else if (std::regex_search(at, text.cend(), m, constant, flags)) {
      lines.push_back("const " + scope() + m[1].str() + " = " + squeeze(m[2]));
    } else if (std::regex_search(at, text.cend(), m, module_close, flags)) {
      if (!modules.empty()) modules.pop_back();
    } else {
      ++at;
      continue;
    }
    at = m[0].second;
  }
  return lines;
}

std::vector<std::string> idl_breaks(const std::vector<std::string>& before,
                                    const std::vector<std::string>& after) {
  const auto key = [](const std::string& line) {
    const auto end = line.find_first_of("{=");
    return line.substr(0, end == std::string::npos ? line.size() : end);
  };
  std::map<std::string, std::string> now;
  for (const auto& line : after) now[key(line)] = line;
  std::vector<std::string> out;
  for (const auto& line : before) {
    const auto it = now.find(key(line));
    if (it == now.end()) {
      out.push_back(key(line) + "removed");
    } else if (it->second != line) {
      out.push_back(key(line) + "changed: " + line + " -> " + it->second);
    }
  }
  return out;
}

}  // namespace couav::test
