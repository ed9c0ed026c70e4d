// The one schema table, joined from its parts in dump order (top-level keys, then each section
// once): schema_fields_scenario.hpp, schema_fields_methods.hpp and schema_fields_satellite.hpp.
// Here are also the sections' meanings, the compile-time guards that every Config member has
// exactly one row, and the look-ups and texts of schema.hpp.
#include "schema.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>

#include "schema_fields_methods.hpp"
#include "schema_fields_satellite.hpp"
#include "schema_fields_scenario.hpp"

namespace couav::config::schema {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The parts one after the other, as one array (the parts stay in the order given).
template <std::size_t... N>
constexpr std::array<Field, (N + ...)> join(const Field (&... parts)[N]) {
  std::array<Field, (N + ...)> all{};
  std::size_t next = 0;
  ((std::copy(std::begin(parts), std::end(parts), all.begin() + next), next += N), ...);
  return all;
}

constexpr auto kFields =
    join(table::kScenarioFields, table::kMethodFields, table::kSatelliteFields);

struct SectionInfo {
  std::string_view name;
  std::string_view meaning;
};

constexpr SectionInfo kSections[] = {
    {"world", "area, stations, UAV fleet, tasks per round, time"},
    {"comm", "U2G and U2U links (paper §III-B)"},
    {"compute", "onboard computation (paper §III-C)"},
    {"uav", "airframe, power model, budgets (paper §III-D, §IV)"},
    {"tasks", "task data per type [UAV video, edge video, sensor] (paper §VI-A)"},
    {"reward", "per-step reward r^t (paper §V-C)"},
    {"objective", "objective weights (paper §IV)"},
    {"sharing", "information sharing between stations (paper §V-C, Algorithm 1)"},
    {"rl", "learning agents: discrete SAC and DQN (paper §V-C, Table I)"},
    {"planners", "classical planners: GA, ALNS heuristic, exact MILP (docs/PLANNERS.md)"},
    {"satellite",
     "satellite link emulator: latency, loss, bandwidth, outages, cost (docs/SATELLITE_LINK.md)"},
};

// --- Compile-time guards: every Config member has exactly one schema entry. ---

// Counts an aggregate's members: the largest n for which T{x1, ..., xn} compiles.
struct AnyValue {
  template <class V>
  // NOLINTNEXTLINE(google-explicit-constructor): for member_count; defined because
  // std::optional's converting constructor instantiates a call to it.
  constexpr operator V() const {
    return V{};
  }
};

template <class A, class... Xs>
constexpr std::size_t member_count() {
  if constexpr (requires { A{Xs{}..., AnyValue{}}; }) {
    return member_count<A, Xs..., AnyValue>();
  } else {
    return sizeof...(Xs);
  }
}

constexpr std::string_view section_prefix_of(std::string_view key) {
  const auto dot = key.find('.');
  return dot == std::string_view::npos ? std::string_view{} : key.substr(0, dot);
}

constexpr std::size_t fields_in(std::string_view section) {
  std::size_t n = 0;
  for (const Field& f : kFields) n += section_prefix_of(f.key) == section ? 1 : 0;
  return n;
}

constexpr bool sections_contiguous_and_known() {
  std::string_view previous;
  std::size_t changes = 0;
  for (const Field& f : kFields) {
    const std::string_view s = section_prefix_of(f.key);
    if (s != previous) {
      ++changes;
      previous = s;
    }
  }
  // Top-level keys come first; then each section exactly once.
  return section_prefix_of(kFields[0].key).empty() && changes == std::size(kSections);
}

constexpr bool keys_unique() {
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    for (std::size_t j = i + 1; j < std::size(kFields); ++j) {
      if (kFields[i].key == kFields[j].key) return false;
    }
  }
  return true;
}

static_assert(member_count<WorldParams>() == fields_in("world"), "schema misses a world field");
static_assert(member_count<CommParams>() == fields_in("comm"), "schema misses a comm field");
static_assert(member_count<ComputeParams>() == fields_in("compute"),
              "schema misses a compute field");
static_assert(member_count<UavParams>() == fields_in("uav"), "schema misses a uav field");
static_assert(member_count<TaskParams>() == fields_in("tasks"), "schema misses a tasks field");
static_assert(member_count<RewardParams>() == fields_in("reward"), "schema misses a reward field");
static_assert(member_count<ObjectiveParams>() == fields_in("objective"),
              "schema misses an objective field");
static_assert(member_count<SharingParams>() == fields_in("sharing"),
              "schema misses a sharing field");
static_assert(member_count<RlParams>() == fields_in("rl"), "schema misses an rl field");
static_assert(member_count<PlannerParams>() == fields_in("planners"),
              "schema misses a planners field");
// The satellite section flattens its two SatelliteDirectionParams (uplink_*, downlink_*).
static_assert(member_count<SatelliteParams>() - 2 + 2 * member_count<SatelliteDirectionParams>() ==
                  fields_in("satellite"),
              "schema misses a satellite field");
