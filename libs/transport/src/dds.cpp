#include "couav/transport/dds.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/config.h>
#include <fastrtps/utils/IPLocator.h>
#include <fcntl.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "couav/transport/dds_security.hpp"

#ifndef COUAV_DDS_PROFILES_SOURCE
#define COUAV_DDS_PROFILES_SOURCE ""
#endif
#ifndef COUAV_DDS_PROFILES_INSTALLED
#define COUAV_DDS_PROFILES_INSTALLED ""
#endif

#if defined(__SANITIZE_ADDRESS__)
// Fast DDS 2.9 itself deletes its StatisticsReaderImpl readers through a base of another size
// (AddressSanitizer: new-delete-type-mismatch in RTPSReader::~RTPSReader, on every
// delete_datareader). That check is off in every binary that links couav::transport; all the
// others stay on. ASAN_OPTIONS still overrides it.
extern "C" const char* __asan_default_options() {  // NOLINT(readability-identifier-naming)
  return "new_delete_type_mismatch=0";
}
#endif

namespace couav::transport {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Fast DDS 2.9's DomainParticipantFactory is not safe to use from two threads at once: creating
// two participants at the same time (two experiment units starting together) races on a string
// of the factory (ThreadSanitizer). Every use of the factory here takes this lock.
std::mutex& factory_mutex() {
  static std::mutex mutex;
  return mutex;
}

const char* env_or_null(const char* name) {
  const char* value = std::getenv(name);  // NOLINT(concurrency-mt-unsafe): read-only use
  return (value != nullptr && *value != '\0') ? value : nullptr;
}

eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds timeout) {
  const auto ms = std::max<std::int64_t>(0, timeout.count());
  return {static_cast<std::int32_t>(ms / 1000), static_cast<std::uint32_t>((ms % 1000) * 1000000)};
}

void load_profiles_once(const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::error_code error;
  const std::string key = std::filesystem::weakly_canonical(file, error).string();
  const std::lock_guard lock(mutex);
  if (loaded.contains(key)) return;
  const std::lock_guard factory_lock(factory_mutex());
  if (!std::filesystem::is_regular_file(file)) {
    throw TransportError("Fast DDS XML profiles file '" + file + "' does not exist (set " +
                         std::string(kProfilesFileEnv) + ")");
  }
  if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) !=
      ReturnCode_t::RETCODE_OK) {
    throw TransportError("cannot load the Fast DDS XML profiles of '" + file + "'");
  }
  loaded.insert(key);
}

// host:port (port defaults to Fast DDS's 11811).
std::pair<std::string, std::uint32_t> split_host_port(const std::string& text) {
  std::uint32_t port = eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_PORT;
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return {text, port};
  const std::string port_text = text.substr(colon + 1);
  char* end = nullptr;
  const unsigned long value = std::strtoul(port_text.c_str(), &end, 10);
  if (port_text.empty() || *end != '\0' || value == 0 || value > 65535) {
    throw TransportError(std::string(kDiscoveryServerEnv) + "='" + text +
                         "': the port must be a number in 1..65535");
  }
  port = static_cast<std::uint32_t>(value);
  return {text.substr(0, colon), port};
}

// host:port -> one UDPv4 locator (a host name is resolved).
eprosima::fastrtps::rtps::Locator_t server_locator(const std::string& text) {
  using eprosima::fastrtps::rtps::IPLocator;
  const auto [host, port] = split_host_port(text);
  std::string address = host.empty() ? std::string("127.0.0.1") : host;
  if (!IPLocator::isIPv4(address)) {
    const auto resolved = IPLocator::resolveNameDNS(address);
    if (resolved.first.empty()) {
      throw TransportError(std::string(kDiscoveryServerEnv) + "='" + text + "': cannot resolve '" +
                           address + "' to an IPv4 address");
    }
    address = *resolved.first.begin();
  }
  eprosima::fastrtps::rtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(locator, address);
  locator.port = port;
  return locator;
}

