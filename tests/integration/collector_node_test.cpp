// The metrics collector as a service when its database is held by another connection
// (SQLITE_BUSY past the timeout): its worker retries the batch with back-off instead of ending,
// the service stays SERVING, and the sample is stored once the lock is released. DDS waits are
// on matched status; the collector's state is read from its /metrics.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>

#include "couav/metrics_collector/metrics_collector_node.hpp"
#include "couav/metrics_collector/sample_records.hpp"
#include "couav/test/http_client.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/transport/topics.hpp"

namespace {

using namespace std::chrono_literals;
namespace mc = couav::metrics_collector;
namespace msg = couav::msg;
namespace transport = couav::transport;

constexpr auto kGuard = 30s;  // failure guard only

std::uint32_t test_domain() {
  static const std::uint32_t domain = transport::reserve_free_domain(40);
  return domain;
}

// Reads the collector's /metrics until `holds` is true of it; false after the guard.
bool metrics_until(std::uint16_t port, const std::function<bool(const std::string&)>& holds) {
  const auto deadline = std::chrono::steady_clock::now() + kGuard;
  while (std::chrono::steady_clock::now() < deadline) {
    if (holds(couav::test::get_metrics(port))) return true;
    std::this_thread::sleep_for(20ms);  // polls a state the collector publishes, not a delay
  }
  return false;
}

bool has(const std::string& text, const std::string& line) {
  return text.find(line) != std::string::npos;
}

// The value of the unlabelled sample `name` in an exposition (-1 if absent).
long long sample_value(const std::string& text, const std::string& name) {
  const std::size_t at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stoll(text.substr(at + name.size() + 2));
}

TEST(MetricsCollectorNode, ABusyDatabaseDelaysTheSamplesAndLosesNone) {
  const couav::test::TempDir dir;
  const std::string db = (dir.path() / "metrics.sqlite").string();
  mc::NodeOptions options;
  options.domain_id = test_domain();
  options.database_path = db;
  options.database_busy_timeout_ms = 20;
  mc::MetricsCollectorNode node(options);
  const auto http_port = static_cast<std::uint16_t>(node.http_port());

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);

  transport::Participant sim(test_domain());
  transport::Writer<msg::EpisodeMetrics> writer(sim, transport::topics::kEpisodeMetrics,
                                                transport::profiles::kMetrics);
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  msg::EpisodeMetrics m;
  m.run_id("busy");
  m.method("greedy");
  m.scale(40);
  m.seed(1U);
  m.episode(0U);
  m.phase(1);
  msg::Metric reward;
  reward.name("average_reward");
  reward.value(2.5);
  m.metrics().push_back(reward);
  writer.write(m);

  // The collector met the lock at least twice (so it retried) and stored nothing yet.
  ASSERT_TRUE(metrics_until(http_port, [](const std::string& text) {
    return sample_value(text, "couav_collector_store_busy_total") >= 2;
  }));
  EXPECT_TRUE(has(couav::test::get_metrics(http_port),
                  "couav_collector_records_total{kind=\"round\",outcome=\"inserted\"} 0\n"));
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);

  EXPECT_TRUE(metrics_until(http_port, [](const std::string& text) {
    return has(text, "couav_collector_records_total{kind=\"round\",outcome=\"inserted\"} 1\n");
  }));
  transport::ServingStatus status = transport::ServingStatus::kUnknown;
  ASSERT_TRUE(
      transport::health_check(
          transport::make_channel("127.0.0.1:" + std::to_string(node.grpc_port())), "", status)
          .ok());
  EXPECT_EQ(status, transport::ServingStatus::kServing);
  node.stop();
}

// A training sample of no station, and a round of no scale, are refused by field before they
// become records (the store takes any int for either).
TEST(SampleRecords, AStationOrAScaleOutOfRangeIsRefusedByField) {
  msg::TrainingMetrics t;
  t.run_id("r");
  t.method("masac");
  t.episode(0U);
  for (const int station : {-1, 0, 3}) {
    t.station(station);
    EXPECT_NO_THROW((void)mc::to_record(t)) << station;
  }
  for (const int station : {-2, 4, 1 << 30}) {
    t.station(station);
    try {
      (void)mc::to_record(t);
      ADD_FAILURE() << "station " << station << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("training_metrics.station"), std::string::npos);
    }
  }
  msg::EpisodeMetrics m;
  m.run_id("r");
  m.method("greedy");
  m.phase(1);
  m.scale(110);
  EXPECT_NO_THROW((void)mc::to_record(m));
  for (const int scale : {0, -5, 1001}) {
    m.scale(scale);
    EXPECT_THROW((void)mc::to_record(m), std::invalid_argument) << scale;
  }
}

}  // namespace
