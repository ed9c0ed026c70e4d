// A small wrapper over Fast DDS 2.9 so services do not repeat its boilerplate: a Participant
// (one DomainParticipant with one Publisher and one Subscriber), typed Writer<T> and Reader<T>
// whose QoS come from XML profiles (deploy/dds/profiles.xml, never from code), waits on matched
// status and on data (condition variables fed by listeners, never sleeps), and writes that throw
// instead of failing silently. No torch, no algorithm library here.
//
// Lifetime: every Writer and Reader must be destroyed before the Participant it was made from.
// Writers and readers are thread-safe (Fast DDS is); their waits may be called from any thread.
#pragma once

#include <array>
#include <chrono>
#include <compare>
#include <cstdint>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "couav/transport/checked_type.hpp"
#include "couav/transport/data_signal.hpp"
#include "couav/transport/error.hpp"
#include "couav/transport/msgs.hpp"
#include "couav/transport/topics.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class DataWriter;
class DataReader;
}  // namespace eprosima::fastdds::dds

namespace couav::transport {

/// Path of the Fast DDS XML profiles file.
inline constexpr const char* kProfilesFileEnv = "COUAV_DDS_PROFILES";
/// Participant profile name (e.g. couav_participant_udp in containers).
inline constexpr const char* kProfileEnv = "COUAV_DDS_PROFILE";
/// host:port of the Discovery Server, for the couav_participant_client profile.
inline constexpr const char* kDiscoveryServerEnv = "COUAV_DDS_DISCOVERY_SERVER";
/// Comma-separated host names (or IPv4 addresses) of the peers a participant announces itself
/// to by unicast, where multicast does not reach (a swarm's overlay network, with DDS Security,
/// which the Discovery Server cannot be combined with in Fast DDS 2.9). They are resolved when
/// the participant is made, waiting up to $COUAV_DDS_PEERS_TIMEOUT_MS (default 30000) for every
/// one: two peers that started together and each left the other out would never match (Fast
/// DDS 2.9 cannot add an initial peer later). One still unresolved then (a peer not running) is
/// left out, said on stderr: it announces itself to this one when it starts, which is enough
/// unless it too was made before this one's name resolved (a swarm adds a task to its DNS only
/// once healthy): Participant::unreached_peers then names it, for its owner to make the
/// participant anew (ManagedNode does).
/// A timeout that is not a number of milliseconds in 0..3600000 throws TransportError.
inline constexpr const char* kPeersEnv = "COUAV_DDS_PEERS";
inline constexpr const char* kPeersTimeoutEnv = "COUAV_DDS_PEERS_TIMEOUT_MS";

/// $COUAV_DDS_PROFILES if set; else the source tree's deploy/dds/profiles.xml if it exists;
/// else the installed <prefix>/share/couav/dds/profiles.xml. Throws TransportError if the
/// chosen file does not exist.
[[nodiscard]] std::string default_profiles_file();
/// $COUAV_DDS_PROFILE if set and not empty, else `fallback`.
[[nodiscard]] std::string default_participant_profile(
    std::string_view fallback = profiles::kParticipant);

/// Highest domain id whose UDP ports Fast DDS can compute (RTPS port mapping).
inline constexpr std::uint32_t kMaxDomainId = 232;

/// A DDS domain id no other holder on this machine has (an flock on
/// /tmp/couav-dds-domain-<id>.lock), held for the lease's lifetime: runs and tests that start
/// at the same time on one machine never share a domain, so their samples never meet, and a
/// process that runs one unit after another (couav experiment) frees each unit's id when the
/// unit ends. Move-only; the lock is released by the destructor or when the process ends.
class DomainLease {
 public:
  /// Searches from `first`; throws TransportError if every id up to kMaxDomainId is taken.
  explicit DomainLease(std::uint32_t first);
  ~DomainLease();
  DomainLease(DomainLease&& other) noexcept;
  DomainLease& operator=(DomainLease&& other) noexcept;
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  [[nodiscard]] std::uint32_t id() const { return id_; }

