// Tests of the metrics collector's core: the SQLite store (exactly-once, durable, queries), the
// CSV and Prometheus exports and the HTTP /metrics server over a real loopback socket.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "couav/metrics_collector/export.hpp"
#include "couav/metrics_collector/http_server.hpp"
#include "couav/metrics_collector/store.hpp"
#include "couav/test/http_client.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/util/files.hpp"

namespace mc = couav::metrics_collector;
using couav::test::http_exchange;
using couav::test::HttpReply;
using couav::test::TempDir;

namespace {

mc::RoundRecord round_record(std::string method, std::string phase, int episode,
                             std::vector<mc::Metric> metrics, std::string run_id = "r1") {
  mc::RoundRecord r;
  r.run_id = std::move(run_id);
  r.method = std::move(method);
  r.scale = 110;
  r.seed = 7;
  r.episode = episode;
  r.phase = std::move(phase);
  r.metrics = std::move(metrics);
  return r;
}

mc::TrainingRecord training_record(int step, std::vector<mc::Metric> metrics) {
  mc::TrainingRecord r;
  r.run_id = "r1";
  r.method = "couav_pro";
  r.station = 0;
  r.episode = 0;
  r.step = step;
  r.metrics = std::move(metrics);
  return r;
}

mc::LinkRecord link_record(std::string direction, int station, std::uint64_t messages,
                           std::uint64_t bytes, double cost, std::uint64_t lost,
                           std::vector<double> latency_s, int step = 0) {
  mc::LinkRecord r;
  r.run_id = "r1";
  r.episode = 0;
  r.step = step;
  r.direction = std::move(direction);
  r.station = station;
  r.messages = messages;
  r.bytes = bytes;
  r.cost = cost;
  r.lost = lost;
  r.latency_s = std::move(latency_s);
  return r;
}

// Built with += rather than "m" + std::to_string(t), which trips GCC 12's false -Wrestrict.
std::string writer_method(int t) {
  std::string name = "m";
  name += std::to_string(t);
  return name;
}

const std::vector<mc::Metric> three_rates = {
    {"average_reward", 1.5}, {"collection_rate", 0.5}, {"completion_rate", 0.25}};

}  // namespace

TEST(MetricsStore, InsertAndQueryBack) {
  mc::MetricsStore store;
  const std::vector<mc::RoundRecord> batch = {
      round_record("couav_pro", "train", 0, three_rates),
      round_record("couav_pro", "train", 1, {{"average_reward", 2.0}, {"collection_rate", 0.75}}),
      round_record("couav_pro", "eval", 0, {{"average_reward", 3.0}}),
      round_record("rnd", "eval", 0, {{"average_reward", -0.5}}, "r2"),
  };
  const mc::InsertResult result = store.insert(batch);
  EXPECT_TRUE(result.ok());
  EXPECT_EQ(result.inserted, 4U);
  EXPECT_EQ(result.duplicates, 0U);

  const auto all = store.rounds();
  ASSERT_EQ(all.size(), 7U);
  // Ordered by run_id, method, scale, seed, phase, episode, metric.
  EXPECT_EQ(all[0], (mc::RoundRow{"r1", "couav_pro", 110, 7, 0, "eval", "average_reward", 3.0}));
  EXPECT_EQ(all[1], (mc::RoundRow{"r1", "couav_pro", 110, 7, 0, "train", "average_reward", 1.5}));
  EXPECT_EQ(all[3], (mc::RoundRow{"r1", "couav_pro", 110, 7, 0, "train", "completion_rate", 0.25}));
  EXPECT_EQ(all[6], (mc::RoundRow{"r2", "rnd", 110, 7, 0, "eval", "average_reward", -0.5}));

  mc::RoundQuery q;
  q.run_id = "r1";
  q.phase = "train";
  q.metric = "collection_rate";
  const auto rows = store.rounds(q);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0].episode, 0);
  EXPECT_EQ(rows[1].episode, 1);
  EXPECT_DOUBLE_EQ(rows[1].value, 0.75);

  mc::RoundQuery range;
  range.method = "couav_pro";
  range.first_episode = 1;
  range.last_episode = 5;
  EXPECT_EQ(store.rounds(range).size(), 2U);
  EXPECT_EQ(store.episodes(range), std::vector<int>{1});

  mc::RoundQuery train;
  train.run_id = "r1";
  train.phase = "train";
  EXPECT_EQ(store.count_rounds(train).rounds, 2U);
  EXPECT_EQ(store.count_rounds(train).values, 5U);
  EXPECT_EQ(store.episodes(train), (std::vector<int>{0, 1}));
  EXPECT_EQ(store.count_rounds().rounds, 4U);
  mc::RoundQuery other_seed;
  other_seed.seed = 8;
  EXPECT_EQ(store.count_rounds(other_seed).rounds, 0U);

  ASSERT_TRUE(store.insert(training_record(10, {{"critic_loss", 1.25}, {"alpha", 0.2}})).ok());
  ASSERT_TRUE(store.insert(link_record("uplink", 0, 2, 300, 0.5, 1, {0.25, 0.5})).ok());

  mc::TrainingQuery tq;
  tq.metric = "alpha";
  const auto training = store.training(tq);
  ASSERT_EQ(training.size(), 1U);
  EXPECT_EQ(training[0], (mc::TrainingRow{"r1", "couav_pro", 0, 0, 10, "alpha", 0.2}));

  const auto links = store.links();
  ASSERT_EQ(links.size(), 1U);
  EXPECT_EQ(links[0], link_record("uplink", 0, 2, 300, 0.5, 1, {0.25, 0.5}));
  mc::LinkQuery lq;
  lq.direction = "downlink";
  EXPECT_TRUE(store.links(lq).empty());

  const auto runs = store.runs();
  ASSERT_EQ(runs.size(), 2U);
  EXPECT_EQ(runs[0], (mc::RunInfo{"r1", {"couav_pro"}, 110, 7, 2, 1, 0, {}}));
  EXPECT_EQ(runs[1], (mc::RunInfo{"r2", {"rnd"}, 110, 7, 0, 1, 0, {}}));
}

