// ProgressLine: the in-place bar on a terminal, a line per tenth of the episodes elsewhere.
#include "couav/cli/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <utility>

namespace couav::cli {

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

ProgressLine::ProgressLine(std::ostream& err, bool terminal, std::string label)
    : err_(err), terminal_(terminal), label_(std::move(label)) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(const control::StatusReply& s) {
  const bool eval = s.phase() == control::PHASE_EVAL;
  const std::uint32_t phase_total = eval ? s.eval_episodes() : s.episodes();
  if (phase_total == 0) return;
  const std::uint32_t episode = std::min(s.episode(), phase_total - 1);  // 0-based, running
  const char* phase = eval ? "eval " : "train";
  if (terminal_) {
    const std::uint32_t total = s.episodes() + s.eval_episodes();
    const std::uint32_t done = (eval ? s.episodes() : 0) + episode;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * static_cast<double>(done) / total);
    err_ << "\r" << label_ << "[" << std::string(static_cast<std::size_t>(filled), '#')
         << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] " << phase
         << " episode " << episode + 1 << "/" << phase_total << " step " << s.step() << "   "
         << std::flush;
    line_open_ = true;
    return;
  }
  const int phase_index = eval ? 1 : 0;
  const std::uint32_t tenth = 10 * episode / phase_total;
  if (phase_index == last_phase_ && tenth == last_tenth_) return;
  last_phase_ = phase_index;
  last_tenth_ = tenth;
  err_ << label_ << phase << " episode " << episode + 1 << "/" << phase_total << "\n" << std::flush;
}

void ProgressLine::finish() {
  if (!line_open_) return;
  err_ << "\n" << std::flush;
  line_open_ = false;
}

}  // namespace couav::cli
