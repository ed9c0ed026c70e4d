#include "couav/transport/grpc.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/health_check_service_interface.h>

#include <cstdint>
#include <cstdlib>
#include <optional>
#include <utility>

namespace couav::transport {

namespace {

// --- the few bytes of protobuf wire format the generic probes need -----------------------------
// Debian's gRPC ships no generated health or reflection stubs, and generating our own copies of
// those .proto files would clash with the descriptors libgrpc++_reflection registers.

void put_varint(std::string& out, std::uint64_t value) {
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
}

void put_string_field(std::string& out, std::uint32_t field, std::string_view value) {
  put_varint(out, (std::uint64_t{field} << 3) | 2);
  put_varint(out, value.size());
  out.append(value);
}

// One field of a message: varint value or length-delimited bytes.
struct WireField {
  std::uint32_t number = 0;
  std::uint32_t type = 0;
  std::uint64_t varint = 0;
  std::string_view bytes;
};

class WireReader {
 public:
  explicit WireReader(std::string_view data) : data_(data) {}

  // The next field, std::nullopt at the end; throws on malformed input.
  std::optional<WireField> next() {
    if (pos_ == data_.size()) return std::nullopt;
    const std::uint64_t key = varint();
    WireField field;
    field.number = static_cast<std::uint32_t>(key >> 3);
    field.type = static_cast<std::uint32_t>(key & 7);
    switch (field.type) {
      case 0: field.varint = varint(); break;
      case 1: skip(8); break;
      case 2: {
        const std::uint64_t length = varint();
        if (length > data_.size() - pos_) throw TransportError("truncated protobuf message");
        field.bytes = data_.substr(pos_, length);
        pos_ += length;
        break;
      }
      case 5: skip(4); break;
      default: throw TransportError("unsupported protobuf wire type");
    }
    return field;
  }

 private:
  std::uint64_t varint() {
    std::uint64_t value = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ == data_.size()) throw TransportError("truncated protobuf varint");
      const auto byte = static_cast<std::uint8_t>(data_[pos_++]);
      value |= std::uint64_t{byte & 0x7fU} << shift;
      if ((byte & 0x80U) == 0) return value;
    }
    throw TransportError("protobuf varint too long");
  }
  void skip(std::size_t n) {
    if (n > data_.size() - pos_) throw TransportError("truncated protobuf message");
    pos_ += n;
  }

  std::string_view data_;
  std::size_t pos_ = 0;
};

grpc::ByteBuffer to_buffer(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

std::string to_string(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  std::string out;
  if (!buffer.Dump(&slices).ok()) return out;
  for (const auto& slice : slices) {
    out.append(reinterpret_cast<const char*>(slice.begin()), slice.size());
  }
  return out;
}

// Waits for the one operation in flight on `cq`; its ok flag.
bool await(grpc::CompletionQueue& cq) {
  void* tag = nullptr;
  bool ok = false;
  return cq.Next(&tag, &ok) && ok;
}

void drain(grpc::CompletionQueue& cq) {
  cq.Shutdown();
  void* tag = nullptr;
  bool ok = false;
  while (cq.Next(&tag, &ok)) {
  }
}

// One request, one response over a generic call (the same bytes on the wire as a unary call
// or a bidirectional stream with one message each way). `response` stays empty if the server
// sent none.
grpc::Status generic_call(const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
                          const std::string& request, std::optional<std::string>& response,
                          std::chrono::system_clock::time_point deadline) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(deadline);
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(&context, method, &cq);
  int tag = 0;
  call->StartCall(&tag);
  bool ok = await(cq);
  if (ok) {
    call->Write(to_buffer(request), &tag);
    ok = await(cq);
  }
  if (ok) {
    call->WritesDone(&tag);
    ok = await(cq);
  }
  grpc::ByteBuffer buffer;
  if (ok) {
    call->Read(&buffer, &tag);
    if (await(cq)) response = to_string(buffer);
  }
  grpc::Status status;
  call->Finish(&status, &tag);
  await(cq);
  drain(cq);
  return status;
}

// "" / "port" / ":port" / "host:port" -> {host, host:port}.
std::pair<std::string, std::string> bind_address(std::string_view address) {
  std::string text(address);
  if (text.empty()) text = ":0";
  if (text.find(':') == std::string::npos) text = ":" + text;
  if (text.front() == ':') text = kDefaultBindHost + text;
  const auto colon = text.rfind(':');
  return {text.substr(0, colon), text};
}

}  // namespace

// ---------------------------------------------------------------------------------------------

GrpcServer::GrpcServer(std::unique_ptr<grpc::Server> server, std::string host, int port)
    : server_(std::move(server)), host_(std::move(host)), port_(port) {}

GrpcServer::~GrpcServer() {
  if (!server_) return;
  shutdown();
  wait();
}

GrpcServer::GrpcServer(GrpcServer&&) noexcept = default;

GrpcServer& GrpcServer::operator=(GrpcServer&& other) noexcept {
  if (this != &other) {
    if (server_) {
      shutdown();
      wait();
    }
    server_ = std::move(other.server_);
    host_ = std::move(other.host_);
    port_ = other.port_;
  }
  return *this;
}

