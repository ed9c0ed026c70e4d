// A minimal HTTP/1.1 server on POSIX sockets for Prometheus scrapes: GET (or HEAD) /metrics
// answers the text from a callback, other paths 404, other methods 405. An accept thread hands
// each connection to one of `workers` threads, each connection bounded by io_timeout_ms, so a
// client that connects and sends nothing holds one worker for at most that long and never the
// others' scrapes; connections beyond the workers wait in a queue of at most `queue`, and one
// more is closed at once. Connection: close after each answer.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace couav::metrics_collector {

struct HttpServerOptions {
  std::string address = "127.0.0.1";  // numeric IPv4 or IPv6 address to bind
  std::uint16_t port = 0;             // 0: an ephemeral port, see HttpServer::port()
  int io_timeout_ms = 2000;           // a connection is dropped this long after it was accepted
  std::string path = "/metrics";
  int workers = 4;  // connections served at once
  int queue = 64;   // accepted connections waiting for a worker (>= 1)
};

/// The whole answer to a request head (up to its blank line): its request line checked (METHOD
/// SP target SP HTTP-version: 400, 505, 404 or 405 when it does not fit), then `render`'s body
/// for a GET or HEAD of `path`, 500 with the reason if `render` throws. What HttpServer sends;
/// the fuzz target http_request calls it directly.
std::string http_answer(std::string_view request, const std::string& path,
                        const std::function<std::string()>& render);

class HttpServer {
 public:
  /// `render` returns the body for the metrics path; it runs on the worker threads (at once
  /// on several: it must be thread-safe) and may throw (the client gets 500).
  HttpServer(HttpServerOptions options, std::function<std::string()> render);
  ~HttpServer();  // stop()
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and listens, then starts the threads: when it returns, connections are accepted.
  /// Throws std::runtime_error naming the address and port if it cannot bind,
  /// std::invalid_argument for an address that is not numeric, std::logic_error if running.
  void start();
  /// Wakes the threads (a connection in progress ends at once), waits for them, closes the
  /// connections still queued and the socket. Idempotent.
  void stop();

  bool running() const { return thread_.joinable(); }
  /// The bound port while running (the ephemeral one if options.port was 0), else 0.
  std::uint16_t port() const { return port_; }
  const HttpServerOptions& options() const { return options_; }

 private:
  void accept_connections();
  void serve_connections();
  void handle(int client, std::chrono::steady_clock::time_point deadline);

  HttpServerOptions options_;
  std::function<std::string()> render_;
  int listen_fd_ = -1;
  int wake_read_ = -1;
  int wake_write_ = -1;
  std::uint16_t port_ = 0;
  std::thread thread_;  // accepts
  std::vector<std::thread> workers_;
  std::mutex mutex_;  // guards queued_ and stopping_
  std::condition_variable queued_changed_;
  struct Accepted {
    int client = -1;
    std::chrono::steady_clock::time_point deadline;  // io_timeout_ms after its accept
  };
  std::deque<Accepted> queued_;  // oldest first
  bool stopping_ = false;
};

}  // namespace couav::metrics_collector
