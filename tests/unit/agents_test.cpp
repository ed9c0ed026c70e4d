// Tests of the decay model, the decision encoder, and the learners' checkpoints and model
// synchronisation (small networks, a few episodes).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "couav/agents/encoder.hpp"
#include "couav/agents/learner.hpp"
#include "couav/agents/training.hpp"
#include "couav/knowledge/decay.hpp"
#include "couav/test/configs.hpp"
#include "couav/util/files.hpp"

using couav::agents::Learner;
using couav::agents::Method;

namespace {

couav::config::Config small_learning_config() {
  couav::config::Config cfg = couav::test::small_learning_config();
  cfg.rl.dqn_epsilon_decay_decisions = 500;
  return cfg;
}

std::vector<double> flatten(const std::vector<couav::agents::EpisodeResult>& results) {
  std::vector<double> out;
  for (const auto& r : results) {
    for (double v : couav::world::metric_values(r.metrics)) out.push_back(v);
    out.push_back(static_cast<double>(r.stats.updates));
    out.push_back(r.stats.critic_loss_sum);
  }
  return out;
}

}  // namespace

TEST(Decay, BeliefFollowsAlgorithmOneRecursion) {
  // I(T) = I(T-1) exp(-lambda (T - T_recent)) from I = 1 at T_recent: after d steps the product
  // is exp(-lambda (1 + 2 + ... + d)) = exp(-lambda d (d + 1) / 2). lambda 0.01, d = 3:
  // exp(-0.06) = 0.9417645.
  EXPECT_NEAR(couav::knowledge::belief(7, 10, 0.01), 0.9417645335842487, 1e-12);
  EXPECT_DOUBLE_EQ(couav::knowledge::belief(10, 10, 0.01), 1.0);
  EXPECT_DOUBLE_EQ(couav::knowledge::belief(-1, 10, 0.01), 0.0);
  double recursive = 1.0;
  for (int t = 8; t <= 10; ++t) recursive = couav::knowledge::decay_step(recursive, 0.01, t, 7);
  EXPECT_NEAR(recursive, couav::knowledge::belief(7, 10, 0.01), 1e-12);
}

TEST(Decay, ExpectedGapMatchesTheBinomialSumByHand) {
  // K = 4, p = 0.1, T0 = 2, I0 = 1, lambda = 0.5: q = 0.9^3 = 0.729,
  //   n = 0: 0.271^2                      = 0.073441
  //   n = 1: 2 * 0.729 * 0.271 * e^-0.5   = 0.2396506
  //   n = 2: 0.729^2 * e^-1               = 0.1955068
  // sum = 0.5085984.
  EXPECT_NEAR(couav::knowledge::expected_decay_gap(4, 0.1, 2, 1.0, 0.5), 0.5085983992999288, 1e-12);
  // Worst case I0 e^{-lambda T0} = e^{-5} for lambda 0.5, T0 = 10.
  EXPECT_NEAR(couav::knowledge::worst_case_decay_gap(1.0, 0.5, 10), 0.006737946999085467, 1e-15);
  // Certain contact (p = 1): q = 0, only n = 0 remains: I0.
  EXPECT_NEAR(couav::knowledge::expected_decay_gap(4, 1.0, 10, 2.0, 0.5), 2.0, 1e-12);
}