// runs() is kept between calls: each kind of record that changes its answer refreshes it,
// and a reopened store lists the same.
TEST(MetricsStore, TheListOfRunsFollowsEveryBatchThatChangesIt) {
  const TempDir dir;
  const std::string path = (dir.path() / "runs.db").string();
  std::vector<mc::RunInfo> listed;
  {
    mc::MetricsStore store({.path = path});
    store.insert(round_record("sac", "train", 0, three_rates));
    ASSERT_EQ(store.runs().size(), 1U);
    EXPECT_EQ(store.runs()[0].train_rounds, 1U);
    store.insert(round_record("sac", "train", 1, three_rates));
    store.insert(round_record("sac", "eval", 0, three_rates));
    EXPECT_EQ(store.runs()[0].train_rounds, 2U);
    EXPECT_EQ(store.runs()[0].eval_rounds, 1U);
    store.insert(training_record(0, {{"alpha", 0.2}}));  // run r1, method couav_pro
    EXPECT_EQ(store.runs()[0].methods, (std::vector<std::string>{"couav_pro", "sac"}));
    mc::LinkRecord link = link_record("uplink", 0, 1, 40, 0.1, 0, {0.25});
    link.run_id = "only-links";
    store.insert(link);
    ASSERT_EQ(store.runs().size(), 2U);
    EXPECT_EQ(store.runs()[0].run_id, "only-links");
    EXPECT_EQ(store.runs()[0].train_rounds, 0U);
    mc::EventRecord start;
    start.run_id = "r1";
    start.source = "fleet_sim";
    start.phase = "train";
    start.kind = "start";
    start.facts = {{"commit", "abc1234"}};
    store.insert(start);
    EXPECT_EQ(store.runs()[1].events, 1U);
    EXPECT_EQ(store.runs()[1].provenance, start.facts);
    store.insert(round_record("sac", "train", 1, three_rates));  // a duplicate: the same list
    listed = store.runs();
  }
  const mc::MetricsStore reopened({.path = path});
  EXPECT_EQ(reopened.runs(), listed);
}

TEST(MetricsStore, DuplicateIsIgnoredAndCounted) {
  mc::MetricsStore store;
  const auto record = round_record("couav_pro", "train", 0, three_rates);
  EXPECT_EQ(store.insert(record).inserted, 1U);
  const mc::InsertResult again = store.insert(record);
  EXPECT_TRUE(again.ok());
  EXPECT_EQ(again.inserted, 0U);
  EXPECT_EQ(again.duplicates, 1U);

  // The same record twice in one batch: stored once.
  const auto other = round_record("couav_pro", "train", 1, three_rates);
  const std::vector<mc::RoundRecord> batch = {other, other};
  const mc::InsertResult both = store.insert(batch);
  EXPECT_EQ(both.inserted, 1U);
  EXPECT_EQ(both.duplicates, 1U);

  const auto training = training_record(3, {{"alpha", 0.5}});
  store.insert(training);
  EXPECT_EQ(store.insert(training).duplicates, 1U);
  const auto link = link_record("downlink", 2, 1, 64, 0.1, 0, {});
  store.insert(link);
  EXPECT_EQ(store.insert(link).duplicates, 1U);

  EXPECT_EQ(store.count_rounds().rounds, 2U);
  EXPECT_EQ(store.count_rounds().values, 6U);
  EXPECT_EQ(store.training().size(), 1U);
  EXPECT_EQ(store.links().size(), 1U);
  const mc::Counters c = store.counters();
  EXPECT_EQ(c.rounds, (mc::KindCounters{2, 2, 0, 0, 0}));
  EXPECT_EQ(c.training, (mc::KindCounters{1, 1, 0, 0, 0}));
  EXPECT_EQ(c.links, (mc::KindCounters{1, 1, 0, 0, 0}));
  EXPECT_EQ(c.duplicates_ignored(), 4U);
  EXPECT_EQ(store.snapshot().rounds.at({"couav_pro", "train"}), 2U);
}

