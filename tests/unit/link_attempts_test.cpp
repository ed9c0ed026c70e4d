// The metrics collector's store keeps one attempt of each episode's link records
// (docs/RELIABILITY.md, "Link metrics of an abandoned attempt"): the latest it has received.
// An abandoned attempt's records that differ from the replay's are no conflict, and a
// database written before attempts (schema version 2) opens with its rows at attempt 0.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <string>
#include <vector>

#include "couav/metrics_collector/store.hpp"
#include "couav/test/temp_dir.hpp"

namespace mc = couav::metrics_collector;

namespace {

mc::LinkRecord link(int step, std::uint32_t attempt, std::uint64_t messages) {
  mc::LinkRecord r;
  r.run_id = "r1";
  r.episode = 2;
  r.step = step;
  r.direction = "uplink";
  r.station = 1;
  r.messages = messages;
  r.bytes = 40 * messages;
  r.cost = 0.5 * static_cast<double>(messages);
  r.latency_s = {0.25 * static_cast<double>(messages)};
  r.attempt = attempt;
  return r;
}

// (step, attempt, messages) of the run's records of episode 2, in step order.
std::vector<std::tuple<int, std::uint32_t, std::uint64_t>> kept(const mc::MetricsStore& store) {
  std::vector<std::tuple<int, std::uint32_t, std::uint64_t>> out;
  mc::LinkQuery query;
  query.run_id = "r1";
  for (const mc::LinkRecord& r : store.links(query)) {
    if (r.episode == 2) out.emplace_back(r.step, r.attempt, r.messages);
  }
  return out;
}

}  // namespace

TEST(LinkAttempts, ALaterAttemptReplacesTheEpisodesRecordsAndAnEarlierOneIsKeptOut) {
  const couav::test::TempDir dir;
  const std::string path = (dir.path() / "links.db").string();
  mc::MetricsStore store(mc::StoreOptions{.path = path});
  const std::vector<mc::LinkRecord> abandoned = {link(0, 0, 3), link(1, 0, 4), link(2, 0, 5)};
  ASSERT_EQ(store.insert(abandoned).inserted, 3U);
  mc::LinkRecord other_episode = link(0, 0, 9);
  other_episode.episode = 1;
  ASSERT_TRUE(store.insert(std::vector{other_episode}).ok());

  // The replay's first step differs from the abandoned attempt's (a participant was late
  // before it was lost): not a conflict; the abandoned attempt's rows of episode 2 go.
  const mc::InsertResult replay = store.insert(std::vector{link(0, 1, 7)});
  EXPECT_TRUE(replay.ok()) << ::testing::PrintToString(replay.errors);
  EXPECT_EQ(replay.inserted, 1U);
  EXPECT_EQ(kept(store), (std::vector<std::tuple<int, std::uint32_t, std::uint64_t>>{{0, 1, 7}}));
  // The link totals are of what is stored: the replaced rows are taken out of them, as a
  // reopened store, which rebuilds them from its rows, has them.
  const mc::Snapshot::LinkTotals totals = store.snapshot().links.at("uplink");
  EXPECT_EQ(totals.messages, 7U + 9U);
  EXPECT_EQ(totals.bytes, 40U * (7U + 9U));
  EXPECT_DOUBLE_EQ(totals.cost, 0.5 * (7 + 9));
  EXPECT_EQ(totals.latency_s.count, 2U);
  EXPECT_DOUBLE_EQ(totals.latency_s.sum, 0.25 * (7 + 9));
  {
    const mc::MetricsStore reopened(mc::StoreOptions{.path = path});
    const mc::Snapshot::LinkTotals rebuilt = reopened.snapshot().links.at("uplink");
    EXPECT_EQ(rebuilt.messages, totals.messages);
    EXPECT_DOUBLE_EQ(rebuilt.cost, totals.cost);
    EXPECT_EQ(rebuilt.latency_s.counts, totals.latency_s.counts);
  }

  // A late sample of the abandoned attempt (its writer's history, delivered after the
  // replay's) is kept out and counted, not stored and not a conflict.
  const mc::InsertResult late = store.insert(std::vector{link(1, 0, 4)});
  EXPECT_TRUE(late.ok());
  EXPECT_EQ(late.superseded, 1U);
  EXPECT_EQ(late.inserted, 0U);
  EXPECT_EQ(store.counters().links.superseded, 1U);
  ASSERT_EQ(kept(store).size(), 1U);

  // Within one attempt a different value is still a conflict, a repeat still a duplicate.
  EXPECT_EQ(store.insert(std::vector{link(0, 1, 8)}).conflicts, 1U);
  EXPECT_EQ(store.insert(std::vector{link(0, 1, 7)}).duplicates, 1U);
  // Other episodes are untouched.
  mc::LinkQuery first;
  first.run_id = "r1";
  first.first_episode = first.last_episode = 1;
  EXPECT_EQ(store.links(first).size(), 1U);
}

TEST(LinkAttempts, AVersionTwoDatabaseIsBroughtToVersionThreeWithItsRowsAtAttemptZero) {
  const couav::test::TempDir dir;
  const std::string path = (dir.path() / "v2.db").string();
  {
    mc::MetricsStore store(mc::StoreOptions{.path = path});
    ASSERT_TRUE(store.insert(std::vector{link(0, 0, 3), link(1, 0, 4)}).ok());
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "DROP INDEX links_by_attempt; ALTER TABLE links DROP COLUMN attempt;"
                         " PRAGMA user_version = 2",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  mc::MetricsStore store(mc::StoreOptions{.path = path});
  EXPECT_EQ(kept(store),
            (std::vector<std::tuple<int, std::uint32_t, std::uint64_t>>{{0, 0, 3}, {1, 0, 4}}));
  EXPECT_EQ(store.insert(std::vector{link(0, 1, 6)}).inserted, 1U);
  EXPECT_EQ(kept(store), (std::vector<std::tuple<int, std::uint32_t, std::uint64_t>>{{0, 1, 6}}));
}
