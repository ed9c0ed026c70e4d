// Replays (docs/RELIABILITY.md) without middleware: an episode played again from its start as
// its next attempt, the station agents taking their learners back to its start, gives the
// rounds of the undisturbed run; an agent taken up after a restart joins any later round of its
// run; a round cut off does not stop the next run; the durable records refuse bad input naming
// the field.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "couav/agents/learner.hpp"
#include "couav/agents/training.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/lockstep_cores.hpp"
#include "couav/fleet_sim/run_record.hpp"
#include "couav/station_agent/resume_record.hpp"
#include "couav/station_agent/station_agent.hpp"
#include "couav/test/configs.hpp"
#include "couav/util/record_file.hpp"

using couav::fleet_sim::FleetSim;
using couav::fleet_sim::observation_of;
using couav::fleet_sim::Phase;
using couav::fleet_sim::RunSpec;
using couav::station_agent::StationAgent;

namespace {

couav::config::Config small_config() { return couav::test::small_run_config(13); }

RunSpec spec_of(const std::string& run_id) {
  RunSpec s;
  s.run_id = run_id;
  s.method = "masac";
  s.seed = 13;
  s.train_episodes = 3;
  s.eval_episodes = 1;
  return s;
}

// The run played in lockstep with the four stations (no link traffic: masac); at training
// episode 1, step `lost_at` (-1: never), the episode is abandoned and played again.
std::vector<std::vector<std::pair<std::string, double>>> play(int lost_at, bool keep_starts) {
  const auto cfg = small_config();
  FleetSim sim(cfg, spec_of("r"));
  std::vector<std::unique_ptr<StationAgent>> agents;
  for (int p : sim.participants()) {
    agents.push_back(std::make_unique<StationAgent>(cfg, "masac", p, cfg.seed));
    agents.back()->keep_round_starts(keep_starts);
  }
  auto observe = [&](bool submit) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const int p = sim.participants()[i];
      const auto actions = agents[i]->on_observation(observation_of(sim, p));
      if (submit) sim.submit(p, actions);
    }
  };
  std::vector<std::vector<std::pair<std::string, double>>> rounds;
  while (!sim.finished()) {
    sim.begin_episode();
    sim.deliver({}, 0, 0.0, 0.0, 0);
    while (!sim.episode_done()) {
      if (sim.phase() == Phase::kTrain && sim.episode() == 1 && sim.attempt() == 0 &&
          sim.step() == lost_at) {
        sim.replay_episode();  // a participant lost here: the episode from its start again
        sim.deliver({}, 0, 0.0, 0.0, 0);
      }
      observe(true);
      sim.advance();
      sim.deliver({}, 0, 0.0, 0.0, 0);
    }
    observe(false);
    rounds.push_back(sim.episode_metrics());
  }
  return rounds;
}

couav::station_agent::ObservationData first_observation(const std::string& run_id, int episode,
                                                        std::uint32_t attempt) {
  const auto cfg = small_config();
  RunSpec s = spec_of(run_id);
  FleetSim sim(cfg, s);
  sim.resume_at(Phase::kTrain, episode, attempt);
  return observation_of(sim, 0);
}

}  // namespace

TEST(Replays, AnEpisodePlayedAgainFromItsStartGivesTheRoundsOfTheUndisturbedRun) {
  const auto undisturbed = play(-1, true);
  EXPECT_EQ(play(7, true), undisturbed);
  // Without the round's start kept, the later attempt is refused naming it.
  try {
    (void)play(7, false);
    ADD_FAILURE() << "a replay was taken without the round's start";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("observation.attempt 1"), std::string::npos) << e.what();
  }
}

TEST(Replays, ARoundCutOffDoesNotStopTheNextRunOfAnAgentThatKeepsRoundStarts) {
  const auto cfg = small_config();
  FleetSim sim(cfg, spec_of("cut"));
  StationAgent agent(cfg, "masac", 0, cfg.seed);
  agent.keep_round_starts(true);
  sim.begin_episode();
  for (int step = 0; step < 3; ++step) {  // steps 0..2, then the run is stopped
    std::vector<couav::world::Action> mine = agent.on_observation(observation_of(sim, 0));
    sim.submit(0, mine);
    for (int p = 1; p < 4; ++p) sim.miss(p);
    sim.advance();
  }
  EXPECT_NO_THROW((void)agent.on_observation(first_observation("next", 0, 0)));
}

TEST(Replays, AnAgentTakenUpAfterARestartJoinsAnyLaterRoundOfItsRunOnly) {
  const auto cfg = small_config();
  StationAgent resumed(cfg, "masac", 0, cfg.seed);
  resumed.resume_after({"r", true, 0});
  EXPECT_NO_THROW((void)resumed.on_observation(first_observation("r", 2, 1)));
  StationAgent fresh(cfg, "masac", 0, cfg.seed);
  EXPECT_THROW((void)fresh.on_observation(first_observation("r", 2, 1)), std::invalid_argument);
  StationAgent other(cfg, "masac", 0, cfg.seed);
  other.resume_after({"r", true, 2});
  EXPECT_THROW((void)other.on_observation(first_observation("r", 1, 0)), std::invalid_argument);
}

