#include "couav/station_agent/resume_record.hpp"

#include <limits>
#include <stdexcept>

#include "couav/util/record_file.hpp"
#include "couav/util/wire.hpp"

namespace couav::station_agent {
namespace {

constexpr std::string_view kHeader = "couav-resume 2";
constexpr std::string_view kHeaderBeforeSlots = "couav-resume 1";
constexpr std::int64_t kMaxInt = std::numeric_limits<int>::max();

}  // namespace

std::string to_text(const ResumeRecord& r) {
  return util::record_text(kHeader, {{"run_id", r.run_id},
                                     {"training", r.training ? "1" : "0"},
                                     {"episode", std::to_string(r.episode)},
                                     {"episodes_trained", std::to_string(r.episodes_trained)},
                                     {"config_fingerprint", std::to_string(r.config_fingerprint)},
                                     {"checkpoint_slot", std::to_string(r.checkpoint_slot)}});
}

std::filesystem::path checkpoint_file(const std::string& checkpoint, int slot) {
  return slot == 0 ? std::filesystem::path(checkpoint) : std::filesystem::path(checkpoint + ".1");
}

int next_checkpoint_slot(std::optional<int> kept) { return kept == 0 ? 1 : 0; }

ResumeRecord parse_resume_record(std::string_view text, std::string_view what) {
  const bool before_slots = text.starts_with(std::string(kHeaderBeforeSlots) + "\n");
  const util::RecordFields fields(text, before_slots ? kHeaderBeforeSlots : kHeader, what, 4096);
  fields.expect_count(before_slots ? 5 : 6);
  ResumeRecord r;
  r.run_id = fields.text("run_id");
  if (auto problem = util::run_id_problem(r.run_id, std::string(what) + ": run_id");
      !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  r.training = fields.number("training", 0, 1) == 1;
  r.episode = static_cast<int>(fields.number("episode", 0, kMaxInt));
  r.episodes_trained = fields.unsigned_number("episodes_trained");
  r.config_fingerprint = fields.unsigned_number("config_fingerprint");
  r.checkpoint_slot = before_slots ? 0 : static_cast<int>(fields.number("checkpoint_slot", 0, 1));
  return r;
}

}  // namespace couav::station_agent
