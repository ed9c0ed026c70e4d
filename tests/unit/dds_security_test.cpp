// DDS Security over real Fast DDS (docs/SECURITY.md, "DDS Security"): participants of a keystore
// made by the code of `couav security init` match and exchange data on the topics their grants
// allow; a participant without an identity from the keystore's CA is never matched; an
// identity may not write or read a topic its permissions do not grant. Every negative check
// follows a positive one on the same topic (a legitimate reader received the sample, the
// writer saw it acknowledged), so nothing waits on a sleep.
#include "couav/transport/dds_security.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "couav/security/keystore.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/topics.hpp"

namespace {

using namespace std::chrono_literals;
namespace tp = couav::transport;
namespace topics = couav::transport::topics;
namespace profiles = couav::transport::profiles;
namespace msg = couav::msg;

constexpr auto kGuard = 30s;  // failure guard only

std::uint32_t test_domain() {
  static const std::uint32_t domain = tp::reserve_free_domain(20);
  return domain;
}

// One keystore per test process: couav's grants and two of the tests' own.
const std::filesystem::path& keystore() {
  static const couav::test::TempDir* dir = [] {
    auto* d = new couav::test::TempDir();  // lives for the process
    std::vector<tp::Grant> grants = tp::couav_grants();
    // May read the metrics, nothing else: a dashboard's identity.
    grants.push_back({.identity = "metrics_reader",
                      .publish = {},
                      .subscribe = {std::string(topics::kEpisodeMetrics)}});
    const auto spec = tp::keystore_spec(grants);
    static_cast<void>(couav::security::init_keystore(d->path(), spec, false));
    return d;
  }();
  return dir->path();
}

// Another CA's keystore with the same identity names: a stranger's keys.
const std::filesystem::path& strangers_keystore() {
  static const couav::test::TempDir* dir = [] {
    auto* d = new couav::test::TempDir();
    static_cast<void>(
        couav::security::init_keystore(d->path(), tp::keystore_spec(tp::couav_grants()), false));
    return d;
  }();
  return dir->path();
}

tp::Participant secured(const std::string& name, const std::filesystem::path& store = keystore()) {
  return tp::Participant(test_domain(), tp::default_participant_profile(),
                         tp::default_profiles_file(), name, store.string());
}

msg::Observation observation(int station, int step) {
  msg::Observation o;
  o.station(station);
  o.step(step);
  return o;
}

std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

TEST(DdsSecurity, TheDocumentsProtectAsAskedAndGrantEachIdentityItsTopicsOnly) {
  const std::string encrypted = tp::governance_xml();
  EXPECT_NE(encrypted.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(encrypted.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(encrypted.find("<enable_write_access_control>true"), std::string::npos);
  for (const auto& grant : tp::couav_grants()) {
    SCOPED_TRACE(grant.identity);
    const std::string xml = tp::permissions_xml(grant, "CN=" + grant.identity, "a", "b");
    EXPECT_EQ(occurrences(xml, "<topic>"), grant.publish.size() + grant.subscribe.size());
    EXPECT_NE(xml.find("<default>DENY</default>"), std::string::npos);
    const bool fleet = grant.identity == "fleet_sim";
    for (int g = 0; g < 4; ++g) {
      const std::string topic = topics::station_topic(topics::kObservation, g);
      const bool publishes = std::count(grant.publish.begin(), grant.publish.end(), topic) > 0;
      const bool reads = std::count(grant.subscribe.begin(), grant.subscribe.end(), topic) > 0;
      EXPECT_EQ(publishes, fleet) << topic;
      EXPECT_EQ(reads, grant.identity == "station_agent_" + std::to_string(g)) << topic;
    }
    // Each station's actions on a topic of its own: written by that station, read by fleet_sim.
    for (int g = -1; g < 4; ++g) {
      const std::string topic = topics::station_topic(topics::kActions, g);
      const bool writes = std::count(grant.publish.begin(), grant.publish.end(), topic) > 0;
      const bool reads = std::count(grant.subscribe.begin(), grant.subscribe.end(), topic) > 0;
      EXPECT_EQ(writes,
                grant.identity == tp::identity_of(g < 0 ? "station_agent/central"
                                                        : "station_agent/" + std::to_string(g)))
          << topic;
      EXPECT_EQ(reads, fleet) << topic;
    }
  }
}

TEST(DdsSecurity, ParticipantsOfTheKeystoreMatchOnTheirGrantedTopicsAndExchangeData) {
  tp::Participant fleet = secured("fleet_sim");
  tp::Participant station = secured("station_agent/0");
  tp::Writer<msg::Observation> writer(fleet, topics::station_topic(topics::kObservation, 0),
                                      profiles::kReliableKeepAll);
  tp::Reader<msg::Observation> reader(station, topics::station_topic(topics::kObservation, 0),
                                      profiles::kReliableKeepAll);
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  writer.write(observation(0, 7));
  std::vector<msg::Observation> got;
  ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
  EXPECT_EQ(got[0].step(), 7);
}

// Without an identity, or with one of another CA, a participant matches nobody of the run:
// the secured writer and reader each match exactly their one legitimate peer, and the station
// takes the real observation and none of the forged ones. (The outsiders may match among
// themselves: that is no business of the run's.)
TEST(DdsSecurity, AParticipantWithoutAnIdentityFromTheCaIsNeverMatched) {
  tp::Participant fleet = secured("fleet_sim");
  tp::Participant station = secured("station_agent/0");
  tp::Participant unsecured(test_domain(), tp::default_participant_profile(),
                            tp::default_profiles_file(), "station_agent/0");
  // The same names, certified by another CA.
  tp::Participant stranger_station = secured("station_agent/0", strangers_keystore());
  tp::Participant stranger_fleet = secured("fleet_sim", strangers_keystore());
  const std::string topic = topics::station_topic(topics::kObservation, 0);
  tp::Writer<msg::Observation> writer(fleet, topic, profiles::kReliableKeepAll);
  tp::Reader<msg::Observation> reader(station, topic, profiles::kReliableKeepAll);
  tp::Reader<msg::Observation> unsecured_reader(unsecured, topic, profiles::kReliableKeepAll);
  tp::Writer<msg::Observation> unsecured_writer(unsecured, topic, profiles::kReliableKeepAll);
  tp::Reader<msg::Observation> stranger_reader(stranger_station, topic, profiles::kReliableKeepAll);
  tp::Writer<msg::Observation> stranger_writer(stranger_fleet, topic, profiles::kReliableKeepAll);
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  // Forged rounds first, then the real one.
  unsecured_writer.write(observation(0, 99));
  stranger_writer.write(observation(0, 98));
  writer.write(observation(0, 7));
  std::vector<msg::Observation> got;
  ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
  ASSERT_TRUE(writer.wait_for_acknowledgments(kGuard));
  EXPECT_EQ(got[0].step(), 7);
  EXPECT_FALSE(reader.take().has_value()) << "a forged observation reached the station";
  EXPECT_EQ(writer.matched(), 1) << "fleet_sim's writer matched a reader without the identity";
  EXPECT_EQ(reader.matched(), 1) << "the station matched a writer without the identity";
  for (tp::Reader<msg::Observation>* outsider : {&unsecured_reader, &stranger_reader}) {
    std::vector<msg::Observation> heard;
    outsider->take_all(heard);
    for (const auto& o : heard) EXPECT_NE(o.step(), 7) << "an outsider read the real observation";
  }
}

template <class Entity>
void expect_refused(tp::Participant& participant, const std::string& topic) {
  try {
    Entity entity(participant, topic, profiles::kReliableKeepAll);
    ADD_FAILURE() << "created on " << topic << " without a grant";
  } catch (const tp::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find(topic), std::string::npos) << e.what();
  }
}

TEST(DdsSecurity, AnIdentityCanNeitherWriteNorReadATopicItsPermissionsDoNotGrant) {
  tp::Participant station1 = secured("station_agent/1");
  // Station 1 may not publish observations (fleet_sim's), nor read station 0's.
  expect_refused<tp::Writer<msg::Observation>>(station1,
                                               topics::station_topic(topics::kObservation, 0));
  expect_refused<tp::Writer<msg::Observation>>(station1,
                                               topics::station_topic(topics::kObservation, 1));
  expect_refused<tp::Reader<msg::Observation>>(station1,
                                               topics::station_topic(topics::kObservation, 0));
  expect_refused<tp::Writer<msg::EpisodeMetrics>>(station1, std::string(topics::kEpisodeMetrics));
  // Nor write another station's actions, or the central agent's.
  expect_refused<tp::Writer<msg::Actions>>(station1, topics::station_topic(topics::kActions, 0));
  expect_refused<tp::Writer<msg::Actions>>(station1, topics::station_topic(topics::kActions, -1));
  // The metrics reader may read round metrics, and only that.
  tp::Participant fleet = secured("fleet_sim");
  tp::Participant dashboard = secured("metrics_reader");
  expect_refused<tp::Reader<msg::Observation>>(dashboard,
                                               topics::station_topic(topics::kObservation, 0));
  expect_refused<tp::Reader<msg::Actions>>(dashboard, topics::station_topic(topics::kActions, 0));
  expect_refused<tp::Writer<msg::EpisodeMetrics>>(dashboard, std::string(topics::kEpisodeMetrics));
  tp::Writer<msg::EpisodeMetrics> metrics(fleet, topics::kEpisodeMetrics, profiles::kMetrics);
  tp::Reader<msg::EpisodeMetrics> reader(dashboard, topics::kEpisodeMetrics, profiles::kMetrics);
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  msg::EpisodeMetrics m;
  m.run_id("secured");
  metrics.write(m);
  std::vector<msg::EpisodeMetrics> got;
  ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
  EXPECT_EQ(got[0].run_id(), "secured");
}

TEST(DdsSecurity, AKeystoreFileThatIsMissingIsNamedBeforeFastDdsSeesIt) {
  try {
    tp::Participant p = secured("no_such_identity");
    FAIL() << "a participant was made without its enclave";
  } catch (const couav::security::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_identity"), std::string::npos) << e.what();
  }
}

TEST(DdsSecurity, APeerWhoseHandshakeSucceededIsNotPending) {
  tp::Participant fleet = secured("fleet_sim");
  tp::Participant station = secured("station_agent/0");
  ASSERT_TRUE(fleet.wait_authorized(1, kGuard));
  ASSERT_TRUE(station.wait_authorized(1, kGuard));
  EXPECT_TRUE(fleet.stalled_peers(0ms).empty());
  EXPECT_TRUE(station.stalled_peers(0ms).empty());
  tp::Participant unsecured(test_domain(), tp::default_participant_profile(),
                            tp::default_profiles_file(), "plain");
  EXPECT_TRUE(unsecured.stalled_peers(0ms).empty()) << "an unsecured participant has no handshakes";
}

// A measurement, run by hand (docs/SECURITY.md, "A handshake that never ends"): how often
// Fast DDS 2.9.1 leaves a handshake pending when N (default 7) secured participants start at
// once, over ROUNDS (default 20) rounds, each pending pair given 8 s.
//   build/release/tests/dds_security_test --gtest_also_run_disabled_tests
//     --gtest_filter='*HowOftenParticipantsStartingTogetherStall*'
TEST(DdsSecurity, DISABLED_HowOftenParticipantsStartingTogetherStall) {
  const char* n_text = std::getenv("N");
  const char* rounds_text = std::getenv("ROUNDS");
  const int n = n_text != nullptr ? std::atoi(n_text) : 7;
  const int rounds = rounds_text != nullptr ? std::atoi(rounds_text) : 20;
  const std::vector<std::string> names = {"metrics_collector", "satellite_link",  "station_agent/0",
                                          "station_agent/1",   "station_agent/2", "station_agent/3",
                                          "fleet_sim"};
  ASSERT_TRUE(n >= 2 && n <= static_cast<int>(names.size()));
  int stalled_rounds = 0;
  for (int r = 0; r < rounds; ++r) {
    std::vector<std::unique_ptr<tp::Participant>> participants;
    for (int i = 0; i < n; ++i) {
      participants.push_back(std::make_unique<tp::Participant>(
          test_domain(), tp::default_participant_profile(), tp::default_profiles_file(),
          names[static_cast<std::size_t>(i)], keystore().string()));
    }
    bool all = true;
    for (auto& p : participants)
      all = p->wait_authorized(static_cast<std::size_t>(n - 1), 8s) && all;
    if (!all) ++stalled_rounds;
  }
  std::cout << "participants " << n << ": " << stalled_rounds << " of " << rounds
            << " rounds with a handshake still pending after 8 s\n";
}

}  // namespace
