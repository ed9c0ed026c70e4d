// The learners' networks (libs/rl/src/networks.hpp): the shared per-candidate scorer of
// rl.network = slots is equivariant to the order of the slots, ignores what an empty slot holds,
// keeps its size whatever the number of slots, learns, and checkpoints like the MLP.
#include "networks.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "couav/rl/agents.hpp"
#include "couav/util/rng.hpp"

namespace rl = couav::rl;

namespace {

constexpr int kContext = 3;
constexpr int kSlotFeatures = 5;

couav::config::RlParams params_of(couav::config::Network network) {
  couav::config::RlParams p;
  p.hidden_units = 32;
  p.network = network;
  return p;
}

// A row of `slots` filled slots (feature 0 = 1) with features drawn from `rng`.
std::vector<float> random_row(int slots, couav::util::Rng& rng) {
  std::vector<float> row(static_cast<std::size_t>(kContext + slots * kSlotFeatures));
  for (auto& v : row) v = static_cast<float>(rng.uniform(-1, 1));
  for (int s = 0; s < slots; ++s) row[static_cast<std::size_t>(kContext + s * kSlotFeatures)] = 1;
  return row;
}

std::vector<float> permuted(const std::vector<float>& row, const std::vector<int>& order) {
  std::vector<float> out = row;
  for (std::size_t s = 0; s < order.size(); ++s) {
    std::copy_n(row.begin() + kContext + order[s] * kSlotFeatures, kSlotFeatures,
                out.begin() + kContext + static_cast<std::ptrdiff_t>(s) * kSlotFeatures);
  }
  return out;
}

// The largest change of a slot's probability when the slots are permuted.
double permutation_error(couav::config::Network network) {
  constexpr int kSlots = 4;
  rl::DiscreteSac sac(kContext + kSlots * kSlotFeatures, 0, kSlots + 1, params_of(network), 3,
                      kSlotFeatures);
  couav::util::Rng rng(5);
  const std::vector<std::uint8_t> mask(kSlots + 1, 1);
  const std::vector<int> order = {2, 0, 3, 1};
  double worst = 0.0;
  for (int trial = 0; trial < 5; ++trial) {
    const auto row = random_row(kSlots, rng);
    std::vector<float> probs;
    std::vector<float> probs_permuted;
    sac.policy(row, mask, probs);
    sac.policy(permuted(row, order), mask, probs_permuted);
    for (std::size_t s = 0; s < order.size(); ++s) {
      worst = std::max(
          worst, std::abs(double{probs_permuted[s]} - probs[static_cast<std::size_t>(order[s])]));
    }
    worst = std::max(worst, std::abs(double{probs_permuted[kSlots]} - probs[kSlots]));
  }
  return worst;
}

}  // namespace

TEST(SlotNetwork, PermutingTheSlotsPermutesThePolicy) {
  EXPECT_LT(permutation_error(couav::config::Network::kSlots), 1e-6);
  // The flat MLP has no such symmetry: the check can fail.
  EXPECT_GT(permutation_error(couav::config::Network::kMlp), 1e-4);
}

TEST(SlotNetwork, WhatAnEmptySlotHoldsChangesNothing) {
  constexpr int kSlots = 4;
  rl::DiscreteSac sac(kContext + kSlots * kSlotFeatures, 0, kSlots + 1,
                      params_of(couav::config::Network::kSlots), 7, kSlotFeatures);
  couav::util::Rng rng(9);
  auto row = random_row(kSlots, rng);
  const auto empty = static_cast<std::size_t>(kContext + 3 * kSlotFeatures);
  std::fill_n(row.begin() + static_cast<std::ptrdiff_t>(empty), kSlotFeatures, 0.0F);
  auto junk = row;
  for (int f = 1; f < kSlotFeatures; ++f)
    junk[empty + static_cast<std::size_t>(f)] = 0.7F * static_cast<float>(f);
  const std::vector<std::uint8_t> mask = {1, 1, 1, 0, 1};
  std::vector<float> clean_probs;
  std::vector<float> junk_probs;
  sac.policy(row, mask, clean_probs);
  sac.policy(junk, mask, junk_probs);
  EXPECT_EQ(junk_probs[3], 0.0F);
  for (std::size_t a = 0; a < clean_probs.size(); ++a) {
    EXPECT_NEAR(junk_probs[a], clean_probs[a], 1e-7) << "action " << a;
  }
}

TEST(SlotNetwork, ItsSizeDoesNotDependOnTheNumberOfSlots) {
  const auto p = params_of(couav::config::Network::kSlots);
  const auto small = rl::DiscreteSac(kContext + 4 * kSlotFeatures, 2, 5, p, 1, kSlotFeatures);
  const auto large = rl::DiscreteSac(kContext + 32 * kSlotFeatures, 2, 33, p, 1, kSlotFeatures);
  EXPECT_EQ(small.flat_parameters().size(), large.flat_parameters().size());
  const auto q = rl::Dqn(kContext + 4 * kSlotFeatures, 5, p, 1, kSlotFeatures);
  EXPECT_GT(q.flat_parameters().size(), 0U);
}

