// A run's provenance (docs/SERVICES.md, "Provenance"): the rules of a RunEvent from the wire,
// and the collector's store keeping each event once, in timeline order, through a version 1
// database brought to version 2.
#include "couav/service/run_events.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <string>

#include "couav/metrics_collector/sample_records.hpp"
#include "couav/metrics_collector/store.hpp"
#include "couav/test/temp_dir.hpp"

namespace mc = couav::metrics_collector;

namespace {

couav::msg::RunEvent valid_event() {
  couav::msg::RunEvent e;
  e.run_id("run-1");
  e.source("satellite_link");
  e.ordinal(3);
  e.phase(1);
  e.episode(2);
  e.step(17);
  e.kind("impairment");
  e.detail("uplink_latency_s 0.25 -> 0.6");
  couav::msg::ConfigEntry fact;
  fact.key("commit");
  fact.value("abc1234");
  e.facts().push_back(fact);
  return e;
}

mc::EventRecord record(std::string source, std::uint32_t sequence, std::string phase, int episode,
                       int step, std::string kind) {
  return {"run-1", std::move(source), sequence, std::move(phase), episode,
          step,    std::move(kind),   "detail", {{"by", "ctl"}}};
}

}  // namespace

TEST(RunEvents, AValidEventConvertsFieldForField) {
  const mc::EventRecord e = mc::to_record(valid_event());
  EXPECT_EQ(e, (mc::EventRecord{"run-1",
                                "satellite_link",
                                3,
                                "eval",
                                2,
                                17,
                                "impairment",
                                "uplink_latency_s 0.25 -> 0.6",
                                {{"commit", "abc1234"}}}));
}

// Each field from the wire is checked before the event is stored, and the error names it.
TEST(RunEvents, EveryBadFieldIsRefusedNamingIt) {
  const auto refusal = [](auto&& edit) {
    couav::msg::RunEvent e = valid_event();
    edit(e);
    return couav::service::run_event_problem(e);
  };
  EXPECT_EQ(refusal([](auto&) {}), "");
  EXPECT_NE(refusal([](auto& e) { e.run_id(""); }).find("run_event.run_id"), std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.source("a b"); }).find("run_event.source"), std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.source("station_agent/1"); }).find("run_event.source"),
            std::string::npos);
  // The link writes its impairment changes and nothing else; fleet_sim everything else.
  EXPECT_NE(refusal([](auto& e) { e.kind("start"); }).find("not written by satellite_link"),
            std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.source("fleet_sim"); }).find("not written by fleet_sim"),
            std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.phase(2); }).find("run_event.phase"), std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.step(-1); }).find("run_event.step"), std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.kind("reboot"); }).find("run_event.kind"), std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.detail("two\nlines"); }).find("run_event.detail"),
            std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.detail(std::string(256, 'x')); }).find("256 bytes"),
            std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.facts()[0].key("a=b"); }).find("run_event.facts[0].key"),
            std::string::npos);
  EXPECT_NE(refusal([](auto& e) { e.facts()[0].value("x\ty"); }).find("run_event.facts[0].value"),
            std::string::npos);
  couav::msg::RunEvent late = valid_event();
  late.episode(1U << 30U);
  EXPECT_THROW(mc::to_record(late), std::invalid_argument);
}

TEST(RunEvents, TheStoreKeepsEachEventOnceInTimelineOrder) {
  mc::MetricsStore store;
  const mc::EventRecord start = record("fleet_sim", 0, "train", 0, 0, "start");
  const mc::EventRecord change = record("satellite_link", 0, "eval", 1, 4, "impairment");
  const mc::EventRecord note = record("fleet_sim", 1, "train", 3, 9, "note");
  EXPECT_EQ(store.insert(change).inserted, 1U);
  EXPECT_EQ(store.insert(note).inserted, 1U);
  EXPECT_EQ(store.insert(start).inserted, 1U);
  EXPECT_EQ(store.insert(start).duplicates, 1U);  // delivered again: counted, not stored twice
  mc::EventRecord other = note;
  other.detail = "another detail";
  const mc::InsertResult conflict = store.insert(other);
  EXPECT_EQ(conflict.conflicts, 1U);
  ASSERT_EQ(conflict.errors.size(), 1U);
  EXPECT_NE(conflict.errors[0].find("source=\"fleet_sim\", sequence=1"), std::string::npos);
  mc::EventRecord bad = note;
  bad.sequence = 2;
  bad.detail = "a\nb";
  EXPECT_EQ(store.insert(bad).invalid, 1U);
  // Training before evaluation, then by episode and step.
  EXPECT_EQ(store.events("run-1"), (std::vector<mc::EventRecord>{start, note, change}));
  EXPECT_TRUE(store.events("run-2").empty());
}

TEST(RunEvents, ARunsProvenanceIsItsStartEventsFacts) {
  mc::MetricsStore store;
  mc::EventRecord start = record("fleet_sim", 0, "train", 0, 0, "start");
  start.facts = {{"commit", "abc1234"}, {"security", "dds-security+grpc-mtls"}};
  store.insert(start);
  store.insert(record("fleet_sim", 1, "train", 0, 5, "note"));
  const auto runs = store.runs();
  ASSERT_EQ(runs.size(), 1U);
  EXPECT_EQ(runs[0].events, 2U);
  EXPECT_EQ(runs[0].provenance, start.facts);
}

// A database written before run events (schema version 1) opens, gains the table, and keeps
// what it held.
TEST(RunEvents, AVersionOneDatabaseIsBroughtToTheCurrentVersion) {
  const couav::test::TempDir dir;
  const std::string path = (dir.path() / "v1.db").string();
  {
    mc::MetricsStore store(mc::StoreOptions{.path = path});
    store.insert(mc::RoundRecord{"old", "greedy", 20, 1, 0, "eval", {{"average_reward", 1.5}}});
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "DROP TABLE run_events; DROP INDEX links_by_attempt;"
                         " ALTER TABLE links DROP COLUMN attempt;"
                         " PRAGMA user_version = 1",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  mc::MetricsStore store(mc::StoreOptions{.path = path});
  EXPECT_EQ(store.rounds().size(), 1U);
  EXPECT_EQ(store.insert(record("fleet_sim", 0, "train", 0, 0, "start")).inserted, 1U);
  EXPECT_EQ(store.events("run-1").size(), 1U);
}