TEST(MetricsStore, MoreMetricsForAStoredRoundAreAdded) {
  // The fleet simulator sends the round; a station later adds its own metric for that round.
  mc::MetricsStore store;
  store.insert(round_record("couav_pro", "train", 0, three_rates));
  const mc::InsertResult added =
      store.insert(round_record("couav_pro", "train", 0, {{"missed_decisions", 2.0}}));
  EXPECT_EQ(added.inserted, 1U);
  EXPECT_EQ(store.count_rounds().rounds, 1U);
  EXPECT_EQ(store.count_rounds().values, 4U);
  EXPECT_EQ(store.snapshot().rounds.at({"couav_pro", "train"}), 1U);
}

TEST(MetricsStore, ConflictingValueIsRejectedAndReported) {
  mc::MetricsStore store;
  store.insert(round_record("couav_pro", "train", 0, three_rates));

  // One new metric and one changed: the record is all-or-nothing, the next one is stored.
  const std::vector<mc::RoundRecord> batch = {
      round_record("couav_pro", "train", 0, {{"encounters", 4.0}, {"collection_rate", 0.625}}),
      round_record("couav_pro", "train", 1, three_rates),
  };
  const mc::InsertResult result = store.insert(batch);
  EXPECT_FALSE(result.ok());
  EXPECT_EQ(result.conflicts, 1U);
  EXPECT_EQ(result.inserted, 1U);
  ASSERT_EQ(result.errors.size(), 1U);
  EXPECT_EQ(result.rejected, std::vector<std::size_t>{0});  // the node names its sample's writer
  const std::string& error = result.errors[0];
  EXPECT_NE(error.find("episode=0"), std::string::npos) << error;
  EXPECT_NE(error.find("\"collection_rate\""), std::string::npos) << error;
  EXPECT_NE(error.find("stored 0.5, received 0.625"), std::string::npos) << error;

  mc::RoundQuery q;
  q.last_episode = 0;
  const auto rows = store.rounds(q);
  ASSERT_EQ(rows.size(), 3U);  // "encounters" was not stored
  EXPECT_EQ(rows[1].metric, "collection_rate");
  EXPECT_DOUBLE_EQ(rows[1].value, 0.5);

  store.insert(training_record(1, {{"alpha", 0.5}}));
  EXPECT_EQ(store.insert(training_record(1, {{"alpha", 0.4}})).conflicts, 1U);
  store.insert(link_record("uplink", 0, 1, 10, 0.5, 0, {0.1}));
  const auto link_conflict = store.insert(link_record("uplink", 0, 1, 10, 0.5, 0, {0.2}));
  EXPECT_EQ(link_conflict.conflicts, 1U);
  ASSERT_EQ(link_conflict.errors.size(), 1U);
  EXPECT_NE(link_conflict.errors[0].find("other latencies"), std::string::npos);
  EXPECT_EQ(store.links()[0].latency_s, std::vector<double>{0.1});

  const mc::Counters c = store.counters();
  EXPECT_EQ(c.rounds.conflicts, 1U);
  EXPECT_EQ(c.training.conflicts, 1U);
  EXPECT_EQ(c.links.conflicts, 1U);
  EXPECT_EQ(c.duplicates_ignored(), 0U);
}