 private:
  std::uint32_t id_ = 0;
  int fd_ = -1;
};

/// A domain id held until this process ends (a DomainLease that is never released): for
/// processes that use one domain for their whole life (tests, `couav run`).
[[nodiscard]] std::uint32_t reserve_free_domain(std::uint32_t first);

/// One DomainParticipant made from an XML participant profile, with one Publisher and one
/// Subscriber (default QoS) shared by every Writer and Reader made from it. RAII: the destructor
/// deletes every entity it contains.
class Participant {
 public:
  /// Loads `profiles_file` (once per process), creates the participant on `domain_id` from
  /// `profile`. For a Discovery Server client profile, $COUAV_DDS_DISCOVERY_SERVER (host:port)
  /// replaces the server locators of the profile. `name` (optional) is the participant name
  /// seen by discovery tools. With a `keystore` (a folder made by `couav security init`), the
  /// participant enables DDS Security with the enclave of its name (identity_of(name),
  /// dds_security.hpp): it then matches only participants the keystore's CA vouches for, on
  /// the topics its permissions grant. Throws TransportError, or security::SecurityError
  /// naming a keystore file that is missing or does not verify.
  explicit Participant(std::uint32_t domain_id, std::string profile = default_participant_profile(),
                       std::string profiles_file = default_profiles_file(),
                       const std::string& name = {}, const std::string& keystore = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) = delete;
  Participant& operator=(Participant&&) = delete;

  [[nodiscard]] std::uint32_t domain_id() const;
  [[nodiscard]] const std::string& profile() const;
  [[nodiscard]] const std::string& profiles_file() const;
  /// The DDS Security identity (enclave) it uses; empty when it is not secured.
  [[nodiscard]] const std::string& security_identity() const;
  /// Waits until DDS Security has authorized `count` remote participants; false on timeout.
  bool wait_authorized(std::size_t count, std::chrono::milliseconds timeout);
  /// The GUID prefixes of remote participants discovered at least `age` ago whose DDS Security
  /// handshake has neither succeeded nor failed (always empty without security). A handshake
  /// here takes well under 2 s; one still pending after seconds is the Fast DDS 2.9.1 stall of
  /// docs/SECURITY.md, which only a new participant (a new GUID) gets past.
  [[nodiscard]] std::vector<std::string> stalled_peers(std::chrono::milliseconds age) const;
  /// The names of $COUAV_DDS_PEERS that did not resolve when it was made (left out of its
  /// initial peers).
  [[nodiscard]] const std::vector<std::string>& left_out_peers() const;
  /// Of left_out_peers(), those that resolve now to IPv4 addresses none of which a discovered
  /// participant announced: a peer this one may never match, since neither has the other as an
  /// initial peer. Resolves names (DNS): not for a hot path.
  [[nodiscard]] std::vector<std::string> unreached_peers() const;

  [[nodiscard]] eprosima::fastdds::dds::DomainParticipant& native();
  [[nodiscard]] eprosima::fastdds::dds::Publisher& publisher();
  [[nodiscard]] eprosima::fastdds::dds::Subscriber& subscriber();

  /// The participant's Topic of that name, created (and its type registered) on first use;
  /// reference-counted so several writers and readers share it. Throws TransportError if the
  /// topic exists with another type. Used by Writer and Reader.
  eprosima::fastdds::dds::Topic& acquire_topic(std::string_view name,
                                               const eprosima::fastdds::dds::TypeSupport& type);
  void release_topic(eprosima::fastdds::dds::Topic& topic);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The GUID of the DataWriter that wrote a sample: its participant's 12-byte prefix, then its
/// 4-byte entity id. What a log names a misbehaving writer by; comparable, so a set of writers
/// already reported can hold it.
struct WriterGuid {
  std::array<std::uint8_t, 16> bytes{};
  /// As Fast DDS prints a GUID_t ("1.f.3c.…|0.0.1.3").
  [[nodiscard]] std::string to_string() const;
  // The NOLINT: clang-tidy 14 sees the 0 that a defaulted <=> compares with as a null pointer
  // (there is no pointer here).
  friend auto operator<=>(const WriterGuid&,
                          const WriterGuid&) = default;  // NOLINT(modernize-use-nullptr)
};

/// A sample and the writer it came from (Reader::take_all_with_writers).
template <class T>
struct FromWriter {
  T sample;
  WriterGuid writer;
};

/// Called by a reader's takes for samples it could not decode (detail::CheckedType): `count`
/// refused since the last call, the writer of the first of them (a zero GUID if Fast DDS did
/// not say) and why the last one was refused.
using RefusedSamples =
    std::function<void(const WriterGuid& writer, std::uint64_t count, const std::string& why)>;

namespace detail {

/// The type-erased part of Writer<T>: everything but the sample type.
class WriterCore {
 public:
  WriterCore(Participant& participant, std::string_view topic, std::string_view profile,
             const eprosima::fastdds::dds::TypeSupport& type);
  ~WriterCore();
  WriterCore(const WriterCore&) = delete;
  WriterCore& operator=(const WriterCore&) = delete;
  WriterCore(WriterCore&&) = delete;
  WriterCore& operator=(WriterCore&&) = delete;

