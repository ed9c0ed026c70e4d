// What a person sees of a run's progress on standard error. On a terminal: one line rewritten
// in place (a carriage return before each update) with a bar, the phase, the episode and the
// step. Anywhere else (a log file, a pipe, CI): one plain line each time the run enters a phase
// or passes another tenth of the phase's episodes, so a log gets about twenty readable lines a
// run instead of thousands of carriage-return updates of one line.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

#include "couav/control/control.pb.h"

namespace couav::cli {

/// Is standard error a terminal?
bool stderr_is_terminal();

class ProgressLine {
 public:
  /// `label` starts every line ("sac@110/seed1: "), empty for none.
  ProgressLine(std::ostream& err, bool terminal, std::string label = {});
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine();

  /// One status poll of the run (any state; only a run with episodes is shown).
  void update(const control::StatusReply& status);
  /// Ends an in-place line with a newline (nothing otherwise). Idempotent; the destructor
  /// calls it.
  void finish();

 private:
  std::ostream& err_;
  bool terminal_;
  std::string label_;
  bool line_open_ = false;  // terminal: an in-place line waits for its newline
  int last_phase_ = -1;     // plain: the phase and tenth of the last line printed
  std::uint32_t last_tenth_ = 0;
};

}  // namespace couav::cli
