// Where a station agent stood in a run when it last saw a round end, kept beside its checkpoint
// (`--checkpoint FILE` writes FILE.round after every round) so that the agent, started again
// after a crash, takes the run up at the episode fleet_sim plays next (docs/RELIABILITY.md).
// A small text file: "couav-resume 2" then one "name value" line per field.
//
// The learner's checkpoint alternates between two files (slots: FILE and FILE.1), and the
// record names the one it goes with: a checkpoint is written into the slot the record kept
// does not name, then the record. A record that cannot be written after its checkpoint (the
// disk filled between the two) leaves the pair kept before whole.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace couav::station_agent {

struct ResumeRecord {
  std::string run_id;
  bool training = false;
  int episode = 0;
  std::uint64_t episodes_trained = 0;    // the learner's count in the checkpoint beside it
  std::uint64_t config_fingerprint = 0;  // fnv1a64 of config::dump_yaml, as announced
  int checkpoint_slot = 0;               // the checkpoint file it goes with (checkpoint_file)
  friend bool operator==(const ResumeRecord&, const ResumeRecord&) = default;
};

/// The checkpoint file of `slot` (0 or 1) for `--checkpoint checkpoint`: the path itself, or the
/// path with ".1" appended.
[[nodiscard]] std::filesystem::path checkpoint_file(const std::string& checkpoint, int slot);
/// The slot to write the next checkpoint into, with `kept` the slot of the record on disk
/// (none: slot 0): never the kept one.
[[nodiscard]] int next_checkpoint_slot(std::optional<int> kept);

[[nodiscard]] std::string to_text(const ResumeRecord& record);
/// The record in `text`; std::invalid_argument naming `what` and the line that is wrong (a
/// missing or repeated field, a bad run id, a value that is not one). A record of the format
/// before slots ("couav-resume 1") reads with slot 0, the one checkpoint file it had.
[[nodiscard]] ResumeRecord parse_resume_record(std::string_view text, std::string_view what);

}  // namespace couav::station_agent
