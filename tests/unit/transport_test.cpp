// couav::transport over real Fast DDS and gRPC, in one process: two participants on a domain id
// of this test process exchange samples; waits are on matched status and on data received
// (timeouts only guard failures, nothing sleeps). Also the XML profiles (KEEP_ALL,
// TRANSIENT_LOCAL, UDP-only, Discovery Server) and the gRPC helpers (health, reflection).
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>
#include <thread>
#include <vector>

#include "couav/control/control.grpc.pb.h"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/transport/topics.hpp"

namespace {

using namespace std::chrono_literals;
using couav::transport::Participant;
using couav::transport::Reader;
using couav::transport::TransportError;
using couav::transport::Writer;
namespace msg = couav::msg;
namespace topics = couav::transport::topics;
namespace profiles = couav::transport::profiles;

constexpr auto kGuard = 20s;  // failure guard only

// A domain of its own per test process (ctest runs tests in parallel, one process each).
std::uint32_t test_domain() {
  static const std::uint32_t domain = couav::transport::reserve_free_domain(10);
  return domain;
}

std::string profile_name(std::string_view profile) { return std::string(profile); }

msg::UavReport make_uav(int id, int station) {
  msg::UavReport uav;
  const double b = 100.0 * id;
  uav.id(id);
  uav.station(station);
  uav.phase(static_cast<std::uint8_t>(id % 6));
  uav.position_x(b + 1.5);
  uav.position_y(b + 2.5);
  uav.position_z(b + 3.5);
  uav.last_task(id + 7);
  uav.target_task(id + 8);
  uav.leg_start_x(b + 4.25);
  uav.leg_start_y(b + 5.25);
  uav.leg_start_z(b + 6.25);
  uav.leg_length_m(b + 7.125);
  uav.remaining(b + 8.125);
  uav.battery_flight_j(b + 9.0625);
  uav.battery_process_j(b + 10.0625);
  uav.processing_time_left_s(b + 11.5);
  uav.storage_free_bytes(b + 12.5e9);
  uav.flight_energy_j(b + 13.75);
  uav.processing_energy_j(b + 14.75);
  uav.airborne_time_s(b + 15.5);
  uav.takeoff_time_s(b + 16.5);
  uav.landing_time_s(-1.0);
  uav.tasks_collected(id + 3);
  return uav;
}

void expect_same(const msg::UavReport& a, const msg::UavReport& b) {
  EXPECT_EQ(a.id(), b.id());
  EXPECT_EQ(a.station(), b.station());
  EXPECT_EQ(a.phase(), b.phase());
  EXPECT_EQ(a.position_x(), b.position_x());
  EXPECT_EQ(a.position_y(), b.position_y());
  EXPECT_EQ(a.position_z(), b.position_z());
  EXPECT_EQ(a.last_task(), b.last_task());
  EXPECT_EQ(a.target_task(), b.target_task());
  EXPECT_EQ(a.leg_start_x(), b.leg_start_x());
  EXPECT_EQ(a.leg_start_y(), b.leg_start_y());
  EXPECT_EQ(a.leg_start_z(), b.leg_start_z());
  EXPECT_EQ(a.leg_length_m(), b.leg_length_m());
  EXPECT_EQ(a.remaining(), b.remaining());
  EXPECT_EQ(a.battery_flight_j(), b.battery_flight_j());
  EXPECT_EQ(a.battery_process_j(), b.battery_process_j());
  EXPECT_EQ(a.processing_time_left_s(), b.processing_time_left_s());
  EXPECT_EQ(a.storage_free_bytes(), b.storage_free_bytes());
  EXPECT_EQ(a.flight_energy_j(), b.flight_energy_j());
  EXPECT_EQ(a.processing_energy_j(), b.processing_energy_j());
  EXPECT_EQ(a.airborne_time_s(), b.airborne_time_s());
  EXPECT_EQ(a.takeoff_time_s(), b.takeoff_time_s());
  EXPECT_EQ(a.landing_time_s(), b.landing_time_s());
  EXPECT_EQ(a.tasks_collected(), b.tasks_collected());
}

// An observation with sequences longer than fastddsgen's default bound of 100 elements.
msg::Observation make_observation() {
  msg::Observation obs;
  const int num_tasks = 170;
  obs.run_id("run-transport-1");
  obs.episode(12U);
  obs.step(345);
  obs.time_s(3450.5);
  obs.station(2);
  obs.scenario_seed(0xfedcba9876543210ULL);
  obs.num_tasks(num_tasks);
  for (int i = 0; i < 4; ++i) obs.uavs().push_back(make_uav(8 + i, 2));
  for (int m = 0; m < num_tasks; ++m) {
    obs.collected_since().push_back(m % 3 == 0 ? -1 : m);
    obs.claimed_since().push_back(m % 5 == 0 ? m + 1 : -1);
  }
  obs.last_heard_step({340, 0, 345, -1});
  for (int i = 0; i < 3; ++i) obs.heard_uavs().push_back(make_uav(i, 0));
  obs.heard_steps({340, 339, 0});
  obs.deciding_uavs({8, 10, 11});
  for (std::size_t i = 0; i < obs.deciding_uavs().size(); ++i) {
    for (int m = 0; m <= num_tasks; ++m) {
      obs.masks().push_back(static_cast<std::uint8_t>((m + static_cast<int>(i)) % 2));
    }
  }
  obs.uav_rewards({0.0, 1.25, -0.5, 3.0});
  obs.done(false);
  return obs;
}

msg::Actions make_actions() {
  msg::Actions actions;
  actions.run_id("run-transport-1");
  actions.episode(12U);
  actions.step(345);
  actions.station(2);
  for (int i = 0; i < 3; ++i) {
    msg::Action action;
    action.uav(8 + i);
    action.choice(i == 2 ? 170 : 40 + i);
    actions.actions().push_back(action);
  }
  actions.compute_us(87.5);
  return actions;
}

TEST(Transport, ObservationAndActionsRoundTripWithEveryField) {
  Participant sim(test_domain(), profile_name(profiles::kParticipant),
                  couav::transport::default_profiles_file(), "test_fleet_sim");
  Participant station(test_domain(), profile_name(profiles::kParticipant),
                      couav::transport::default_profiles_file(), "test_station");
  Writer<msg::Observation> obs_writer(sim, topics::kObservation, profiles::kReliableKeepAll);
  Reader<msg::Observation> obs_reader(station, topics::kObservation, profiles::kReliableKeepAll);
  Writer<msg::Actions> act_writer(station, topics::kActions, profiles::kReliableKeepAll);
  Reader<msg::Actions> act_reader(sim, topics::kActions, profiles::kReliableKeepAll);
  ASSERT_TRUE(obs_writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(obs_reader.wait_for_matched(1, kGuard));
  ASSERT_TRUE(act_writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(act_reader.wait_for_matched(1, kGuard));
  EXPECT_EQ(obs_writer.topic(), "couav/observation");

  const msg::Observation sent = make_observation();
  obs_writer.write(sent);
  std::vector<msg::Observation> got;
  ASSERT_TRUE(obs_reader.wait_take(got, 1, kGuard));
  ASSERT_EQ(got.size(), 1U);
  const msg::Observation& obs = got[0];
  EXPECT_EQ(obs.run_id(), sent.run_id());
  EXPECT_EQ(obs.episode(), sent.episode());
  EXPECT_EQ(obs.step(), sent.step());
  EXPECT_EQ(obs.time_s(), sent.time_s());
  EXPECT_EQ(obs.station(), sent.station());
  EXPECT_EQ(obs.scenario_seed(), sent.scenario_seed());
  EXPECT_EQ(obs.num_tasks(), sent.num_tasks());
  ASSERT_EQ(obs.uavs().size(), sent.uavs().size());
  for (std::size_t i = 0; i < obs.uavs().size(); ++i) expect_same(obs.uavs()[i], sent.uavs()[i]);
  EXPECT_EQ(obs.collected_since(), sent.collected_since());
  EXPECT_EQ(obs.claimed_since(), sent.claimed_since());
  EXPECT_EQ(obs.last_heard_step(), sent.last_heard_step());
  ASSERT_EQ(obs.heard_uavs().size(), 3U);
  for (std::size_t i = 0; i < obs.heard_uavs().size(); ++i) {
    expect_same(obs.heard_uavs()[i], sent.heard_uavs()[i]);
  }
  EXPECT_EQ(obs.heard_steps(), sent.heard_steps());
  EXPECT_EQ(obs.deciding_uavs(), sent.deciding_uavs());
  EXPECT_EQ(obs.masks().size(), 3U * 171U);
  EXPECT_EQ(obs.masks(), sent.masks());
  EXPECT_EQ(obs.uav_rewards(), sent.uav_rewards());
  EXPECT_EQ(obs.done(), sent.done());
  EXPECT_TRUE(obs == sent);  // the generated operator== covers every member too

  const msg::Actions reply = make_actions();
  act_writer.write(reply);
  std::vector<msg::Actions> acts;
  ASSERT_TRUE(act_reader.wait_take(acts, 1, kGuard));
  ASSERT_EQ(acts.size(), 1U);
  EXPECT_EQ(acts[0].run_id(), reply.run_id());
  EXPECT_EQ(acts[0].episode(), reply.episode());
  EXPECT_EQ(acts[0].step(), reply.step());
  EXPECT_EQ(acts[0].station(), reply.station());
  ASSERT_EQ(acts[0].actions().size(), reply.actions().size());
  for (std::size_t i = 0; i < reply.actions().size(); ++i) {
    EXPECT_EQ(acts[0].actions()[i].uav(), reply.actions()[i].uav());
    EXPECT_EQ(acts[0].actions()[i].choice(), reply.actions()[i].choice());
  }
  EXPECT_EQ(acts[0].compute_us(), reply.compute_us());
  EXPECT_TRUE(acts[0] == reply);

  EXPECT_FALSE(obs_reader.take().has_value());
  EXPECT_EQ(obs_reader.lost(), 0U);
  EXPECT_EQ(act_reader.lost(), 0U);
}

TEST(Transport, KeepAllDeliversThousandSamplesInOrder) {
  Participant a(test_domain());
  Participant b(test_domain());
  Writer<msg::Actions> writer(a, topics::kActions, profiles::kReliableKeepAll);
  Reader<msg::Actions> reader(b, topics::kActions, profiles::kReliableKeepAll);
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));

  constexpr int kSamples = 1000;
  msg::Actions actions = make_actions();
  for (int i = 0; i < kSamples; ++i) {  // written faster than read: nothing may be dropped
    actions.step(i);
    actions.actions()[0].choice(i % 171);
    writer.write(actions);
  }
  std::vector<msg::Actions> got;
  ASSERT_TRUE(reader.wait_take(got, kSamples, kGuard)) << "received " << got.size();
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kSamples));
  for (int i = 0; i < kSamples; ++i) {
    ASSERT_EQ(got[i].step(), i);
    ASSERT_EQ(got[i].actions()[0].choice(), i % 171);
  }
  EXPECT_TRUE(writer.wait_for_acknowledgments(kGuard));
  EXPECT_FALSE(reader.take().has_value());
  EXPECT_EQ(reader.lost(), 0U);
  EXPECT_EQ(reader.rejected(), 0U);
}

