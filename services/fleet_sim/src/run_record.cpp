#include "couav/fleet_sim/run_record.hpp"

#include <limits>
#include <stdexcept>

#include "couav/util/record_file.hpp"
#include "couav/util/wire.hpp"

namespace couav::fleet_sim {
namespace {

constexpr std::string_view kHeader = "couav-run 1";
constexpr std::string_view kHex = "0123456789abcdef";
constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();
constexpr std::int64_t kMaxUint32 = std::numeric_limits<std::uint32_t>::max();
// A StartRequest is a few hundred bytes; its hex twice that.
constexpr std::size_t kMaxRecordBytes = 65536;

std::string hex_of(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    out += kHex[b >> 4U];
    out += kHex[b & 0xfU];
  }
  return out;
}

std::string bytes_of(const std::string& hex, const std::string& field) {
  if (hex.size() % 2 != 0) throw std::invalid_argument(field + ": an odd number of hex digits");
  std::string out;
  out.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const auto hi = kHex.find(hex[i]);
    const auto lo = kHex.find(hex[i + 1]);
    if (hi == std::string_view::npos || lo == std::string_view::npos) {
      throw std::invalid_argument(field + ": not lowercase hex");
    }
    out += static_cast<char>((hi << 4U) | lo);
  }
  return out;
}

}  // namespace

std::string to_text(const RunRecord& r) {
  return util::record_text(kHeader, {{"run_id", r.run_id},
                                     {"request", hex_of(r.request)},
                                     {"config_fingerprint", std::to_string(r.config_fingerprint)},
                                     {"phase", r.phase == Phase::kTrain ? "0" : "1"},
                                     {"episode", std::to_string(r.episode)},
                                     {"attempt", std::to_string(r.attempt)},
                                     {"next_event", std::to_string(r.next_event)},
                                     {"finished", r.finished ? "1" : "0"}});
}

RunRecord parse_run_record(std::string_view text, std::string_view what) {
  const util::RecordFields fields(text, kHeader, what, kMaxRecordBytes);
  fields.expect_count(8);
  const std::string where(what);
  RunRecord r;
  r.run_id = fields.text("run_id");
  if (auto problem = util::run_id_problem(r.run_id, where + ": run_id"); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  r.request = bytes_of(fields.text("request"), where + ": request");
  r.config_fingerprint = fields.unsigned_number("config_fingerprint");
  r.phase = fields.number("phase", 0, 1) == 0 ? Phase::kTrain : Phase::kEval;
  r.episode = static_cast<int>(fields.number("episode", 0, kMaxInt));
  r.attempt = static_cast<std::uint32_t>(fields.number("attempt", 0, kMaxUint32 - 1));
  r.next_event = static_cast<std::uint32_t>(fields.number("next_event", 0, kMaxUint32));
  r.finished = fields.number("finished", 0, 1) == 1;
  return r;
}

}  // namespace couav::fleet_sim