// $COUAV_DDS_DISCOVERY_SERVER=host:port: a client (or super client) contacts the server there;
// a server (or backup) keeps the listening addresses of its profile and takes the port.
void apply_discovery_server_env(dds::DomainParticipantQos& qos) {
  const char* server = env_or_null(kDiscoveryServerEnv);
  if (server == nullptr) return;
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  auto& builtin = qos.wire_protocol().builtin;
  auto& discovery = builtin.discovery_config;
  const auto protocol = discovery.discoveryProtocol;
  if (protocol == DiscoveryProtocol_t::SERVER || protocol == DiscoveryProtocol_t::BACKUP) {
    const std::uint32_t port = split_host_port(server).second;
    for (auto& listen : builtin.metatrafficUnicastLocatorList) listen.port = port;
    return;
  }
  if (protocol != DiscoveryProtocol_t::CLIENT && protocol != DiscoveryProtocol_t::SUPER_CLIENT) {
    return;
  }
  const auto locator = server_locator(server);
  if (discovery.m_DiscoveryServers.empty()) {
    eprosima::fastdds::rtps::RemoteServerAttributes remote;
    remote.ReadguidPrefix(eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX);
    discovery.m_DiscoveryServers.push_back(remote);
  }
  for (auto& remote : discovery.m_DiscoveryServers) {
    remote.metatrafficUnicastLocatorList.clear();
    remote.metatrafficUnicastLocatorList.push_back(locator);
  }
}

// The IPv4 addresses `host` resolves to now (itself for an address); empty when it does not.
std::vector<std::string> resolve_ipv4(const std::string& host) {
  using eprosima::fastrtps::rtps::IPLocator;
  if (IPLocator::isIPv4(host)) return {host};
  const auto resolved = IPLocator::resolveNameDNS(host);
  return {resolved.first.begin(), resolved.first.end()};
}

// The IPv4 addresses of this host's (or container's) interfaces.
std::set<std::string> own_ipv4_addresses() {
  std::set<std::string> own;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return own;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    std::array<char, INET_ADDRSTRLEN> text{};
    const auto* in = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);  // NOLINT: the C API
    if (inet_ntop(AF_INET, &in->sin_addr, text.data(), text.size()) != nullptr) {
      own.insert(text.data());
    }
  }
  freeifaddrs(list);
  return own;
}

