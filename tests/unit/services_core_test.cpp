// The services' cores without middleware: the fleet simulator, the station agents and an ideal
// satellite link played in lockstep in one thread must give exactly the rounds of the
// in-process training loop (couav::agents::train / evaluate); silent stations are counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "couav/agents/training.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/lockstep_cores.hpp"
#include "couav/methods/methods.hpp"
#include "couav/msg/couav.h"
#include "couav/station_agent/station_agent.hpp"
#include "couav/test/configs.hpp"

using couav::fleet_sim::FleetSim;
using couav::fleet_sim::global_observation_of;
using couav::fleet_sim::observation_of;
using couav::fleet_sim::RunSpec;
using couav::station_agent::StationAgent;

namespace {

// The default world (110 tasks) with small learners.
couav::config::Config small_config() {
  couav::config::Config cfg = couav::test::small_learning_config();
  cfg.seed = 11;
  cfg.sharing.sync_interval_steps = 5;
  return cfg;
}

// The ideal link: every uplink reaches every other station at the step it was sent.
void ideal_link(FleetSim& sim) {
  std::vector<couav::world::NewsDelivery> deliveries;
  double bytes = 0.0;
  const auto news = sim.uplinks();
  for (const auto& n : news) {
    bytes += n.payload_bytes;
    for (int to = 0; to < 4; ++to) {
      if (to != n.from_station) deliveries.push_back({to, n});
    }
  }
  // 4 uplinks and 12 downlink copies, as the world counts a sync.
  const int copies = static_cast<int>(news.size() + deliveries.size());
  sim.deliver(
      deliveries, copies,
      bytes + static_cast<double>(deliveries.size()) * (news.empty() ? 0.0 : news[0].payload_bytes),
      0.0, 0);
}

struct Played {
  std::vector<std::vector<double>> rounds;  // world metric values per episode
  int missed_decisions = 0;
};

// Plays the run in lockstep; `silent` is a station that never answers (-2: none); `link` is
// the satellite exchange of each step.
Played play(const couav::config::Config& cfg, const RunSpec& spec, int silent = -2,
            const std::function<void(FleetSim&)>& link = ideal_link) {
  FleetSim sim(cfg, spec);
  std::vector<std::unique_ptr<StationAgent>> agents;
  for (int p : sim.participants()) {
    agents.push_back(std::make_unique<StationAgent>(cfg, spec.method, p, cfg.seed));
  }
  Played played;
  auto send_observations = [&](bool collect) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const int p = sim.participants()[i];
      if (p == silent) continue;
      std::vector<couav::world::Action> actions;
      if (sim.centralised()) {
        actions = agents[i]->on_global_observation(global_observation_of(sim));
      } else {
        actions = agents[i]->on_observation(observation_of(sim, p));
      }
      if (collect) sim.submit(p, actions);
    }
  };
  while (!sim.finished()) {
    sim.begin_episode();
    link(sim);
    while (!sim.episode_done()) {
      send_observations(true);
      if (silent >= 0) sim.miss(silent);
      sim.advance();
      link(sim);
    }
    send_observations(false);  // the final observation: rewards of the last step, done
    std::vector<double> values;
    for (const auto& [name, value] : sim.episode_metrics()) {
      if (name == "missed_decisions") played.missed_decisions += static_cast<int>(value);
      const auto world_names = couav::world::metric_names();
      if (std::find(world_names.begin(), world_names.end(), name) != world_names.end()) {
        values.push_back(value);
      }
    }
    played.rounds.push_back(values);
  }
  return played;
}

std::vector<std::vector<double>> in_process(const couav::config::Config& cfg,
                                            const std::string& method, int train, int eval) {
  auto policy = couav::methods::make_policy(method, cfg, cfg.seed);
  std::vector<std::vector<double>> rounds;
  if (auto* learner = couav::methods::as_learner(*policy)) {
    for (const auto& r : couav::agents::train(*learner, cfg, 0, train)) {
      rounds.push_back(couav::world::metric_values(r.metrics));
    }
  }
  for (const auto& m : couav::agents::evaluate(*policy, cfg, eval)) {
    rounds.push_back(couav::world::metric_values(m));
  }
  return rounds;
}

}  // namespace