  void write(const void* sample);
  bool try_write(const void* sample);
  [[nodiscard]] WriterGuid guid() const;
  [[nodiscard]] int matched() const;
  [[nodiscard]] bool matches_participant_of(const WriterGuid& endpoint) const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout);
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  [[nodiscard]] int incompatible_qos() const;
  [[nodiscard]] const std::string& topic() const;
  [[nodiscard]] eprosima::fastdds::dds::DataWriter& native();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The type-erased part of Reader<T>.
class ReaderCore {
 public:
  ReaderCore(Participant& participant, std::string_view topic, std::string_view profile,
             const eprosima::fastdds::dds::TypeSupport& type);
  ~ReaderCore();
  ReaderCore(const ReaderCore&) = delete;
  ReaderCore& operator=(const ReaderCore&) = delete;
  ReaderCore(ReaderCore&&) = delete;
  ReaderCore& operator=(ReaderCore&&) = delete;

  /// Takes the next sample with valid data into `sample` (skipping dispose/unregister
  /// notifications), and its writer's GUID into `writer` if given; false when none is left.
  bool take_next(void* sample, WriterGuid* writer = nullptr);
  void on_refused(RefusedSamples handler);
  void signal_to(DataSignal* signal);
  [[nodiscard]] std::uint64_t unread() const;
  bool wait_for_data(std::chrono::milliseconds timeout);
  [[nodiscard]] int matched() const;
  [[nodiscard]] bool matches_participant_of(const WriterGuid& endpoint) const;
  bool wait_for_matched(int count, std::chrono::milliseconds timeout);
  [[nodiscard]] std::uint64_t lost() const;
  [[nodiscard]] std::uint64_t rejected() const;
  [[nodiscard]] int incompatible_qos() const;
  [[nodiscard]] const std::string& topic() const;
  [[nodiscard]] eprosima::fastdds::dds::DataReader& native();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace detail

/// A DataWriter of T on `topic`, with the QoS of the XML data_writer profile `profile`.
template <class T, class PubSubT = pubsub_type_t<T>>
class Writer {
 public:
  Writer(Participant& participant, std::string_view topic, std::string_view profile)
      : core_(participant, topic, profile,
              eprosima::fastdds::dds::TypeSupport(new detail::CheckedType<PubSubT>())) {}

  /// Publishes one sample. Throws TransportError naming the topic if Fast DDS refuses it (a
  /// full KEEP_ALL history still full after the profile's max_blocking_time, or a sample that
  /// does not serialise).
  void write(const T& sample) { core_.write(&sample); }
  /// As write(), but a KEEP_ALL history still full after the profile's max_blocking_time (a
  /// matched reliable reader that acknowledges nothing: a paused or stalled peer) returns
  /// false and the sample is not written; any other refusal still throws.
  bool try_write(const T& sample) { return core_.try_write(&sample); }
  /// This writer's GUID, as its readers see it in FromWriter::writer.
  [[nodiscard]] WriterGuid guid() const { return core_.guid(); }

  /// Number of matched readers now.
  [[nodiscard]] int matched() const { return core_.matched(); }
  /// Whether a matched endpoint belongs to the DDS participant of `endpoint` (any entity of it,
  /// say the writer of one of its samples): a restarted service has a new participant.
  [[nodiscard]] bool matches_participant_of(const WriterGuid& endpoint) const {
    return core_.matches_participant_of(endpoint);
  }
  /// Waits until at least `count` readers are matched; false on timeout (a failure guard).
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) {
    return core_.wait_for_matched(count, timeout);
  }
  /// Waits until every matched reliable reader acknowledged every sample written.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return core_.wait_for_acknowledgments(timeout);
  }
  /// Readers found on the topic whose QoS cannot match this writer's (see the profiles).
  [[nodiscard]] int incompatible_qos() const { return core_.incompatible_qos(); }
  [[nodiscard]] const std::string& topic() const { return core_.topic(); }
  [[nodiscard]] eprosima::fastdds::dds::DataWriter& native() { return core_.native(); }

