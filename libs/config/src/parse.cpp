// Parsing one YAML value for one schema field: plain scalars only (a quoted "3" is a string, not
// a number), exact numbers within the field's range, the enums by name, the per-type sequences
// and the outage windows. set_field stores the value only once all of it is valid, so a failed
// --set leaves the Config as it was.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <variant>
#include <vector>

#include "loader_internal.hpp"

namespace couav::config::detail {
namespace {

using schema::Field;

// Sets `text` to the node's plain (unquoted) scalar text; false for anything else.
bool plain_scalar(const YAML::Node& node, std::string& text) {
  if (!node.IsScalar() || is_quoted(node)) return false;
  text = node.Scalar();
  return true;
}

template <class Number>
bool parse_exact(std::string_view text, Number& out, std::errc& error) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+') {
    text.remove_prefix(1);
  }
  const char* const end = text.data() + text.size();
  const auto result = std::from_chars(text.data(), end, out);
  error = result.ec;
  return result.ptr == end && !text.empty() &&
         (result.ec == std::errc{} || result.ec == std::errc::result_out_of_range);
}

double parse_double(const YAML::Node& node, std::string_view key, double min, double max,
                    const Context& ctx) {
  std::string text;
  double value = 0.0;
  std::errc error{};
  if (!plain_scalar(node, text) || !parse_exact(text, value, error)) {
    fail(ctx.at(node), key, "expected a number, got " + describe(node));
  }
  if (error == std::errc::result_out_of_range || !std::isfinite(value) || value < min ||
      value > max) {
    fail(ctx.at(node), key, text + " is out of range " + range_of(min, max));
  }
  return value;
}

int parse_int(const YAML::Node& node, std::string_view key, double min, double max,
              const Context& ctx) {
  std::string text;
  long long value = 0;
  std::errc error{};
  if (!plain_scalar(node, text) || !parse_exact(text, value, error)) {
    fail(ctx.at(node), key, "expected an integer, got " + describe(node));
  }
  if (error == std::errc::result_out_of_range || static_cast<double>(value) < min ||
      static_cast<double>(value) > max) {
    fail(ctx.at(node), key, text + " is out of range " + range_of(min, max));
  }
  return static_cast<int>(value);
}

std::uint64_t parse_seed(const YAML::Node& node, std::string_view key, const Context& ctx) {
  std::string text;
  std::uint64_t value = 0;
  std::errc error{};
  if (!plain_scalar(node, text) || text.starts_with('-') || !parse_exact(text, value, error)) {
    fail(ctx.at(node), key, "expected a non-negative integer, got " + describe(node));
  }
  if (error == std::errc::result_out_of_range) {
    fail(ctx.at(node), key,
         text + " is out of range [0, " +
             std::to_string(std::numeric_limits<std::uint64_t>::max()) + "]");
  }
  return value;
}

Density parse_density(const YAML::Node& node, std::string_view key, const Context& ctx) {
  if (node.IsScalar()) {
    for (const Density d : schema::kDensities) {
      if (node.Scalar() == to_string(d)) return d;
    }
  }
  fail(ctx.at(node), key, "expected one of " + schema::density_names() + ", got " + describe(node));
}

schema::PerType parse_per_type(const YAML::Node& node, std::string_view key, double min, double max,
                               const Context& ctx) {
  constexpr std::size_t kSize = std::tuple_size_v<schema::PerType>;
  const std::string expected = "expected a sequence of " + std::to_string(kSize) +
                               " numbers [UAV video, edge video, sensor], got ";
  if (!node.IsSequence()) fail(ctx.at(node), key, expected + describe(node));
  if (node.size() != kSize) {
    fail(ctx.at(node), key,
         expected + std::to_string(node.size()) + (node.size() == 1 ? " element" : " elements"));
  }
  schema::PerType values{};
  for (std::size_t i = 0; i < kSize; ++i) {
    const std::string element_key = std::string(key) + "[" + std::to_string(i) + "]";
    const Context element_ctx{ctx.origin, node.Mark()};
    values[i] = parse_double(node[i], element_key, min, max, element_ctx);
  }
  return values;
}

std::optional<double> parse_optional_double(const YAML::Node& node, std::string_view key,
                                            double min, double max, const Context& ctx) {
  if (node.IsScalar() && !is_quoted(node) && node.Scalar() == "profile") return std::nullopt;
  std::string text;
  double value = 0.0;
  std::errc error{};
  if (!plain_scalar(node, text) || !parse_exact(text, value, error)) {
    fail(ctx.at(node), key, "expected a number or profile, got " + describe(node));
  }
  return parse_double(node, key, min, max, ctx);
}

std::vector<OutageWindow> parse_windows(const YAML::Node& node, std::string_view key, double min,
                                        double max, const Context& ctx) {
  if (!node.IsSequence()) {
    fail(ctx.at(node), key,
         "expected a sequence of [start_s, end_s] pairs (e.g. [[100, 120]], [] for none), got " +
             describe(node));
  }
  std::vector<OutageWindow> windows;
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string element_key = std::string(key) + "[" + std::to_string(i) + "]";
    const Context element_ctx{ctx.origin, node.Mark()};
    const YAML::Node pair = node[i];
    if (!pair.IsSequence() || pair.size() != 2) {
      fail(element_ctx.at(pair), element_key,
           "expected a pair [start_s, end_s], got " +
               (pair.IsSequence() ? std::to_string(pair.size()) + " elements" : describe(pair)));
    }
    const Context pair_ctx{ctx.origin, pair.Mark()};
    const OutageWindow w{parse_double(pair[0], element_key, min, max, pair_ctx),
                         parse_double(pair[1], element_key, min, max, pair_ctx)};
    if (!(w.start_s < w.end_s)) {
      fail(element_ctx.at(pair), element_key,
           "start " + schema::pretty_number(w.start_s) + " must be less than end " +
               schema::pretty_number(w.end_s));
    }
    windows.push_back(w);
  }
  return windows;
}

void parse_choice(Config& config, const schema::ChoiceRef& choice, const YAML::Node& node,
                  std::string_view key, const Context& ctx) {
  if (!node.IsScalar() || !choice.set(config, node.Scalar())) {
    fail(ctx.at(node), key, "expected one of " + choice.names() + ", got " + describe(node));
  }
}

}  // namespace

void set_field(Config& config, const Field& field, const YAML::Node& value, const Context& ctx) {
  struct Visitor {
    Config& c;
    const Field& f;
    const YAML::Node& v;
    const Context& ctx;
    void operator()(schema::IntRef r) const { r(c) = parse_int(v, f.key, f.min, f.max, ctx); }
    void operator()(schema::DoubleRef r) const { r(c) = parse_double(v, f.key, f.min, f.max, ctx); }
    void operator()(schema::SeedRef r) const { r(c) = parse_seed(v, f.key, ctx); }
    void operator()(schema::DensityRef r) const { r(c) = parse_density(v, f.key, ctx); }
    void operator()(schema::PerTypeRef r) const {
      r(c) = parse_per_type(v, f.key, f.min, f.max, ctx);
    }
    void operator()(schema::OptionalDoubleRef r) const {
      r(c) = parse_optional_double(v, f.key, f.min, f.max, ctx);
    }
    void operator()(schema::WindowsRef r) const {
      r(c) = parse_windows(v, f.key, f.min, f.max, ctx);
    }
    void operator()(const schema::ChoiceRef& r) const { parse_choice(c, r, v, f.key, ctx); }
  };
  std::visit(Visitor{config, field, value, ctx}, field.access);
}

}  // namespace couav::config::detail