// fleet_sim waits on one DataSignal for the actions of every station, each on its own topic.
TEST(Transport, ASignalSharedByReadersWakesOnASampleOfAnyOfThem) {
  Participant a(test_domain());
  Participant b(test_domain());
  couav::transport::DataSignal signal;
  std::vector<std::unique_ptr<Writer<msg::Actions>>> writers;
  std::vector<std::unique_ptr<Reader<msg::Actions>>> readers;
  for (int g = 0; g < 2; ++g) {
    const std::string topic = topics::station_topic(topics::kActions, g);
    writers.push_back(std::make_unique<Writer<msg::Actions>>(a, topic, profiles::kReliableKeepAll));
    readers.push_back(std::make_unique<Reader<msg::Actions>>(b, topic, profiles::kReliableKeepAll));
    readers.back()->signal_to(&signal);
  }
  for (int g = 0; g < 2; ++g) {
    ASSERT_TRUE(writers[g]->wait_for_matched(1, kGuard));
    ASSERT_TRUE(readers[g]->wait_for_matched(1, kGuard));
  }
  auto mark = signal.mark();
  EXPECT_FALSE(signal.wait_since(mark, std::chrono::milliseconds(50))) << "raised without data";
  for (int g : {1, 0}) {
    mark = signal.mark();
    writers[g]->write(make_actions());
    EXPECT_TRUE(signal.wait_since(mark, kGuard)) << "a sample on reader " << g;
    std::vector<msg::Actions> got;
    EXPECT_TRUE(readers[g]->wait_take(got, 1, kGuard));
  }
  // A sample that arrived after the mark ends the wait at once, even if already taken.
  mark = signal.mark();
  writers[0]->write(make_actions());
  std::vector<msg::Actions> got;
  ASSERT_TRUE(readers[0]->wait_take(got, 1, kGuard));
  EXPECT_TRUE(signal.wait_since(mark, std::chrono::milliseconds(0)));
}

