// The metrics collector's Query reply cache (couav/metrics_collector/query_cache.hpp): a reply
// is served again only while the store holds the same records of the kinds it read.
#include "couav/metrics_collector/query_cache.hpp"

#include <gtest/gtest.h>

namespace mc = couav::metrics_collector;
namespace control = couav::control;

namespace {

control::QueryRequest request(const std::string& run_id, control::MetricSource source) {
  control::QueryRequest r;
  r.set_run_id(run_id);
  r.set_source(source);
  return r;
}

control::QueryReply reply_of(double value) {
  control::QueryReply r;
  r.add_rows()->set_value(value);
  return r;
}

}  // namespace

TEST(QueryCache, AReplyIsServedAgainUntilARecordOfAKindItReadIsStored) {
  mc::QueryCache cache;
  mc::Counters now;
  const auto episodes = request("r1", control::METRIC_SOURCE_EPISODE);
  control::QueryReply got;
  EXPECT_FALSE(cache.find(episodes, now, got));
  cache.keep(episodes, now, reply_of(1.0));
  ASSERT_TRUE(cache.find(episodes, now, got));
  EXPECT_EQ(got.rows(0).value(), 1.0);
  // Records of a kind the query does not read leave it current; a round does not.
  now.links.inserted += 5;
  now.training.inserted += 2;
  now.rounds.duplicates += 1;
  EXPECT_TRUE(cache.find(episodes, now, got));
  now.rounds.inserted += 1;
  EXPECT_FALSE(cache.find(episodes, now, got));
  // Another request is another entry; METRIC_SOURCE_ALL reads every kind.
  const auto all = request("r1", control::METRIC_SOURCE_ALL);
  cache.keep(all, now, reply_of(2.0));
  EXPECT_FALSE(cache.find(request("r2", control::METRIC_SOURCE_ALL), now, got));
  ASSERT_TRUE(cache.find(all, now, got));
  EXPECT_EQ(got.rows(0).value(), 2.0);
  now.links.inserted += 1;
  EXPECT_FALSE(cache.find(all, now, got));
}

TEST(QueryCache, KeepsTheNewestEntriesAndNoHugeReply) {
  mc::QueryCache cache;
  const mc::Counters now;
  control::QueryReply got;
  for (std::size_t i = 0; i <= mc::QueryCache::kEntries; ++i) {
    cache.keep(request("run-" + std::to_string(i), control::METRIC_SOURCE_LINK), now,
               reply_of(static_cast<double>(i)));
  }
  EXPECT_FALSE(cache.find(request("run-0", control::METRIC_SOURCE_LINK), now, got));
  EXPECT_TRUE(cache.find(request("run-1", control::METRIC_SOURCE_LINK), now, got));
  control::QueryReply huge;
  for (int i = 0; i <= mc::QueryCache::kMaxRows; ++i) huge.add_rows();
  cache.keep(request("huge", control::METRIC_SOURCE_LINK), now, huge);
  EXPECT_FALSE(cache.find(request("huge", control::METRIC_SOURCE_LINK), now, got));
}