TEST(Encoder, OffersTheCheapestFeasibleTasksAndReturnOnlyWhenNoneIsLeft) {
  couav::config::Config cfg;
  cfg.rl.candidates = 5;
  couav::world::World world(cfg, {.information = couav::world::InformationMode::kGlobal});
  world.reset(3);
  const couav::agents::DecisionEncoder encoder(cfg, 5, couav::agents::FleetView::kWholeFleet);
  EXPECT_EQ(encoder.obs_dim(), couav::agents::kUavFeatures + 5 * couav::agents::kSlotFeatures);
  EXPECT_EQ(encoder.num_actions(), 6);
  const auto& obs = world.observations()[1];
  couav::world::StepClaims claims(world.scenario().num_tasks(), 4, world.options().information);
  std::vector<float> features(static_cast<std::size_t>(encoder.obs_dim()));
  std::vector<std::uint8_t> mask(6);
  std::vector<int> slots(5);
  encoder.encode(world.scenario(), world.costs(), obs, 0, claims, features, mask, slots);
  const auto& costs = world.costs();
  const couav::world::DecisionPoint depot{1, -1};
  auto cost = [&](int m) {
    return costs.flight_energy_j(costs.leg_distance_m(depot, m)) + costs.collection_energy_j(m);
  };
  double worst_offered = 0.0;
  for (int s = 0; s < 5; ++s) {
    ASSERT_GE(slots[static_cast<std::size_t>(s)], 0);
    EXPECT_EQ(mask[static_cast<std::size_t>(s)], 1);
    EXPECT_EQ(obs.masks[0][static_cast<std::size_t>(slots[static_cast<std::size_t>(s)])], 1);
    worst_offered = std::max(worst_offered, cost(slots[static_cast<std::size_t>(s)]));
    if (s > 0) {
      EXPECT_LE(cost(slots[static_cast<std::size_t>(s - 1)]),
                cost(slots[static_cast<std::size_t>(s)]));
    }
  }
  EXPECT_EQ(mask[5], 0) << "return is offered only when no task is feasible";
  for (int m = 0; m < world.scenario().num_tasks(); ++m) {
    const bool offered = std::find(slots.begin(), slots.end(), m) != slots.end();
    if (!offered && obs.masks[0][static_cast<std::size_t>(m)] != 0) {
      EXPECT_GE(cost(m), worst_offered) << "task " << m << " is cheaper than an offered one";
    }
  }
  // Tasks handed out earlier in the step are not offered again.
  for (int s = 0; s < 5; ++s) claims.claim(slots[static_cast<std::size_t>(s)], 1);
  std::vector<int> again(5);
  encoder.encode(world.scenario(), world.costs(), obs, 0, claims, features, mask, again);
  for (int s : again) EXPECT_EQ(std::find(slots.begin(), slots.end(), s), slots.end());
  // Battery features: a full battery at the depot.
  EXPECT_FLOAT_EQ(features[0], 1.0F);
  EXPECT_FLOAT_EQ(features[7], 1.0F);
}

// sharing.claim_avoid_belief: the cheapest task, claimed by another station a step ago, is not
// offered while other tasks are feasible; a claim heard long ago (belief below the threshold)
// changes nothing; and with the option off (the paper) the claimed task is offered first.
TEST(Encoder, TasksAnotherStationProbablyHoldsWaitBehindTheOthers) {
  couav::config::Config cfg;
  cfg.rl.candidates = 5;
  couav::world::World world(cfg, {.information = couav::world::InformationMode::kShared});
  world.reset(3);
  couav::world::StationObservation obs = world.observations()[1];
  obs.step = 10;  // the decision as if at step 10, so that claims can be heard before it
  couav::world::StationKnowledge known = *obs.knowledge;
  obs.knowledge = &known;
  const couav::world::StepClaims claims(world.scenario().num_tasks(), 4,
                                        world.options().information);
  auto offered = [&](const couav::config::Config& c) {
    const couav::agents::DecisionEncoder encoder(c, 5, couav::agents::FleetView::kOwnStation);
    std::vector<float> features(static_cast<std::size_t>(encoder.obs_dim()));
    std::vector<std::uint8_t> mask(6);
    std::vector<int> slots(5);
    encoder.encode(world.scenario(), world.costs(), obs, 0, claims, features, mask, slots);
    return slots;
  };
  const std::vector<int> plain = offered(cfg);
  const int cheapest = plain[0];
  ASSERT_GE(cheapest, 0);
  known.claimed_since[static_cast<std::size_t>(cheapest)] = obs.step - 1;  // heard a step ago
  couav::config::Config avoiding = cfg;
  avoiding.sharing.claim_avoid_belief = 0.5;
  const std::vector<int> avoided = offered(avoiding);
  EXPECT_EQ(std::find(avoided.begin(), avoided.end(), cheapest), avoided.end());
  EXPECT_EQ(avoided[0], plain[1]) << "the others move up a slot";
  EXPECT_EQ(offered(cfg)[0], cheapest) << "option off: offered as before";
  known.claimed_since[static_cast<std::size_t>(cheapest)] = obs.step - 5;  // belief e^-0.15
  avoiding.sharing.claim_avoid_belief = 0.9;
  EXPECT_EQ(offered(avoiding)[0], cheapest) << "a belief below the threshold changes nothing";
}