TEST(Transport, TransientLocalMetricsReachALateReader) {
  Participant sim(test_domain());
  Participant collector(test_domain());
  Writer<msg::EpisodeMetrics> writer(sim, topics::kEpisodeMetrics, profiles::kMetrics);
  // More samples than Fast DDS's default limits (the type has no key: one instance).
  constexpr int kEpisodes = 60;
  for (int e = 0; e < kEpisodes; ++e) {
    msg::EpisodeMetrics m;
    m.run_id("late-reader");
    m.method("couav_pro");
    m.scale(170);
    m.seed(42U);
    m.episode(static_cast<std::uint32_t>(e));
    m.phase(static_cast<std::uint8_t>(e % 2));
    msg::Metric reward;
    reward.name("reward");
    reward.value(0.5 * e);
    m.metrics().push_back(reward);
    writer.write(m);
  }
  // Only now does the reader exist.
  Reader<msg::EpisodeMetrics> reader(collector, topics::kEpisodeMetrics, profiles::kMetrics);
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  std::vector<msg::EpisodeMetrics> got;
  ASSERT_TRUE(reader.wait_take(got, kEpisodes, kGuard)) << "received " << got.size();
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kEpisodes));
  std::vector<int> seen(kEpisodes, 0);
  for (const auto& m : got) {
    ASSERT_LT(m.episode(), static_cast<std::uint32_t>(kEpisodes));
    ++seen[m.episode()];
    EXPECT_EQ(m.run_id(), "late-reader");
    EXPECT_EQ(m.method(), "couav_pro");
    EXPECT_EQ(m.phase(), m.episode() % 2);
    ASSERT_EQ(m.metrics().size(), 1U);
    EXPECT_EQ(m.metrics()[0].name(), "reward");
    EXPECT_EQ(m.metrics()[0].value(), 0.5 * m.episode());
  }
  for (int e = 0; e < kEpisodes; ++e) EXPECT_EQ(seen[e], 1) << "episode " << e;
}

