// Tests of the learning pieces on tiny inputs against values computed by hand from the paper's
// §V-C equations (Eq. target, Eq. loss, Eq. actor loss) and Christodoulou 2019's temperature
// loss; the DQN target; the soft update; masking; the replay buffer; checkpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include "adam.hpp"
#include "couav/rl/agents.hpp"
#include "couav/rl/losses.hpp"

namespace rl = couav::rl;

namespace {

torch::Tensor t(std::initializer_list<float> values) {
  return torch::tensor(std::vector<float>(values));
}

torch::Tensor row(std::initializer_list<float> values) {
  return torch::tensor(std::vector<float>(values)).unsqueeze(0);
}

torch::Tensor mask_row(std::initializer_list<bool> values) {
  std::vector<std::uint8_t> bytes;
  for (bool v : values) bytes.push_back(v ? 1 : 0);
  return torch::tensor(bytes).to(torch::kBool).unsqueeze(0);
}

couav::config::RlParams small_params() {
  couav::config::RlParams p;
  p.hidden_units = 16;
  return p;
}

rl::Batch random_batch(int size, int obs_dim, int extra_dim, int actions, std::uint64_t seed) {
  couav::util::Rng rng(seed);
  rl::ReplayBuffer buffer(static_cast<std::size_t>(size), obs_dim, extra_dim, actions);
  std::vector<float> obs(static_cast<std::size_t>(obs_dim));
  std::vector<float> next(static_cast<std::size_t>(obs_dim));
  std::vector<float> extra(static_cast<std::size_t>(extra_dim));
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(actions), 1);
  for (int i = 0; i < size; ++i) {
    for (auto& v : obs) v = static_cast<float>(rng.uniform(-1, 1));
    for (auto& v : next) v = static_cast<float>(rng.uniform(-1, 1));
    for (auto& v : extra) v = static_cast<float>(rng.uniform(-1, 1));
    mask[0] = static_cast<std::uint8_t>(i % 2);  // action 0 sometimes infeasible
    const int action = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(actions - 1)));
    buffer.add({obs, extra, mask, action, static_cast<float>(rng.uniform()), next, extra, mask,
                i % 7 == 0});
  }
  rl::Batch batch;
  couav::util::Rng sampler(seed + 1);
  buffer.sample(size, sampler, batch);
  return batch;
}

}  // namespace

TEST(Losses, MaskedLogSoftmaxGivesMaskedActionsZeroProbability) {
  // logits [1, 2, 3], action 1 masked: softmax over {1, 3}:
  // p0 = e^1 / (e^1 + e^3) = 1 / (1 + e^2) = 0.1192029, p2 = 0.8807971.
  const auto log_probs = rl::masked_log_softmax(row({1, 2, 3}), mask_row({true, false, true}));
  EXPECT_NEAR(log_probs[0][0].item<float>(), std::log(0.1192029F), 1e-5);
  EXPECT_NEAR(log_probs[0][2].item<float>(), std::log(0.8807971F), 1e-5);
  EXPECT_EQ(log_probs[0][1].item<float>(), 0.0F);  // reported as 0, not -inf
  EXPECT_FALSE(log_probs.isnan().any().item<bool>());
}

TEST(Losses, MaskedPolicyAgreesWithMaskedLogSoftmaxAndHasFiniteGradients) {
  const auto logits = row({1, 2, 3}).requires_grad_();
  const auto mask = mask_row({true, false, true});
  const auto pi = rl::masked_policy(logits, mask.logical_not());
  EXPECT_NEAR(pi.probs[0][0].item<float>(), 0.1192029, 1e-6);  // 1 / (1 + e^2)
  EXPECT_EQ(pi.probs[0][1].item<float>(), 0.0F);
  EXPECT_NEAR(pi.probs[0][2].item<float>(), 0.8807971, 1e-6);
  EXPECT_TRUE(torch::allclose(pi.log_probs, rl::masked_log_softmax(logits, mask)));
  (pi.probs * pi.log_probs).sum().backward();
  EXPECT_FALSE(logits.grad().isnan().any().item<bool>());
  EXPECT_EQ(logits.grad()[0][1].item<float>(), 0.0F);  // no gradient through a masked action
}