class LockstepCores : public ::testing::TestWithParam<std::string> {};

TEST_P(LockstepCores, ReproduceTheInProcessLoopExactly) {
  const auto cfg = small_config();
  const std::string method = GetParam();
  const bool learns = couav::methods::method_info(method).learns;
  const RunSpec spec{"t", method, learns ? 2 : 0, 2, cfg.seed};
  const Played played = play(cfg, spec);
  const auto expected = in_process(cfg, method, learns ? 2 : 0, 2);
  ASSERT_EQ(played.rounds.size(), expected.size());
  for (std::size_t r = 0; r < expected.size(); ++r) {
    EXPECT_EQ(played.rounds[r], expected[r]) << method << " round " << r;
  }
  EXPECT_EQ(played.missed_decisions, 0);
}

INSTANTIATE_TEST_SUITE_P(Methods, LockstepCores,
                         ::testing::Values("couav-pro", "masac", "sac", "dqn", "ga", "rnd",
                                           "greedy", "alns"),
                         [](const auto& test) {
                           std::string n = test.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

// fleet_sim's node skips the link exchange while the link is idle and there is nothing to send
// (FleetSim::link_exchange_needed). Over a delayed, jittered and lossy link, whose copies arrive
// one or more steps after they were sent, that must give exactly the rounds of asking the link
// at every step, as the middleware-free reference (and the lockstep benchmark) do.
TEST(LockstepCores, SkippingTheIdleLinkGivesTheRoundsOfAskingItEveryStep) {
  auto cfg = small_config();
  cfg.satellite.profile = couav::config::SatelliteProfile::kGeo;
  cfg.satellite.downlink.jitter_s = 25.0;  // copies spread over up to 3 steps of 10 s
  cfg.satellite.uplink.loss_model = couav::config::LossModel::kRandom;
  cfg.satellite.uplink.loss_probability = 0.3;
  const RunSpec spec{"t", "couav-pro", 2, 1, cfg.seed};

  couav::fleet_sim::LockstepLink every_step(cfg);
  const Played asked = play(cfg, spec, -2, [&](FleetSim& sim) { every_step.exchange(sim); });

  couav::fleet_sim::LockstepLink when_needed(cfg);
  bool idle = false;
  int exchanged = 0;
  int skipped = 0;
  const Played skipping = play(cfg, spec, -2, [&](FleetSim& sim) {
    if (!sim.link_exchange_needed(idle)) {
      sim.deliver({}, 0, 0.0, 0.0, 0);
      ++skipped;
      return;
    }
    ++exchanged;
    idle = when_needed.exchange(sim);
  });

  ASSERT_EQ(skipping.rounds.size(), asked.rounds.size());
  for (std::size_t r = 0; r < asked.rounds.size(); ++r) {
    EXPECT_EQ(skipping.rounds[r], asked.rounds[r]) << "round " << r;
  }
  // The case is not trivial: steps were skipped (52 of 270 here: with this jitter copies are in
  // flight most of the time), copies were delivered steps after they were sent and some were
  // lost, and the link changed the rounds against the ideal one.
  EXPECT_GE(skipped, 20);
  const auto& stats = when_needed.link().stats();
  EXPECT_GT(stats.end_to_end.delivered, 0U);
  EXPECT_GT(stats.end_to_end.lost(), 0U);
  EXPECT_GT(stats.end_to_end.latency.max_s, cfg.world.dt_s);  // a copy a step or more late
  EXPECT_EQ(stats.end_to_end.delivered, every_step.link().stats().end_to_end.delivered);
  EXPECT_NE(play(cfg, spec).rounds, asked.rounds);
}

TEST(LockstepCores, ASilentStationIsCountedAndItsUavsGoHome) {
  const auto cfg = small_config();
  const Played played = play(cfg, RunSpec{"t", "masac", 0, 1, cfg.seed}, /*silent=*/2);
  ASSERT_EQ(played.rounds.size(), 1U);
  // At step 0 all four UAVs of station 2 decide; sent home from the depot they never fly.
  EXPECT_EQ(played.missed_decisions, 4);
}

TEST(LockstepCores, ActionsThatAreNotTheParticipantsAreRejectedByField) {
  const auto cfg = small_config();
  FleetSim sim(cfg, RunSpec{"t", "masac", 0, 1, cfg.seed});
  sim.begin_episode();
  const std::vector<couav::world::Action> foreign = {{5, 0}};  // UAV 5 is station 1's
  try {
    sim.submit(0, foreign);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("actions[0].uav 5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(sim.has_submitted(0));
  EXPECT_THROW(sim.submit(7, foreign), std::invalid_argument);
  EXPECT_THROW(StationAgent(cfg, "sac", 0, 1), std::invalid_argument);
  EXPECT_THROW(StationAgent(cfg, "masac", couav::station_agent::kCentral, 1),
               std::invalid_argument);
}

// Found by the fleet_samples fuzz target: a station's Actions with a choice its mask forbids (or
// a task given to two of its UAVs) passed submit(), and advance() then threw from World::step,
// which had already applied the actions before it: the run failed. Now submit() refuses it by
// field, nothing is kept, and the step still advances.
TEST(LockstepCores, ActionsTheWorldWouldRefuseAreRefusedAtSubmitAndTheStepGoesOn) {
  auto cfg = small_config();
  cfg.uav.battery_flight_j = 25e3;  // too little for the far tasks: they are masked at step 0
  FleetSim sim(cfg, RunSpec{"t", "masac", 0, 1, cfg.seed});
  sim.begin_episode();
  const auto& obs = *sim.view(0).observation;
  ASSERT_GE(obs.deciding_uavs.size(), 2U);
  int masked = -1;
  int open = -1;
  for (int m = 0; m < sim.world().return_action(); ++m) {
    (obs.masks[0][static_cast<std::size_t>(m)] == 0 ? masked : open) = m;
  }
  ASSERT_GE(open, 0);
  ASSERT_GE(masked, 0);
  std::vector<couav::world::Action> actions;
  for (const int uav : obs.deciding_uavs) actions.push_back({uav, sim.world().return_action()});
  actions[0].choice = masked;
  try {
    sim.submit(0, actions);
    ADD_FAILURE() << "a masked choice was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is masked"), std::string::npos) << e.what();
  }
  actions[0].choice = open;
  actions[1].choice = open;  // two UAVs of one station, one task
  try {
    sim.submit(0, actions);
    ADD_FAILURE() << "one task for two UAVs of a station was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("in one step"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(sim.has_submitted(0));
  for (int p : sim.participants()) sim.miss(p);
  EXPECT_NO_THROW((void)sim.advance());
  EXPECT_EQ(sim.step(), 1);
}

// The measured decay gap of §V-C against the binomial formula where both are known by hand:
// with no encounter possible (a U2U minimum rate no link reaches) every station goes a whole
// sync interval of T0 = 5 steps without news, so each interval contributes exp(-0.01 * 5) =
// 0.9512294; and with p = 0 the formula keeps only its n = T0 term, the same value.
TEST(LockstepCores, MeasuredDecayGapMatchesTheFormulaWithoutEncounters) {
  auto cfg = small_config();
  cfg.comm.u2u_min_rate_bps = 1e15;
  FleetSim sim(cfg, RunSpec{"t", "masac", 0, 1, cfg.seed});
  std::vector<std::unique_ptr<StationAgent>> agents;
  for (int p : sim.participants()) {
    agents.push_back(std::make_unique<StationAgent>(cfg, "masac", p, cfg.seed));
  }
  sim.begin_episode();
  while (!sim.episode_done()) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const int p = sim.participants()[i];
      sim.submit(p, agents[i]->on_observation(observation_of(sim, p)));
    }
    sim.advance();
  }
  ASSERT_GE(sim.step(), 10);  // UAVs flew for at least two sync intervals
  EXPECT_FALSE(sim.world().stations_in_contact(0, 1));
  std::map<std::string, double> m;
  for (const auto& [name, value] : sim.episode_metrics()) m[name] = value;
  EXPECT_LE(sim.episode_metrics().size(), couav::msg::kMaxMetrics);  // fits an EpisodeMetrics
  EXPECT_EQ(m.at("encounters"), 0.0);
  EXPECT_EQ(m.at("contact_probability"), 0.0);
  EXPECT_NEAR(m.at("decay_gap_measured"), 0.951229424500714, 1e-12);
  EXPECT_NEAR(m.at("decay_gap_expected"), 0.951229424500714, 1e-12);
}

// With the default U2U range, UAVs of different stations meet: the contact probability the
// formula takes is positive, and the measured gap is between exp(-lambda T0) and 1.
TEST(LockstepCores, EncountersGiveAPositiveContactProbability) {
  const auto cfg = small_config();
  FleetSim sim(cfg, RunSpec{"t", "masac", 0, 1, cfg.seed});
  std::vector<std::unique_ptr<StationAgent>> agents;
  for (int p : sim.participants()) {
    agents.push_back(std::make_unique<StationAgent>(cfg, "masac", p, cfg.seed));
  }
  sim.begin_episode();
  while (!sim.episode_done()) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      const int p = sim.participants()[i];
      sim.submit(p, agents[i]->on_observation(observation_of(sim, p)));
    }
    sim.advance();
  }
  std::map<std::string, double> m;
  for (const auto& [name, value] : sim.episode_metrics()) m[name] = value;
  ASSERT_GT(m.at("encounters"), 0.0);
  EXPECT_GT(m.at("contact_probability"), 0.0);
  EXPECT_GT(m.at("decay_gap_measured"), std::exp(-0.01 * 5) - 1e-12);
  EXPECT_LE(m.at("decay_gap_measured"), 1.0);
}

