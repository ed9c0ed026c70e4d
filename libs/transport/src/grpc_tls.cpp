#include "couav/transport/grpc_tls.hpp"

#include <arpa/inet.h>
#include <grpcpp/security/auth_context.h>
#include <grpcpp/security/auth_metadata_processor.h>

#include <algorithm>
#include <iostream>
#include <mutex>
#include <string>
#include <utility>

#include "couav/security/keystore.hpp"
#include "couav/transport/error.hpp"
#include "couav/util/files.hpp"

namespace couav::transport {
namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Runs once per call, after the TLS handshake has verified the client's certificate against
// the CA: the certificate's CN is the client's identity (security/keystore.hpp).
class ClientIdentityCheck final : public grpc::AuthMetadataProcessor {
 public:
  // The object is made on the server's owner's thread, called on gRPC's threads and destroyed
  // on the owner's again, handed over each time by gRPC through synchronisation that
  // ThreadSanitizer cannot see: one lock, taken at the end of construction, around every call
  // and at destruction, makes that order visible (uncontended: one lock a call).
  ClientIdentityCheck(std::string server, std::vector<std::string> allowed)
      : server_(std::move(server)), allowed_(std::move(allowed)) {
    const std::lock_guard lock(handoff());
  }
  ~ClientIdentityCheck() override { const std::lock_guard lock(handoff()); }
  ClientIdentityCheck(const ClientIdentityCheck&) = delete;
  ClientIdentityCheck& operator=(const ClientIdentityCheck&) = delete;
  ClientIdentityCheck(ClientIdentityCheck&&) = delete;
  ClientIdentityCheck& operator=(ClientIdentityCheck&&) = delete;

  [[nodiscard]] bool IsBlocking() const override { return false; }

  grpc::Status Process(const InputMetadata& /*auth_metadata*/, grpc::AuthContext* context,
                       OutputMetadata* /*consumed*/, OutputMetadata* /*response*/) override {
    const std::lock_guard lock(handoff());
    const auto names = context->FindPropertyValues("x509_common_name");
    if (names.size() != 1) {
      return {grpc::StatusCode::UNAUTHENTICATED, "the client certificate has no common name"};
    }
    const std::string client(names.front().data(), names.front().size());
    if (std::find(allowed_.begin(), allowed_.end(), client) != allowed_.end()) return {};
    return {grpc::StatusCode::PERMISSION_DENIED,
            "identity '" + client + "' may not call " + server_ +
                "'s control API (allowed: " + joined(allowed_) + ")"};
  }

 private:
  static std::mutex& handoff() {
    static std::mutex mutex;
    return mutex;
  }
  std::string server_;
  std::vector<std::string> allowed_;
};

struct EnclavePem {
  std::string ca, certificate, key;
};

EnclavePem read_enclave(const GrpcSecurity& security) {
  // The enclave's own check names a missing file or a certificate that does not verify;
  // gRPC's errors name neither.
  security::check_enclave(security.keystore, security.identity);
  const auto files = security::enclave_files(security.keystore, security.identity);
  return {util::read_file(files.identity_ca), util::read_file(files.certificate),
          util::read_file(files.key)};
}

}  // namespace

GrpcSecurity client_tls(std::filesystem::path keystore, std::string identity) {
  return {.keystore = std::move(keystore),
          .identity = std::move(identity),
          .allowed_clients = {},
          .insecure = false};
}

bool is_loopback_host(std::string_view host) {
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost") return true;
  // An address, parsed: a name that only begins with "127." ("127.0.0.1.example") is not one.
  const std::string text(host);
  in_addr v4{};
  if (::inet_pton(AF_INET, text.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  return ::inet_pton(AF_INET6, text.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

std::shared_ptr<grpc::ServerCredentials> server_credentials(const GrpcSecurity& security,
                                                            std::string_view host) {
  if (!security.tls()) {
    if (!is_loopback_host(host)) {
      if (!security.insecure) {
        throw TransportError("refusing to serve the control API in plaintext on '" +
                             std::string(host) +
                             "', which is not loopback: give --tls DIR (mutual TLS), or "
                             "--insecure to accept that anyone who reaches it controls it");
      }
      std::cerr << "warning: the control API is served in plaintext on '" << host
                << "' (--insecure): anyone who reaches it can stop, reconfigure or read the "
                   "run\n";
    }
    return grpc::InsecureServerCredentials();
  }
  const EnclavePem pem = read_enclave(security);
  grpc::SslServerCredentialsOptions options(
      GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_root_certs = pem.ca;
  options.pem_key_cert_pairs.push_back({pem.key, pem.certificate});
  auto credentials = grpc::SslServerCredentials(options);
  credentials->SetAuthMetadataProcessor(
      std::make_shared<ClientIdentityCheck>(security.identity, security.allowed_clients));
  return credentials;
}

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const GrpcSecurity& security) {
  if (!security.tls()) return grpc::InsecureChannelCredentials();
  const EnclavePem pem = read_enclave(security);
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = pem.ca;
  options.pem_private_key = pem.key;
  options.pem_cert_chain = pem.certificate;
  return grpc::SslCredentials(options);
}

}  // namespace couav::transport