TEST(Losses, SoftQTargetMatchesHandValue) {
  // Eq. (target): r + gamma (1 - d) sum_a pi (min Q' - alpha log pi), gamma 0.9, alpha 0.5,
  // pi = [0.25, 0.75], Q1' = [1, 4], Q2' = [2, 3] -> min = [1, 3]:
  // 0.25 (1 + 0.5 * 1.3862944) + 0.75 (3 + 0.5 * 0.2876821) = 0.4232868 + 2.3578808 = 2.7811676
  // y = 1 + 0.9 * 2.7811676 = 3.5030508; a terminal row gives y = r = 2.
  const auto probs = torch::tensor({{0.25F, 0.75F}, {0.25F, 0.75F}});
  const auto log_probs = probs.log();
  const auto q1 = torch::tensor({{1.0F, 4.0F}, {1.0F, 4.0F}});
  const auto q2 = torch::tensor({{2.0F, 3.0F}, {2.0F, 3.0F}});
  const auto y = rl::soft_q_target(t({1, 2}), t({0, 1}), 0.9, probs, log_probs, q1, q2, 0.5);
  EXPECT_NEAR(y[0].item<float>(), 3.5030508, 1e-5);
  EXPECT_NEAR(y[1].item<float>(), 2.0, 1e-6);
}

TEST(Losses, CriticLossIsMeanSquaredError) {
  // Eq. (loss): mean((1 - 0)^2, (2 - 4)^2) = (1 + 4) / 2 = 2.5
  EXPECT_NEAR(rl::critic_loss(t({1, 2}), t({0, 4})).item<float>(), 2.5, 1e-6);
}

TEST(Losses, ActorLossMatchesHandValue) {
  // Eq. (actor loss): sum_a pi (alpha log pi - min Q) with the numbers above:
  // 0.25 (0.5 ln 0.25 - 1) + 0.75 (0.5 ln 0.75 - 3)
  //   = 0.25 (-1.6931472) + 0.75 (-3.1438410) = -0.4232868 - 2.3578808 = -2.7811676
  const auto probs = row({0.25F, 0.75F});
  const auto loss = rl::actor_loss(probs, probs.log(), row({1.0F, 4.0F}), row({2.0F, 3.0F}), 0.5);
  EXPECT_NEAR(loss.item<float>(), -2.7811676, 1e-5);
}

TEST(Losses, AlphaLossMatchesHandValueAndPushesTowardTheTarget) {
  // -log_alpha (sum pi log pi + H_target): sum pi log pi = 0.25 ln 0.25 + 0.75 ln 0.75
  //   = -0.3465736 - 0.2157616 = -0.5623352; H_target = 0.3; log_alpha = ln 0.5 = -0.6931472
  // loss = 0.6931472 * (-0.5623352 + 0.3) = -0.1818366; d loss / d log_alpha = 0.2623352 > 0:
  // the entropy (0.56) is above the target, so gradient descent lowers alpha.
  const auto log_alpha = torch::full({1}, std::log(0.5F), torch::requires_grad());
  const auto probs = row({0.25F, 0.75F});
  const auto loss = rl::alpha_loss(log_alpha, probs, probs.log(), t({0.3F}));
  EXPECT_NEAR(loss.item<float>(), -0.1818366, 1e-5);
  loss.backward();
  EXPECT_NEAR(log_alpha.grad().item<float>(), 0.2623352, 1e-5);
}

TEST(Losses, DqnTargetTakesTheBestFeasibleAction) {
  // max over feasible {5, 2} (7 is masked) = 5: y = 1 + 0.9 * 5 = 5.5; terminal: y = r = 1.
  const auto q = torch::tensor({{5.0F, 2.0F, 7.0F}, {5.0F, 2.0F, 7.0F}});
  const auto mask = torch::tensor({{1, 1, 0}, {1, 1, 0}}).to(torch::kBool);
  const auto y = rl::dqn_target(t({1, 1}), t({0, 1}), 0.9, q, mask);
  EXPECT_NEAR(y[0].item<float>(), 5.5, 1e-6);
  EXPECT_NEAR(y[1].item<float>(), 1.0, 1e-6);
}

TEST(Losses, SoftUpdateIsPolyakAveraging) {
  torch::nn::Linear target(1, 1);
  torch::nn::Linear source(1, 1);
  {
    torch::NoGradGuard no_grad;
    target->weight.fill_(0.0);
    target->bias.fill_(2.0);
    source->weight.fill_(1.0);
    source->bias.fill_(0.0);
  }
  rl::soft_update(*target, *source, 0.1);  // 0.1 * 1 + 0.9 * 0 = 0.1; 0.9 * 2 = 1.8
  EXPECT_NEAR(target->weight.item<float>(), 0.1, 1e-7);
  EXPECT_NEAR(target->bias.item<float>(), 1.8, 1e-6);
  rl::soft_update(*target, *source, 0.1);  // 0.1 + 0.9 * 0.1 = 0.19
  EXPECT_NEAR(target->weight.item<float>(), 0.19, 1e-7);
}

