// ProgressLine: what a run's progress looks like on a terminal and in a log file.
#include "couav/cli/progress.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>

namespace couav::cli {
namespace {

control::StatusReply status(control::Phase phase, std::uint32_t episode, std::uint32_t step) {
  control::StatusReply s;
  s.set_state(control::RUN_STATE_RUNNING);
  s.set_episodes(400);
  s.set_eval_episodes(50);
  s.set_phase(phase);
  s.set_episode(episode);
  s.set_step(step);
  return s;
}

// A whole run polled at every step of every episode, as `couav run` polls it.
void play_run(ProgressLine& line) {
  for (std::uint32_t e = 0; e < 400; ++e) {
    for (std::uint32_t step = 0; step < 50; step += 5)
      line.update(status(control::PHASE_TRAIN, e, step));
  }
  for (std::uint32_t e = 0; e < 50; ++e) {
    for (std::uint32_t step = 0; step < 50; step += 5)
      line.update(status(control::PHASE_EVAL, e, step));
  }
  line.finish();
}

TEST(ProgressLine, ALogGetsALinePerTenthOfEachPhaseAndNoCarriageReturn) {
  std::ostringstream err;
  ProgressLine line(err, false, "sac@110: ");
  play_run(line);
  const std::string text = err.str();
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 20);
  EXPECT_EQ(text.substr(0, text.find('\n')), "sac@110: train episode 1/400");
  EXPECT_NE(text.find("sac@110: train episode 361/400\n"), std::string::npos);
  EXPECT_NE(text.find("sac@110: eval  episode 46/50\n"), std::string::npos);
}

TEST(ProgressLine, ATerminalGetsOneLineRewrittenInPlace) {
  std::ostringstream err;
  ProgressLine line(err, true);
  play_run(line);
  const std::string text = err.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1);  // the one finish() writes
  EXPECT_EQ(std::count(text.begin(), text.end(), '\r'), 4500);
  EXPECT_NE(text.find("] eval  episode 50/50 step 45"), std::string::npos);
  line.finish();  // idempotent
  const std::string after = err.str();
  EXPECT_EQ(std::count(after.begin(), after.end(), '\n'), 1);
}

TEST(ProgressLine, ARunWithoutEpisodesShowsNothing) {
  std::ostringstream err;
  {
    ProgressLine line(err, true);
    control::StatusReply idle;
    line.update(idle);
  }
  EXPECT_EQ(err.str(), "");
}

}  // namespace
}  // namespace couav::cli
