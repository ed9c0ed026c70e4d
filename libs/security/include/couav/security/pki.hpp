// The public-key operations couav's keystore needs (docs/SECURITY.md, "Keys"), over OpenSSL 3:
// ECDSA P-256 keys, a self-signed certificate authority, certificates it issues (with subject
// alternative names, usable both as a DDS Security identity and as a TLS certificate), and
// S/MIME signatures of the DDS Security governance and permissions documents. Everything is
// PEM text in memory; files are the keystore's business. No middleware here.
//
// Every function throws SecurityError naming the operation and OpenSSL's reason.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace couav::security {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A new ECDSA P-256 private key (PKCS#8 PEM). PKI-DH and gRPC both accept P-256.
[[nodiscard]] std::string generate_private_key();

/// What a certificate says about its subject.
struct CertificateSubject {
  std::string common_name;                // the subject is "CN=<common_name>"
  std::vector<std::string> dns_names;     // subject alternative names (TLS host names)
  std::vector<std::string> ip_addresses;  // subject alternative names, dotted IPv4
};

/// A self-signed CA certificate (PEM) for `key_pem`, valid `days` days from now.
[[nodiscard]] std::string self_signed_ca(std::string_view key_pem, std::string_view common_name,
                                         int days);

/// A certificate (PEM) for the public half of `subject_key_pem`, issued by the CA, valid `days`
/// days from now; usable for TLS server and client authentication. Its serial is random.
[[nodiscard]] std::string issue_certificate(std::string_view ca_cert_pem,
                                            std::string_view ca_key_pem,
                                            std::string_view subject_key_pem,
                                            const CertificateSubject& subject, int days);

/// `document` signed by the CA as Fast DDS reads governance and permissions files: S/MIME,
/// clear-signed (the text stays readable), detached signature, text mode.
[[nodiscard]] std::string smime_sign(std::string_view document, std::string_view signer_cert_pem,
                                     std::string_view signer_key_pem);

/// The signed text of an S/MIME document if its signature verifies against `ca_cert_pem`;
/// throws SecurityError otherwise. What Fast DDS's Access-Permissions plugin checks.
[[nodiscard]] std::string smime_verify(std::string_view smime, std::string_view ca_cert_pem);

/// True if `cert_pem` was issued by `ca_cert_pem`, is within its validity and its key matches
/// `key_pem` (empty: not checked).
[[nodiscard]] bool certificate_verifies(std::string_view cert_pem, std::string_view ca_cert_pem,
                                        std::string_view key_pem = {});

/// The subject of a certificate as RFC 2253 text ("CN=fleet_sim"): what a permissions grant
/// names.
[[nodiscard]] std::string subject_of(std::string_view cert_pem);

/// The DNS and IP subject alternative names of a certificate, in order.
[[nodiscard]] std::vector<std::string> alternative_names_of(std::string_view cert_pem);

/// The certificate's validity as the DDS Security permissions write it
/// ("2026-12-24T01:02:03"): {not_before, not_after}, UTC.
[[nodiscard]] std::pair<std::string, std::string> validity_of(std::string_view cert_pem);

}  // namespace couav::security