// $COUAV_DDS_PEERS=host,host,...: each one's IPv4 address an initial peer (port 0: Fast DDS
// tries the metatraffic ports of the first participant ids there), on top of the profile's;
// the names are resolved until all are, or $COUAV_DDS_PEERS_TIMEOUT_MS has passed. Returns
// the names left out.
std::vector<std::string> apply_peers_env(dds::DomainParticipantQos& qos,
                                         const std::string& participant) {
  const char* peers = env_or_null(kPeersEnv);
  if (peers == nullptr) return {};
  using eprosima::fastrtps::rtps::IPLocator;
  std::vector<std::string> pending;
  const std::string text = peers;
  for (std::size_t begin = 0; begin <= text.size();) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    if (end > begin) pending.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  long timeout_ms = 30000;
  if (const char* t = env_or_null(kPeersTimeoutEnv)) {
    char* end = nullptr;
    const long value = std::strtol(t, &end, 10);
    if (end == t || *end != '\0' || value < 0 || value > 3600000) {
      throw TransportError(std::string(kPeersTimeoutEnv) + "='" + t +
                           "': must be a number of milliseconds in 0..3600000");
    }
    timeout_ms = value;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  auto& initial = qos.wire_protocol().builtin.initialPeersList;
  while (true) {
    std::vector<std::string> unresolved;
    for (const std::string& host : pending) {
      const auto addresses = resolve_ipv4(host);
      if (addresses.empty()) {
        unresolved.push_back(host);
        continue;
      }
      eprosima::fastrtps::rtps::Locator_t locator;
      locator.kind = LOCATOR_KIND_UDPv4;
      IPLocator::setIPv4(locator, addresses.front());
      locator.port = 0;
      initial.push_back(locator);
    }
    pending = std::move(unresolved);
    if (pending.empty() || std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // DNS has no wait to offer
  }
  for (const std::string& host : pending) {
    std::cerr << (participant.empty() ? "couav" : participant) << ": " << kPeersEnv << ": '" << host
              << "' does not resolve after " << timeout_ms
              << " ms: left out of the initial peers (it announces itself when it starts, "
                 "else this participant is made anew once the name resolves)\n";
  }
  return pending;
}

// For an entity Fast DDS refused: with DDS Security, the permissions are the likelier reason.
std::string not_granted_hint(const Participant& participant) {
  if (participant.security_identity().empty()) return "";
  return " Or do the DDS Security permissions of '" + participant.security_identity() +
         "' not grant it?";
}

}  // namespace

std::string default_profiles_file() {
  if (const char* file = env_or_null(kProfilesFileEnv)) return file;
  std::string source = COUAV_DDS_PROFILES_SOURCE;
  if (!source.empty() && std::filesystem::is_regular_file(source)) return source;
  std::string installed = COUAV_DDS_PROFILES_INSTALLED;
  if (!installed.empty() && std::filesystem::is_regular_file(installed)) return installed;
  throw TransportError("no Fast DDS XML profiles file: set " + std::string(kProfilesFileEnv) +
                       " (looked for '" + source + "' and '" + installed + "')");
}

std::string default_participant_profile(std::string_view fallback) {
  if (const char* profile = env_or_null(kProfileEnv)) return profile;
  return std::string(fallback);
}

// ---------------------------------------------------------------------------------------------

// What DDS Security made of each remote participant discovered (docs/SECURITY.md): refused
// ones are logged once; those neither authorized nor refused are pending. Fast DDS 2.9.1 now
// and then leaves a handshake pending for good when five or more participants start together
// (docs/SECURITY.md, "A handshake that never ends"): stalled_peers() names them, so that the
// owner can make its participant anew.
class AuthenticationLog : public dds::DomainParticipantListener {
 public:
  explicit AuthenticationLog(std::string name) : name_(std::move(name)) {}

  void on_participant_discovery(
      dds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const std::string guid = text_of(info.info.m_guid);
    const std::lock_guard lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      if (!authorized_.contains(guid)) discovered_.try_emplace(guid, Clock::now());
      for (const auto* list : {&info.info.metatraffic_locators, &info.info.default_locators}) {
        for (const auto& locator : list->unicast) {
          if (locator.kind == LOCATOR_KIND_UDPv4) {
            addresses_.insert(eprosima::fastrtps::rtps::IPLocator::toIPv4string(locator));
          }
        }
      }
    } else if (info.status == Status::REMOVED_PARTICIPANT ||
               info.status == Status::DROPPED_PARTICIPANT) {
      discovered_.erase(guid);
    }
  }
#if HAVE_SECURITY
  void onParticipantAuthentication(
      dds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
    const std::string guid = text_of(info.guid);
    const std::lock_guard lock(mutex_);
    discovered_.erase(guid);
    if (info.status == Info::AUTHORIZED_PARTICIPANT) {
      authorized_.insert(guid);
      changed_.notify_all();
    } else if (refused_.insert(guid).second) {
      std::cerr << name_ << ": DDS Security refused participant " << guid
                << " (it failed authentication)\n";
    }
  }
#endif

  bool wait_authorized(std::size_t count, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return authorized_.size() >= count; });
  }

  // Whether a participant was discovered with a unicast locator at this IPv4 address.
  bool reached(const std::string& address) const {
    const std::lock_guard lock(mutex_);
    return addresses_.contains(address);
  }

  std::vector<std::string> stalled_peers(std::chrono::milliseconds age) const {
    const std::lock_guard lock(mutex_);
    std::vector<std::string> stalled;
    for (const auto& [guid, since] : discovered_) {
      if (Clock::now() - since >= age) stalled.push_back(guid);
    }
    return stalled;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static std::string text_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
    std::ostringstream text;
    text << guid.guidPrefix;
    return text.str();
  }

  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, Clock::time_point> discovered_;  // neither authorized nor refused yet
  std::set<std::string> authorized_;
  std::set<std::string> refused_;
  std::set<std::string> addresses_;  // of every participant discovered, never forgotten
};