// The fleet features (slot features 16, 17) see another station's UAV at a candidate's site
// only in the whole fleet's view (the centralised methods); the own-station view and the actor's
// other features do not change. CoUAV-Pro's critic-only input sees it, trusted less the longer
// ago it was heard (Algorithm 1's belief).
TEST(Encoder, AnotherStationsUavAtACandidateReachesTheCentralActorAndTheCriticOnly) {
  using couav::agents::FleetView;
  using couav::agents::kSlotFeatures;
  using couav::agents::kUavFeatures;
  couav::config::Config cfg;
  cfg.rl.candidates = 5;
  couav::world::World world(cfg, {.information = couav::world::InformationMode::kGlobal});
  world.reset(3);
  couav::world::StationObservation obs = world.observations()[1];
  couav::world::StationKnowledge known = *obs.knowledge;
  obs.knowledge = &known;
  const couav::world::StepClaims claims(world.scenario().num_tasks(), 4,
                                        world.options().information);
  auto encode = [&](FleetView view, std::vector<int>& slots) {
    const couav::agents::DecisionEncoder encoder(cfg, 5, view);
    std::vector<float> features(static_cast<std::size_t>(encoder.obs_dim()));
    std::vector<std::uint8_t> mask(6);
    encoder.encode(world.scenario(), world.costs(), obs, 0, claims, features, mask, slots);
    return features;
  };
  auto extra = [&](const std::vector<int>& slots) {
    const couav::agents::DecisionEncoder encoder(cfg, 5, FleetView::kOwnStation);
    std::vector<float> out(static_cast<std::size_t>(encoder.critic_extra_dim()));
    encoder.encode_critic_extra(world.scenario(), obs, 0, slots, out);
    return out;
  };
  std::vector<int> slots(5);
  const auto own_before = encode(FleetView::kOwnStation, slots);
  const auto fleet_before = encode(FleetView::kWholeFleet, slots);
  const auto extra_before = extra(slots);
  const int task = slots[0];
  ASSERT_GE(task, 0);
  // Station 0's UAV 0, heard now, idle at the cheapest candidate's site.
  auto& heard = known.uavs[0];
  ASSERT_EQ(heard.heard_step, 0) << "global mode hears every UAV at every step";
  heard.state.phase = couav::world::UavPhase::kIdle;
  heard.state.last_task = task;
  heard.state.position = world.scenario().tasks[static_cast<std::size_t>(task)].position;
  const auto own_after = encode(FleetView::kOwnStation, slots);
  const auto fleet_after = encode(FleetView::kWholeFleet, slots);
  EXPECT_EQ(own_after, own_before) << "a station's own view holds only its own UAVs";
  const std::size_t margin = kUavFeatures + 16;  // slot 0's margin
  EXPECT_LT(fleet_after[margin], fleet_before[margin]);
  EXPECT_LT(fleet_after[margin], 0.0F) << "the other UAV is nearer than the decider";
  EXPECT_GT(fleet_after[margin + 1], fleet_before[margin + 1]) << "one more UAV nearer";
  for (std::size_t f = 0; f < fleet_after.size(); ++f) {
    if (f < kUavFeatures || (f - kUavFeatures) % kSlotFeatures < 16) {
      EXPECT_EQ(fleet_after[f], fleet_before[f]) << "feature " << f;
    }
  }
  // The critic's slot block: 3 per other station, then 2 per slot.
  const std::size_t critic_margin = 3 * 3;
  const auto fresh = extra(slots);
  EXPECT_LT(fresh[critic_margin], extra_before[critic_margin]);
  obs.step = 20;  // the same report, heard 20 steps ago: belief exp(-0.01 * 20 * 21 / 2) = 0.12
  const auto stale = extra(slots);
  EXPECT_GT(stale[critic_margin], fresh[critic_margin]);
  EXPECT_NEAR(stale[0], std::exp(-0.01 * 20 * 21 / 2.0), 1e-6) << "belief in station 0's news";
}

