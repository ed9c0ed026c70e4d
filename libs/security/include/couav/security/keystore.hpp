// couav's keystore (docs/SECURITY.md, "Keys"; modelled on ROS 2's SROS2 keystore): two
// certificate authorities and one enclave per identity, each enclave a folder that holds
// everything its one participant or client needs and nothing any other needs, so that a
// container is given only its own enclave.
//
//   DIR/private/identity_ca.key.pem       the CA keys: never copied into an enclave (0600)
//   DIR/private/permissions_ca.key.pem
//   DIR/public/identity_ca.cert.pem       the CA certificates
//   DIR/public/permissions_ca.cert.pem
//   DIR/enclaves/NAME/identity_ca.cert.pem     copies of the public CA certificates
//   DIR/enclaves/NAME/permissions_ca.cert.pem
//   DIR/enclaves/NAME/governance.p7s           the domain's governance, signed
//   DIR/enclaves/NAME/permissions.p7s          what NAME may publish and subscribe, signed
//   DIR/enclaves/NAME/cert.pem                 NAME's certificate (CN=NAME, with the enclave's
//                                              alternative names: DDS identity and TLS)
//   DIR/enclaves/NAME/key.pem                  NAME's private key (0600)
//
// The documents' content is the caller's (transport renders DDS Security XML); this file only
// keeps keys, issues certificates and signs. Every file is written atomically.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "couav/security/pki.hpp"

namespace couav::security {

/// One identity of the keystore.
struct EnclaveSpec {
  std::string name;  // [A-Za-z0-9_]+: a folder name and the certificate's CN
  std::vector<std::string> dns_names;
  std::vector<std::string> ip_addresses;
};

/// What the caller renders for an enclave: its permissions document, given the enclave, the
/// subject its certificate carries ("CN=NAME") and the certificate's validity.
using PermissionsRenderer =
    std::function<std::string(const EnclaveSpec& enclave, const std::string& subject,
                              const std::string& not_before, const std::string& not_after)>;

struct KeystoreSpec {
  std::vector<EnclaveSpec> enclaves;
  std::string governance_xml;
  PermissionsRenderer permissions;
  int certificate_days = 3650;
};

/// What init_keystore did, for its report.
struct KeystoreReport {
  std::vector<std::string> created;  // keys and certificates made now
  std::vector<std::string> kept;     // existing ones kept
};

/// Creates the keystore in `dir` or brings an existing one up to date. Existing CA and enclave
/// keys and certificates are kept (a certificate is renewed if it no longer verifies against
/// its CA or its key) unless `rotate`, which makes every key and certificate anew; the signed
/// documents are always rendered and signed again. Throws SecurityError or
/// std::runtime_error naming the file.
KeystoreReport init_keystore(const std::filesystem::path& dir, const KeystoreSpec& spec,
                             bool rotate);

/// The files of an enclave (the layout above).
struct EnclaveFiles {
  std::filesystem::path identity_ca, permissions_ca, governance, permissions, certificate, key;
};
[[nodiscard]] EnclaveFiles enclave_files(const std::filesystem::path& dir, const std::string& name);

/// The folder of enclave `name` inside keystore `dir`.
[[nodiscard]] std::filesystem::path enclave_dir(const std::filesystem::path& dir,
                                                const std::string& name);

/// Checks that the enclave's files exist and are readable, that its certificate verifies
/// against its identity CA with its key, and that its documents verify against its
/// permissions CA; throws SecurityError naming the file and the defect. What a service checks
/// before it hands the files to Fast DDS or gRPC, whose own errors do not say which file.
void check_enclave(const std::filesystem::path& dir, const std::string& name);

}  // namespace couav::security