static_assert(member_count<Config>() == fields_in("") + std::size(kSections),
              "Config has a top-level member or section the schema does not know");
static_assert(sections_contiguous_and_known(), "keep each section's fields together");
static_assert(keys_unique(), "duplicate key in the schema");

std::string shortest(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// Splits "1.5e+07" into mantissa "1.5", sign '+', digits "7" (leading zeros dropped).
struct Parts {
  std::string mantissa;
  char sign = '+';
  std::string exponent;  // empty when there is none
};

Parts split(const std::string& text) {
  Parts p;
  const auto e = text.find('e');
  p.mantissa = text.substr(0, e);
  if (e == std::string::npos) return p;
  std::size_t i = e + 1;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) p.sign = text[i++];
  while (i + 1 < text.size() && text[i] == '0') ++i;
  p.exponent = text.substr(i);
  return p;
}

}  // namespace

std::span<const Field> fields() { return kFields; }

const Field* find(std::string_view key) {
  const auto it = std::find_if(std::begin(kFields), std::end(kFields),
                               [key](const Field& f) { return f.key == key; });
  return it == std::end(kFields) ? nullptr : &*it;
}

bool is_section(std::string_view name) {
  return std::any_of(std::begin(kSections), std::end(kSections),
                     [name](const SectionInfo& s) { return s.name == name; });
}

std::string_view section_meaning(std::string_view section) {
  for (const SectionInfo& s : kSections) {
    if (s.name == section) return s.meaning;
  }
  return {};
}

std::string_view section_of(std::string_view key) { return section_prefix_of(key); }

std::string_view leaf_of(std::string_view key) {
  const auto dot = key.find('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

std::string_view type_name(const Field& field) {
  constexpr std::array<std::string_view, std::variant_size_v<Access>> kNames = {
      "int",
      "double",
      "uint64",
      "enum",
      "double[3]",
      "double or profile",
      "[[double, double], ...]",
      "enum"};
  return kNames[field.access.index()];
}

std::string range_text(const Field& field) {
  if (std::holds_alternative<SeedRef>(field.access)) {
    std::string text = "[0, ";
    return text.append(std::to_string(std::numeric_limits<std::uint64_t>::max())).append("]");
  }
  if (std::holds_alternative<DensityRef>(field.access)) return density_names();
  if (const auto* choice = std::get_if<ChoiceRef>(&field.access)) return choice->names();
  std::string text = "[";
  text.append(pretty_number(field.min)).append(", ").append(pretty_number(field.max)).append("]");
  if (std::holds_alternative<PerTypeRef>(field.access)) text += " each";
  if (std::holds_alternative<OptionalDoubleRef>(field.access)) text += " or profile";
  if (std::holds_alternative<WindowsRef>(field.access)) text += " each, start < end";
  return text;
}

std::string density_names() {
  std::string names;
  for (const Density d : kDensities) {
    if (!names.empty()) names += '|';
    names += to_string(d);
  }
  return names;
}

std::string value_text(const Field& field, Config& config) {
  struct Visitor {
    Config& c;
    std::string operator()(IntRef r) const { return std::to_string(r(c)); }
    std::string operator()(DoubleRef r) const { return yaml_number(r(c)); }
    std::string operator()(SeedRef r) const { return std::to_string(r(c)); }
    std::string operator()(DensityRef r) const { return to_string(r(c)); }
    std::string operator()(PerTypeRef r) const {
      std::string text = "[";
      for (const double v : r(c)) text += (text.size() > 1 ? ", " : "") + yaml_number(v);
      return text + "]";
    }
    std::string operator()(OptionalDoubleRef r) const {
      return r(c) ? yaml_number(*r(c)) : std::string("profile");
    }
    std::string operator()(WindowsRef r) const {
      std::string text = "[";
      for (const OutageWindow& w : r(c)) {
        text += (text.size() > 1 ? ", [" : "[") + yaml_number(w.start_s) + ", " +
                yaml_number(w.end_s) + "]";
      }
      return text + "]";
    }
    std::string operator()(ChoiceRef r) const { return r.get(c); }
  };
  return std::visit(Visitor{config}, field.access);
}

std::string yaml_number(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  Parts p = split(shortest(value));
  if (p.mantissa.find('.') == std::string::npos) p.mantissa += ".0";
  if (p.exponent.empty()) return p.mantissa;
  return p.mantissa + "e" + p.sign + p.exponent;
}

std::string pretty_number(double value) {
  if (value == kInf) return "inf";
  if (value == -kInf) return "-inf";
  const Parts p = split(shortest(value));
  if (p.exponent.empty()) return p.mantissa;
  return p.mantissa + "e" + (p.sign == '-' ? "-" : "") + p.exponent;
}

}  // namespace couav::config::schema