struct Participant::Impl {
  struct TopicEntry {
    dds::Topic* topic = nullptr;
    int users = 0;
  };

  std::uint32_t domain_id = 0;
  std::string profile;
  std::string profiles_file;
  std::string security_identity;
  std::unique_ptr<AuthenticationLog> authentication_log;
  std::vector<std::string> left_out_peers;  // names of $COUAV_DDS_PEERS that did not resolve
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mutex;
  std::map<std::string, TopicEntry, std::less<>> topics;

  ~Impl() {
    if (participant == nullptr) return;
    participant->delete_contained_entities();
    const std::lock_guard lock(factory_mutex());
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

Participant::Participant(std::uint32_t domain_id, std::string profile, std::string profiles_file,
                         const std::string& name, const std::string& keystore)
    : impl_(std::make_unique<Impl>()) {
  if (domain_id > kMaxDomainId) {
    throw TransportError("DDS domain id " + std::to_string(domain_id) + " is outside 0.." +
                         std::to_string(kMaxDomainId));
  }
  impl_->domain_id = domain_id;
  impl_->profile = std::move(profile);
  impl_->profiles_file = std::move(profiles_file);
  load_profiles_once(impl_->profiles_file);

  const std::lock_guard lock(factory_mutex());
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(impl_->profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw TransportError("no participant profile '" + impl_->profile + "' in '" +
                         impl_->profiles_file + "' (set " + std::string(kProfileEnv) + ")");
  }
  if (!name.empty()) qos.name(name);
  apply_discovery_server_env(qos);
  impl_->left_out_peers = apply_peers_env(qos, name);
  if (!keystore.empty()) {
#if !HAVE_SECURITY
    throw TransportError("this Fast DDS was built without DDS Security: --security cannot work");
#endif
    if (name.empty()) throw TransportError("a secured participant needs a name (its identity)");
    impl_->security_identity = identity_of(name);
    for (auto& [key, value] : dds_security_properties(keystore, impl_->security_identity)) {
      qos.properties().properties().emplace_back(key, value);
    }
  }
  impl_->authentication_log = std::make_unique<AuthenticationLog>(name.empty() ? "couav" : name);
  impl_->participant = factory->create_participant(domain_id, qos, impl_->authentication_log.get(),
                                                   dds::StatusMask::none());
  if (impl_->participant == nullptr) {
    // With security, Fast DDS's log (stderr) has the plugin's reason: a library built without
    // security, or files it refused.
    throw TransportError("cannot create a DDS participant on domain " + std::to_string(domain_id) +
                         " with profile '" + impl_->profile + "'" +
                         (keystore.empty() ? std::string()
                                           : " and DDS Security identity '" + identity_of(name) +
                                                 "' of keystore '" + keystore +
                                                 "' (Fast DDS's log above says why)"));
  }
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    throw TransportError("cannot create the DDS publisher / subscriber of profile '" +
                         impl_->profile + "'");
  }
}

Participant::~Participant() = default;

std::uint32_t Participant::domain_id() const { return impl_->domain_id; }
const std::string& Participant::profile() const { return impl_->profile; }
const std::string& Participant::profiles_file() const { return impl_->profiles_file; }
const std::string& Participant::security_identity() const { return impl_->security_identity; }
bool Participant::wait_authorized(std::size_t count, std::chrono::milliseconds timeout) {
  return impl_->authentication_log->wait_authorized(count, timeout);
}
std::vector<std::string> Participant::stalled_peers(std::chrono::milliseconds age) const {
  if (impl_->security_identity.empty()) return {};
  return impl_->authentication_log->stalled_peers(age);
}
const std::vector<std::string>& Participant::left_out_peers() const {
  return impl_->left_out_peers;
}
std::vector<std::string> Participant::unreached_peers() const {
  if (impl_->left_out_peers.empty()) return {};  // the watchdog asks every second
  std::vector<std::string> unreached;
  const std::set<std::string> own = own_ipv4_addresses();
  for (const std::string& host : impl_->left_out_peers) {
    const auto addresses = resolve_ipv4(host);
    // Its own name (a stack gives every service the same list) is never discovered.
    const bool reached = std::ranges::any_of(addresses, [&](const std::string& a) {
      return own.contains(a) || impl_->authentication_log->reached(a);
    });
    if (!addresses.empty() && !reached) unreached.push_back(host);
  }
  return unreached;
}
dds::DomainParticipant& Participant::native() { return *impl_->participant; }
dds::Publisher& Participant::publisher() { return *impl_->publisher; }
dds::Subscriber& Participant::subscriber() { return *impl_->subscriber; }

dds::Topic& Participant::acquire_topic(std::string_view name, const dds::TypeSupport& type) {
  const std::lock_guard lock(impl_->mutex);
  if (auto it = impl_->topics.find(name); it != impl_->topics.end()) {
    if (it->second.topic->get_type_name() != type.get_type_name()) {
      throw TransportError("topic '" + std::string(name) + "' already has type '" +
                           it->second.topic->get_type_name() + "', not '" + type.get_type_name() +
                           "'");
    }
    ++it->second.users;
    return *it->second.topic;
  }
  if (impl_->participant->find_type(type.get_type_name()).empty() &&
      type.register_type(impl_->participant) != ReturnCode_t::RETCODE_OK) {
    throw TransportError("cannot register DDS type '" + type.get_type_name() + "'");
  }
  dds::Topic* topic = impl_->participant->create_topic(std::string(name), type.get_type_name(),
                                                       dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw TransportError("cannot create topic '" + std::string(name) + "' of type '" +
                         type.get_type_name() + "'");
  }
  impl_->topics.emplace(std::string(name), Impl::TopicEntry{topic, 1});
  return *topic;
}

void Participant::release_topic(dds::Topic& topic) {
  const std::lock_guard lock(impl_->mutex);
  for (auto it = impl_->topics.begin(); it != impl_->topics.end(); ++it) {
    if (it->second.topic != &topic) continue;
    if (--it->second.users == 0) {
      impl_->participant->delete_topic(it->second.topic);
      impl_->topics.erase(it);
    }
    return;
  }
}

namespace {

static_assert(eprosima::fastrtps::rtps::GuidPrefix_t::size +
                  eprosima::fastrtps::rtps::EntityId_t::size ==
              std::tuple_size_v<decltype(WriterGuid::bytes)>);

WriterGuid writer_guid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  WriterGuid out;
  const auto& prefix = guid.guidPrefix.value;
  const auto& entity = guid.entityId.value;
  std::copy(std::begin(prefix), std::end(prefix), out.bytes.begin());
  std::copy(std::begin(entity), std::end(entity), out.bytes.begin() + std::size(prefix));
  return out;
}

// The remote endpoints a listener's matched statuses name, kept as they come and go: Fast DDS
// 2.9's get_matched_subscriptions / get_matched_publications are not implemented.
void note_match(std::set<WriterGuid>& remote, const eprosima::fastrtps::rtps::InstanceHandle_t& h,
                int change) {
  const WriterGuid guid = writer_guid_of(eprosima::fastrtps::rtps::iHandle2GUID(h));
  if (change > 0) remote.insert(guid);
  if (change < 0) remote.erase(guid);
}

// Whether one of `remote` belongs to the DDS participant of `of`: a GUID's first 12 bytes are
// its participant's prefix.
bool any_of_participant(const std::set<WriterGuid>& remote, const WriterGuid& of) {
  constexpr std::size_t kPrefix = 12;
  return std::any_of(remote.begin(), remote.end(), [&](const WriterGuid& g) {
    return std::equal(g.bytes.begin(), g.bytes.begin() + kPrefix, of.bytes.begin());
  });
}

}  // namespace

