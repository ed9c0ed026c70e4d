// DDS Security for couav's participants (docs/SECURITY.md, "DDS Security"): who may publish and
// subscribe what (the data flow of docs/INTERFACES.md, as permissions grants), the domain's
// governance, the keystore that holds both, and the participant properties that select Fast DDS
// 2.9's builtin plugins (PKI-DH, Access-Permissions, AES-GCM-GMAC) with one enclave's files.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "couav/security/keystore.hpp"

namespace couav::transport {

/// $COUAV_SECURITY_DIR: the keystore every service and `couav run` use when --security is not
/// given.
inline constexpr const char* kSecurityDirEnv = "COUAV_SECURITY_DIR";

/// What one identity may do on the DDS domain (topic names of topics.hpp).
struct Grant {
  std::string identity;  // an enclave name: [A-Za-z0-9_]+
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};

/// The identities of couav's participants and what each may publish and subscribe: fleet_sim
/// alone publishes the clock, observations, link requests and round metrics; a station agent
/// only actions and training metrics; satellite_link only link responses and link metrics; the
/// collector only subscribes (to the metrics). Plus "ctl", the control client's identity (a TLS
/// client; nothing on DDS).
[[nodiscard]] std::vector<Grant> couav_grants();

/// The identity (enclave name) of a participant name: "station_agent/2" -> "station_agent_2".
[[nodiscard]] std::string identity_of(std::string_view participant_name);

/// The governance document: unauthenticated participants may not join; discovery, liveliness
/// and every topic's data encrypted (AES-GCM) and access-controlled, on domains 0-232.
[[nodiscard]] std::string governance_xml();

/// The permissions document of `grant` for the certificate subject `subject`, valid from
/// `not_before` to `not_after` (the certificate's validity), everything else denied.
[[nodiscard]] std::string permissions_xml(const Grant& grant, std::string_view subject,
                                          std::string_view not_before, std::string_view not_after);

/// The keystore of `grants`: one enclave per grant, whose certificate also names the service
/// for TLS (DNS: the identity with '_' as '-', the service name, localhost; IP 127.0.0.1).
[[nodiscard]] security::KeystoreSpec keystore_spec(const std::vector<Grant>& grants);

/// The Fast DDS participant properties ("dds.sec.*") that enable the builtin plugins with the
/// files of enclave `identity` of keystore `dir`, after security::check_enclave has checked
/// them (throws security::SecurityError naming the file).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> dds_security_properties(
    const std::filesystem::path& dir, const std::string& identity);

}  // namespace couav::transport
