#include "couav/security/keystore.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <system_error>

#include "couav/util/files.hpp"

namespace couav::security {
namespace fs = std::filesystem;
namespace {

constexpr const char* kIdentityCa = "identity_ca";
constexpr const char* kPermissionsCa = "permissions_ca";

enum class Visibility { kPublic, kPrivate };

void write(const fs::path& path, const std::string& text, Visibility visibility) {
  fs::create_directories(path.parent_path());
  util::write_file_atomically(path, text);  // created 0600
  if (visibility == Visibility::kPublic) {
    fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                              fs::perms::others_read);
  }
}

struct Authority {
  std::string cert, key;
};

// The CA `name`: kept if its key and certificate exist and agree, else made (and reported).
Authority authority(const fs::path& dir, const std::string& name, int days, bool rotate,
                    KeystoreReport& report) {
  const fs::path key_file = dir / "private" / (name + ".key.pem");
  const fs::path cert_file = dir / "public" / (name + ".cert.pem");
  if (!rotate && fs::exists(key_file) && fs::exists(cert_file)) {
    Authority ca{util::read_file(cert_file), util::read_file(key_file)};
    if (certificate_verifies(ca.cert, ca.cert, ca.key)) {
      report.kept.push_back(cert_file.string());
      return ca;
    }
  }
  Authority ca;
  ca.key = generate_private_key();
  ca.cert = self_signed_ca(ca.key, "couav " + name, days);
  write(key_file, ca.key, Visibility::kPrivate);
  write(cert_file, ca.cert, Visibility::kPublic);
  report.created.push_back(cert_file.string());
  return ca;
}

void check_name(const std::string& name) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) != 0 || c == '_';
  });
  if (!ok) {
    throw SecurityError("security: an enclave name must be [A-Za-z0-9_]+, not '" + name + "'");
  }
}

// The enclave's key and certificate: kept if they still verify against the identity CA,
// and still carry the names the spec asks for, else made anew.
std::string enclave_certificate(const EnclaveFiles& files, const EnclaveSpec& enclave,
                                const Authority& identity_ca, int days, bool rotate,
                                KeystoreReport& report) {
  std::vector<std::string> wanted = enclave.dns_names;
  wanted.insert(wanted.end(), enclave.ip_addresses.begin(), enclave.ip_addresses.end());
  if (!rotate && fs::exists(files.key) && fs::exists(files.certificate)) {
    const std::string key = util::read_file(files.key);
    std::string cert = util::read_file(files.certificate);
    if (certificate_verifies(cert, identity_ca.cert, key) && alternative_names_of(cert) == wanted) {
      report.kept.push_back(files.certificate.string());
      return cert;
    }
  }
  const std::string key =
      (!rotate && fs::exists(files.key)) ? util::read_file(files.key) : generate_private_key();
  std::string cert = issue_certificate(identity_ca.cert, identity_ca.key, key,
                                       {.common_name = enclave.name,
                                        .dns_names = enclave.dns_names,
                                        .ip_addresses = enclave.ip_addresses},
                                       days);
  write(files.key, key, Visibility::kPrivate);
  write(files.certificate, cert, Visibility::kPublic);
  report.created.push_back(files.certificate.string());
  return cert;
}

void readable(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw SecurityError("security: " + file.string() + " is missing or not a regular file");
  }
}

}  // namespace

fs::path enclave_dir(const fs::path& dir, const std::string& name) {
  return dir / "enclaves" / name;
}

EnclaveFiles enclave_files(const fs::path& dir, const std::string& name) {
  const fs::path e = enclave_dir(dir, name);
  return {.identity_ca = e / "identity_ca.cert.pem",
          .permissions_ca = e / "permissions_ca.cert.pem",
          .governance = e / "governance.p7s",
          .permissions = e / "permissions.p7s",
          .certificate = e / "cert.pem",
          .key = e / "key.pem"};
}

KeystoreReport init_keystore(const fs::path& dir, const KeystoreSpec& spec, bool rotate) {
  for (const auto& enclave : spec.enclaves) check_name(enclave.name);
  KeystoreReport report;
  const Authority identity = authority(dir, kIdentityCa, spec.certificate_days, rotate, report);
  const Authority permissions =
      authority(dir, kPermissionsCa, spec.certificate_days, rotate, report);
  const std::string governance = smime_sign(spec.governance_xml, permissions.cert, permissions.key);
  for (const auto& enclave : spec.enclaves) {
    const EnclaveFiles files = enclave_files(dir, enclave.name);
    const std::string cert =
        enclave_certificate(files, enclave, identity, spec.certificate_days, rotate, report);
    const auto [not_before, not_after] = validity_of(cert);
    const std::string grant = spec.permissions(enclave, subject_of(cert), not_before, not_after);
    write(files.identity_ca, identity.cert, Visibility::kPublic);
    write(files.permissions_ca, permissions.cert, Visibility::kPublic);
    write(files.governance, governance, Visibility::kPublic);
    write(files.permissions, smime_sign(grant, permissions.cert, permissions.key),
          Visibility::kPublic);
  }
  return report;
}

void check_enclave(const fs::path& dir, const std::string& name) {
  const EnclaveFiles files = enclave_files(dir, name);
  for (const auto& file : {files.identity_ca, files.permissions_ca, files.governance,
                           files.permissions, files.certificate, files.key}) {
    readable(file);
  }
  const std::string ca = util::read_file(files.identity_ca);
  if (!certificate_verifies(util::read_file(files.certificate), ca, util::read_file(files.key))) {
    throw SecurityError("security: " + files.certificate.string() + " does not verify against " +
                        files.identity_ca.string() + " with the key " + files.key.string());
  }
  const std::string permissions_ca = util::read_file(files.permissions_ca);
  for (const auto& document : {files.governance, files.permissions}) {
    try {
      static_cast<void>(smime_verify(util::read_file(document), permissions_ca));
    } catch (const SecurityError& e) {
      throw SecurityError("security: " + document.string() + " is not signed by " +
                          files.permissions_ca.string() + " (" + e.what() + ")");
    }
  }
}

}  // namespace couav::security
