// The pieces every row of the schema table is made of (private to couav::config; included by
// schema.cpp and the schema_fields_*.hpp headers only): the bindings of a row to its Config
// member, the enum choices, the section structs' short names and the sources rows cite.
// Sources (full citations in docs/CONFIGURATION.md):
//   "Table I"         the paper's Table I (or the paper's text where named, e.g. §VI-A)
//   Zeng 2019         Y. Zeng, J. Xu, R. Zhang, "Energy minimization for wireless communication
//                     with rotary-wing UAV", IEEE TWC 2019
//   Gong 2023         H. Gong et al., closed-form multi-rotor UAV power modelling, 2023 (the
//                     paper's [gong2023modelling])
//   Al-Hourani 2014   A. Al-Hourani, S. Kandeepan, S. Lardner, "Optimal LAP altitude for maximum
//                     coverage", IEEE WCL 2014
//   calibrated        chosen so the problem is hard in the paper's regime (docs/CALIBRATION.md)
//   design decision   the paper gives no value; ours, explained in docs/CONFIGURATION.md
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "couav/config/config.hpp"
#include "schema.hpp"

namespace couav::config::schema::table {

template <auto Section, auto Member>
constexpr auto& in(Config& c) {
  return (c.*Section).*Member;
}

template <auto Member>
constexpr auto& top(Config& c) {
  return c.*Member;
}

// A member of a struct inside a section (the satellite link's two directions).
template <auto Section, auto Part, auto Member>
constexpr auto& in_part(Config& c) {
  return ((c.*Section).*Part).*Member;
}

template <auto Part, auto Member>
constexpr auto& sat(Config& c) {
  return in_part<&Config::satellite, Part, Member>(c);
}

template <class E, std::size_t N>
std::string join_names(const std::array<E, N>& all) {
  std::string names;
  for (const E value : all) {
    if (!names.empty()) names += '|';
    names += to_string(value);
  }
  return names;
}

// An enum field by name; Ref returns the member, kAll lists the values.
template <auto Ref, const auto& kAll>
struct EnumChoice {
  static std::string get(Config& c) { return to_string(Ref(c)); }
  static bool set(Config& c, std::string_view name) {
    for (const auto value : kAll) {
      if (to_string(value) == name) {
        Ref(c) = value;
        return true;
      }
    }
    return false;
  }
  static std::string names() { return join_names(kAll); }
  static constexpr ChoiceRef kRef{&get, &set, &names};
};

// An optional enum: `profile` (the empty optional) or one of the values.
template <auto Ref, const auto& kAll>
struct OptionalEnumChoice {
  static std::string get(Config& c) { return Ref(c) ? to_string(*Ref(c)) : "profile"; }
  static bool set(Config& c, std::string_view name) {
    if (name == "profile") {
      Ref(c).reset();
      return true;
    }
    for (const auto value : kAll) {
      if (to_string(value) == name) {
        Ref(c) = value;
        return true;
      }
    }
    return false;
  }
  static std::string names() { return "profile|" + join_names(kAll); }
  static constexpr ChoiceRef kRef{&get, &set, &names};
};

inline constexpr std::string_view kTableI = "Table I";
inline constexpr std::string_view kSectionVIA = "paper §VI-A";
inline constexpr std::string_view kZeng = "Zeng et al. 2019 (rotary-wing UAV energy model)";
inline constexpr std::string_view kGong = "Gong et al. 2023 (multi-rotor power model)";
inline constexpr std::string_view kAlHourani = "Al-Hourani et al. 2014 (urban)";
inline constexpr std::string_view kCalibrated = "calibrated (docs/CALIBRATION.md)";
inline constexpr std::string_view kDesign = "design decision";

using W = WorldParams;
using Cm = CommParams;
using Cp = ComputeParams;
using U = UavParams;
using T = TaskParams;
using R = RewardParams;
using O = ObjectiveParams;
using Sh = SharingParams;
using Rl = RlParams;
using Pl = PlannerParams;
using Sa = SatelliteParams;
using Sd = SatelliteDirectionParams;

inline constexpr std::string_view kProfile = "satellite.profile (docs/SATELLITE_LINK.md)";
inline constexpr std::string_view kSatDesign = "design decision (docs/SATELLITE_LINK.md)";

}  // namespace couav::config::schema::table
