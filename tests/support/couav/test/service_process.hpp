// A service started as a child process (fork + execv, no shell) whose standard output is read
// for its gRPC port: the way the tests run every service in its own process.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace couav::test {

class ServiceProcess {
 public:
  /// Runs `binary args...` with stderr to /dev/null and waits for the line that names the
  /// port ("<participant>: gRPC on port N, ..." within its first three lines); throws
  /// std::runtime_error without one.
  ServiceProcess(const std::string& binary, std::vector<std::string> args);
  /// SIGTERM, then waits up to 10 s: a service that does not end in time, or ends with a
  /// non-zero status, fails the test (it is then killed).
  ~ServiceProcess();
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  /// "127.0.0.1:<port>".
  [[nodiscard]] std::string target() const { return "127.0.0.1:" + std::to_string(port_); }
  /// SIGKILL and reap: a crash as the service sees it.
  void kill_hard();
  /// SIGTERM and reap, as the destructor does (an orchestrator stopping the service): one that
  /// does not end within 10 s, or ends with a non-zero status, fails the test.
  void terminate();
  /// SIGSTOP, `how_long`, then SIGCONT: a service that is alive but late (a paused container,
  /// a starved process), as the others see it.
  void pause_for(std::chrono::milliseconds how_long);
  /// SIGSTOP and SIGCONT apart, for a pause that lasts until something happens elsewhere.
  void pause();
  void resume();
  /// Waits for the process to end after a shutdown request; its exit status (-1: a signal).
  int wait_exit();

 private:
  std::string name_;  // the service (its first argument), for failure messages
  pid_t pid_ = -1;
  FILE* stdout_ = nullptr;
  int port_ = 0;
};

}  // namespace couav::test
