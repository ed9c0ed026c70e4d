// The gRPC side of couav::transport: start a server with grpc.health.v1 and server reflection
// on, bound to loopback unless told otherwise, plaintext or mutual TLS (grpc_tls.hpp); a default
// deadline for every client call; and two generic probes (health check, reflection service
// list) that need no generated stubs.
#pragma once

#include <grpcpp/grpcpp.h>

#include <array>
#include <chrono>
#include <concepts>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "couav/transport/error.hpp"
#include "couav/transport/grpc_tls.hpp"

namespace couav::transport {

/// Host a server binds when the address names none (":50051", "50051" or "").
inline constexpr const char* kDefaultBindHost = "127.0.0.1";
/// Client deadline in milliseconds (default 5000).
inline constexpr const char* kGrpcTimeoutEnv = "COUAV_GRPC_TIMEOUT_MS";

/// A running gRPC server. The destructor shuts it down (1 s grace) and waits for it.
class GrpcServer {
 public:
  GrpcServer(std::unique_ptr<grpc::Server> server, std::string host, int port);
  ~GrpcServer();
  GrpcServer(const GrpcServer&) = delete;
  GrpcServer& operator=(const GrpcServer&) = delete;
  GrpcServer(GrpcServer&&) noexcept;
  GrpcServer& operator=(GrpcServer&&) noexcept;

  /// The bound port (the one picked when asked for port 0).
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] const std::string& host() const { return host_; }
  /// host:port to connect to (a wildcard host 0.0.0.0 / [::] is given as 127.0.0.1).
  [[nodiscard]] std::string target() const;
  [[nodiscard]] grpc::Server& server() { return *server_; }

  /// Health status of `service` ("" = the whole server, SERVING from the start).
  void set_serving(bool serving, const std::string& service = {});
  /// Marks every service NOT_SERVING, then shuts down, letting calls in flight finish within
  /// `grace`. Idempotent.
  void shutdown(std::chrono::milliseconds grace = std::chrono::seconds(1));
  /// Blocks until the server has shut down.
  void wait();

 private:
  std::unique_ptr<grpc::Server> server_;
  std::string host_;
  int port_ = 0;
};

/// The largest request a server accepts (bytes).
inline constexpr int kMaxRequestBytes = 1 << 20;

/// Starts a server on `address` ("host:port"; no host = 127.0.0.1; port 0 = pick) serving
/// `services` plus grpc.health.v1.Health (SERVING) and grpc.reflection.v1alpha.ServerReflection,
/// with `security`'s credentials (server_credentials: plaintext off loopback is refused unless
/// insecure). Throws TransportError if it cannot bind, security::SecurityError for a bad enclave.
GrpcServer start_server(std::string_view address, std::span<grpc::Service* const> services,
                        const GrpcSecurity& security = {});

template <class... Services>
requires(std::derived_from<Services, grpc::Service>&&...) GrpcServer
    start_server(std::string_view address, Services&... services) {
  const std::array<grpc::Service*, sizeof...(Services)> list{&services...};
  return start_server(address, std::span<grpc::Service* const>(list));
}

/// The client call timeout: $COUAV_GRPC_TIMEOUT_MS, else 5 s.
[[nodiscard]] std::chrono::milliseconds default_timeout();
/// now + default_timeout(), for grpc::ClientContext::set_deadline on every call.
[[nodiscard]] std::chrono::system_clock::time_point default_deadline();
/// A channel to `target` ("host:port"), plaintext or TLS (channel_credentials).
[[nodiscard]] std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                                          const GrpcSecurity& security = {});

/// grpc.health.v1.HealthCheckResponse.ServingStatus.
enum class ServingStatus { kUnknown = 0, kServing = 1, kNotServing = 2, kServiceUnknown = 3 };

/// Calls grpc.health.v1.Health/Check for `service` ("" = the server).
grpc::Status health_check(const std::shared_ptr<grpc::Channel>& channel, const std::string& service,
                          ServingStatus& status,
                          std::chrono::system_clock::time_point deadline = default_deadline());

/// The fully qualified names of the services the server lists through reflection.
grpc::Status list_services(const std::shared_ptr<grpc::Channel>& channel,
                           std::vector<std::string>& services,
                           std::chrono::system_clock::time_point deadline = default_deadline());

}  // namespace couav::transport