std::string GrpcServer::target() const {
  const bool wildcard = host_ == "0.0.0.0" || host_ == "[::]" || host_ == "::";
  return (wildcard ? std::string(kDefaultBindHost) : host_) + ":" + std::to_string(port_);
}

void GrpcServer::set_serving(bool serving, const std::string& service) {
  if (!server_) return;
  if (auto* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(service, serving);
  }
}

void GrpcServer::shutdown(std::chrono::milliseconds grace) {
  if (!server_) return;
  if (auto* health = server_->GetHealthCheckService()) health->Shutdown();
  server_->Shutdown(std::chrono::system_clock::now() + grace);
}

void GrpcServer::wait() {
  if (server_) server_->Wait();
}

GrpcServer start_server(std::string_view address, std::span<grpc::Service* const> services,
                        const GrpcSecurity& security) {
  // Both are process-wide switches read when a ServerBuilder is made.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  auto [host, bind] = bind_address(address);
  const auto credentials = server_credentials(security, host);
  grpc::ServerBuilder builder;
  int port = 0;
  // Without SO_REUSEPORT a second server on a taken port fails instead of sharing it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // Every request of the control APIs is a few kilobytes (a configuration is the largest):
  // a bigger one is refused before it is parsed (RESOURCE_EXHAUSTED), and so is metadata
  // beyond gRPC's 8 KiB default. Replies may be larger (a Query of many rows).
  builder.SetMaxReceiveMessageSize(kMaxRequestBytes);
  builder.AddChannelArgument(GRPC_ARG_MAX_METADATA_SIZE, 8 * 1024);
  builder.AddListeningPort(bind, credentials, &port);
  for (grpc::Service* service : services) builder.RegisterService(service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    throw TransportError("cannot start a gRPC server on '" + bind + "' (address in use?)");
  }
  return {std::move(server), std::move(host), port};
}

std::chrono::milliseconds default_timeout() {
  const char* text = std::getenv(kGrpcTimeoutEnv);  // NOLINT(concurrency-mt-unsafe): read-only
  if (text != nullptr && *text != '\0') {
    char* end = nullptr;
    const long long ms = std::strtoll(text, &end, 10);
    if (*end == '\0' && ms > 0) return std::chrono::milliseconds(ms);
  }
  return std::chrono::seconds(5);
}

std::chrono::system_clock::time_point default_deadline() {
  return std::chrono::system_clock::now() + default_timeout();
}

std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                            const GrpcSecurity& security) {
  return grpc::CreateChannel(target, channel_credentials(security));
}

grpc::Status health_check(const std::shared_ptr<grpc::Channel>& channel, const std::string& service,
                          ServingStatus& status, std::chrono::system_clock::time_point deadline) {
  status = ServingStatus::kUnknown;
  std::string request;
  if (!service.empty()) put_string_field(request, 1, service);  // HealthCheckRequest.service

  std::optional<std::string> response;
  grpc::Status result =
      generic_call(channel, "/grpc.health.v1.Health/Check", request, response, deadline);
  if (!result.ok()) return result;
  if (!response) return {grpc::StatusCode::UNKNOWN, "no health check response"};
  try {
    WireReader reader(*response);
    while (const auto field = reader.next()) {
      if (field->number == 1 && field->type == 0) {  // HealthCheckResponse.status
        status = static_cast<ServingStatus>(field->varint);
      }
    }
  } catch (const TransportError& error) {
    return {grpc::StatusCode::INTERNAL, std::string("health response: ") + error.what()};
  }
  return grpc::Status::OK;
}

grpc::Status list_services(const std::shared_ptr<grpc::Channel>& channel,
                           std::vector<std::string>& services,
                           std::chrono::system_clock::time_point deadline) {
  std::string request;
  put_string_field(request, 7, "");  // ServerReflectionRequest.list_services

  std::optional<std::string> response;
  grpc::Status result =
      generic_call(channel, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                   request, response, deadline);
  if (!result.ok()) return result;
  if (!response) return {grpc::StatusCode::UNKNOWN, "no server reflection response"};

  try {
    WireReader reader(*response);
    while (const auto field = reader.next()) {
      if (field->type != 2) continue;
      if (field->number == 7) {  // error_response {error_code = 1, error_message = 2}
        int code = static_cast<int>(grpc::StatusCode::UNKNOWN);
        std::string message;
        WireReader error(field->bytes);
        while (const auto e = error.next()) {
          if (e->number == 1 && e->type == 0) code = static_cast<int>(e->varint);
          if (e->number == 2 && e->type == 2) message = std::string(e->bytes);
        }
        return {static_cast<grpc::StatusCode>(code), "server reflection: " + message};
      }
      if (field->number != 6) continue;  // list_services_response {repeated service = 1}
      WireReader list(field->bytes);
      while (const auto entry = list.next()) {
        if (entry->number != 1 || entry->type != 2) continue;
        WireReader service(entry->bytes);  // ServiceResponse {name = 1}
        while (const auto name = service.next()) {
          if (name->number == 1 && name->type == 2) services.emplace_back(name->bytes);
        }
      }
    }
  } catch (const TransportError& error) {
    return {grpc::StatusCode::INTERNAL, std::string("reflection response: ") + error.what()};
  }
  return grpc::Status::OK;
}

}  // namespace couav::transport