TEST(DiscreteSac, MaskedActionsAreNeverSampled) {
  rl::DiscreteSac sac(4, 0, 6, small_params(), 1);
  const std::vector<float> obs = {0.1F, -0.2F, 0.3F, 0.9F};
  const std::vector<std::uint8_t> mask = {0, 1, 0, 1, 1, 0};
  std::vector<float> probs;
  sac.policy(obs, mask, probs);
  EXPECT_EQ(probs[0], 0.0F);
  EXPECT_EQ(probs[2], 0.0F);
  EXPECT_EQ(probs[5], 0.0F);
  EXPECT_NEAR(probs[1] + probs[3] + probs[4], 1.0, 1e-6);
  couav::util::Rng rng(3);
  std::array<int, 6> counts{};
  for (int i = 0; i < 20000; ++i) ++counts[static_cast<std::size_t>(sac.act(obs, mask, rng, true))];
  EXPECT_EQ(counts[0] + counts[2] + counts[5], 0);
  for (int a : {1, 3, 4}) {
    // Binomial, 20000 draws: 5 standard deviations is at most 5 * sqrt(20000 / 4) = 354.
    EXPECT_NEAR(counts[static_cast<std::size_t>(a)], 20000 * probs[static_cast<std::size_t>(a)],
                360);
  }
  const int greedy = sac.act(obs, mask, rng, false);
  EXPECT_EQ(mask[static_cast<std::size_t>(greedy)], 1);
}

TEST(DiscreteSac, UpdatesReduceTheCriticLossOnAFixedBatch) {
  rl::DiscreteSac sac(5, 2, 4, small_params(), 7);
  const auto batch = random_batch(64, 5, 2, 4, 11);
  const double first = sac.update(batch).critic_loss;
  double last = first;
  for (int i = 0; i < 300; ++i) last = sac.update(batch).critic_loss;
  EXPECT_LT(last, 0.5 * first);
  EXPECT_TRUE(std::isfinite(sac.alpha()));
}

TEST(DiscreteSac, ANonFiniteLossThrowsDivergedAndChangesNoParameter) {
  rl::DiscreteSac sac(5, 2, 4, small_params(), 7);
  auto batch = random_batch(64, 5, 2, 4, 11);
  batch.reward[3] = std::numeric_limits<float>::quiet_NaN();
  const auto before = sac.flat_parameters();
  const double alpha = sac.alpha();
  EXPECT_THROW(sac.update(batch), rl::Diverged);
  EXPECT_EQ(sac.flat_parameters(), before);
  EXPECT_EQ(sac.alpha(), alpha);
  // A decision on a non-finite observation is refused the same way, not sampled from NaNs.
  std::vector<float> obs(5, std::numeric_limits<float>::infinity());
  const std::vector<std::uint8_t> mask(4, 1);
  couav::util::Rng rng(1);
  EXPECT_THROW(static_cast<void>(sac.act(obs, mask, rng, true)), rl::Diverged);
}

TEST(DiscreteSac, CheckpointRestoresEverythingSoTrainingContinuesIdentically) {
  const auto batch = random_batch(64, 5, 2, 4, 5);
  rl::DiscreteSac straight(5, 2, 4, small_params(), 9);
  rl::DiscreteSac resumed(5, 2, 4, small_params(), 1234);  // different init, then loaded
  for (int i = 0; i < 5; ++i) straight.update(batch);
  std::stringstream checkpoint;
  straight.save(checkpoint);
  resumed.load(checkpoint);
  EXPECT_EQ(straight.flat_parameters(), resumed.flat_parameters());
  EXPECT_DOUBLE_EQ(straight.alpha(), resumed.alpha());
  for (int i = 0; i < 5; ++i) {
    straight.update(batch);
    resumed.update(batch);
  }
  // Adam's moments were restored too, or the parameters would now differ.
  EXPECT_EQ(straight.flat_parameters(), resumed.flat_parameters());
}