std::string WriterGuid::to_string() const {
  eprosima::fastrtps::rtps::GUID_t guid;
  auto& prefix = guid.guidPrefix.value;
  std::copy(bytes.begin(), bytes.begin() + std::size(prefix), std::begin(prefix));
  std::copy(bytes.begin() + std::size(prefix), bytes.end(), std::begin(guid.entityId.value));
  std::ostringstream text;
  text << guid;
  return text.str();
}

namespace detail {

// ---------------------------------------------------------------------------------------------
// Listeners only update counters under their own mutex and notify; no Fast DDS call is made
// while that mutex is held (Fast DDS may call a listener with its own locks taken).

struct WriterCore::State final : dds::DataWriterListener {
  State(Participant& owner, std::string_view name) : participant(owner), topic_name(name) {}

  void on_publication_matched(dds::DataWriter* /*writer*/,
                              const dds::PublicationMatchedStatus& status) override {
    {
      const std::lock_guard lock(mutex);
      matched = status.current_count;
      note_match(remote, status.last_subscription_handle, status.current_count_change);
    }
    cv.notify_all();
  }
  void on_offered_incompatible_qos(dds::DataWriter* /*writer*/,
                                   const dds::OfferedIncompatibleQosStatus& status) override {
    const std::lock_guard lock(mutex);
    incompatible = status.total_count;
  }

