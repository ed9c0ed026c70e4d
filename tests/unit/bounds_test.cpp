// The data plane's bounds (idl/couav.idl, docs/INTERFACES.md "Bounds"): the IDL's constants are
// the configuration's maxima, the largest valid samples fit their types, and a reader refuses
// what does not before decoding it: raw CDR bytes with huge lengths, an oversized payload, a
// boolean that is not 0 or 1 (which the generated code lets escape as an exception).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <functional>
#include <string>
#include <vector>

#include "couav/config/config.hpp"
#include "couav/config/loader.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/topics.hpp"
#include "couav/world/world.hpp"

namespace {

using namespace std::chrono_literals;
using couav::transport::Participant;
using couav::transport::Reader;
using couav::transport::Writer;
using couav::transport::WriterGuid;
using eprosima::fastrtps::rtps::SerializedPayload_t;
namespace msg = couav::msg;
namespace topics = couav::transport::topics;
namespace profiles = couav::transport::profiles;
namespace detail = couav::transport::detail;

constexpr auto kGuard = 20s;  // failure guard only
// The check is on the whole sample: a sequence may pass its own bound by what the sample's
// other fields leave of theirs (a short run id, 16 rewards of 64), then the sample's own
// checks refuse it. This many bytes more than the bound are past any such slack.
constexpr std::size_t kPastTheSlack = 4096;

std::uint32_t test_domain() {
  static const std::uint32_t domain = couav::transport::reserve_free_domain(30);
  return domain;
}

// The configuration accepts `max` for `key` and refuses the next value up.
void expect_schema_maximum(const char* key, std::uint32_t max) {
  couav::config::Config cfg;
  EXPECT_NO_THROW(couav::config::apply_override(cfg, std::string(key) + "=" + std::to_string(max)));
  EXPECT_THROW(couav::config::apply_override(cfg, std::string(key) + "=" + std::to_string(max + 1)),
               couav::config::ConfigError)
      << key;
}

TEST(Bounds, TheIdlBoundsAreTheConfigurationsMaxima) {
  expect_schema_maximum("world.num_tasks", msg::kMaxTasks);
  expect_schema_maximum("world.uavs_per_station", msg::kMaxUavsPerStation);
  expect_schema_maximum("world.num_stations", msg::kMaxStations);
}

// A ParticipantInfo carries every key of the schema, each under the string limit the type's
// maximum size counts; the bound is the schema's size with headroom, not a large number.
TEST(Bounds, EveryConfigurationKeyFitsAParticipantInfo) {
  const auto keys = couav::config::describe_keys(couav::config::Config{});
  EXPECT_LE(keys.size(), msg::kMaxConfigKeys);
  EXPECT_GT(keys.size(), msg::kMaxConfigKeys / 4);
  for (const auto& k : keys) {
    EXPECT_LT(k.key.size() + k.value.size(), 255U) << k.key;
  }
}

TEST(Bounds, TheLargestWorldsStateFitsItsSequence) {
  couav::config::Config cfg;
  cfg.world.num_tasks = static_cast<int>(msg::kMaxTasks);
  cfg.world.uavs_per_station = static_cast<int>(msg::kMaxUavsPerStation);
  couav::world::World world(cfg, {});
  world.reset(7);
  const std::string state = world.save_state();
  EXPECT_LE(state.size(), msg::kMaxWorldStateBytes);
  // The bound is the measured size with headroom, not an arbitrary large number.
  EXPECT_GT(state.size(), msg::kMaxWorldStateBytes / 4);
}

msg::GlobalObservation global_observation(std::size_t state_bytes) {
  msg::GlobalObservation g;
  g.run_id("bounds");
  g.episode(2U);
  g.step(5);
  g.scenario_seed(11U);
  g.world_state(std::vector<std::uint8_t>(state_bytes, 0x5a));
  g.uav_rewards(std::vector<double>(16, 0.5));
  g.done(false);
  return g;
}

// `sample` serialised by the generated type, which checks no bound when it writes.
template <class PubSubT, class T>
std::vector<std::uint8_t> cdr_bytes(const T& sample) {
  PubSubT type;
  SerializedPayload_t payload(static_cast<std::uint32_t>(type.getSerializedSizeProvider(
      const_cast<T*>(&sample))()));  // NOLINT(cppcoreguidelines-pro-type-const-cast)
  EXPECT_TRUE(
      type.serialize(const_cast<T*>(&sample),  // NOLINT(cppcoreguidelines-pro-type-const-cast)
                     &payload));
  return {payload.data, payload.data + payload.length};
}

SerializedPayload_t payload_of(const std::vector<std::uint8_t>& bytes) {
  SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return payload;
}

// Decodes `bytes` with the checked type; returns "" if it decoded, else the refusal's reason.
template <class PubSubT, class T>
std::string refusal_of(const std::vector<std::uint8_t>& bytes) {
  detail::CheckedType<PubSubT> type;
  SerializedPayload_t payload = payload_of(bytes);
  T out;
  const std::uint64_t before = detail::decode_refusals().count;
  const bool decoded = type.deserialize(&payload, &out);
  EXPECT_EQ(detail::decode_refusals().count, before + (decoded ? 0U : 1U));
  return decoded ? "" : detail::decode_refusals().last_reason;
}

TEST(Bounds, AWellFormedSampleDecodes) {
  const msg::GlobalObservation g = global_observation(msg::kMaxWorldStateBytes);
  EXPECT_EQ((refusal_of<msg::GlobalObservationPubSubType, msg::GlobalObservation>(
                cdr_bytes<msg::GlobalObservationPubSubType>(g))),
            "");
}

TEST(Bounds, APayloadLargerThanTheTypesBoundIsRefusedBeforeDecoding) {
  const std::vector<std::uint8_t> bytes = cdr_bytes<msg::GlobalObservationPubSubType>(
      global_observation(msg::kMaxWorldStateBytes + kPastTheSlack));
  // The generated type decodes it (it checks no bound); the checked one refuses it.
  msg::GlobalObservationPubSubType plain;
  SerializedPayload_t payload = payload_of(bytes);
  msg::GlobalObservation out;
  EXPECT_TRUE(plain.deserialize(&payload, &out));
  EXPECT_NE((refusal_of<msg::GlobalObservationPubSubType, msg::GlobalObservation>(bytes))
                .find("more than the type's maximum"),
            std::string::npos);
}

// The offset of the first 4-byte `marker` in `bytes`.
std::size_t offset_of(const std::vector<std::uint8_t>& bytes, std::uint32_t marker) {
  for (std::size_t i = 0; i + 4 <= bytes.size(); ++i) {
    std::uint32_t word = 0;
    std::memcpy(&word, bytes.data() + i, 4);
    if (word == marker) return i;
  }
  ADD_FAILURE() << "marker not found";
  return 0;
}

TEST(Bounds, HugeLengthsAreRefusedBeforeTheyAllocate) {
  msg::Observation obs;
  obs.run_id("huge");
  obs.num_tasks(0x5a5a5a5a);  // a marker: the UAV sequence's length follows it
  obs.uavs().resize(2);
  const std::vector<std::uint8_t> good = cdr_bytes<msg::ObservationPubSubType>(obs);
  const std::size_t length_at = offset_of(good, 0x5a5a5a5aU) + 4;
  for (const std::uint32_t length : {0xffffffffU, 0x10000000U, msg::kMaxUavsPerStation + 1U}) {
    std::vector<std::uint8_t> bytes = good;
    std::memcpy(bytes.data() + length_at, &length, 4);
    EXPECT_NE((refusal_of<msg::ObservationPubSubType, msg::Observation>(bytes)), "") << length;
  }
  // The run id's own length (right after the 4-byte encapsulation header).
  std::vector<std::uint8_t> bytes = good;
  const std::uint32_t huge = 0xfffffff0U;
  std::memcpy(bytes.data() + 4, &huge, 4);
  EXPECT_NE((refusal_of<msg::ObservationPubSubType, msg::Observation>(bytes)), "");
}

TEST(Bounds, ABooleanOtherThanZeroOrOneIsRefusedNotThrown) {
  msg::GlobalObservation g = global_observation(8);
  g.done(true);
  std::vector<std::uint8_t> bytes = cdr_bytes<msg::GlobalObservationPubSubType>(g);
  ASSERT_EQ(bytes.back(), 1U);  // `done`, the type's last field
  bytes.back() = 2;
  msg::GlobalObservationPubSubType plain;
  SerializedPayload_t payload = payload_of(bytes);
  msg::GlobalObservation out;
  EXPECT_ANY_THROW(plain.deserialize(&payload, &out));  // what escaped into a service's loop
  EXPECT_NE((refusal_of<msg::GlobalObservationPubSubType, msg::GlobalObservation>(bytes))
                .find("malformed CDR"),
            std::string::npos);
}

// A foreign writer's raw bytes under the GlobalObservation type name: what a peer that does not
// use the generated code can put on the wire.
class RawGlobalObservation : public eprosima::fastdds::dds::TopicDataType {
 public:
  using Bytes = std::vector<std::uint8_t>;
  RawGlobalObservation() {
    setName(msg::GlobalObservationPubSubType().getName());
    m_typeSize = 4096;  // only the initial payload size: each sample is sized as it is written
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const Bytes& bytes = *static_cast<Bytes*>(data);
    if (bytes.size() > payload->max_size) return false;
    std::copy(bytes.begin(), bytes.end(), payload->data);
    payload->length = static_cast<std::uint32_t>(bytes.size());
    return true;
  }
  bool deserialize(SerializedPayload_t* /*payload*/, void* /*data*/) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<Bytes*>(data)->size()); };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void* /*data*/, eprosima::fastrtps::rtps::InstanceHandle_t* /*handle*/,
              bool /*force_md5*/) override {
    return false;
  }
};

