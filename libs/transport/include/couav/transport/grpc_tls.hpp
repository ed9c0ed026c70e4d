// Mutual TLS for couav's control APIs (docs/SECURITY.md, "Control APIs"): a server presents its
// enclave's certificate, requires a client certificate from the keystore's identity CA and lets
// only the identities it names call it; a client presents its own enclave's certificate and
// checks the server's against the same CA. The certificates are the keystore's (`couav security
// init`), the ones the DDS participants use: one identity per process, whichever it speaks.
#pragma once

#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace couav::transport {

/// $COUAV_TLS_DIR: the keystore every service, `couav run` and `couav ctl` use for gRPC TLS
/// when --tls is not given.
inline constexpr const char* kTlsDirEnv = "COUAV_TLS_DIR";
/// The operator's client identity (`couav ctl`, couavctl, `couav run`'s driver): the one
/// identity besides a service's own that its control API lets in.
inline constexpr const char* kControlClientIdentity = "ctl";

/// How one gRPC server or client authenticates.
struct GrpcSecurity {
  /// A keystore folder: mutual TLS with enclave `identity`. Empty: plaintext.
  std::filesystem::path keystore;
  std::string identity;
  /// Server only: the client identities (certificate CN) that may call; any other client with
  /// a valid certificate gets PERMISSION_DENIED on every call, health checks included.
  std::vector<std::string> allowed_clients;
  /// Server only: allow plaintext on an address other than loopback (a warning is printed).
  bool insecure = false;

  [[nodiscard]] bool tls() const { return !keystore.empty(); }
};

/// A client's security: mutual TLS with enclave `identity` of `keystore`, or plaintext when
/// `keystore` is empty.
[[nodiscard]] GrpcSecurity client_tls(std::filesystem::path keystore, std::string identity);

/// Whether `host` (an address's host part) is a loopback address: 127.0.0.0/8, ::1, localhost.
[[nodiscard]] bool is_loopback_host(std::string_view host);

/// The credentials of a server bound to `host`: TLS (after security::check_enclave; throws
/// security::SecurityError naming the file) with the client check above, or plaintext, which a
/// non-loopback `host` refuses (TransportError) unless `security.insecure`.
[[nodiscard]] std::shared_ptr<grpc::ServerCredentials> server_credentials(
    const GrpcSecurity& security, std::string_view host);

/// The credentials of a client: TLS with enclave `security.identity` (checked as above), or
/// plaintext.
[[nodiscard]] std::shared_ptr<grpc::ChannelCredentials> channel_credentials(
    const GrpcSecurity& security);

}  // namespace couav::transport
