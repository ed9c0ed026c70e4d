// Rules for values that arrive from the wire (a gRPC request, a DDS sample) and are used as
// names: each rule lives here once, and every service that takes such a value checks it here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace couav::util {

/// The longest run id accepted (bytes). Unit run ids of `couav experiment` are the run's name,
/// a slash and the unit's id (`paper/couav-pro@110:slots/seed3`): far below it.
inline constexpr std::size_t kMaxRunIdBytes = 128;

/// What is wrong with `id` as a run id, naming `field` ("" when nothing is): 1 to
/// kMaxRunIdBytes bytes of letters, digits and `. _ - : @ / +` (the last four are in the unit
/// ids of `couav experiment`), so that it fits in gRPC metadata, a log line, a Prometheus label
/// and a results file name (a 3 MB id once made every later call fail).
std::string run_id_problem(std::string_view id, std::string_view field = "run_id");

/// The longest method or metric name accepted (bytes).
inline constexpr std::size_t kMaxNameBytes = 64;

/// What is wrong with `name` as a method or metric name from the wire, naming `field` ("" when
/// nothing is): 1 to kMaxNameBytes bytes of letters, digits and `. _ -`, so that it is a
/// Prometheus label value, a CSV field and a log word as it is.
std::string name_problem(std::string_view name, std::string_view field);

/// The largest count a double carries exactly (2^53).
inline constexpr double kMaxCount = 9007199254740992.0;

/// A count from the wire (bytes, messages) as an integer, truncated: nullopt unless it is
/// finite, >= 0 and at most kMaxCount (casting NaN, a negative or 1e300 to an integer is
/// undefined behaviour).
std::optional<std::uint64_t> as_count(double value);

}  // namespace couav::util