msg::EpisodeMetrics numbered_metrics(std::uint32_t episode) {
  msg::EpisodeMetrics m;
  m.run_id("bounded");
  m.method("sac");
  m.episode(episode);
  return m;
}

// The metrics profile bounds a writer's history (docs/INTERFACES.md, "QoS profiles"): written
// with no reader, only the newest max_samples stay for a collector that joins later.
TEST(Transport, AMetricsWriterKeepsItsNewestSamplesForALateReaderAndNoMore) {
  Participant sim(test_domain());
  Participant collector(test_domain());
  Writer<msg::EpisodeMetrics> writer(sim, topics::kEpisodeMetrics, profiles::kMetrics);
  const auto limits = writer.native().get_qos().resource_limits();
  ASSERT_GT(limits.max_samples, 0) << "the metrics history is unbounded";
  const auto kept = static_cast<std::uint32_t>(limits.max_samples);
  const std::uint32_t written = kept + 100;
  for (std::uint32_t e = 0; e < written; ++e) writer.write(numbered_metrics(e));
  Reader<msg::EpisodeMetrics> reader(collector, topics::kEpisodeMetrics, profiles::kMetrics);
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  std::vector<msg::EpisodeMetrics> got;
  ASSERT_TRUE(reader.wait_take(got, kept, kGuard)) << "received " << got.size();
  ASSERT_TRUE(writer.wait_for_acknowledgments(kGuard));
  EXPECT_FALSE(reader.take().has_value()) << "more than the newest " << kept;
  ASSERT_EQ(got.size(), kept);
  for (std::uint32_t i = 0; i < kept; ++i) ASSERT_EQ(got[i].episode(), written - kept + i);
}

// ... and the bound loses nothing for a reader that is matched: three histories' worth pass
// through one that takes as they come (a full history waits for its oldest to be acknowledged).
TEST(Transport, AMatchedMetricsReaderLosesNothingBeyondTheHistoryBound) {
  Participant sim(test_domain());
  Participant collector(test_domain());
  Writer<msg::EpisodeMetrics> writer(sim, topics::kEpisodeMetrics, profiles::kMetrics);
  Reader<msg::EpisodeMetrics> reader(collector, topics::kEpisodeMetrics, profiles::kMetrics);
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  const auto written =
      3U * static_cast<std::uint32_t>(writer.native().get_qos().resource_limits().max_samples);
  std::vector<msg::EpisodeMetrics> got;
  bool all = false;
  std::thread taker([&] { all = reader.wait_take(got, written, kGuard); });
  for (std::uint32_t e = 0; e < written; ++e) writer.write(numbered_metrics(e));
  taker.join();
  ASSERT_TRUE(all) << "received " << got.size() << " of " << written;
  for (std::uint32_t i = 0; i < written; ++i) ASSERT_EQ(got[i].episode(), i);
  EXPECT_EQ(reader.lost(), 0U);
}

TEST(Transport, VolatileReaderCreatedLateGetsNoHistory) {
  Participant a(test_domain());
  Participant b(test_domain());
  Writer<msg::Clock> writer(a, topics::kClock, profiles::kReliableKeepAll);
  msg::Clock clock;
  clock.run_id("volatile");
  clock.step(1);
  writer.write(clock);
  Reader<msg::Clock> reader(b, topics::kClock, profiles::kReliableKeepAll);
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  clock.step(2);
  clock.time_s(2.0);
  clock.phase(1);
  clock.done(true);
  clock.episode(3U);
  writer.write(clock);
  std::vector<msg::Clock> got;
  ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
  ASSERT_EQ(got.size(), 1U);  // step 1 was written before the reader: not replayed
  EXPECT_EQ(got[0].step(), 2);
  EXPECT_TRUE(got[0] == clock);
}

class TransportProfiles : public ::testing::TestWithParam<std::string> {};