  Participant& participant;
  std::string topic_name;
  dds::Topic* topic = nullptr;
  dds::DataWriter* writer = nullptr;
  mutable std::mutex mutex;
  std::condition_variable cv;
  int matched = 0;
  std::set<WriterGuid> remote;  // the matched endpoints (note_match)
  int incompatible = 0;
};

WriterCore::WriterCore(Participant& participant, std::string_view topic, std::string_view profile,
                       const dds::TypeSupport& type)
    : state_(std::make_unique<State>(participant, topic)) {
  state_->topic = &participant.acquire_topic(topic, type);
  state_->writer = participant.publisher().create_datawriter_with_profile(
      state_->topic, std::string(profile), state_.get(), dds::StatusMask::all());
  if (state_->writer == nullptr) {
    participant.release_topic(*state_->topic);
    throw TransportError("cannot create a DataWriter on topic '" + std::string(topic) +
                         "' with profile '" + std::string(profile) +
                         "' (is it a data_writer profile of '" + participant.profiles_file() +
                         "'?" + not_granted_hint(participant) + ")");
  }
}

WriterCore::~WriterCore() {
  state_->writer->set_listener(nullptr);
  state_->participant.publisher().delete_datawriter(state_->writer);
  state_->participant.release_topic(*state_->topic);
}

WriterGuid WriterCore::guid() const { return writer_guid_of(state_->writer->guid()); }

void WriterCore::write(const void* sample) {
  // Fast DDS takes void* but only reads the sample to serialise it.
  if (!state_->writer->write(const_cast<void*>(sample))) {
    throw TransportError("DDS write on topic '" + state_->topic_name +
                         "' failed (history still full after max_blocking_time, or the sample "
                         "does not serialise)");
  }
}

bool WriterCore::try_write(const void* sample) {
  const ReturnCode_t result = state_->writer->write(const_cast<void*>(sample), dds::HANDLE_NIL);
  if (result == ReturnCode_t::RETCODE_OK) return true;
  if (result == ReturnCode_t::RETCODE_TIMEOUT) return false;  // the history stayed full
  throw TransportError("DDS write on topic '" + state_->topic_name + "' failed (return code " +
                       std::to_string(result()) + ": the sample does not serialise, or no memory)");
}

int WriterCore::matched() const {
  const std::lock_guard lock(state_->mutex);
  return state_->matched;
}

bool WriterCore::matches_participant_of(const WriterGuid& endpoint) const {
  const std::lock_guard lock(state_->mutex);
  return any_of_participant(state_->remote, endpoint);
}

bool WriterCore::wait_for_matched(int count, std::chrono::milliseconds timeout) {
  std::unique_lock lock(state_->mutex);
  return state_->cv.wait_for(lock, timeout, [&] { return state_->matched >= count; });
}

bool WriterCore::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  return state_->writer->wait_for_acknowledgments(to_duration(timeout)) == ReturnCode_t::RETCODE_OK;
}

