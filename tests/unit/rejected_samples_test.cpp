// The record of the DDS samples a node dropped (libs/service rejected_samples.hpp): counts per
// topic, one log line per (topic, writer) that names the writer's GUID and the reason, a bound
// on the writers it names; and the readers' take_all_with_writers (libs/transport) that gives
// each sample's writer, over real Fast DDS on a domain of this test process; the collector's
// exposition of its counts.
#include "couav/service/rejected_samples.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "couav/metrics_collector/export.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/topics.hpp"

namespace {

using couav::service::RejectedSamples;
using couav::transport::WriterGuid;

WriterGuid writer_number(std::size_t n) {
  WriterGuid guid;
  guid.bytes[0] = static_cast<std::uint8_t>(n & 0xffU);
  guid.bytes[1] = static_cast<std::uint8_t>(n >> 8U);
  guid.bytes[15] = 3;  // a user writer's entity kind
  return guid;
}

}  // namespace

// A writer that publishes a malformed sample at every step is logged once, with the topic, the
// field and its GUID, then only counted; each topic keeps its own count, and a reason that
// quotes the wire cannot add a line to the log.
TEST(RejectedSamples, CountsPerTopicAndLogsTheFirstOfEachWriterOnce) {
  std::vector<std::string> lines;
  RejectedSamples record("fleet_sim", [&lines](const std::string& line) { lines.push_back(line); });
  const WriterGuid first = writer_number(1);
  const WriterGuid second = writer_number(2);
  record.track("couav/link/request");
  for (int i = 0; i < 5; ++i) {
    record.reject("couav/actions", first, "actions[0].uav 999 is not a deciding UAV");
  }
  record.reject("couav/actions", second, "actions.compute_us nan is not a compute time");
  record.reject("couav/link/response", first, "link_response.bytes nan\nfleet_sim: forged line");
  EXPECT_EQ(record.counts(),
            (std::map<std::string, std::uint64_t>{
                {"couav/actions", 6}, {"couav/link/request", 0}, {"couav/link/response", 1}}));
  EXPECT_EQ(record.count("couav/actions"), 6U);
  EXPECT_EQ(record.count("couav/clock"), 0U);
  ASSERT_EQ(lines.size(), 3U);
  EXPECT_NE(first.to_string(), second.to_string());
  for (const auto& [line, topic, writer, field] :
       {std::tuple{lines[0], "couav/actions", first, "actions[0].uav 999"},
        std::tuple{lines[1], "couav/actions", second, "actions.compute_us"},
        std::tuple{lines[2], "couav/link/response", first, "link_response.bytes"}}) {
    EXPECT_EQ(line.rfind("fleet_sim: ", 0), 0U) << line;
    EXPECT_NE(line.find(topic), std::string::npos) << line;
    EXPECT_NE(line.find("writer " + writer.to_string()), std::string::npos) << line;
    EXPECT_NE(line.find(field), std::string::npos) << line;
    EXPECT_NE(line.find("only counted"), std::string::npos) << line;
  }
  EXPECT_EQ(lines[2].find('\n'), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("nan\\x0afleet_sim"), std::string::npos) << lines[2];
}

// A peer that makes a new writer for every sample cannot grow the log without bound: past the
// limit, one line says so and the rest is only counted.
TEST(RejectedSamples, StopsNamingNewWritersPastItsLimit) {
  std::vector<std::string> lines;
  RejectedSamples record("satellite_link",
                         [&lines](const std::string& line) { lines.push_back(line); });
  const std::size_t writers = RejectedSamples::kMaxLoggedWriters + 10;
  for (std::size_t n = 0; n < writers; ++n) {
    record.reject("couav/link/request", writer_number(n), std::string(1000, 'x'));
  }
  EXPECT_EQ(record.count("couav/link/request"), writers);
  ASSERT_EQ(lines.size(), RejectedSamples::kMaxLoggedWriters + 1);
  EXPECT_LT(lines[0].size(), RejectedSamples::kMaxReasonBytes + 200);  // the reason is cut
  EXPECT_NE(lines.back().find("only counted"), std::string::npos) << lines.back();
}

TEST(RejectedSamples, CountsEveryRejectionOfConcurrentThreads) {
  RejectedSamples record("metrics_collector", [](const std::string& /*line*/) {});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&record, t] {
      for (int i = 0; i < 1000; ++i) {
        record.reject(t % 2 == 0 ? "couav/metrics/link" : "couav/metrics/episode",
                      writer_number(static_cast<std::size_t>(i % 7)), "bad");
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(record.count("couav/metrics/link"), 2000U);
  EXPECT_EQ(record.count("couav/metrics/episode"), 2000U);
}

// A reader names the writer of each sample (what a service logs when it drops one): the GUID of
// that writer, one per writer, printed as Fast DDS prints it; take_all keeps working alongside.
TEST(RejectedSamples, ReadersNameTheWriterOfEachSample) {
  namespace tp = couav::transport;
  using couav::msg::Actions;
  constexpr auto kGuard = std::chrono::seconds(20);  // failure guard only
  const std::uint32_t domain = tp::reserve_free_domain(10);
  tp::Participant a(domain);
  tp::Participant b(domain);
  tp::Writer<Actions> first(a, tp::topics::kActions, tp::profiles::kReliableKeepAll);
  tp::Writer<Actions> second(a, tp::topics::kActions, tp::profiles::kReliableKeepAll);
  tp::Reader<Actions> reader(b, tp::topics::kActions, tp::profiles::kReliableKeepAll);
  ASSERT_TRUE(first.wait_for_matched(1, kGuard));
  ASSERT_TRUE(second.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(2, kGuard));
  EXPECT_NE(first.guid(), second.guid());
  EXPECT_NE(first.guid().to_string().find('|'), std::string::npos) << first.guid().to_string();
  Actions actions;
  actions.step(1);
  first.write(actions);
  actions.step(2);
  second.write(actions);
  std::vector<tp::FromWriter<Actions>> got;
  for (int i = 0; i < 100 && got.size() < 2; ++i) {
    if (!reader.wait_for_data(kGuard)) break;
    reader.take_all_with_writers(got);
  }
  ASSERT_EQ(got.size(), 2U);
  for (const auto& in : got) {
    EXPECT_EQ(in.writer, in.sample.step() == 1 ? first.guid() : second.guid()) << in.sample.step();
  }
  actions.step(3);
  first.write(actions);
  std::vector<Actions> plain;
  ASSERT_TRUE(reader.wait_take(plain, 1, kGuard));
  EXPECT_EQ(plain[0].step(), 3);
}

// The collector's counts are exposed per topic (its own topic names), after its other families.
TEST(RejectedSamples, TheCollectorExposesItsCountsByTopic) {
  const couav::metrics_collector::MetricsStore store;
  const std::string text = couav::metrics_collector::render_prometheus(
      store, {{"couav/metrics/episode", 0}, {"couav/metrics/link", 3}});
  const std::string family =
      "# TYPE couav_rejected_samples_total counter\n"
      "couav_rejected_samples_total{topic=\"couav/metrics/episode\"} 0\n"
      "couav_rejected_samples_total{topic=\"couav/metrics/link\"} 3\n";
  ASSERT_GE(text.size(), family.size());
  EXPECT_EQ(text.substr(text.size() - family.size()), family) << text;
}