// The largest world state the type holds (128 KiB) must be fragmented (UDP datagrams are at
// most 64 KiB); over shared memory and over UDPv4 only (the container profile) it still arrives
// whole.
TEST_P(TransportProfiles, LargeGlobalObservationArrivesWhole) {
  Participant a(test_domain(), GetParam());
  Participant b(test_domain(), GetParam());
  Writer<msg::GlobalObservation> writer(a, topics::kGlobalObservation, profiles::kReliableKeepAll);
  Reader<msg::GlobalObservation> reader(b, topics::kGlobalObservation, profiles::kReliableKeepAll);
  ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
  msg::GlobalObservation sent;
  sent.run_id("large");
  sent.episode(1U);
  sent.step(9);
  sent.scenario_seed(7U);
  sent.world_state().resize(msg::kMaxWorldStateBytes);
  for (std::size_t i = 0; i < sent.world_state().size(); ++i) {
    sent.world_state()[i] = static_cast<std::uint8_t>((i * 131U) % 251U);
  }
  sent.uav_rewards(std::vector<double>(16, 0.25));
  sent.done(true);
  for (int i = 0; i < 3; ++i) {
    sent.step(9 + i);
    writer.write(sent);
  }
  std::vector<msg::GlobalObservation> got;
  ASSERT_TRUE(reader.wait_take(got, 3, kGuard)) << "received " << got.size();
  ASSERT_EQ(got.size(), 3U);
  for (int i = 0; i < 3; ++i) {
    sent.step(9 + i);
    EXPECT_TRUE(got[i] == sent) << "sample " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, TransportProfiles,
                         ::testing::Values(std::string(profiles::kParticipant),
                                           std::string(profiles::kParticipantShm),
                                           std::string(profiles::kParticipantUdp)));

TEST(Transport, DiscoveryServerClientsMatchThroughTheServer) {
  // A port of this process for the server; clients are told where it is through the environment.
  const std::string port = std::to_string(21000 + getpid() % 20000);
  ASSERT_EQ(setenv(couav::transport::kDiscoveryServerEnv, ("127.0.0.1:" + port).c_str(), 1), 0);
  {
    Participant server(test_domain(), profile_name(profiles::kDiscoveryServer));
    Participant a(test_domain(), profile_name(profiles::kParticipantClient));
    Participant b(test_domain(), profile_name(profiles::kParticipantClient));
    Writer<msg::ParticipantInfo> writer(a, topics::kParticipantInfo, profiles::kLatestState);
    Reader<msg::ParticipantInfo> reader(b, topics::kParticipantInfo, profiles::kLatestState);
    ASSERT_TRUE(writer.wait_for_matched(1, kGuard));
    ASSERT_TRUE(reader.wait_for_matched(1, kGuard));
    msg::ParticipantInfo info;
    info.participant("station_agent/1");
    info.role("station_agent");
    info.state(msg::lifecycle::kActive);
    info.config_fingerprint(17);
    msg::ConfigEntry entry;
    entry.key("world.num_tasks");
    entry.value("110");
    info.config().push_back(entry);
    writer.write(info);
    std::vector<msg::ParticipantInfo> got;
    ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
    EXPECT_TRUE(got.at(0) == info);
  }
  ASSERT_EQ(unsetenv(couav::transport::kDiscoveryServerEnv), 0);
}

TEST(Transport, LatestStateKeepsOnlyTheNewestSamplePerInstance) {
  Participant a(test_domain());
  Participant b(test_domain());
  Writer<msg::ParticipantInfo> writer(a, topics::kParticipantInfo, profiles::kLatestState);
  msg::ParticipantInfo info;
  info.role("station_agent");
  for (int station = 0; station < 4; ++station) {
    info.participant("station_agent/" + std::to_string(station));
    for (int configured = 0; configured < 5; ++configured) {
      info.config_fingerprint(configured);
      writer.write(info);
    }
  }
  Reader<msg::ParticipantInfo> reader(b, topics::kParticipantInfo, profiles::kLatestState);
  std::vector<msg::ParticipantInfo> got;
  ASSERT_TRUE(reader.wait_take(got, 4, kGuard));
  ASSERT_EQ(got.size(), 4U);
  for (const auto& h : got) EXPECT_EQ(h.config_fingerprint(), 4U) << h.participant();
}

// The QoS come from deploy/dds/profiles.xml (Fast DDS's defaults differ on every line checked).
// Separate processes default to UDPv4 alone: with Fast DDS 2.9's shared memory, a process
// killed with SIGKILL and started again may never hear its peers (docs/RELIABILITY.md).
TEST(Transport, TheDefaultParticipantProfileHasNoSharedMemory) {
  Participant p(test_domain());
  const auto transports = p.native().get_qos().transport();
  EXPECT_FALSE(transports.use_builtin_transports);
  ASSERT_EQ(transports.user_transports.size(), 1U);
  EXPECT_NE(std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
                transports.user_transports[0]),
            nullptr);
  Participant shm(test_domain(), profile_name(profiles::kParticipantShm));
  EXPECT_TRUE(shm.native().get_qos().transport().use_builtin_transports);
}