int WriterCore::incompatible_qos() const {
  const std::lock_guard lock(state_->mutex);
  return state_->incompatible;
}

const std::string& WriterCore::topic() const { return state_->topic_name; }
dds::DataWriter& WriterCore::native() { return *state_->writer; }

// ---------------------------------------------------------------------------------------------

struct ReaderCore::State final : dds::DataReaderListener {
  State(Participant& owner, std::string_view name) : participant(owner), topic_name(name) {}

  void on_data_available(dds::DataReader* /*reader*/) override {
    {
      const std::lock_guard lock(mutex);
      ++data_events;
    }
    cv.notify_all();
    if (DataSignal* shared = signal.load()) shared->raise();
  }
  void on_subscription_matched(dds::DataReader* /*reader*/,
                               const dds::SubscriptionMatchedStatus& status) override {
    {
      const std::lock_guard lock(mutex);
      matched = status.current_count;
      note_match(remote, status.last_publication_handle, status.current_count_change);
    }
    cv.notify_all();
  }
  void on_sample_lost(dds::DataReader* /*reader*/, const dds::SampleLostStatus& status) override {
    const std::lock_guard lock(mutex);
    lost = static_cast<std::uint64_t>(status.total_count);
  }
  void on_sample_rejected(dds::DataReader* /*reader*/,
                          const dds::SampleRejectedStatus& status) override {
    const std::lock_guard lock(mutex);
    rejected = status.total_count;
  }
  void on_requested_incompatible_qos(dds::DataReader* /*reader*/,
                                     const dds::RequestedIncompatibleQosStatus& status) override {
    const std::lock_guard lock(mutex);
    incompatible = status.total_count;
  }

  Participant& participant;
  std::string topic_name;
  dds::Topic* topic = nullptr;
  dds::DataReader* reader = nullptr;
  mutable std::mutex mutex;
  std::condition_variable cv;
  std::uint64_t data_events = 0;  // on_data_available calls so far
  std::uint64_t drained_at = 0;   // data_events before the last take that found nothing
  int matched = 0;
  std::set<WriterGuid> remote;  // the matched endpoints (note_match)
  int incompatible = 0;
  std::uint64_t lost = 0;
  std::uint64_t rejected = 0;
  RefusedSamples on_refused;  // set before the first take, called only from takes
  std::atomic<DataSignal*> signal{nullptr};
};

ReaderCore::ReaderCore(Participant& participant, std::string_view topic, std::string_view profile,
                       const dds::TypeSupport& type)
    : state_(std::make_unique<State>(participant, topic)) {
  state_->topic = &participant.acquire_topic(topic, type);
  state_->reader = participant.subscriber().create_datareader_with_profile(
      state_->topic, std::string(profile), state_.get(), dds::StatusMask::all());
  if (state_->reader == nullptr) {
    participant.release_topic(*state_->topic);
    throw TransportError("cannot create a DataReader on topic '" + std::string(topic) +
                         "' with profile '" + std::string(profile) +
                         "' (is it a data_reader profile of '" + participant.profiles_file() +
                         "'?" + not_granted_hint(participant) + ")");
  }
}

ReaderCore::~ReaderCore() {
  state_->reader->set_listener(nullptr);
  state_->participant.subscriber().delete_datareader(state_->reader);
  state_->participant.release_topic(*state_->topic);
}

void ReaderCore::on_refused(RefusedSamples handler) { state_->on_refused = std::move(handler); }

