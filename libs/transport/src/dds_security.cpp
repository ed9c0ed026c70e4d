#include "couav/transport/dds_security.hpp"

#include <algorithm>
#include <sstream>

#include "couav/transport/dds.hpp"
#include "couav/transport/msgs.hpp"
#include "couav/transport/topics.hpp"

namespace couav::transport {
namespace {

namespace tp = topics;

std::vector<std::string> names(std::initializer_list<std::string_view> topics) {
  return {topics.begin(), topics.end()};
}

// The domain ids a grant and the governance cover: every id couav can use.
void domains(std::ostringstream& xml, const char* indent) {
  xml << indent << "<domains><id_range><min>0</min><max>" << kMaxDomainId
      << "</max></id_range></domains>\n";
}

void topic_list(std::ostringstream& xml, const char* element,
                const std::vector<std::string>& topics) {
  if (topics.empty()) return;
  xml << "        <" << element << ">\n          <topics>\n";
  for (const auto& t : topics) xml << "            <topic>" << t << "</topic>\n";
  xml << "          </topics>\n        </" << element << ">\n";
}

}  // namespace

std::vector<Grant> couav_grants() {
  constexpr int kStations = static_cast<int>(msg::kMaxStations);
  std::vector<Grant> grants;
  Grant fleet{.identity = "fleet_sim",
              .publish = names({tp::kClock, tp::kGlobalObservation, tp::kLinkRequest,
                                tp::kEpisodeMetrics, tp::kRunEvents}),
              .subscribe = names({tp::kLinkResponse, tp::kParticipantInfo})};
  for (int station = 0; station < kStations; ++station) {
    fleet.publish.push_back(tp::station_topic(tp::kObservation, station));
  }
  for (int role : tp::kStationRoles) {
    fleet.subscribe.push_back(tp::station_topic(tp::kActions, role));
  }
  grants.push_back(std::move(fleet));
  for (int station = 0; station < kStations; ++station) {
    grants.push_back({.identity = "station_agent_" + std::to_string(station),
                      .publish = {tp::station_topic(tp::kActions, station),
                                  tp::station_topic(tp::kTrainingMetrics, station)},
                      .subscribe = {tp::station_topic(tp::kObservation, station)}});
  }
  grants.push_back({.identity = "station_agent_central",
                    .publish = {tp::station_topic(tp::kActions, -1),
                                tp::station_topic(tp::kTrainingMetrics, -1)},
                    .subscribe = names({tp::kGlobalObservation})});
  grants.push_back({.identity = "satellite_link",
                    .publish = names({tp::kLinkResponse, tp::kLinkMetrics, tp::kRunEvents}),
                    .subscribe = names({tp::kLinkRequest})});
  Grant collector{.identity = "metrics_collector",
                  .publish = {},
                  .subscribe = names({tp::kEpisodeMetrics, tp::kLinkMetrics, tp::kRunEvents})};
  for (int role : tp::kStationRoles) {
    collector.subscribe.push_back(tp::station_topic(tp::kTrainingMetrics, role));
  }
  grants.push_back(std::move(collector));
  // Every service says what it is and how it is configured; fleet_sim checks them at Start.
  for (Grant& g : grants) g.publish.emplace_back(tp::kParticipantInfo);
  grants.push_back({.identity = "ctl", .publish = {}, .subscribe = {}});
  return grants;
}

std::string identity_of(std::string_view participant_name) {
  std::string identity(participant_name);
  std::replace(identity.begin(), identity.end(), '/', '_');
  return identity;
}

std::string governance_xml() {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<!-- couav's DDS Security governance: written by `couav security init` "
         "(libs/transport/src/dds_security.cpp). -->\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"omg_shared_ca_governance.xsd\">\n"
         "  <domain_access_rules>\n    <domain_rule>\n";
  domains(xml, "      ");
  xml << "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
         "      <enable_join_access_control>true</enable_join_access_control>\n"
         "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
         "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
         "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
         "      <topic_access_rules>\n        <topic_rule>\n"
         "          <topic_expression>*</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
         "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
         "        </topic_rule>\n      </topic_access_rules>\n"
         "    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return xml.str();
}

std::string permissions_xml(const Grant& grant, std::string_view subject,
                            std::string_view not_before, std::string_view not_after) {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<!-- couav's DDS Security permissions of "
      << grant.identity
      << ": written by `couav security init`. -->\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"omg_shared_ca_permissions.xsd\">\n"
         "  <permissions>\n    <grant name=\""
      << grant.identity << "\">\n      <subject_name>" << subject
      << "</subject_name>\n      <validity>\n        <not_before>" << not_before
      << "</not_before>\n        <not_after>" << not_after << "</not_after>\n      </validity>\n";
  if (!grant.publish.empty() || !grant.subscribe.empty()) {
    xml << "      <allow_rule>\n";
    domains(xml, "        ");
    topic_list(xml, "publish", grant.publish);
    topic_list(xml, "subscribe", grant.subscribe);
    xml << "      </allow_rule>\n";
  }
  xml << "      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return xml.str();
}

security::KeystoreSpec keystore_spec(const std::vector<Grant>& grants) {
  security::KeystoreSpec spec;
  for (const auto& grant : grants) {
    security::EnclaveSpec enclave{.name = grant.identity,
                                  .dns_names = {grant.identity, "localhost"},
                                  .ip_addresses = {"127.0.0.1"}};
    // compose names a station agent's service station_<g> (compose.yaml).
    constexpr std::string_view kAgent = "station_agent_";
    if (grant.identity.starts_with(kAgent)) {
      enclave.dns_names.push_back("station_" + grant.identity.substr(kAgent.size()));
    }
    spec.enclaves.push_back(std::move(enclave));
  }
  spec.governance_xml = governance_xml();
  spec.permissions = [grants](const security::EnclaveSpec& enclave, const std::string& subject,
                              const std::string& not_before, const std::string& not_after) {
    const auto it = std::find_if(grants.begin(), grants.end(),
                                 [&](const Grant& g) { return g.identity == enclave.name; });
    return permissions_xml(*it, subject, not_before, not_after);
  };
  return spec;
}

std::vector<std::pair<std::string, std::string>> dds_security_properties(
    const std::filesystem::path& dir, const std::string& identity) {
  security::check_enclave(dir, identity);
  const auto files = security::enclave_files(std::filesystem::absolute(dir), identity);
  const auto file = [](const std::filesystem::path& p) { return "file://" + p.string(); };
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file(files.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file(files.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file(files.key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file(files.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", file(files.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file(files.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace couav::transport