// rl.feature_scale = physical: the same physical state gives the same features whatever the
// run's battery, area and |Tk| (the configured scaling divides by the run's own maxima, so the
// features change with them).
TEST(Encoder, PhysicalScalingGivesTheSameFeaturesAcrossBatteriesAreasAndTaskCounts) {
  using couav::agents::FleetView;
  auto first_features = [](couav::config::Config cfg) {
    cfg.rl.candidates = 5;
    couav::world::World world(cfg, {.information = couav::world::InformationMode::kGlobal});
    world.reset(3);
    const couav::agents::DecisionEncoder encoder(cfg, 5, FleetView::kWholeFleet);
    std::vector<float> features(static_cast<std::size_t>(encoder.obs_dim()));
    std::vector<std::uint8_t> mask(6);
    std::vector<int> slots(5);
    const couav::world::StepClaims claims(world.scenario().num_tasks(), 4,
                                          world.options().information);
    encoder.encode(world.scenario(), world.costs(), world.observations()[0], 0, claims, features,
                   mask, slots);
    return features;
  };
  couav::config::Config base;
  couav::config::Config other = base;
  other.uav.battery_flight_j = 2.0 * base.uav.battery_flight_j;
  other.world.num_tasks = 2 * base.world.num_tasks;
  other.world.area_m = 2.0 * base.world.area_m;
  // Configured: a full battery is 1 whatever its size; the positions are shares of the area.
  const auto configured = first_features(base);
  const auto configured_other = first_features(other);
  EXPECT_FLOAT_EQ(configured[0], 1.0F);
  EXPECT_FLOAT_EQ(configured_other[0], 1.0F);
  // Physical: a battery twice Table I's is 2, a depot at the corner of an area twice as wide is
  // twice as far, and the counts are over 110 tasks, not the round's.
  base.rl.feature_scale = couav::config::FeatureScale::kPhysical;
  other.rl.feature_scale = couav::config::FeatureScale::kPhysical;
  const auto physical = first_features(base);
  const auto physical_other = first_features(other);
  EXPECT_EQ(physical, configured) << "at Table I's values the two scalings agree";
  EXPECT_FLOAT_EQ(physical_other[0], 2.0F);
  EXPECT_NEAR(physical_other[5], 2.0F * physical[5], 1e-6);
  EXPECT_NEAR(physical_other[6], 2.0F * physical[6], 1e-6);
  EXPECT_GT(physical_other[8], configured_other[8]) << "feasible tasks counted over 110";
}

class Checkpoints : public ::testing::TestWithParam<Method> {};

TEST_P(Checkpoints, TrainSaveLoadTrainEqualsTrainingStraight) {
  const auto cfg = small_learning_config();
  Learner straight(GetParam(), cfg, 5);
  const auto straight_results = couav::agents::train(straight, cfg, 0, 4);

  Learner first(GetParam(), cfg, 5);
  couav::agents::train(first, cfg, 0, 2);
  const auto path = std::filesystem::temp_directory_path() /
                    ("couav-ckpt-" + couav::agents::method_name(GetParam()) + ".bin");
  first.save(path);
  Learner resumed(GetParam(), cfg, 999);  // other init; everything comes from the file
  resumed.load(path);
  EXPECT_EQ(resumed.stats().episodes, 2U);
  const auto resumed_results = couav::agents::train(resumed, cfg, 2, 2);
  std::filesystem::remove(path);

  const std::vector<couav::agents::EpisodeResult> tail(straight_results.begin() + 2,
                                                       straight_results.end());
  ASSERT_GT(straight.stats().updates, 0U) << "the test must exercise the optimisers";
  EXPECT_EQ(flatten(tail), flatten(resumed_results));
  // The whole state: networks, buffers, RNG, counters.
  EXPECT_EQ(straight.fingerprint(), resumed.fingerprint());
}