 private:
  detail::WriterCore core_;
};

/// A DataReader of T on `topic`, with the QoS of the XML data_reader profile `profile`.
template <class T, class PubSubT = pubsub_type_t<T>>
class Reader {
 public:
  Reader(Participant& participant, std::string_view topic, std::string_view profile)
      : core_(participant, topic, profile,
              eprosima::fastdds::dds::TypeSupport(new detail::CheckedType<PubSubT>())) {}

  /// Appends every sample received and not yet taken to `out`, in reception order (per writer
  /// and instance, the order written); returns how many it appended.
  std::size_t take_all(std::vector<T>& out) {
    std::size_t taken = 0;
    for (;;) {
      T sample;
      if (!core_.take_next(&sample)) return taken;
      out.push_back(std::move(sample));
      ++taken;
    }
  }
  /// As take_all, with each sample's writer: for a service that names the writer of a sample
  /// it drops (service::RejectedSamples).
  std::size_t take_all_with_writers(std::vector<FromWriter<T>>& out) {
    std::size_t taken = 0;
    for (;;) {
      FromWriter<T> received;
      if (!core_.take_next(&received.sample, &received.writer)) return taken;
      out.push_back(std::move(received));
      ++taken;
    }
  }
  /// Who hears of samples this reader drops undecoded: a payload larger than T's bound or
  /// malformed CDR (detail::CheckedType). Set before the first take; called from the takes.
  void on_refused(RefusedSamples handler) { core_.on_refused(std::move(handler)); }
  /// Also raise `signal` whenever a sample arrives (nullptr: stop). Set it before the writers
  /// match; the signal must outlive the reader or be unset first.
  void signal_to(DataSignal* signal) { core_.signal_to(signal); }
  /// The next sample, if any.
  std::optional<T> take() {
    T sample;
    if (!core_.take_next(&sample)) return std::nullopt;
    return sample;
  }
  /// Takes samples into `out` until it holds at least `count`, waiting for data; false if the
  /// timeout passed first (what arrived is in `out`).
  bool wait_take(std::vector<T>& out, std::size_t count, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      take_all(out);
      if (out.size() >= count) return true;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || !core_.wait_for_data(left)) {
        take_all(out);
        return out.size() >= count;
      }
    }
  }

  /// Samples received and not yet taken.
  [[nodiscard]] std::uint64_t unread() const { return core_.unread(); }
  /// Waits until a sample is available to take; false on timeout.
  bool wait_for_data(std::chrono::milliseconds timeout) { return core_.wait_for_data(timeout); }
  [[nodiscard]] int matched() const { return core_.matched(); }
  /// Whether a matched endpoint belongs to the DDS participant of `endpoint` (any entity of it,
  /// say the writer of one of its samples): a restarted service has a new participant.
  [[nodiscard]] bool matches_participant_of(const WriterGuid& endpoint) const {
    return core_.matches_participant_of(endpoint);
  }
  /// Waits until at least `count` writers are matched; false on timeout (a failure guard).
  bool wait_for_matched(int count, std::chrono::milliseconds timeout) {
    return core_.wait_for_matched(count, timeout);
  }
  /// Samples Fast DDS reported lost / rejected on this reader (0 with the profiles of couav).
  [[nodiscard]] std::uint64_t lost() const { return core_.lost(); }
  [[nodiscard]] std::uint64_t rejected() const { return core_.rejected(); }
  /// Writers found on the topic whose QoS cannot match this reader's.
  [[nodiscard]] int incompatible_qos() const { return core_.incompatible_qos(); }
  [[nodiscard]] const std::string& topic() const { return core_.topic(); }
  [[nodiscard]] eprosima::fastdds::dds::DataReader& native() { return core_.native(); }

 private:
  detail::ReaderCore core_;
};

}  // namespace couav::transport
