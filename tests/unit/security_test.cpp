// couav::security: the keystore's keys, certificates and signed documents (docs/SECURITY.md,
// "Keys"), checked with OpenSSL as Fast DDS and gRPC will check them.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "couav/security/keystore.hpp"
#include "couav/security/pki.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/util/files.hpp"

namespace {

namespace fs = std::filesystem;
using couav::security::EnclaveSpec;
using couav::security::KeystoreSpec;
using couav::security::SecurityError;
namespace sec = couav::security;
using couav::util::read_file;

KeystoreSpec two_enclaves() {
  KeystoreSpec spec;
  spec.enclaves = {
      {.name = "fleet_sim", .dns_names = {"fleet_sim", "localhost"}, .ip_addresses = {"127.0.0.1"}},
      {.name = "station_agent_0", .dns_names = {}, .ip_addresses = {}}};
  spec.governance_xml = "<governance>domain rules</governance>\n";
  spec.permissions = [](const EnclaveSpec& e, const std::string& subject, const std::string& from,
                        const std::string& to) {
    return "<grant name=\"" + e.name + "\">" + subject + " " + from + " " + to + "</grant>\n";
  };
  return spec;
}

unsigned mode_of(const fs::path& file) {
  struct stat st {};
  EXPECT_EQ(::stat(file.c_str(), &st), 0) << file;
  return st.st_mode & 0777U;
}

TEST(Pki, AnIssuedCertificateVerifiesAgainstItsCaOnlyAndCarriesItsNames) {
  const std::string ca_key = sec::generate_private_key();
  const std::string ca = sec::self_signed_ca(ca_key, "test ca", 30);
  const std::string other_key = sec::generate_private_key();
  const std::string other_ca = sec::self_signed_ca(other_key, "other ca", 30);
  const std::string key = sec::generate_private_key();
  const std::string cert = sec::issue_certificate(
      ca, ca_key, key,
      {.common_name = "fleet_sim", .dns_names = {"fleet_sim"}, .ip_addresses = {"127.0.0.1"}}, 30);
  EXPECT_TRUE(sec::certificate_verifies(cert, ca, key));
  EXPECT_FALSE(sec::certificate_verifies(cert, other_ca));
  EXPECT_FALSE(sec::certificate_verifies(cert, ca, other_key)) << "another key matched";
  EXPECT_EQ(sec::subject_of(cert), "CN=fleet_sim");
  EXPECT_EQ(sec::alternative_names_of(cert), (std::vector<std::string>{"fleet_sim", "127.0.0.1"}));
  const auto [from, to] = sec::validity_of(cert);
  EXPECT_LT(from, to);
  EXPECT_EQ(from.size(), 19U) << from;  // 2026-12-24T01:02:03
}

TEST(Pki, ASignedDocumentVerifiesUnchangedAndATamperedOneOrAnotherSignerDoesNot) {
  const std::string ca_key = sec::generate_private_key();
  const std::string ca = sec::self_signed_ca(ca_key, "permissions ca", 30);
  const std::string document = "<dds>\n  <permissions/>\n</dds>\n";
  const std::string signed_document = sec::smime_sign(document, ca, ca_key);
  EXPECT_NE(signed_document.find("multipart/signed"), std::string::npos);
  std::string verified = sec::smime_verify(signed_document, ca);
  std::erase(verified, '\r');  // text mode canonicalises line ends
  EXPECT_EQ(verified, document);

  std::string tampered = signed_document;
  tampered.replace(tampered.find("<permissions/>"), 14, "<permissions*>");
  EXPECT_THROW(static_cast<void>(sec::smime_verify(tampered, ca)), SecurityError);
  const std::string other_key = sec::generate_private_key();
  const std::string other_ca = sec::self_signed_ca(other_key, "other", 30);
  EXPECT_THROW(static_cast<void>(sec::smime_verify(signed_document, other_ca)), SecurityError);
}

TEST(Keystore, EachEnclaveHoldsWhatItsParticipantNeedsAndNoCaKey) {
  const couav::test::TempDir dir;
  const auto report = sec::init_keystore(dir.path(), two_enclaves(), false);
  EXPECT_EQ(report.created.size(), 4U);  // two CAs, two enclave certificates
  EXPECT_TRUE(report.kept.empty());
  for (const std::string name : {"fleet_sim", "station_agent_0"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(sec::check_enclave(dir.path(), name));
    const auto files = sec::enclave_files(dir.path(), name);
    EXPECT_EQ(sec::subject_of(read_file(files.certificate)), "CN=" + name);
    EXPECT_EQ(mode_of(files.key), 0600U);
    EXPECT_EQ(mode_of(files.certificate), 0644U);
    std::string grant =
        sec::smime_verify(read_file(files.permissions), read_file(files.permissions_ca));
    EXPECT_NE(grant.find("<grant name=\"" + name + "\">CN=" + name + " "), std::string::npos)
        << grant;
    for (const auto& entry : fs::directory_iterator(sec::enclave_dir(dir.path(), name))) {
      EXPECT_NE(read_file(entry.path()), read_file(dir.path() / "private/identity_ca.key.pem"));
      EXPECT_NE(read_file(entry.path()), read_file(dir.path() / "private/permissions_ca.key.pem"));
    }
  }
  EXPECT_EQ(mode_of(dir.path() / "private/identity_ca.key.pem"), 0600U);
  // Identities are told apart: one enclave's key does not go with another's certificate.
  const auto a = sec::enclave_files(dir.path(), "fleet_sim");
  const auto b = sec::enclave_files(dir.path(), "station_agent_0");
  EXPECT_FALSE(sec::certificate_verifies(read_file(a.certificate), read_file(a.identity_ca),
                                         read_file(b.key)));
}

TEST(Keystore, RunningAgainKeepsTheKeysAndRotatingReplacesThem) {
  const couav::test::TempDir dir;
  static_cast<void>(sec::init_keystore(dir.path(), two_enclaves(), false));
  const auto files = sec::enclave_files(dir.path(), "fleet_sim");
  const std::string key = read_file(files.key);
  const std::string ca = read_file(files.identity_ca);
  const auto again = sec::init_keystore(dir.path(), two_enclaves(), false);
  EXPECT_TRUE(again.created.empty());
  EXPECT_EQ(again.kept.size(), 4U);
  EXPECT_EQ(read_file(files.key), key);
  EXPECT_EQ(read_file(files.identity_ca), ca);

  const auto rotated = sec::init_keystore(dir.path(), two_enclaves(), true);
  EXPECT_EQ(rotated.created.size(), 4U);
  EXPECT_NE(read_file(files.key), key);
  EXPECT_NE(read_file(files.identity_ca), ca);
  EXPECT_NO_THROW(sec::check_enclave(dir.path(), "fleet_sim"));
  // The old CA no longer vouches for the new certificate.
  EXPECT_FALSE(sec::certificate_verifies(read_file(files.certificate), ca));
}

TEST(Keystore, AMissingOrTamperedFileIsNamed) {
  const couav::test::TempDir dir;
  static_cast<void>(sec::init_keystore(dir.path(), two_enclaves(), false));
  const auto files = sec::enclave_files(dir.path(), "station_agent_0");
  std::string permissions = read_file(files.permissions);
  permissions.replace(permissions.find("CN=station_agent_0"), 18, "CN=station_agent_1");
  couav::util::write_file_atomically(files.permissions, permissions);
  try {
    sec::check_enclave(dir.path(), "station_agent_0");
    FAIL() << "a tampered permissions file was accepted";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find(files.permissions.string()), std::string::npos)
        << e.what();
  }
  fs::remove(files.key);
  try {
    sec::check_enclave(dir.path(), "station_agent_0");
    FAIL() << "a missing key was accepted";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find(files.key.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(sec::check_enclave(dir.path(), "satellite_link"), SecurityError);
}

TEST(Keystore, AnEnclaveNameThatIsNotAFolderNameIsRefusedBeforeAnythingIsWritten) {
  const couav::test::TempDir dir;
  KeystoreSpec spec = two_enclaves();
  spec.enclaves.push_back({.name = "../escape", .dns_names = {}, .ip_addresses = {}});
  EXPECT_THROW(static_cast<void>(sec::init_keystore(dir.path(), spec, false)), SecurityError);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