namespace {

// A run's evaluation scenarios follow its eval_seed, not its training seed: an experiment that
// trains with seeds 1..N evaluates all of them on the same held-out scenarios. Played by a
// deterministic planner, the scenario is all that sets a round's metrics.
TEST(LockstepCores, EvaluationScenariosFollowTheEvalSeedNotTheTrainingSeed) {
  const couav::config::Config cfg = small_config();  // seed 11
  const Played own = play(cfg, RunSpec{"own", "greedy", 0, 3, cfg.seed});
  const Played held_out = play(cfg, RunSpec{"held-out", "greedy", 0, 3, 5, cfg.seed});
  const Played without = play(cfg, RunSpec{"without", "greedy", 0, 3, 5});
  ASSERT_EQ(own.rounds.size(), 3U);
  EXPECT_EQ(held_out.rounds, own.rounds) << "run seed 5 with eval_seed 11: seed 11's scenarios";
  ASSERT_EQ(without.rounds.size(), 3U);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_NE(without.rounds[r], own.rounds[r]) << "eval_seed 0 is the run's seed 5, round " << r;
  }
}

}  // namespace

namespace {

// A malformed Observation (as a participant that is not part of the run could publish) is
// rejected with the field named, and the agent still answers the next valid one: an
// out-of-range UAV id used to index past the reward array (SIGSEGV in station_agent).
TEST(LockstepCores, MalformedObservationsAreRejectedByFieldAndChangeNothing) {
  const couav::config::Config cfg = small_config();
  FleetSim sim(cfg, RunSpec{"bad", "masac", 0, 1, cfg.seed});
  sim.begin_episode();
  StationAgent agent(cfg, "masac", 2, cfg.seed);
  const auto good = observation_of(sim, 2);
  struct Case {
    const char* field;
    std::function<void(couav::station_agent::ObservationData&)> spoil;
  };
  const std::vector<Case> cases = {
      {"observation.uavs[0].id", [](auto& o) { o.uavs[0].id = 1000000; }},
      {"observation.uavs[1].id", [](auto& o) { o.uavs[1].id = -3; }},
      {"observation.uavs[0].id", [](auto& o) { o.uavs[0].station = 0; }},
      {"observation.uavs[2]: a UAV with a value that is not finite",
       [](auto& o) { o.uavs[2].battery_flight_j = std::nan(""); }},
      // Found by the station_samples fuzz target: finite, but the encoder's features overflowed
      // and the actor's logits were NaN (the learner then failed the run as diverged).
      {"observation.uavs[0]: a UAV with a value that is not finite or beyond any of the model",
       [](auto& o) { o.uavs[0].flight_energy_j = 1e300; }},
      {"observation.uavs[1]: a UAV at a position outside the area",
       [](auto& o) {
         o.uavs[1].position = {1e6, 0.0, 50.0};
       }},
      {"observation.uav_rewards[1]",
       [](auto& o) { o.previous_rewards[1] = std::numeric_limits<double>::infinity(); }},
      {"observation.deciding_uavs[0]", [](auto& o) { o.deciding_uavs[0] = 0; }},
      {"observation.station", [](auto& o) { o.station = 1; }},
      // Reports of other stations' UAVs: of another station, distinct, heard by now, a state.
      {"observation.heard_uavs[0] (UAV 8 of station 2) is not a UAV of another station",
       [](auto& o) {
         o.heard = {{0, o.uavs[0]}};
       }},
      {"observation.heard_uavs[1] reports UAV 1 twice",
       [&](auto& o) {
         o.heard = {{0, sim.world().uavs()[1]}, {0, sim.world().uavs()[1]}};
       }},
      {"observation.heard_uavs[0] heard at step 5",
       [&](auto& o) {
         o.heard = {{5, sim.world().uavs()[1]}};
       }},
      {"observation.heard_uavs[0] is a UAV with a task index out of",
       [&](auto& o) {
         o.heard = {{0, sim.world().uavs()[1]}};
         o.heard[0].state.target_task = 100000;
       }},
  };
  for (const auto& c : cases) {
    auto bad = good;
    c.spoil(bad);
    try {
      (void)agent.on_observation(bad);
      ADD_FAILURE() << c.field << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
  const auto actions = agent.on_observation(good);
  EXPECT_EQ(actions.size(), good.deciding_uavs.size());
}

}  // namespace

namespace {

using ObservationSpoil = std::function<void(couav::station_agent::ObservationData&)>;
using GlobalSpoil = std::function<void(couav::station_agent::GlobalObservationData&)>;

// Each spoiled copy of `good` is refused with the field named; `agent` then answers `good` as a
// twin that never saw them does (nothing of a refused observation was kept).
template <class Data, class Answer>
void expect_refused_then_unchanged(
    const std::vector<std::pair<const char*, std::function<void(Data&)>>>& cases, const Data& good,
    const Answer& answer, StationAgent& agent, StationAgent& twin) {
  for (const auto& [field, spoil] : cases) {
    Data bad = good;
    spoil(bad);
    try {
      (void)answer(agent, bad);
      ADD_FAILURE() << field << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  const auto got = answer(agent, good);
  const auto expected = answer(twin, good);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].uav, expected[i].uav) << i;
    EXPECT_EQ(got[i].choice, expected[i].choice) << i;
  }
}

// An observation that does not follow the run's clock (a skipped or replayed step, an episode
// that begins while one is in progress or out of order, another run's step or episode that is
// not its first), or one of a new run that is malformed, is refused and changes nothing: the
// round in progress goes on (it used to begin another round, or give up the current one, first).
TEST(LockstepCores, ObservationsOffTheRunsClockAreRefusedAndChangeNothing) {
  const couav::config::Config cfg = small_config();
  FleetSim sim(cfg, RunSpec{"clock", "masac", 2, 1, cfg.seed});
  sim.begin_episode();
  StationAgent agent(cfg, "masac", 2, cfg.seed);
  StationAgent twin(cfg, "masac", 2, cfg.seed);
  sim.submit(2, agent.on_observation(observation_of(sim, 2)));
  (void)twin.on_observation(observation_of(sim, 2));
  for (int p : {0, 1, 3}) sim.miss(p);
  sim.advance();
  const int tasks = cfg.world.num_tasks;
  const std::vector<std::pair<const char*, ObservationSpoil>> cases = {
      {"observation.step 3 does not follow step 0", [](auto& o) { o.step = 3; }},
      {"observation.step 0 does not follow step 0", [](auto& o) { o.step = 0; }},
      {"observation.episode: training episode 1 begins while training episode 0",
       [](auto& o) { o.step = 0, o.episode = 1; }},
      {"observation.step 4 of training episode 0, which this agent has not seen begin",
       [](auto& o) { o.run_id = "another-run", o.step = 4; }},
      {"observation.uavs[2]: a UAV with a value that is not finite",
       [](auto& o) { o.run_id = "another-run", o.step = 0, o.uavs[2].remaining = std::nan(""); }},
      {"observation.episode: training episode 3 of a run this agent has not seen begin",
       [](auto& o) { o.run_id = "another-run", o.step = 0, o.episode = 3; }},
      {"observation.uavs[0]: a UAV with a task index out of [-1, ",
       [tasks](auto& o) { o.uavs[0].target_task = tasks; }},
      {"observation.uavs[1]: a UAV with a task index out of [-1, ",
       [](auto& o) { o.uavs[1].last_task = -2; }},
      {"observation.claimed_since[3] 99", [](auto& o) { o.knowledge.claimed_since[3] = 99; }},
      {"observation.time_s", [](auto& o) { o.time_s = std::numeric_limits<double>::infinity(); }},
  };
  auto answer = [](StationAgent& a, const couav::station_agent::ObservationData& o) {
    return a.on_observation(o);
  };
  expect_refused_then_unchanged(cases, observation_of(sim, 2), answer, agent, twin);
}

// The central agent's replica is not reset or overwritten by a refused global observation: a
// world_state of another step, rewards that are not finite or not one per UAV, another run's
// malformed first step; its next answer is the twin's.
TEST(LockstepCores, GlobalObservationsOffTheRunsClockAreRefusedAndChangeNothing) {
  const couav::config::Config cfg = small_config();
  FleetSim sim(cfg, RunSpec{"clock", "greedy", 0, 2, cfg.seed});
  sim.begin_episode();
  const int central = couav::station_agent::kCentral;
  StationAgent agent(cfg, "greedy", central, cfg.seed);
  StationAgent twin(cfg, "greedy", central, cfg.seed);
  const auto first = global_observation_of(sim);
  sim.submit(central, agent.on_global_observation(first));
  (void)twin.on_global_observation(first);
  sim.advance();
  const std::vector<std::pair<const char*, GlobalSpoil>> cases = {
      {"global_observation.world_state is of step 0, the observation of step 1",
       [&first](auto& g) { g.world_state = first.world_state; }},
      {"global_observation.previous_rewards[3] is not finite",
       [](auto& g) { g.previous_rewards[3] = std::nan(""); }},
      {"global_observation.previous_rewards has 17 entries",
       [](auto& g) { g.previous_rewards.push_back(0.0); }},
      {"global_observation.world_state",
       [](auto& g) { g.run_id = "another-run", g.step = 0, g.world_state.resize(12); }},
      {"global_observation.episode: evaluation episode 5 begins while",
       [](auto& g) { g.step = 0, g.episode = 5; }},
  };
  auto answer = [](StationAgent& a, const couav::station_agent::GlobalObservationData& g) {
    return a.on_global_observation(g);
  };
  expect_refused_then_unchanged(cases, global_observation_of(sim), answer, agent, twin);
}

}  // namespace