TEST(MetricsStore, InvalidRecordsAreRejectedNamingTheField) {
  mc::MetricsStore store;
  const std::vector<mc::RoundRecord> batch = {
      round_record("couav_pro", "test", 0, three_rates),
      round_record("couav_pro", "train", 0, {{"average_reward", std::nan("")}}),
      round_record("", "train", 0, three_rates),
      round_record("couav_pro", "train", 0, {{"x", 1.0}, {"x", 1.0}}),
      round_record("couav_pro", "train", 0, {}),
      round_record("couav_pro", "train", -1, three_rates),
      round_record("couav_pro", "train", 0, three_rates, std::string(129, 'r')),
      round_record("couav_pro", "train", 0, three_rates, "a\tb"),
      round_record("rnd \"v2\"", "train", 0, three_rates),  // would need escaping as a label
      round_record("couav_pro", "train", 0, {{"reward\n# TYPE x counter", 1.0}}),
  };
  const mc::InsertResult result = store.insert(batch);
  EXPECT_EQ(result.invalid, 10U);
  ASSERT_EQ(result.errors.size(), 10U);
  EXPECT_EQ(result.rejected, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_NE(result.errors[0].find("phase: must be \"train\" or \"eval\""), std::string::npos);
  EXPECT_NE(result.errors[1].find("is NaN"), std::string::npos);
  EXPECT_NE(result.errors[2].find("method: empty"), std::string::npos);
  EXPECT_NE(result.errors[3].find("appears twice"), std::string::npos);
  EXPECT_NE(result.errors[4].find("metrics: empty"), std::string::npos);
  EXPECT_NE(result.errors[5].find("episode: negative"), std::string::npos);
  EXPECT_NE(result.errors[6].find("run_id: 129 bytes, at most 128"), std::string::npos);
  EXPECT_NE(result.errors[7].find("run_id: byte 1 is 0x09"), std::string::npos);
  EXPECT_NE(result.errors[8].find("method: byte 3 is 0x20"), std::string::npos);
  EXPECT_NE(result.errors[9].find("metrics: a metric name: byte 6 is 0x0a"), std::string::npos);
  EXPECT_EQ(store.insert(link_record("sideways", 0, 1, 1, 0.0, 0, {})).invalid, 1U);
  EXPECT_EQ(store.insert(link_record("uplink", 0, 1, 1, -1.0, 0, {})).invalid, 1U);
  EXPECT_EQ(store.count_rounds().rounds, 0U);
  EXPECT_EQ(store.counters().rounds.invalid, 10U);
  // Infinite metric values are data (e.g. a diverged loss) and are kept.
  EXPECT_TRUE(
      store.insert(training_record(0, {{"critic_loss", std::numeric_limits<double>::infinity()}}))
          .ok());
  EXPECT_TRUE(std::isinf(store.training()[0].value));
}

TEST(MetricsStore, SurvivesClosingAndReopening) {
  const TempDir dir;
  const std::filesystem::path db = dir.path() / "metrics.sqlite";
  std::string before;
  std::vector<mc::RoundRow> rows_before;
  {
    mc::StoreOptions options;
    options.path = db.string();
    mc::MetricsStore store(options);
    store.insert(round_record("couav_pro", "train", 0, three_rates));
    store.insert(round_record("couav_pro", "train", 1, {{"average_reward", 2.5}}));
    store.insert(training_record(4, {{"alpha", 0.125}}));
    store.insert(link_record("uplink", 1, 3, 900, 1.5, 1, {0.03125, 0.25}));
    EXPECT_TRUE(std::filesystem::exists(db.string() + "-wal"));  // WAL journal in use
    rows_before = store.rounds();
    mc::Snapshot snap = store.snapshot();
    snap.counters = {};  // counters are per process; the data are durable
    before = mc::render_prometheus(snap);
  }
  mc::StoreOptions options;
  options.path = db.string();
  options.synchronous = mc::Synchronous::normal;
  mc::MetricsStore reopened(options);
  EXPECT_EQ(reopened.rounds(), rows_before);
  EXPECT_EQ(reopened.training().size(), 1U);
  ASSERT_EQ(reopened.links().size(), 1U);
  EXPECT_EQ(reopened.links()[0].latency_s, (std::vector<double>{0.03125, 0.25}));
  EXPECT_EQ(mc::render_prometheus(reopened.snapshot()), before);  // aggregates rebuilt
  // Still exactly-once across the restart.
  EXPECT_EQ(reopened.insert(round_record("couav_pro", "train", 0, three_rates)).duplicates, 1U);
  EXPECT_EQ(reopened.insert(link_record("uplink", 1, 3, 900, 1.5, 1, {0.03125, 0.25})).duplicates,
            1U);
  EXPECT_EQ(
      reopened.insert(round_record("couav_pro", "train", 1, {{"average_reward", 2.0}})).conflicts,
      1U);
}

TEST(MetricsStore, RefusesAFileThatIsNotAMetricsDatabase) {
  const TempDir dir;
  const std::filesystem::path junk = dir.path() / "junk.sqlite";
  couav::util::write_file_atomically(junk, std::string(4096, 'x'));
  mc::StoreOptions options;
  options.path = junk.string();
  EXPECT_THROW(mc::MetricsStore{options}, std::runtime_error);
  mc::StoreOptions bad_buckets;
  bad_buckets.latency_buckets_s = {0.5, 0.1};
  EXPECT_THROW(mc::MetricsStore{bad_buckets}, std::invalid_argument);
}

// A database that cannot grow (a full disk; here its page cap): the batch that does not fit is
// refused as StoreFull (so the collector keeps its samples and retries), counted, and changes
// nothing; with room again the same batch goes in.
TEST(MetricsStore, AFullDatabaseRefusesTheBatchAsStoreFullAndChangesNothing) {
  const TempDir dir;
  mc::StoreOptions options;
  options.path = (dir.path() / "metrics.sqlite").string();
  std::vector<mc::RoundRecord> batch;
  batch.reserve(2000);
  for (int e = 0; e < 2000; ++e) batch.push_back(round_record("sac", "train", e, three_rates));
  std::vector<mc::RoundRow> kept;
  {
    mc::StoreOptions capped = options;
    capped.max_page_count = 12;  // the schema and a few rounds
    mc::MetricsStore store(capped);
    store.insert(std::span(batch).first(2));
    kept = store.rounds();
    const auto runs = store.runs();
    EXPECT_THROW(store.insert(batch), mc::StoreFull);
    EXPECT_EQ(store.counters().full, 1U);
    EXPECT_EQ(store.counters().rounds.inserted, 2U);
    EXPECT_EQ(store.rounds(), kept);
    EXPECT_EQ(store.runs(), runs);
    EXPECT_NE(mc::render_prometheus(store).find("couav_collector_store_full_total 1\n"),
              std::string::npos);
  }
  mc::MetricsStore roomy(options);
  EXPECT_EQ(roomy.rounds(), kept);
  EXPECT_EQ(roomy.insert(batch).inserted, batch.size() - 2);
  EXPECT_EQ(roomy.count_rounds().rounds, batch.size());
}

// Another connection holding the database's lock past the timeout: the batch is refused as
// StoreBusy (so the collector can retry it), counted, and changes nothing; once the lock is
// released the same batch goes in.
TEST(MetricsStore, ABusyDatabaseRefusesTheBatchAsStoreBusyAndChangesNothing) {
  const TempDir dir;
  const std::string db = (dir.path() / "metrics.sqlite").string();
  mc::StoreOptions options;
  options.path = db;
  options.busy_timeout_ms = 20;
  mc::MetricsStore store(options);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const mc::RoundRecord record = round_record("couav_pro", "train", 0, three_rates);
  EXPECT_THROW(store.insert(record), mc::StoreBusy);
  EXPECT_EQ(store.counters().busy, 1U);
  EXPECT_EQ(store.counters().rounds, mc::KindCounters{});
  EXPECT_TRUE(store.rounds().empty());
  EXPECT_NE(mc::render_prometheus(store).find("couav_collector_store_busy_total 1\n"),
            std::string::npos);
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  EXPECT_EQ(store.insert(record).inserted, 1U);
  EXPECT_EQ(store.rounds().size(), three_rates.size());
}

TEST(MetricsStore, ConcurrentInsertsAndReads) {
  mc::MetricsStore store;
  constexpr int kThreads = 4;
  constexpr int kEpisodes = 40;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    while (!done.load()) {
      const std::string text = mc::render_prometheus(store);
      EXPECT_NE(text.find("couav_rounds_total"), std::string::npos);
      (void)store.count_rounds();
    }
  });
  std::vector<std::thread> writers;
  writers.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    writers.emplace_back([&store, t] {
      for (int e = 0; e < kEpisodes; ++e) {
        // Every writer also repeats its neighbour's round: each round is stored once.
        store.insert(round_record(writer_method(t), "train", e, three_rates));
        store.insert(round_record(writer_method((t + 1) % kThreads), "train", e, three_rates));
      }
    });
  }
  for (auto& w : writers) w.join();
  done = true;
  reader.join();
  EXPECT_EQ(store.count_rounds().rounds, static_cast<std::uint64_t>(kThreads * kEpisodes));
  const mc::Counters c = store.counters();
  EXPECT_EQ(c.rounds.inserted, static_cast<std::uint64_t>(kThreads * kEpisodes));
  EXPECT_EQ(c.rounds.duplicates, static_cast<std::uint64_t>(kThreads * kEpisodes));
}