TEST(Records, RunAndResumeRecordsRoundTripAndRefuseBadFieldsByName) {
  couav::fleet_sim::RunRecord run{.run_id = "r-1",
                                  .request = std::string("\x00\x01\xff", 3),
                                  .config_fingerprint = 0xfedcba9876543210ULL,
                                  .phase = Phase::kEval,
                                  .episode = 3,
                                  .attempt = 2,
                                  .next_event = 17,
                                  .finished = false};
  const std::string text = couav::fleet_sim::to_text(run);
  EXPECT_EQ(couav::fleet_sim::parse_run_record(text, "f"), run);
  couav::station_agent::ResumeRecord resume{.run_id = "r-1",
                                            .training = true,
                                            .episode = 4,
                                            .episodes_trained = 5,
                                            .config_fingerprint = 0xfedcba9876543210ULL,
                                            .checkpoint_slot = 1};
  EXPECT_EQ(couav::station_agent::parse_resume_record(couav::station_agent::to_text(resume), "f"),
            resume);
  auto refusal = [](const std::string& bad) {
    try {
      (void)couav::fleet_sim::parse_run_record(bad, "run.record");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto spoil = [&](const std::string& from, const std::string& to) {
    std::string bad = text;
    bad.replace(bad.find(from), from.size(), to);
    return refusal(bad);
  };
  EXPECT_NE(spoil("couav-run 1", "couav-run 2").find("first line"), std::string::npos);
  EXPECT_NE(spoil("run_id r-1", "run_id r*1").find("run_id"), std::string::npos);
  EXPECT_NE(spoil("request 0001ff", "request 0001f").find("request"), std::string::npos);
  EXPECT_NE(spoil("request 0001ff", "request 0001fg").find("request"), std::string::npos);
  EXPECT_NE(spoil("phase 1", "phase 2").find("phase"), std::string::npos);
  EXPECT_NE(spoil("episode 3", "episode -3").find("episode"), std::string::npos);
  EXPECT_NE(spoil("attempt 2", "attempt x").find("attempt"), std::string::npos);
  EXPECT_NE(spoil("finished 0", "finished 0\nfinished 1").find("once"), std::string::npos);
  EXPECT_NE(spoil("finished 0", "extra 1").find("no finished"), std::string::npos);
  EXPECT_NE(refusal(text + "more 1\n").find("fields"), std::string::npos);
  EXPECT_NE(refusal(std::string(70000, 'x')).find("bytes"), std::string::npos);
}

// A station's checkpoint alternates between two files, and its record names the one it goes
// with: a record that cannot follow its checkpoint (a disk full between the two writes) leaves
// the pair kept before whole (docs/RELIABILITY.md, "A full disk").
TEST(Records, TheCheckpointAlternatesBetweenTwoSlotsAndTheRecordNamesItsOwn) {
  namespace sa = couav::station_agent;
  EXPECT_EQ(sa::next_checkpoint_slot(std::nullopt), 0);
  EXPECT_EQ(sa::next_checkpoint_slot(0), 1);
  EXPECT_EQ(sa::next_checkpoint_slot(1), 0);
  EXPECT_EQ(sa::checkpoint_file("/d/s.ckpt", 0), std::filesystem::path("/d/s.ckpt"));
  EXPECT_EQ(sa::checkpoint_file("/d/s.ckpt", 1), std::filesystem::path("/d/s.ckpt.1"));
  const sa::ResumeRecord r{.run_id = "r", .checkpoint_slot = 1};
  std::string text = sa::to_text(r);
  EXPECT_NE(text.find("checkpoint_slot 1"), std::string::npos) << text;
  // A slot that is neither file is refused by name.
  std::string bad = text;
  bad.replace(bad.find("checkpoint_slot 1"), 17, "checkpoint_slot 2");
  try {
    (void)sa::parse_resume_record(bad, "s.ckpt.round");
    ADD_FAILURE() << "a slot of 2 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint_slot"), std::string::npos) << e.what();
  }
  // A record of the format before slots goes with the one checkpoint file it had.
  std::string before = text;
  before.replace(before.find("couav-resume 2"), 14, "couav-resume 1");
  before.erase(before.find("checkpoint_slot 1\n"), 18);
  const sa::ResumeRecord old = sa::parse_resume_record(before, "s.ckpt.round");
  EXPECT_EQ(old.checkpoint_slot, 0);
  EXPECT_EQ(old.run_id, "r");
}

// Both forms of a round start (the buffers as fill levels while a round fits in them, the whole
// checkpoint once it does not) take the learner back to exactly what it was.
TEST(Replays, ALearnerRewoundToItsRoundStartIsTheLearnerItWas) {
  for (const int capacity : {100000, 2000}) {
    auto cfg = small_config();
    cfg.rl.replay_capacity = capacity;
    couav::agents::Learner learner(couav::agents::Method::kMasac, cfg, 3);
    couav::agents::train(learner, cfg, 0, 2);
    const std::uint64_t before = learner.fingerprint();
    const std::string start = learner.round_start();
    EXPECT_EQ(start.front(), capacity == 100000 ? 'F' : 'C') << capacity;
    couav::agents::train(learner, cfg, 2, 1);
    ASSERT_NE(learner.fingerprint(), before);
    learner.rewind(start);
    EXPECT_EQ(learner.fingerprint(), before) << capacity;
  }
}
