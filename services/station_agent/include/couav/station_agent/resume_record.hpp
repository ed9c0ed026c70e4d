// Where a station agent stood in a run when it last saw a round end, kept beside its checkpoint
// (`--checkpoint FILE` writes FILE.round after every round) so that the agent, started again
// after a crash, takes the run up at the episode fleet_sim plays next (docs/RELIABILITY.md).
// A small text file: "couav-resume 1" then one "name value" line per field.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace couav::station_agent {

struct ResumeRecord {
  std::string run_id;
  bool training = false;
  int episode = 0;
  std::uint64_t episodes_trained = 0;    // the learner's count in the checkpoint beside it
  std::uint64_t config_fingerprint = 0;  // fnv1a64 of config::dump_yaml, as announced
  friend bool operator==(const ResumeRecord&, const ResumeRecord&) = default;
};

[[nodiscard]] std::string to_text(const ResumeRecord& record);
/// The record in `text`; std::invalid_argument naming `what` and the line that is wrong (a
/// missing or repeated field, a bad run id, a value that is not one).
[[nodiscard]] ResumeRecord parse_resume_record(std::string_view text, std::string_view what);

}  // namespace couav::station_agent
