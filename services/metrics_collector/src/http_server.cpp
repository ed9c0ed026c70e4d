#include "couav/metrics_collector/http_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "couav/metrics_collector/export.hpp"

namespace couav::metrics_collector {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxRequestHead = 16384;  // bytes
constexpr std::size_t kMaxDrain = 65536;        // bytes

std::string errno_text() { return std::strerror(errno); }

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

std::string response(std::string_view status, std::string_view content_type,
                     const std::string& body, bool head_only, std::string_view extra = {}) {
  std::string out = "HTTP/1.1 " + std::string(status) + "\r\n";
  out += "Content-Type: " + std::string(content_type) + "\r\n";
  out += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  out += extra;
  out += "Connection: close\r\n\r\n";
  if (!head_only) out += body;
  return out;
}

std::string plain(std::string_view status, std::string_view extra = {}) {
  return response(status, "text/plain; charset=utf-8", std::string(status) + "\n", false, extra);
}

// One accepted client socket (non-blocking) while it is answered: every wait ends at the
// deadline of the request, or at once when stop() writes to the wake pipe.
class Connection {
 public:
  Connection(int client, int wake_read, Clock::time_point deadline)
      : client_(client), wake_read_(wake_read), deadline_(deadline) {}

  // Waits until the client is ready for `events`; false on timeout, error or stop().
  bool wait(short events, Clock::time_point until) const {
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
      if (left <= 0) return false;
      pollfd fds[2] = {{client_, events, 0}, {wake_read_, POLLIN, 0}};
      const int n = ::poll(fds, 2, static_cast<int>(left));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || fds[1].revents != 0) return false;
      return true;
    }
  }

  // Sends all of `data`, or as much as the client takes by the deadline.
  void send_all(const std::string& data) const {
    std::size_t sent = 0;
    while (sent < data.size()) {
      const ssize_t n = ::send(client_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
      if (n >= 0) {
        sent += static_cast<std::size_t>(n);
      } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
        if (!wait(POLLOUT, deadline_)) return;
      } else if (errno != EINTR) {
        return;
      }
    }
  }

  // One recv into received(): the bytes read, or 0 when the client closed, failed, stayed
  // silent until `until` or stop() was called.
  std::size_t receive(Clock::time_point until) {
    for (;;) {
      const ssize_t n = ::recv(client_, buffer_, sizeof buffer_, 0);
      if (n > 0) return static_cast<std::size_t>(n);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && wait(POLLIN, until)) continue;
      return 0;
    }
  }

  const char* received() const { return buffer_; }

 private:
  int client_;
  int wake_read_;
  Clock::time_point deadline_;
  char buffer_[4096] = {};
};

}  // namespace

std::string http_answer(std::string_view request, const std::string& path,
                        const std::function<std::string()>& render) {
  const std::string_view line = request.substr(0, request.find("\r\n"));
  const std::size_t sp1 = line.find(' ');
  const std::size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp1 == std::string_view::npos || sp2 == std::string_view::npos ||
      line.find(' ', sp2 + 1) != std::string_view::npos || sp1 == 0 || sp2 == sp1 + 1) {
    return plain("400 Bad Request");
  }
  const std::string_view method = line.substr(0, sp1);
  std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = line.substr(sp2 + 1);
  target = target.substr(0, target.find('?'));
  if (version.substr(0, 7) != "HTTP/1.") return plain("505 HTTP Version Not Supported");
  if (target != path) return plain("404 Not Found");
  if (method != "GET" && method != "HEAD") {
    return plain("405 Method Not Allowed", "Allow: GET, HEAD\r\n");
  }
  try {
    return response("200 OK", kPrometheusContentType, render(), method == "HEAD");
  } catch (const std::exception& e) {
    return response("500 Internal Server Error", "text/plain; charset=utf-8",
                    std::string("500 Internal Server Error: ") + e.what() + "\n", false);
  }
}