TEST(MetricsCsv, QuotesFieldsThatNeedIt) {
  EXPECT_EQ(mc::csv_field("plain"), "plain");
  EXPECT_EQ(mc::csv_field(""), "");
  EXPECT_EQ(mc::csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(mc::csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(mc::csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(mc::csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(mc::csv_field(" padded"), "\" padded\"");
  EXPECT_EQ(mc::format_number(0.1), "0.1");
  EXPECT_EQ(mc::format_number(3.0), "3");
  EXPECT_EQ(mc::format_number(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(mc::format_number(1.0 / 3.0), "0.3333333333333333");
}

TEST(MetricsCsv, ExportsTheLongFormatAtomically) {
  mc::MetricsStore store;
  // Nothing a store holds needs quoting (run ids and names are checked): QuotesFieldsThatNeedIt.
  store.insert(round_record("ga", "eval", 3, {{"average_reward", 0.1}}, "run:A"));
  store.insert(round_record("couav_pro", "train", 0, {{"collection_rate", 0.5}}, "run:A"));
  mc::RoundRecord big_seed = round_record("rnd", "train", 2, {{"steps", 120.0}}, "b");
  big_seed.seed = 18446744073709551615ULL;
  store.insert(big_seed);

  const std::string expected =
      "run_id,method,scale,seed,episode,phase,metric,value\n"
      "b,rnd,110,18446744073709551615,2,train,steps,120\n"
      "run:A,couav_pro,110,7,0,train,collection_rate,0.5\n"
      "run:A,ga,110,7,3,eval,average_reward,0.1\n";
  EXPECT_EQ(mc::rounds_csv(store.rounds()), expected);

  const TempDir dir;
  const auto path = dir.path() / "out" / "rounds.csv";
  EXPECT_EQ(mc::export_rounds_csv(store, path), 3U);
  EXPECT_EQ(couav::util::read_file(path), expected);
  mc::RoundQuery eval;
  eval.phase = "eval";
  EXPECT_EQ(mc::export_rounds_csv(store, path, eval), 1U);
  EXPECT_EQ(couav::util::read_file(path),
            "run_id,method,scale,seed,episode,phase,metric,value\n"
            "run:A,ga,110,7,3,eval,average_reward,0.1\n");

  store.insert(training_record(7, {{"critic_loss", 0.75}}));
  EXPECT_EQ(mc::training_csv(store.training()),
            "run_id,method,station,episode,step,metric,value\n"
            "r1,couav_pro,0,0,7,critic_loss,0.75\n");
}

TEST(MetricsPrometheus, EscapesLabelValues) {
  EXPECT_EQ(mc::prometheus_label_value(R"(a\b"c)"
                                       "\n"
                                       "d"),
            R"(a\\b\"c\nd)");
}

TEST(MetricsPrometheus, ExactTextForASmallStore) {
  mc::StoreOptions options;
  options.latency_buckets_s = {0.05, 0.5, 5.0};
  mc::MetricsStore store(options);
  // Label escaping has its own test (EscapesLabelValues): a stored name never needs it.
  const std::string odd_method = "rnd";
  store.insert(round_record("couav_pro", "train", 0, three_rates));
  store.insert(round_record("couav_pro", "train", 1,
                            {{"average_reward", 2.0},
                             {"collection_rate", 0.75},
                             {"completion_rate", 0.5},
                             {"encounters", 3.0}}));
  store.insert(round_record("couav_pro", "train", 1, {{"average_reward", 2.0}}));  // duplicate
  store.insert(
      round_record(odd_method, "eval", 0, {{"average_reward", -0.5}, {"collection_rate", 0.125}}));
  store.insert(training_record(10, {{"alpha", 0.2}, {"critic_loss", 1.25}}));
  store.insert(training_record(20, {{"critic_loss", 0.75}}));
  store.insert(link_record("uplink", 0, 2, 300, 0.5, 1, {0.03125, 0.25}));
  store.insert(link_record("downlink", 1, 1, 100, 0.25, 0, {12.0}));

  const std::string expected =
      R"(# HELP couav_rounds_total Rounds (episodes) whose metrics are stored, by method and phase.
# TYPE couav_rounds_total counter
couav_rounds_total{method="couav_pro",phase="train"} 2
couav_rounds_total{method="rnd",phase="eval"} 1
# HELP couav_last_round_average_reward Average reward per station (total reward / stations) of the last stored round.
# TYPE couav_last_round_average_reward gauge
couav_last_round_average_reward{method="couav_pro",phase="train"} 2
couav_last_round_average_reward{method="rnd",phase="eval"} -0.5
# HELP couav_last_round_collection_ratio Task collection rate (unique tasks collected / |Tk|) of the last stored round.
# TYPE couav_last_round_collection_ratio gauge
couav_last_round_collection_ratio{method="couav_pro",phase="train"} 0.75
couav_last_round_collection_ratio{method="rnd",phase="eval"} 0.125
# HELP couav_last_round_completion_ratio Task completion rate (tasks fully processed / |Tk|) of the last stored round.
# TYPE couav_last_round_completion_ratio gauge
couav_last_round_completion_ratio{method="couav_pro",phase="train"} 0.5
# HELP couav_last_round_processing_time_seconds Take-off of the first UAV to landing of the last, simulated seconds, last stored round.
# TYPE couav_last_round_processing_time_seconds gauge
# HELP couav_last_round_energy_per_uav_joules Mean flight + processing energy per UAV of the last stored round, joules.
# TYPE couav_last_round_energy_per_uav_joules gauge
# HELP couav_last_round_uav_utilisation_ratio Airborne time / (|U| x processing time) of the last stored round.
# TYPE couav_last_round_uav_utilisation_ratio gauge
# HELP couav_last_round_tasks_collected Unique tasks collected in the last stored round.
# TYPE couav_last_round_tasks_collected gauge
# HELP couav_last_round_tasks_completed Tasks fully processed onboard in the last stored round.
# TYPE couav_last_round_tasks_completed gauge
# HELP couav_last_round_duplicate_visits Arrivals at a task another station's UAV already took, last stored round.
# TYPE couav_last_round_duplicate_visits gauge
# HELP couav_last_round_encounters Pairs of UAVs of different stations coming into U2U range, last stored round.
# TYPE couav_last_round_encounters gauge
couav_last_round_encounters{method="couav_pro",phase="train"} 3
# HELP couav_last_round_satellite_messages Satellite sync messages the world counted in the last stored round.
# TYPE couav_last_round_satellite_messages gauge
# HELP couav_last_round_satellite_bytes Satellite sync bytes the world counted in the last stored round.
# TYPE couav_last_round_satellite_bytes gauge
# HELP couav_last_round_steps Simulated steps of the last stored round.
# TYPE couav_last_round_steps gauge
# HELP couav_last_round_decisions Decisions taken in the last stored round.
# TYPE couav_last_round_decisions gauge
# HELP couav_last_round_objective Objective of paper section IV (task values minus weighted energies), last stored round.
# TYPE couav_last_round_objective gauge
# HELP couav_last_round_total_reward Reward summed over all stations and steps of the last stored round.
# TYPE couav_last_round_total_reward gauge
# HELP couav_last_round_missed_decisions Decisions missed by stations silent past the lockstep deadline, last stored round.
# TYPE couav_last_round_missed_decisions gauge
# HELP couav_satellite_messages_total Messages offered to the satellite link, by direction.
# TYPE couav_satellite_messages_total counter
couav_satellite_messages_total{direction="downlink"} 1
couav_satellite_messages_total{direction="uplink"} 2
# HELP couav_satellite_bytes_total Bytes offered to the satellite link, by direction.
# TYPE couav_satellite_bytes_total counter
couav_satellite_bytes_total{direction="downlink"} 100
couav_satellite_bytes_total{direction="uplink"} 300
# HELP couav_satellite_cost_total Satellite link cost (per byte and per message), in the configured cost unit.
# TYPE couav_satellite_cost_total counter
couav_satellite_cost_total{direction="downlink"} 0.25
couav_satellite_cost_total{direction="uplink"} 0.5
# HELP couav_satellite_lost_messages_total Messages the satellite link dropped, by direction.
# TYPE couav_satellite_lost_messages_total counter
couav_satellite_lost_messages_total{direction="downlink"} 0
couav_satellite_lost_messages_total{direction="uplink"} 1
# HELP couav_satellite_latency_seconds One-way latency of delivered satellite messages, simulated seconds.
# TYPE couav_satellite_latency_seconds histogram
couav_satellite_latency_seconds_bucket{direction="downlink",le="0.05"} 0
couav_satellite_latency_seconds_bucket{direction="downlink",le="0.5"} 0
couav_satellite_latency_seconds_bucket{direction="downlink",le="5"} 0
couav_satellite_latency_seconds_bucket{direction="downlink",le="+Inf"} 1
couav_satellite_latency_seconds_sum{direction="downlink"} 12
couav_satellite_latency_seconds_count{direction="downlink"} 1
couav_satellite_latency_seconds_bucket{direction="uplink",le="0.05"} 1
couav_satellite_latency_seconds_bucket{direction="uplink",le="0.5"} 2
couav_satellite_latency_seconds_bucket{direction="uplink",le="5"} 2
couav_satellite_latency_seconds_bucket{direction="uplink",le="+Inf"} 2
couav_satellite_latency_seconds_sum{direction="uplink"} 0.28125
couav_satellite_latency_seconds_count{direction="uplink"} 2
# HELP couav_training_last_value Training statistic (critic loss, alpha, ...) stored last, by method, station (-1 central) and metric.
# TYPE couav_training_last_value gauge
couav_training_last_value{method="couav_pro",station="0",metric="alpha"} 0.2
couav_training_last_value{method="couav_pro",station="0",metric="critic_loss"} 0.75
# HELP couav_collector_records_total Records received since the collector started, by kind and outcome (duplicate: already stored, ignored; superseded: of an episode's attempt a later one replaced).
# TYPE couav_collector_records_total counter
couav_collector_records_total{kind="link",outcome="conflict"} 0
couav_collector_records_total{kind="link",outcome="duplicate"} 0
couav_collector_records_total{kind="link",outcome="inserted"} 2
couav_collector_records_total{kind="link",outcome="invalid"} 0
couav_collector_records_total{kind="link",outcome="superseded"} 0
couav_collector_records_total{kind="round",outcome="conflict"} 0
couav_collector_records_total{kind="round",outcome="duplicate"} 1
couav_collector_records_total{kind="round",outcome="inserted"} 3
couav_collector_records_total{kind="round",outcome="invalid"} 0
couav_collector_records_total{kind="round",outcome="superseded"} 0
couav_collector_records_total{kind="training",outcome="conflict"} 0
couav_collector_records_total{kind="training",outcome="duplicate"} 0
couav_collector_records_total{kind="training",outcome="inserted"} 2
couav_collector_records_total{kind="training",outcome="invalid"} 0
couav_collector_records_total{kind="training",outcome="superseded"} 0
# HELP couav_collector_store_busy_total Batches the database refused because another connection held its lock; each is retried with back-off and changed nothing.
# TYPE couav_collector_store_busy_total counter
couav_collector_store_busy_total 0
# HELP couav_collector_store_full_total Batches the database refused because it could not grow (a full disk); each is retried with back-off and changed nothing.
# TYPE couav_collector_store_full_total counter
couav_collector_store_full_total 0
# HELP couav_rejected_samples_total DDS samples the collector dropped as malformed since it started, by topic.
# TYPE couav_rejected_samples_total counter
)";
  EXPECT_EQ(mc::render_prometheus(store), expected);
}

TEST(MetricsHttpServer, AnswersMetrics404And405OnLoopback) {
  mc::MetricsStore store;
  store.insert(round_record("couav_pro", "train", 0, three_rates));
  mc::HttpServer server({}, [&store] { return mc::render_prometheus(store); });
  EXPECT_EQ(server.port(), 0);
  server.start();  // listening when it returns: no sleep before connecting
  ASSERT_TRUE(server.running());
  ASSERT_NE(server.port(), 0);

  const HttpReply ok =
      http_exchange(server.port(), "GET /metrics HTTP/1.1\r\nHost: localhost\r\n\r\n");
  EXPECT_EQ(ok.status, 200);
  EXPECT_EQ(ok.headers.at("content-type"), "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_EQ(ok.headers.at("content-length"), std::to_string(ok.body.size()));
  EXPECT_EQ(ok.body, mc::render_prometheus(store));
  EXPECT_NE(ok.body.find("couav_rounds_total{method=\"couav_pro\",phase=\"train\"} 1\n"),
            std::string::npos);

  const HttpReply query = http_exchange(server.port(), "GET /metrics?x=1 HTTP/1.0\r\n\r\n");
  EXPECT_EQ(query.status, 200);

  const HttpReply head = http_exchange(server.port(), "HEAD /metrics HTTP/1.1\r\nHost: a\r\n\r\n");
  EXPECT_EQ(head.status, 200);
  EXPECT_TRUE(head.body.empty());

  const HttpReply missing = http_exchange(server.port(), "GET /other HTTP/1.1\r\nHost: a\r\n\r\n");
  EXPECT_EQ(missing.status, 404);

  const HttpReply post = http_exchange(
      server.port(), "POST /metrics HTTP/1.1\r\nHost: a\r\nContent-Length: 5\r\n\r\nhello");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.headers.at("allow"), "GET, HEAD");

  const HttpReply garbage = http_exchange(server.port(), "nonsense\r\n\r\n");
  EXPECT_EQ(garbage.status, 400);

  server.stop();
  EXPECT_FALSE(server.running());
  EXPECT_EQ(server.port(), 0);
  server.stop();  // idempotent
}

TEST(MetricsHttpServer, StopsPromptlyWithAnIdleClientConnected) {
  mc::HttpServerOptions options;
  options.io_timeout_ms = 30000;  // stop() must not wait for this
  mc::HttpServer server(options, [] { return std::string("x 1\n"); });
  server.start();
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(server.port());
  ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  ASSERT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  ::send(fd, "GET /met", 8, MSG_NOSIGNAL);  // half a request, then silence
  const auto begin = std::chrono::steady_clock::now();
  server.stop();
  const auto took = std::chrono::steady_clock::now() - begin;
  EXPECT_LT(took, std::chrono::seconds(2));
  ::close(fd);
}

// A client that connects and sends nothing (or half a request) holds one worker, not the
// server: a scrape meanwhile is answered while the silent connection is still open (before,
// one connection at a time: the scrape waited for the silent one's io_timeout, which closed it).
TEST(MetricsHttpServer, SilentConnectionsDoNotHoldBackAScrape) {
  mc::HttpServerOptions options;
  options.io_timeout_ms = 60000;
  mc::HttpServer server(options, [] { return std::string("x 1\n"); });
  server.start();
  std::vector<int> silent;
  for (int i = 0; i < options.workers - 1; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(server.port());
    ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    ASSERT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
    if (i % 2 == 0) ::send(fd, "GET /met", 8, MSG_NOSIGNAL);  // half a request, then silence
    silent.push_back(fd);
  }
  for (int scrape = 0; scrape < 3; ++scrape) {
    const auto reply = couav::test::http_exchange(server.port(), "GET /metrics HTTP/1.1\r\n\r\n");
    EXPECT_EQ(reply.status, 200);
    EXPECT_EQ(reply.body, "x 1\n");
  }
  for (const int fd : silent) {
    char byte = 0;
    // Still open, nothing sent to it: the server has not given up on it yet.
    EXPECT_EQ(::recv(fd, &byte, 1, MSG_DONTWAIT), -1);
    EXPECT_EQ(errno, EAGAIN);
    ::close(fd);
  }
}

TEST(MetricsHttpServer, RejectsBadAddressesAndBusyPorts) {
  mc::HttpServerOptions bad;
  bad.address = "localhost";  // names are not resolved
  mc::HttpServer named(bad, [] { return std::string(); });
  EXPECT_THROW(named.start(), std::invalid_argument);
  EXPECT_FALSE(named.running());

  mc::HttpServer first({}, [] { return std::string(); });
  first.start();
  mc::HttpServerOptions same;
  same.port = first.port();
  mc::HttpServer second(same, [] { return std::string(); });
  EXPECT_THROW(second.start(), std::runtime_error);
  EXPECT_THROW(first.start(), std::logic_error);
}
