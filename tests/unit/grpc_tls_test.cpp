// Mutual TLS on a control API (transport/grpc_tls.hpp, docs/SECURITY.md "Control APIs"): the
// keystore's ctl identity is served; a client without a certificate, with one from another CA,
// or plaintext, is refused at the handshake; an identity of the CA that the server does not
// name is PERMISSION_DENIED; plaintext off loopback needs `insecure`; a bad enclave is named.
#include "couav/transport/grpc_tls.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "couav/security/keystore.hpp"
#include "couav/security/pki.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/util/files.hpp"

namespace {

namespace tp = couav::transport;
using tp::ServingStatus;

// A keystore of couav's identities in its own folder.
class Keystore {
 public:
  Keystore() {
    static_cast<void>(couav::security::init_keystore(
        dir_.path(), tp::keystore_spec(tp::couav_grants()), /*rotate=*/false));
  }
  [[nodiscard]] const std::filesystem::path& path() const { return dir_.path(); }

 private:
  couav::test::TempDir dir_;
};

// A server of satellite_link's enclave that lets in ctl and itself, like a node's.
tp::GrpcServer tls_server(const Keystore& keys, const std::string& address = "127.0.0.1:0") {
  return tp::start_server(address, {},
                          {.keystore = keys.path(),
                           .identity = "satellite_link",
                           .allowed_clients = {tp::kControlClientIdentity, "satellite_link"},
                           .insecure = false});
}

grpc::Status check(const tp::GrpcServer& server, const std::shared_ptr<grpc::ChannelCredentials>& c,
                   ServingStatus& status) {
  return tp::health_check(grpc::CreateChannel(server.target(), c), "", status,
                          std::chrono::system_clock::now() + std::chrono::seconds(5));
}

grpc::Status check(const tp::GrpcServer& server, const tp::GrpcSecurity& client,
                   ServingStatus& status) {
  return check(server, tp::channel_credentials(client), status);
}

TEST(GrpcTls, TheControlClientIdentityAndTheServiceItselfAreServed) {
  const Keystore keys;
  const tp::GrpcServer server = tls_server(keys);
  for (const char* identity : {tp::kControlClientIdentity, "satellite_link"}) {
    ServingStatus status = ServingStatus::kUnknown;
    const grpc::Status rpc = check(server, tp::client_tls(keys.path(), identity), status);
    ASSERT_TRUE(rpc.ok()) << identity << ": " << rpc.error_message();
    EXPECT_EQ(status, ServingStatus::kServing) << identity;
  }
}

TEST(GrpcTls, AClientWithoutACertificateOrInPlaintextIsRefusedAtTheHandshake) {
  const Keystore keys;
  const tp::GrpcServer server = tls_server(keys);
  // TLS that trusts the server's CA but presents no certificate.
  grpc::SslCredentialsOptions no_certificate;
  no_certificate.pem_root_certs =
      couav::util::read_file(keys.path() / "public" / "identity_ca.cert.pem");
  ServingStatus status = ServingStatus::kUnknown;
  grpc::Status rpc = check(server, grpc::SslCredentials(no_certificate), status);
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::UNAVAILABLE) << rpc.error_message();
  rpc = check(server, tp::GrpcSecurity{}, status);  // plaintext
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::UNAVAILABLE) << rpc.error_message();
  EXPECT_EQ(status, ServingStatus::kUnknown);
}

TEST(GrpcTls, ACertificateFromAnotherCaIsRefusedBothWays) {
  const Keystore keys;
  const Keystore other;  // another identity CA, with enclaves of the same names
  const tp::GrpcServer server = tls_server(keys);
  ServingStatus status = ServingStatus::kUnknown;
  grpc::Status rpc =
      check(server, tp::client_tls(other.path(), tp::kControlClientIdentity), status);
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::UNAVAILABLE) << rpc.error_message();
  // The client checks the server too: a server of the other CA is not trusted.
  const tp::GrpcServer impostor = tls_server(other);
  rpc = check(impostor, tp::client_tls(keys.path(), tp::kControlClientIdentity), status);
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::UNAVAILABLE) << rpc.error_message();
  EXPECT_EQ(status, ServingStatus::kUnknown);
}

TEST(GrpcTls, AnotherIdentityOfTheCaIsDeniedNamingItself) {
  const Keystore keys;
  const tp::GrpcServer server = tls_server(keys);
  ServingStatus status = ServingStatus::kUnknown;
  const grpc::Status rpc = check(server, tp::client_tls(keys.path(), "station_agent_0"), status);
  EXPECT_EQ(rpc.error_code(), grpc::StatusCode::PERMISSION_DENIED) << rpc.error_message();
  EXPECT_NE(rpc.error_message().find("'station_agent_0' may not call satellite_link"),
            std::string::npos)
      << rpc.error_message();
}

TEST(GrpcTls, PlaintextOffLoopbackIsRefusedUnlessInsecure) {
  EXPECT_THROW(tp::start_server("0.0.0.0:0", {}), tp::TransportError);
  try {
    (void)tp::start_server("0.0.0.0:0", {});
  } catch (const tp::TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("--tls DIR"), std::string::npos) << e.what();
  }
  tp::GrpcSecurity insecure;
  insecure.insecure = true;
  const tp::GrpcServer server = tp::start_server("0.0.0.0:0", {}, insecure);
  EXPECT_GT(server.port(), 0);
  // With TLS, any address.
  const Keystore keys;
  EXPECT_GT(tls_server(keys, "0.0.0.0:0").port(), 0);
}

TEST(GrpcTls, LoopbackHosts) {
  for (const char* host : {"127.0.0.1", "127.3.2.1", "localhost", "::1", "[::1]"}) {
    EXPECT_TRUE(tp::is_loopback_host(host)) << host;
  }
  for (const char* host :
       {"0.0.0.0", "[::]", "::", "10.0.0.2", "fleet_sim", "", "128.0.0.1", "127.0.0.1.example"}) {
    EXPECT_FALSE(tp::is_loopback_host(host)) << host;
  }
}

TEST(GrpcTls, AMissingKeyIsNamedBeforeGrpcSeesIt) {
  const Keystore keys;
  std::filesystem::remove(couav::security::enclave_files(keys.path(), "satellite_link").key);
  try {
    (void)tls_server(keys);
    ADD_FAILURE() << "started";
  } catch (const couav::security::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("satellite_link/key.pem"), std::string::npos) << e.what();
  }
}

}  // namespace