HttpServer::HttpServer(HttpServerOptions options, std::function<std::string()> render)
    : options_(std::move(options)), render_(std::move(render)) {
  if (!render_) throw std::invalid_argument("http server: render: empty function");
  if (options_.io_timeout_ms <= 0) throw std::invalid_argument("http server: io_timeout_ms: <= 0");
  if (options_.workers <= 0) throw std::invalid_argument("http server: workers: <= 0");
  if (options_.queue <= 0) throw std::invalid_argument("http server: queue: <= 0");
  if (options_.path.empty() || options_.path.front() != '/') {
    throw std::invalid_argument("http server: path: must start with '/'");
  }
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::start() {
  if (running()) throw std::logic_error("http server: already running");
  const std::string where = options_.address + ":" + std::to_string(options_.port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICHOST | AI_NUMERICSERV | AI_PASSIVE;
  addrinfo* found = nullptr;
  const std::string port_text = std::to_string(options_.port);
  if (const int rc = ::getaddrinfo(options_.address.c_str(), port_text.c_str(), &hints, &found);
      rc != 0) {
    throw std::invalid_argument("http server: address: " + options_.address +
                                " is not a numeric IPv4 or IPv6 address (" + gai_strerror(rc) +
                                ")");
  }
  try {
    listen_fd_ = ::socket(found->ai_family, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (listen_fd_ < 0) throw std::runtime_error(where + ": cannot create socket: " + errno_text());
    const int one = 1;
    ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(listen_fd_, found->ai_addr, found->ai_addrlen) != 0) {
      throw std::runtime_error(where + ": cannot bind: " + errno_text());
    }
    if (::listen(listen_fd_, 64) != 0) {
      throw std::runtime_error(where + ": cannot listen: " + errno_text());
    }
    sockaddr_storage bound{};
    socklen_t length = sizeof bound;
    if (::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &length) != 0) {
      throw std::runtime_error(where + ": getsockname: " + errno_text());
    }
    std::uint16_t port_be = 0;
    if (bound.ss_family == AF_INET6) {
      std::memcpy(&port_be, &reinterpret_cast<const sockaddr_in6*>(&bound)->sin6_port, 2);
    } else {
      std::memcpy(&port_be, &reinterpret_cast<const sockaddr_in*>(&bound)->sin_port, 2);
    }
    port_ = ntohs(port_be);
    int wake[2] = {-1, -1};
    if (::pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) {
      throw std::runtime_error(where + ": cannot create wake pipe: " + errno_text());
    }
    wake_read_ = wake[0];
    wake_write_ = wake[1];
    stopping_ = false;
    for (int i = 0; i < options_.workers; ++i) {
      workers_.emplace_back(&HttpServer::serve_connections, this);
    }
    thread_ = std::thread(&HttpServer::accept_connections, this);
  } catch (...) {
    ::freeaddrinfo(found);
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    queued_changed_.notify_all();
    for (auto& w : workers_) w.join();
    workers_.clear();
    close_fd(listen_fd_);
    close_fd(wake_read_);
    close_fd(wake_write_);
    port_ = 0;
    throw;
  }
  ::freeaddrinfo(found);
}

void HttpServer::stop() {
  if (!thread_.joinable()) return;
  const char byte = 'x';
  while (::write(wake_write_, &byte, 1) < 0 && errno == EINTR) {
  }
  thread_.join();
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  queued_changed_.notify_all();
  for (auto& w : workers_) w.join();
  workers_.clear();
  for (const Accepted& a : queued_) ::close(a.client);
  queued_.clear();
  close_fd(listen_fd_);
  close_fd(wake_read_);
  close_fd(wake_write_);
  port_ = 0;
}

void HttpServer::accept_connections() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_read_, POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (fds[1].revents != 0) return;
    if ((fds[0].revents & POLLIN) == 0) continue;
    const int client = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (client < 0) continue;  // the peer gave up, or out of descriptors: try the next one
    {
      const std::lock_guard lock(mutex_);
      if (queued_.size() < static_cast<std::size_t>(options_.queue)) {
        queued_.push_back(
            {client, Clock::now() + std::chrono::milliseconds(options_.io_timeout_ms)});
        queued_changed_.notify_one();
        continue;
      }
    }
    ::close(client);  // more waiting than the queue holds: refused at once
  }
}

void HttpServer::serve_connections() {
  for (;;) {
    Accepted next{};
    {
      std::unique_lock lock(mutex_);
      queued_changed_.wait(lock, [this] { return stopping_ || !queued_.empty(); });
      if (stopping_) return;
      next = queued_.front();
      queued_.pop_front();
    }
    try {
      handle(next.client, next.deadline);
    } catch (...) {
      // An allocation failure in one answer must not end the worker.
    }
    close_fd(next.client);
  }
}

void HttpServer::handle(int client, Clock::time_point deadline) {
  Connection connection(client, wake_read_, deadline);

  // The request head: up to the blank line.
  std::string request;
  std::size_t head_end = std::string::npos;
  while (head_end == std::string::npos) {
    const std::size_t n = connection.receive(deadline);
    if (n == 0) return;  // closed (or silent) before a whole request
    request.append(connection.received(), n);
    head_end = request.find("\r\n\r\n");
    if (head_end == std::string::npos && request.size() > kMaxRequestHead) {
      connection.send_all(plain("431 Request Header Fields Too Large"));
      return;
    }
  }
  connection.send_all(http_answer(request, options_.path, render_));

  // Lingering close: end our side, then read what the client still sends (a body we did not
  // want) until it closes, so the kernel does not reset the connection under the answer.
  ::shutdown(client, SHUT_WR);
  const auto drain_until = std::min(deadline, Clock::now() + std::chrono::milliseconds(500));
  std::size_t drained = 0;
  while (drained < kMaxDrain) {
    const std::size_t n = connection.receive(drain_until);
    if (n == 0) return;
    drained += n;
  }
}

}  // namespace couav::metrics_collector
