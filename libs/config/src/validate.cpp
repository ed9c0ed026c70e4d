// validate(): every field within its schema range (a Config built in code never went through
// the parser), then the rules between keys that no single schema row can state. A failure throws
// ValidationError naming the keys involved, so that load_text can point at the line of the
// first one the YAML text sets.
#include <algorithm>
#include <array>
#include <charconv>
#include <cstddef>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "loader_internal.hpp"

namespace couav::config {
namespace {

using detail::range_of;
using detail::ValidationError;
using schema::Field;

[[noreturn]] void invalid(std::vector<std::string> keys, const std::string& what) {
  throw ValidationError(std::move(keys), what);
}

std::string list(const schema::PerType& values) {
  std::string text = "[";
  for (const double v : values) text += (text.size() > 1 ? ", " : "") + schema::pretty_number(v);
  return text + "]";
}

std::string item(std::string_view key, double value) {
  return std::string(key) + " (" + schema::pretty_number(value) + ")";
}

std::string item(std::string_view key, std::size_t index, double value) {
  return std::string(key) + "[" + std::to_string(index) + "] (" + schema::pretty_number(value) +
         ")";
}

std::string three_digits(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                    std::chars_format::general, 3);
  return std::string(buffer.data(), result.ptr);
}

void check_range(std::string_view key, double value, double min, double max) {
  if (!(value >= min && value <= max)) {
    invalid({std::string(key)}, item(key, value) + " is out of range " + range_of(min, max));
  }
}

// Every field within its schema range (a Config built in code never went through the parser).
void validate_ranges(const Config& config) {
  Config copy = config;  // the bindings take a mutable Config
  struct Visitor {
    Config& c;
    const Field& f;
    void operator()(schema::IntRef r) const {
      check_range(f.key, static_cast<double>(r(c)), f.min, f.max);
    }
    void operator()(schema::DoubleRef r) const { check_range(f.key, r(c), f.min, f.max); }
    void operator()(schema::SeedRef) const {}
    void operator()(schema::DensityRef r) const {
      const Density d = r(c);
      if (std::find(schema::kDensities.begin(), schema::kDensities.end(), d) ==
          schema::kDensities.end()) {
        invalid({std::string(f.key)},
                std::string(f.key) + " is not one of " + schema::density_names());
      }
    }
    void operator()(schema::PerTypeRef r) const {
      const schema::PerType& values = r(c);
      for (std::size_t i = 0; i < values.size(); ++i) {
        if (!(values[i] >= f.min && values[i] <= f.max)) {
          invalid({std::string(f.key)},
                  item(f.key, i, values[i]) + " is out of range " + range_of(f.min, f.max));
        }
      }
    }
    void operator()(schema::OptionalDoubleRef r) const {
      if (r(c)) check_range(f.key, *r(c), f.min, f.max);
    }
    void operator()(schema::WindowsRef r) const {
      const std::vector<OutageWindow>& windows = r(c);
      for (std::size_t i = 0; i < windows.size(); ++i) {
        const OutageWindow& w = windows[i];
        const std::string key = std::string(f.key) + "[" + std::to_string(i) + "]";
        const std::string text = key + " ([" + schema::pretty_number(w.start_s) + ", " +
                                 schema::pretty_number(w.end_s) + "])";
        if (!(w.start_s >= f.min && w.end_s <= f.max)) {
          invalid({std::string(f.key)}, text + " is out of range " + range_of(f.min, f.max));
        }
        if (!(w.start_s < w.end_s)) {
          invalid({std::string(f.key)}, text + " must have start < end");
        }
      }
    }
    void operator()(const schema::ChoiceRef& r) const {
      Config probe = c;  // set() of the value's own name fails only for an invalid enum value
      if (!r.set(probe, r.get(c))) {
        invalid({std::string(f.key)}, std::string(f.key) + " is not one of " + r.names());
      }
    }
  };
  for (const Field& f : schema::fields()) std::visit(Visitor{copy, f}, f.access);
}

}  // namespace

void validate(const Config& config) {
  validate_ranges(config);
  const WorldParams& w = config.world;
  if (!(w.z_min_m < w.z_max_m)) {
    invalid({"world.z_min_m", "world.z_max_m"}, item("world.z_min_m", w.z_min_m) +
                                                    " must be less than " +
                                                    item("world.z_max_m", w.z_max_m));
  }
  if (w.clusters_min > w.clusters_max) {
    invalid({"world.clusters_min", "world.clusters_max"},
            item("world.clusters_min", w.clusters_min) + " must not exceed " +
                item("world.clusters_max", w.clusters_max));
  }
  // A live step longer than a day is no live run, and its period must fit the clock's count.
  if (w.wall_clock_speedup > 0.0 && w.dt_s / w.wall_clock_speedup > 86400.0) {
    invalid({"world.wall_clock_speedup", "world.dt_s"},
            item("world.wall_clock_speedup", w.wall_clock_speedup) +
                " makes a live step last more than a day (" + item("world.dt_s", w.dt_s) +
                "); give 0 (lockstep) or a larger speed-up");
  }
  const ComputeParams& c = config.compute;
  if (c.capacity_min_cycles_per_s > c.capacity_max_cycles_per_s) {
    invalid({"compute.capacity_min_cycles_per_s", "compute.capacity_max_cycles_per_s"},
            item("compute.capacity_min_cycles_per_s", c.capacity_min_cycles_per_s) +
                " must not exceed " +
                item("compute.capacity_max_cycles_per_s", c.capacity_max_cycles_per_s));
  }
  const UavParams& u = config.uav;
  if (u.cruise_low_speed_mps > u.cruise_speed_mps) {
    invalid({"uav.cruise_low_speed_mps", "uav.cruise_speed_mps"},
            item("uav.cruise_low_speed_mps", u.cruise_low_speed_mps) + " must not exceed " +
                item("uav.cruise_speed_mps", u.cruise_speed_mps));
  }
  // P_descent takes sqrt((1 - S_FP_perp / A_rotor) V^2 + ...): keep S_FP_perp below A_rotor.
  const double rotor_area = std::numbers::pi * u.rotor_radius_m * u.rotor_radius_m;
  if (!(u.flat_plate_area_perpendicular_m2 < rotor_area)) {
    invalid({"uav.flat_plate_area_perpendicular_m2", "uav.rotor_radius_m"},
            item("uav.flat_plate_area_perpendicular_m2", u.flat_plate_area_perpendicular_m2) +
                " must be less than the rotor disc area pi * uav.rotor_radius_m^2 (" +
                three_digits(rotor_area) + ")");
  }
  const TaskParams& t = config.tasks;
  for (std::size_t k = 0; k < t.size_min_bytes.size(); ++k) {
    if (t.size_min_bytes[k] > t.size_max_bytes[k]) {
      invalid({"tasks.size_min_bytes", "tasks.size_max_bytes"},
              item("tasks.size_min_bytes", k, t.size_min_bytes[k]) + " must not exceed " +
                  item("tasks.size_max_bytes", k, t.size_max_bytes[k]));
    }
  }
  double mix_sum = 0.0;
  for (const double share : t.mix) mix_sum += share;
  if (!(mix_sum > 0.0)) {
    invalid({"tasks.mix"}, "tasks.mix must have a positive sum, got " + list(t.mix));
  }
  for (std::size_t k = 1; k < t.priority.size(); ++k) {
    if (!(t.priority[k - 1] > t.priority[k])) {
      invalid({"tasks.priority"},
              "tasks.priority must be strictly decreasing (Pr1 > Pr2 > Pr3, paper §III-A), got " +
                  list(t.priority));
    }
  }
}

}  // namespace couav::config