TEST(Transport, ProfilesSetTheQos) {
  namespace dds = eprosima::fastdds::dds;
  Participant p(test_domain());
  Writer<msg::Actions> keep_all_w(p, topics::kActions, profiles::kReliableKeepAll);
  Reader<msg::Actions> keep_all_r(p, topics::kActions, profiles::kReliableKeepAll);
  Writer<msg::EpisodeMetrics> metrics_w(p, topics::kEpisodeMetrics, profiles::kMetrics);
  Reader<msg::EpisodeMetrics> metrics_r(p, topics::kEpisodeMetrics, profiles::kMetrics);
  Writer<msg::LinkMetrics> link_w(p, topics::kLinkMetrics, profiles::kLinkMetrics);
  Reader<msg::LinkMetrics> link_r(p, topics::kLinkMetrics, profiles::kLinkMetrics);
  Writer<msg::ParticipantInfo> state_w(p, topics::kParticipantInfo, profiles::kLatestState);
  Reader<msg::ParticipantInfo> state_r(p, topics::kParticipantInfo, profiles::kLatestState);

  struct Limits {
    int samples, instances, per_instance;
  };
  // Every history is bounded (deploy/dds/profiles.xml).
  const auto check = [](const auto& qos, dds::DurabilityQosPolicyKind durability,
                        dds::HistoryQosPolicyKind history, Limits limits) {
    EXPECT_EQ(qos.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(qos.durability().kind, durability);
    EXPECT_EQ(qos.history().kind, history);
    EXPECT_EQ(qos.resource_limits().max_samples, limits.samples);
    EXPECT_EQ(qos.resource_limits().max_instances, limits.instances);
    EXPECT_EQ(qos.resource_limits().max_samples_per_instance, limits.per_instance);
  };
  const Limits lockstep{8192, 8, 1024};
  // No key: one instance; a writer keeps its newest 256 samples (the link's 8192), a reader 8192.
  const Limits metrics_writer{256, 1, 256};
  const Limits link_writer{8192, 1, 8192};
  const Limits metrics_reader{8192, 1, 8192};
  const Limits latest{256, 256, 1};
  check(keep_all_w.native().get_qos(), dds::VOLATILE_DURABILITY_QOS, dds::KEEP_ALL_HISTORY_QOS,
        lockstep);
  check(keep_all_r.native().get_qos(), dds::VOLATILE_DURABILITY_QOS, dds::KEEP_ALL_HISTORY_QOS,
        lockstep);
  check(metrics_w.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS,
        dds::KEEP_ALL_HISTORY_QOS, metrics_writer);
  check(metrics_r.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS,
        dds::KEEP_ALL_HISTORY_QOS, metrics_reader);
  check(link_w.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS, dds::KEEP_ALL_HISTORY_QOS,
        link_writer);
  check(link_r.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS, dds::KEEP_ALL_HISTORY_QOS,
        metrics_reader);
  check(state_w.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS, dds::KEEP_LAST_HISTORY_QOS,
        latest);
  check(state_r.native().get_qos(), dds::TRANSIENT_LOCAL_DURABILITY_QOS, dds::KEEP_LAST_HISTORY_QOS,
        latest);
  EXPECT_EQ(state_w.native().get_qos().history().depth, 1);
  // A metrics writer whose history a paused collector keeps full waits 200 ms, not a lockstep
  // step's worth, before the sample is dropped and counted (service::UnsentSamples); its
  // heartbeat every 100 ms gets a collector that joins a full history to acknowledge sooner.
  for (const auto& qos : {metrics_w.native().get_qos(), link_w.native().get_qos()}) {
    EXPECT_EQ(qos.reliability().max_blocking_time, eprosima::fastrtps::Duration_t(0, 200000000));
    EXPECT_EQ(qos.reliable_writer_qos().times.heartbeatPeriod,
              eprosima::fastrtps::Duration_t(0, 100000000));
  }
  // One participant may hold a writer and a reader of one topic: they match each other.
  EXPECT_TRUE(keep_all_w.wait_for_matched(1, kGuard));
  EXPECT_EQ(keep_all_w.incompatible_qos(), 0);
}

TEST(Transport, ErrorsNameWhatIsWrong) {
  EXPECT_THROW(Participant(233), TransportError);
  try {
    Participant p(test_domain(), "no_such_profile");
    FAIL() << "expected TransportError";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Participant(test_domain(), profile_name(profiles::kParticipant), "/nonexistent.xml"),
               TransportError);
  Participant p(test_domain());
  try {
    Writer<msg::Clock> writer(p, topics::kClock, "no_such_qos");
    FAIL() << "expected TransportError";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_qos"), std::string::npos) << e.what();
  }
  // One topic name, one type.
  Writer<msg::Clock> clock(p, topics::kClock, profiles::kReliableKeepAll);
  Reader<msg::Clock> same(p, topics::kClock, profiles::kReliableKeepAll);  // shares the topic
  EXPECT_THROW((Writer<msg::Actions>{p, topics::kClock, profiles::kReliableKeepAll}),
               TransportError);
}

TEST(Transport, ProfileSelectionFollowsTheEnvironment) {
  ASSERT_EQ(unsetenv(couav::transport::kProfileEnv), 0);
  EXPECT_EQ(couav::transport::default_participant_profile(), "couav_participant");
  ASSERT_EQ(setenv(couav::transport::kProfileEnv, "couav_participant_udp", 1), 0);
  EXPECT_EQ(couav::transport::default_participant_profile(), "couav_participant_udp");
  {
    Participant udp(test_domain());
    EXPECT_EQ(udp.profile(), "couav_participant_udp");
  }
  ASSERT_EQ(unsetenv(couav::transport::kProfileEnv), 0);
  const std::string file = couav::transport::default_profiles_file();
  EXPECT_NE(file.find("profiles.xml"), std::string::npos);
  ASSERT_EQ(setenv(couav::transport::kProfilesFileEnv, "/elsewhere/profiles.xml", 1), 0);
  EXPECT_EQ(couav::transport::default_profiles_file(), "/elsewhere/profiles.xml");
  ASSERT_EQ(unsetenv(couav::transport::kProfilesFileEnv), 0);
}

// $COUAV_DDS_PEERS: each name that resolves becomes a unicast initial peer; one that does not
// (a peer not started yet) is left out rather than failing the participant.
TEST(Transport, PeersOfTheEnvironmentAreTheInitialPeersThatResolve) {
  ASSERT_EQ(setenv(couav::transport::kPeersEnv, "localhost,no-such-peer.invalid,,10.1.2.3", 1), 0);
  ASSERT_EQ(setenv(couav::transport::kPeersTimeoutEnv, "400", 1), 0);  // waited for that long
  Participant p(test_domain());
  ASSERT_EQ(unsetenv(couav::transport::kPeersEnv), 0);
  ASSERT_EQ(unsetenv(couav::transport::kPeersTimeoutEnv), 0);
  std::vector<std::string> peers;
  for (const auto& locator : p.native().get_qos().wire_protocol().builtin.initialPeersList) {
    peers.push_back(eprosima::fastrtps::rtps::IPLocator::ip_to_string(locator));
    EXPECT_EQ(locator.port, 0U);
  }
  EXPECT_EQ(peers, (std::vector<std::string>{"127.0.0.1", "10.1.2.3"}));
  EXPECT_EQ(p.left_out_peers(), (std::vector<std::string>{"no-such-peer.invalid"}));
  EXPECT_TRUE(p.unreached_peers().empty()) << "a name that does not resolve is not unreached yet";
  Participant without(test_domain());
  EXPECT_TRUE(without.native().get_qos().wire_protocol().builtin.initialPeersList.empty());
  EXPECT_TRUE(without.left_out_peers().empty());
  ASSERT_EQ(setenv(couav::transport::kPeersEnv, "localhost", 1), 0);
  ASSERT_EQ(setenv(couav::transport::kPeersTimeoutEnv, "soon", 1), 0);
  EXPECT_THROW({ const Participant refused(test_domain()); }, couav::transport::TransportError);
  ASSERT_EQ(unsetenv(couav::transport::kPeersEnv), 0);
  ASSERT_EQ(unsetenv(couav::transport::kPeersTimeoutEnv), 0);
}

TEST(Transport, LifecycleStatesAgreeBetweenIdlAndProto) {
  EXPECT_EQ(msg::lifecycle::kUnknown, couav::control::STATE_UNKNOWN);
  EXPECT_EQ(msg::lifecycle::kUnconfigured, couav::control::STATE_UNCONFIGURED);
  EXPECT_EQ(msg::lifecycle::kInactive, couav::control::STATE_INACTIVE);
  EXPECT_EQ(msg::lifecycle::kActive, couav::control::STATE_ACTIVE);
  EXPECT_EQ(msg::lifecycle::kFinalized, couav::control::STATE_FINALIZED);
  EXPECT_EQ(couav::control::PHASE_TRAIN, 0);
  EXPECT_EQ(couav::control::PHASE_EVAL, 1);
}

// ---------------------------------------------------------------------------------------------

// A stub of one control service, for the test only.
class StubStation final : public couav::control::StationControl::Service {
 public:
  grpc::Status GetStatus(grpc::ServerContext* /*context*/,
                         const couav::control::GetStatusRequest* /*request*/,
                         couav::control::StationStatus* reply) override {
    reply->set_station(2);
    reply->set_method("couav_pro");
    reply->set_mode(couav::control::PHASE_EVAL);
    reply->set_state(couav::control::STATE_ACTIVE);
    return grpc::Status::OK;
  }
  grpc::Status Checkpoint(grpc::ServerContext* /*context*/,
                          const couav::control::CheckpointRequest* request,
                          couav::control::CheckpointReply* /*reply*/) override {
    if (request->path().empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "path: must not be empty"};
    }
    return grpc::Status::OK;
  }
};