INSTANTIATE_TEST_SUITE_P(AllMethods, Checkpoints,
                         ::testing::Values(Method::kCoUavPro, Method::kMasac, Method::kSac,
                                           Method::kDqn),
                         [](const auto& param_info) {
                           std::string name = couav::agents::method_name(param_info.param);
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

TEST(Checkpoints, CorruptTruncatedOrForeignCheckpointsAreRejectedAndChangeNothing) {
  const auto cfg = small_learning_config();
  Learner learner(Method::kSac, cfg, 1);
  couav::agents::train(learner, cfg, 0, 1);
  const std::string good = learner.checkpoint();
  std::string corrupt = good;
  corrupt[corrupt.size() / 2] = static_cast<char>(corrupt[corrupt.size() / 2] ^ 0x5A);
  Learner other(Method::kSac, cfg, 2);
  const std::uint64_t before = other.fingerprint();
  try {
    other.restore(corrupt, "corrupt.ckpt");
    FAIL() << "a corrupt checkpoint must be rejected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  EXPECT_THROW(other.restore(good.substr(0, good.size() - 10), "short.ckpt"), std::runtime_error);
  Learner dqn(Method::kDqn, cfg, 3);
  EXPECT_THROW(dqn.restore(good, "sac.ckpt"), std::runtime_error);
  EXPECT_EQ(other.fingerprint(), before) << "a rejected checkpoint changed the learner";
  other.restore(good, "good.ckpt");
  EXPECT_EQ(other.fingerprint(), learner.fingerprint());
}

// A checkpoint from a learner of another network width, sealed as a good file is (same method,
// observation and extra sizes: the header passes), is refused and changes nothing. libtorch's
// archive, used before, loaded it and left the networks in the file's shapes.
TEST(Checkpoints, ACheckpointOfAnotherNetworkWidthIsRefusedAndChangesNothing) {
  auto cfg = small_learning_config();
  auto wide_cfg = cfg;
  wide_cfg.rl.hidden_units *= 2;
  const Learner wide(Method::kSac, wide_cfg, 1);
  Learner learner(Method::kSac, cfg, 1);
  const std::uint64_t before = learner.fingerprint();
  try {
    learner.restore(wide.checkpoint(), "wide.ckpt");
    FAIL() << "a checkpoint of another width must be rejected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("wide.ckpt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("shape"), std::string::npos) << e.what();
  }
  EXPECT_EQ(learner.fingerprint(), before);
}

// The counters at the end of a checkpoint are checked before they are cast to integers: a NaN
// under a correct seal (what a forged file gives the reader) is refused, not cast (undefined
// behaviour before).
TEST(Checkpoints, ACounterThatIsNotACountIsRefusedBeforeItIsCast) {
  const auto cfg = small_learning_config();
  Learner learner(Method::kSac, cfg, 1);
  const std::string good = learner.checkpoint();
  const std::string magic = good.substr(0, 8);
  std::string payload = couav::util::unseal(magic, good, "good");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  payload.replace(payload.size() - 8 * sizeof(double), sizeof nan,
                  reinterpret_cast<const char*>(&nan), sizeof nan);
  const std::uint64_t before = learner.fingerprint();
  try {
    learner.restore(couav::util::seal(magic, payload), "forged.ckpt");
    FAIL() << "a NaN episode count must be rejected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("counter 0 is not a count"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(learner.fingerprint(), before);
}

TEST(ModelSync, AveragesTheStationsNetworksAndCountsThePayload) {
  auto cfg = small_learning_config();
  cfg.sharing.model_sync_every = 1;
  Learner learner(Method::kCoUavPro, cfg, 4);
  couav::agents::train(learner, cfg, 0, 1);
  const auto& stats = learner.stats();
  ASSERT_GT(stats.model_syncs, 0U);
  // Parameters of one station: actor 228-32-32-13 and four critics (261)-32-32-13, with the
  // observation of 12 + 12 x 18 = 228 features and the critic's 33 extra (3 per other station,
  // 2 per candidate slot):
  //   actor  228*32+32 + 32*32+32 + 32*13+13 = 7328 + 1056 + 429 = 8813
  //   critic 261*32+32 + 1056 + 429          = 8384 + 1056 + 429 = 9869, x4 = 39476
  // total 48289 floats = 193156 bytes, sent up and down by 4 stations: 8 * 193156 = 1545248.
  EXPECT_DOUBLE_EQ(stats.model_sync_bytes, static_cast<double>(stats.model_syncs) * 1545248.0);
}

TEST(Files, SealDetectsTruncationAndCorruption) {
  const std::string sealed = couav::util::seal("TESTFILE", "payload bytes");
  EXPECT_EQ(couav::util::unseal("TESTFILE", sealed, "f"), "payload bytes");
  EXPECT_THROW(couav::util::unseal("OTHERMAG", sealed, "f"), std::runtime_error);
  EXPECT_THROW(couav::util::unseal("TESTFILE", sealed.substr(0, sealed.size() - 1), "f"),
               std::runtime_error);
  std::string flipped = sealed;
  flipped[18] = 'X';
  EXPECT_THROW(couav::util::unseal("TESTFILE", flipped, "f"), std::runtime_error);
  const auto path = std::filesystem::temp_directory_path() / "couav-atomic-test.txt";
  couav::util::write_file_atomically(path, "first");
  couav::util::write_file_atomically(path, "second");
  EXPECT_EQ(couav::util::read_file(path), "second");
  std::filesystem::remove(path);
}

// A station agent runs a learner of its own station only. Four of them, fed the same
// observations, must act and learn exactly as one learner of all four stations: this is what
// makes the distributed run reproduce the in-process one.
TEST(StationLearners, FourSingleStationLearnersEqualOneLearnerOfAllStations) {
  const auto cfg = small_learning_config();
  for (const Method method : {Method::kMasac, Method::kCoUavPro}) {
    Learner all(method, cfg, 21);
    std::vector<std::unique_ptr<Learner>> single;
    for (int s = 0; s < 4; ++s) single.push_back(std::make_unique<Learner>(method, cfg, 21, s));
    EXPECT_EQ(single[2]->station(), 2);
    couav::world::World world(cfg, {.information = all.information()});
    for (int episode = 0; episode < 2; ++episode) {
      world.reset(couav::agents::training_seed(3, episode));
      all.begin_round(world, 0);
      for (auto& s : single) s->begin_round(world.scenario().num_uavs());
      std::vector<couav::world::Action> expected;
      std::vector<couav::world::Action> got;
      while (!world.done()) {
        expected.clear();
        got.clear();
        all.act(world, expected);
        for (auto& s : single) s->act(world.scenario(), world.costs(), world.observations(), got);
        ASSERT_EQ(got.size(), expected.size());
        for (std::size_t i = 0; i < got.size(); ++i) {
          ASSERT_EQ(got[i].uav, expected[i].uav);
          ASSERT_EQ(got[i].choice, expected[i].choice) << "UAV " << got[i].uav;
        }
        const auto result = world.step(expected);
        all.after_step(world, result);
        for (auto& s : single) s->after_step(result);
      }
    }
    std::uint64_t updates = 0;
    for (const auto& s : single) updates += s->stats().updates;
    EXPECT_GT(updates, 0U);
    EXPECT_EQ(updates, all.stats().updates);
  }
}

TEST(StationLearners, CentralisedMethodsAndModelSyncAreRejectedForOneStation) {
  auto cfg = small_learning_config();
  EXPECT_THROW(Learner(Method::kSac, cfg, 1, 0), std::invalid_argument);
  EXPECT_THROW(Learner(Method::kMasac, cfg, 1, 4), std::invalid_argument);
  cfg.sharing.model_sync_every = 1;
  try {
    Learner(Method::kCoUavPro, cfg, 1, 0);
    ADD_FAILURE() << "model sync accepted for a single station";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sharing.model_sync_every"), std::string::npos);
  }
}
