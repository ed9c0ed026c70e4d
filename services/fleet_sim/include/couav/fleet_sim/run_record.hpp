// fleet_sim's durable record of the run in progress (docs/RELIABILITY.md): written atomically to
// DATA_DIR/run.record when the run starts, at each episode's (or attempt's) start and when the
// run ends, so that fleet_sim started again after a crash resumes the run it finds: the
// episode in progress is played again as its next attempt. Pure: text in, text out.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "couav/fleet_sim/fleet_sim.hpp"

namespace couav::fleet_sim {

struct RunRecord {
  std::string run_id;
  std::string request;                   // the run's StartRequest, serialised
  std::uint64_t config_fingerprint = 0;  // fnv1a64 of fleet_sim's configuration at the Start
  Phase phase = Phase::kTrain;           // the episode in progress
  int episode = 0;
  std::uint32_t attempt = 0;
  std::uint32_t next_event = 0;  // the next ordinal of fleet_sim's RunEvents in the run
  bool finished = false;         // done, failed or stopped: nothing to resume
  friend bool operator==(const RunRecord&, const RunRecord&) = default;
};

[[nodiscard]] std::string to_text(const RunRecord& record);
/// std::invalid_argument naming `what` and the field when the text is not a record.
[[nodiscard]] RunRecord parse_run_record(std::string_view text, std::string_view what);

}  // namespace couav::fleet_sim