TEST(TransportGrpc, ServerAnswersHealthReflectionAndItsService) {
  StubStation station;
  couav::transport::GrpcServer server = couav::transport::start_server("127.0.0.1:0", station);
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.host(), "127.0.0.1");
  auto channel = couav::transport::make_channel(server.target());

  couav::transport::ServingStatus status{};
  grpc::Status rpc = couav::transport::health_check(channel, "", status);
  ASSERT_TRUE(rpc.ok()) << rpc.error_message();
  EXPECT_EQ(status, couav::transport::ServingStatus::kServing);

  std::vector<std::string> services;
  rpc = couav::transport::list_services(channel, services);
  ASSERT_TRUE(rpc.ok()) << rpc.error_message();
  auto has = [&](const std::string& name) {
    return std::find(services.begin(), services.end(), name) != services.end();
  };
  EXPECT_TRUE(has("couav.control.StationControl"));
  EXPECT_TRUE(has("grpc.health.v1.Health"));
  EXPECT_TRUE(has("grpc.reflection.v1alpha.ServerReflection"));

  auto stub = couav::control::StationControl::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(couav::transport::default_deadline());
  couav::control::StationStatus reply;
  rpc = stub->GetStatus(&context, couav::control::GetStatusRequest(), &reply);
  ASSERT_TRUE(rpc.ok()) << rpc.error_message();
  EXPECT_EQ(reply.station(), 2);
  EXPECT_EQ(reply.method(), "couav_pro");
  EXPECT_EQ(reply.mode(), couav::control::PHASE_EVAL);

  grpc::ClientContext bad;
  bad.set_deadline(couav::transport::default_deadline());
  couav::control::CheckpointReply checkpoint;
  rpc = stub->Checkpoint(&bad, couav::control::CheckpointRequest(), &checkpoint);
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(rpc.error_message().find("path"), std::string::npos);

  server.set_serving(false);
  rpc = couav::transport::health_check(channel, "", status);
  ASSERT_TRUE(rpc.ok()) << rpc.error_message();
  EXPECT_EQ(status, couav::transport::ServingStatus::kNotServing);

  // The port is taken: a second server on it fails loudly instead of sharing it.
  StubStation other;
  EXPECT_THROW(couav::transport::start_server("127.0.0.1:" + std::to_string(server.port()), other),
               TransportError);
  server.shutdown();
}