// A checkpoint is read only into tensors of the shapes the agent already has: another network
// width, a non-finite value, a record out of place or bytes after the last are refused naming
// the record (libtorch's archive, used before, gave a parameter whatever shape the file had,
// and its reader crashed on malformed archives: found by the checkpoint fuzz target).
TEST(DiscreteSac, ACheckpointOfAnotherShapeOrWithBadValuesIsRefusedNamingTheRecord) {
  auto wide_params = small_params();
  wide_params.hidden_units *= 2;
  rl::DiscreteSac wide(5, 2, 4, wide_params, 9);
  std::stringstream wide_checkpoint;
  wide.save(wide_checkpoint);
  rl::DiscreteSac agent(5, 2, 4, small_params(), 9);
  auto refused = [&](const std::string& bytes, const std::string& says) {
    std::stringstream in(bytes);
    try {
      agent.load(in);
      ADD_FAILURE() << says << ": accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused(wide_checkpoint.str(), "checkpoint record actor.0.weight: shape");
  std::stringstream own;
  agent.save(own);
  const std::string good = own.str();
  refused(good + "x", "1 bytes after the last record");
  refused(good.substr(0, good.size() - 3), "log_alpha: truncated");
  std::string renamed = good;
  renamed[renamed.find("actor")] = 'b';
  refused(renamed, "actor.0.weight: another record is in its place");
  // The first weight of the actor made NaN: after its record's header (name, kind, rank, sizes).
  std::string nan = good;
  const std::size_t first_value = 2 + std::string("actor.0.weight").size() + 1 + 1 + 2 * 8;
  const float not_a_number = std::numeric_limits<float>::quiet_NaN();
  nan.replace(first_value, sizeof(float), reinterpret_cast<const char*>(&not_a_number),
              sizeof(float));
  refused(nan, "actor.0.weight: a value is not finite");
  std::stringstream again(good);
  agent.load(again);  // and its own checkpoint still loads
}

// The station agents of one process are built at the same time by their own threads (couav run);
// each agent's weights must depend on its seed only, never on how the threads interleave
// (libtorch initialises weights from one global generator).
TEST(DiscreteSac, AgentsBuiltConcurrentlyGetTheWeightsOfTheirSeed) {
  auto params = small_params();
  params.hidden_units = 128;  // long enough to build that unsynchronised threads interleave
  std::vector<std::vector<float>> expected;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    expected.push_back(rl::DiscreteSac(40, 8, 9, params, seed).flat_parameters());
  }
  for (int round = 0; round < 10; ++round) {
    std::vector<std::vector<float>> got(4);
    std::vector<std::thread> threads;
    for (std::size_t g = 0; g < 4; ++g) {
      threads.emplace_back(
          [&, g] { got[g] = rl::DiscreteSac(40, 8, 9, params, g + 1).flat_parameters(); });
    }
    for (auto& t : threads) t.join();
    for (std::size_t g = 0; g < 4; ++g) {
      ASSERT_EQ(got[g], expected[g]) << "round " << round << ", seed " << g + 1;
    }
  }
}

TEST(Dqn, ActsGreedilyOnFeasibleActionsAndExploresOnlyAmongThem) {
  rl::Dqn dqn(3, 5, small_params(), 2);
  const std::vector<float> obs = {0.5F, -0.5F, 0.25F};
  std::vector<float> q;
  dqn.q_values(obs, q);
  const std::vector<std::uint8_t> mask = {1, 0, 1, 1, 0};
  int best = 0;
  for (int a : {0, 2, 3}) {
    if (q[static_cast<std::size_t>(a)] > q[static_cast<std::size_t>(best)]) best = a;
  }
  couav::util::Rng rng(4);
  EXPECT_EQ(dqn.act(obs, mask, rng, 0.0), best);
  std::array<int, 5> counts{};
  for (int i = 0; i < 3000; ++i) ++counts[static_cast<std::size_t>(dqn.act(obs, mask, rng, 1.0))];
  EXPECT_EQ(counts[1] + counts[4], 0);
  for (int a : {0, 2, 3}) EXPECT_NEAR(counts[static_cast<std::size_t>(a)], 1000, 150);
}

TEST(Dqn, UpdatesReduceTheLossOnAFixedBatch) {
  rl::Dqn dqn(5, 4, small_params(), 3);
  const auto batch = random_batch(64, 5, 0, 4, 13);
  const double first = dqn.update(batch).loss;
  double last = first;
  for (int i = 0; i < 300; ++i) last = dqn.update(batch).loss;
  EXPECT_LT(last, 0.5 * first);
}

TEST(Dqn, ANonFiniteLossThrowsDivergedAndChangesNoParameter) {
  rl::Dqn dqn(5, 4, small_params(), 3);
  auto batch = random_batch(64, 5, 0, 4, 13);
  batch.reward[0] = std::numeric_limits<float>::infinity();
  const auto before = dqn.flat_parameters();
  EXPECT_THROW(dqn.update(batch), rl::Diverged);
  EXPECT_EQ(dqn.flat_parameters(), before);
}

TEST(ReplayBuffer, WrapsAroundAndRoundTripsThroughACheckpoint) {
  rl::ReplayBuffer buffer(3, 2, 1, 3);
  const std::vector<std::uint8_t> mask = {1, 1, 1};
  const std::vector<std::uint8_t> none = {0, 0, 0};
  for (int i = 0; i < 5; ++i) {
    const std::vector<float> obs = {static_cast<float>(i), 0.0F};
    const std::vector<float> extra = {1.0F};
    buffer.add({obs, extra, mask, i % 3, static_cast<float>(i), obs, extra, none, true});
  }
  EXPECT_EQ(buffer.size(), 3U);
  couav::util::Rng rng(1);
  rl::Batch batch;
  buffer.sample(200, rng, batch);
  std::set<float> seen(batch.reward.begin(), batch.reward.end());
  EXPECT_EQ(seen, (std::set<float>{2.0F, 3.0F, 4.0F}));  // the two oldest were overwritten
  for (int b = 0; b < batch.size; ++b) {
    EXPECT_EQ(batch.observation[static_cast<std::size_t>(b * 2)],
              batch.reward[static_cast<std::size_t>(b)]);
    EXPECT_EQ(batch.next_mask[static_cast<std::size_t>(b * 3 + 2)], 1) << "terminal gets return";
  }
  std::stringstream saved;
  buffer.save(saved);
  rl::ReplayBuffer copy(3, 2, 1, 3);
  copy.load(saved);
  couav::util::Rng a(8);
  couav::util::Rng b(8);
  rl::Batch ba;
  rl::Batch bb;
  buffer.sample(50, a, ba);
  copy.sample(50, b, bb);
  EXPECT_EQ(ba.observation, bb.observation);
  EXPECT_EQ(ba.action, bb.action);
  rl::ReplayBuffer wrong(4, 2, 1, 3);
  std::stringstream again;
  buffer.save(again);
  EXPECT_THROW(wrong.load(again), std::runtime_error);
}

TEST(ReplayBuffer, RejectsAnActionOutsideItsMask) {
  rl::ReplayBuffer buffer(3, 1, 0, 2);
  const std::vector<float> obs = {0.0F};
  const std::vector<std::uint8_t> mask = {0, 1};
  EXPECT_THROW(buffer.add({obs, {}, mask, 0, 0.0F, obs, {}, mask, false}), std::invalid_argument);
  EXPECT_THROW(buffer.add({obs, {}, std::vector<std::uint8_t>{1}, 0, 0.0F, obs, {}, mask, false}),
               std::invalid_argument);
}

TEST(Torch, LinksOpenBlas) {
  const std::string blas = rl::configure_torch(1);
  EXPECT_NE(blas.find("openblas"), std::string::npos)
      << "libtorch's sgemm_ comes from " << blas << ": install libopenblas0-pthread";
}

// The fused optimiser must make the updates of torch::optim::Adam (amsgrad off, no weight
// decay): same parameters after several steps on the same gradients, two groups with their
// own learning rates.
TEST(MultiTensorAdam, MatchesTorchAdamOverSeveralSteps) {
  torch::manual_seed(3);
  const auto w0 = torch::randn({4, 3});
  const auto b0 = torch::randn({3});
  auto ours_w = w0.clone().set_requires_grad(true);
  auto ours_b = b0.clone().set_requires_grad(true);
  auto ref_w = w0.clone().set_requires_grad(true);
  auto ref_b = b0.clone().set_requires_grad(true);
  couav::rl::MultiTensorAdam ours({{{ours_w}, 1e-2}, {{ours_b}, 3e-3}});
  torch::optim::Adam ref_w_opt({ref_w}, torch::optim::AdamOptions(1e-2));
  torch::optim::Adam ref_b_opt({ref_b}, torch::optim::AdamOptions(3e-3));
  for (int step = 0; step < 5; ++step) {
    const auto x = torch::randn({2, 4});
    ours.zero_grad();
    ref_w_opt.zero_grad();
    ref_b_opt.zero_grad();
    (x.matmul(ours_w) + ours_b).pow(2).sum().backward();
    (x.matmul(ref_w) + ref_b).pow(2).sum().backward();
    ours.step();
    ref_w_opt.step();
    ref_b_opt.step();
  }
  EXPECT_FALSE(torch::equal(ours_w, w0));  // it moved
  EXPECT_TRUE(torch::allclose(ours_w, ref_w, 1e-6, 1e-7));
  EXPECT_TRUE(torch::allclose(ours_b, ref_b, 1e-6, 1e-7));
}