bool ReaderCore::take_next(void* sample, WriterGuid* writer) {
  for (;;) {
    std::uint64_t seen = 0;
    {
      const std::lock_guard lock(state_->mutex);
      seen = state_->data_events;
    }
    // Fast DDS drops a sample that CheckedType refuses inside take_next_sample and takes the
    // next: the first untaken sample's info, read before, names the refused one's writer.
    const DecodeRefusals& refusals = decode_refusals();
    const std::uint64_t refused_before = refusals.count;
    dds::SampleInfo next;
    const bool peeked = state_->on_refused &&
                        state_->reader->get_first_untaken_info(&next) == ReturnCode_t::RETCODE_OK;
    dds::SampleInfo info;
    const ReturnCode_t taken = state_->reader->take_next_sample(sample, &info);
    if (refusals.count != refused_before && state_->on_refused) {
      state_->on_refused(peeked ? writer_guid_of(next.sample_identity.writer_guid()) : WriterGuid{},
                         refusals.count - refused_before, refusals.last_reason);
    }
    if (taken != ReturnCode_t::RETCODE_OK) {
      const std::lock_guard lock(state_->mutex);
      state_->drained_at = seen;
      return false;
    }
    if (!info.valid_data) continue;  // a dispose / unregister notification: skip it
    if (writer != nullptr) *writer = writer_guid_of(info.sample_identity.writer_guid());
    return true;
  }
}

void ReaderCore::signal_to(DataSignal* signal) { state_->signal.store(signal); }

std::uint64_t ReaderCore::unread() const { return state_->reader->get_unread_count(); }

bool ReaderCore::wait_for_data(std::chrono::milliseconds timeout) {
  std::unique_lock lock(state_->mutex);
  return state_->cv.wait_for(lock, timeout,
                             [&] { return state_->data_events != state_->drained_at; });
}

int ReaderCore::matched() const {
  const std::lock_guard lock(state_->mutex);
  return state_->matched;
}

bool ReaderCore::matches_participant_of(const WriterGuid& endpoint) const {
  const std::lock_guard lock(state_->mutex);
  return any_of_participant(state_->remote, endpoint);
}

bool ReaderCore::wait_for_matched(int count, std::chrono::milliseconds timeout) {
  std::unique_lock lock(state_->mutex);
  return state_->cv.wait_for(lock, timeout, [&] { return state_->matched >= count; });
}

std::uint64_t ReaderCore::lost() const {
  const std::lock_guard lock(state_->mutex);
  return state_->lost;
}

std::uint64_t ReaderCore::rejected() const {
  const std::lock_guard lock(state_->mutex);
  return state_->rejected;
}

int ReaderCore::incompatible_qos() const {
  const std::lock_guard lock(state_->mutex);
  return state_->incompatible;
}

const std::string& ReaderCore::topic() const { return state_->topic_name; }
dds::DataReader& ReaderCore::native() { return *state_->reader; }

}  // namespace detail
DomainLease::DomainLease(std::uint32_t first) {
  for (std::uint32_t id = first; id <= kMaxDomainId; ++id) {
    const std::string path = "/tmp/couav-dds-domain-" + std::to_string(id) + ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      id_ = id;
      fd_ = fd;  // kept open: the lock is held until the fd is closed
      return;
    }
    ::close(fd);
  }
  throw TransportError("no free DDS domain id in [" + std::to_string(first) + ", " +
                       std::to_string(kMaxDomainId) + "]");
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) ::close(fd_);  // closing the last fd of the open file releases the flock
}

DomainLease::DomainLease(DomainLease&& other) noexcept
    : id_(other.id_), fd_(std::exchange(other.fd_, -1)) {}

DomainLease& DomainLease::operator=(DomainLease&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    id_ = other.id_;
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

std::uint32_t reserve_free_domain(std::uint32_t first) {
  // Held by the process until it ends (the static is destroyed at exit).
  static std::mutex mutex;
  static std::vector<DomainLease> held;
  const std::lock_guard lock(mutex);
  held.emplace_back(first);
  return held.back().id();
}

}  // namespace couav::transport