TEST(TransportGrpc, DefaultsBindLoopbackAndBoundTheDeadline) {
  StubStation station;
  couav::transport::GrpcServer server = couav::transport::start_server(":0", station);
  EXPECT_EQ(server.host(), "127.0.0.1");
  EXPECT_EQ(server.target(), "127.0.0.1:" + std::to_string(server.port()));
  const auto now = std::chrono::system_clock::now();
  const auto deadline = couav::transport::default_deadline();
  EXPECT_GT(deadline, now);
  EXPECT_LE(deadline, now + couav::transport::default_timeout() + 1s);
  ASSERT_EQ(setenv(couav::transport::kGrpcTimeoutEnv, "250", 1), 0);
  EXPECT_EQ(couav::transport::default_timeout(), 250ms);
  ASSERT_EQ(unsetenv(couav::transport::kGrpcTimeoutEnv), 0);

  // A server that is not there: the deadline ends the call.
  server.shutdown();
  server.wait();
  couav::transport::ServingStatus status{};
  const grpc::Status rpc =
      couav::transport::health_check(couav::transport::make_channel(server.target()), "", status,
                                     std::chrono::system_clock::now() + 300ms);
  EXPECT_FALSE(rpc.ok());
}

}  // namespace

// A lease holds its domain id until it ends: two leases at once never share an id, and a process
// that takes one lease after another (couav experiment: one per unit) never runs out, however
// many it takes; here 300 in turn from id 200, where only 33 ids exist.
TEST(Transport, DomainLeasesAreExclusiveAndReleasedWhenTheyEnd) {
  {
    const couav::transport::DomainLease a(200);
    const couav::transport::DomainLease b(200);
    EXPECT_NE(a.id(), b.id());
    EXPECT_GE(a.id(), 200U);
    EXPECT_LE(b.id(), couav::transport::kMaxDomainId);
  }
  for (int unit = 0; unit < 300; ++unit) {
    const couav::transport::DomainLease lease(200);
    ASSERT_LE(lease.id(), couav::transport::kMaxDomainId) << "unit " << unit;
  }
  couav::transport::DomainLease moved(200);
  const std::uint32_t id = moved.id();
  couav::transport::DomainLease taken(std::move(moved));
  EXPECT_EQ(taken.id(), id);
}