TEST(Bounds, AReaderDropsUndecodableSamplesNamesTheirWriterAndKeepsReading) {
  Participant foreign(test_domain());
  Participant node(test_domain());
  Writer<RawGlobalObservation::Bytes, RawGlobalObservation> raw(foreign, topics::kGlobalObservation,
                                                                profiles::kReliableKeepAll);
  Reader<msg::GlobalObservation> reader(node, topics::kGlobalObservation,
                                        profiles::kReliableKeepAll);
  std::uint64_t refused = 0;
  WriterGuid first_writer;
  std::string why;
  reader.on_refused([&](const WriterGuid& writer, std::uint64_t count, const std::string& reason) {
    if (refused == 0) first_writer = writer;
    refused += count;
    why = reason;
  });
  ASSERT_TRUE(raw.wait_for_matched(1, kGuard));
  ASSERT_TRUE(reader.wait_for_matched(1, kGuard));

  std::vector<std::uint8_t> bad_bool =
      cdr_bytes<msg::GlobalObservationPubSubType>(global_observation(8));
  bad_bool.back() = 7;
  raw.write(cdr_bytes<msg::GlobalObservationPubSubType>(
      global_observation(msg::kMaxWorldStateBytes + kPastTheSlack)));
  raw.write(bad_bool);
  const msg::GlobalObservation good = global_observation(100);
  raw.write(cdr_bytes<msg::GlobalObservationPubSubType>(good));

  std::vector<msg::GlobalObservation> got;
  ASSERT_TRUE(reader.wait_take(got, 1, kGuard));
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0] == good);
  EXPECT_EQ(refused, 2U);
  EXPECT_EQ(first_writer, raw.guid());
  EXPECT_NE(why.find("malformed CDR"), std::string::npos) << why;
}

}  // namespace