TEST(SlotNetwork, LearnsOnAFixedBatchAndResumesFromACheckpointIdentically) {
  constexpr int kSlots = 6;
  constexpr int kObs = kContext + kSlots * kSlotFeatures;
  constexpr int kExtra = 2;
  couav::util::Rng rng(11);
  rl::ReplayBuffer buffer(64, kObs, kExtra, kSlots + 1);
  for (int i = 0; i < 64; ++i) {
    std::vector<std::uint8_t> mask(kSlots + 1, 1);
    mask[kSlots] = 0;
    const std::vector<float> extra = {static_cast<float>(rng.uniform()), 0.5F};
    buffer.add({random_row(kSlots, rng), extra, mask,
                static_cast<int>(rng.below(static_cast<std::uint64_t>(kSlots))),
                static_cast<float>(rng.uniform()), random_row(kSlots, rng), extra, mask,
                i % 9 == 0});
  }
  rl::Batch batch;
  couav::util::Rng sampler(12);
  buffer.sample(64, sampler, batch);
  const auto p = params_of(couav::config::Network::kSlots);
  rl::DiscreteSac sac(kObs, kExtra, kSlots + 1, p, 13, kSlotFeatures);
  const double first = sac.update(batch).critic_loss;
  double last = first;
  for (int i = 0; i < 300; ++i) last = sac.update(batch).critic_loss;
  EXPECT_LT(last, 0.5 * first);

  rl::DiscreteSac resumed(kObs, kExtra, kSlots + 1, p, 99, kSlotFeatures);
  std::stringstream checkpoint;
  sac.save(checkpoint);
  resumed.load(checkpoint);
  for (int i = 0; i < 3; ++i) {
    sac.update(batch);
    resumed.update(batch);
  }
  EXPECT_EQ(sac.flat_parameters(), resumed.flat_parameters());
}

TEST(SlotNetwork, WithoutASlotLayoutItIsRefusedByName) {
  try {
    rl::DiscreteSac sac(10, 0, 4, params_of(couav::config::Network::kSlots), 1);
    FAIL() << "built without a slot layout";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rl.network = slots"), std::string::npos) << e.what();
  }
}

// A critic's per-slot extra features (CoUAV-Pro's, for the slots network) belong to their slot:
// permuting the slots together with their extra blocks permutes the slots' values and leaves the
// return's; the shared extras still reach every slot.
TEST(SlotScorer, EachSlotIsScoredWithItsOwnExtraBlock) {
  constexpr int kSlots = 4;
  constexpr int kShared = 2;
  constexpr int kPerSlot = 2;
  const rl::InputLayout layout{kContext, kSlots, kSlotFeatures, kShared + kSlots * kPerSlot,
                               kPerSlot};
  auto net = rl::make_network(couav::config::Network::kSlots, layout, 32);
  couav::util::Rng rng(11);
  const std::vector<int> order = {3, 1, 0, 2};
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<float> extra(static_cast<std::size_t>(layout.extra));
    for (auto& v : extra) v = static_cast<float>(rng.uniform(-1, 1));
    std::vector<float> row = random_row(kSlots, rng);
    std::vector<float> moved = permuted(row, order);
    std::vector<float> moved_extra = extra;
    for (std::size_t s = 0; s < order.size(); ++s) {
      std::copy_n(extra.begin() + kShared + order[s] * kPerSlot, kPerSlot,
                  moved_extra.begin() + kShared + static_cast<std::ptrdiff_t>(s) * kPerSlot);
    }
    row.insert(row.end(), extra.begin(), extra.end());
    moved.insert(moved.end(), moved_extra.begin(), moved_extra.end());
    const auto q = net->forward(torch::tensor(row).reshape({1, -1}));
    const auto q_moved = net->forward(torch::tensor(moved).reshape({1, -1}));
    for (int s = 0; s < kSlots; ++s) {
      EXPECT_NEAR(q_moved[0][s].item<float>(),
                  q[0][order[static_cast<std::size_t>(s)]].item<float>(), 1e-5);
    }
    EXPECT_NEAR(q_moved[0][kSlots].item<float>(), q[0][kSlots].item<float>(), 1e-5);
  }
  // A change of the shared extras reaches every slot.
  std::vector<float> row = random_row(kSlots, rng);
  row.resize(static_cast<std::size_t>(layout.inputs()), 0.5F);
  const auto before = net->forward(torch::tensor(row).reshape({1, -1}));
  row[static_cast<std::size_t>(layout.observation())] = -3.0F;
  const auto after = net->forward(torch::tensor(row).reshape({1, -1}));
  for (int s = 0; s < kSlots; ++s) {
    EXPECT_NE(after[0][s].item<float>(), before[0][s].item<float>()) << "slot " << s;
  }
}
