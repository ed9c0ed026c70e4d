// ServiceProcess: fork + execv of a service, its port read from its standard output.
#include "couav/test/service_process.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

namespace couav::test {

ServiceProcess::ServiceProcess(const std::string& binary, std::vector<std::string> args) {
  int out[2];
  name_ = args.empty() ? binary : args.front();
  if (pipe(out) != 0) throw std::runtime_error("pipe");
  pid_ = fork();
  if (pid_ == 0) {
    // Dies with the test: a test that crashes leaves no service behind in its DDS domain
    // (where the next run's services would take its announcements for their own).
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    close(out[1]);
    // $COUAV_TEST_SERVICE_LOG: every service's stderr appended to that file (to see why a
    // test failed), else discarded.
    const char* log = std::getenv("COUAV_TEST_SERVICE_LOG");
    const int sink = log != nullptr ? open(log, O_WRONLY | O_CREAT | O_APPEND, 0600)
                                    : open("/dev/null", O_WRONLY);
    dup2(sink, STDERR_FILENO);
    std::vector<char*> argv;
    std::string program = binary;
    argv.push_back(program.data());
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  close(out[1]);
  stdout_ = fdopen(out[0], "r");
  // The first line names the port: "<participant>: gRPC on port N, DDS domain D".
  char line[512];
  for (int lines = 0; lines < 3 && port_ == 0; ++lines) {
    if (fgets(line, sizeof line, stdout_) == nullptr) break;
    const std::string text(line);
    const auto at = text.find("gRPC on port ");
    if (at != std::string::npos) port_ = std::stoi(text.substr(at + 13));
  }
  if (port_ == 0) {
    throw std::runtime_error("no port from " + binary + (args.empty() ? "" : " " + args.front()));
  }
}

ServiceProcess::~ServiceProcess() {
  if (pid_ > 0) terminate();
  if (stdout_ != nullptr) fclose(stdout_);
}

void ServiceProcess::terminate() {
  // SIGTERM must end a service cleanly within seconds; one that hangs fails the test.
  kill(pid_, SIGTERM);
  int status = 0;
  bool ended = false;
  for (int i = 0; i < 200 && !ended; ++i) {
    ended = waitpid(pid_, &status, WNOHANG) == pid_;
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(50));  // polling the child
  }
  if (!ended) {
    ADD_FAILURE() << name_ << " did not end within 10 s of SIGTERM";
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
  } else {
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << name_ << ": exit status " << status;
  }
  pid_ = -1;
}

void ServiceProcess::kill_hard() {
  kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

void ServiceProcess::pause() { kill(pid_, SIGSTOP); }

void ServiceProcess::resume() { kill(pid_, SIGCONT); }

void ServiceProcess::pause_for(std::chrono::milliseconds how_long) {
  pause();
  std::this_thread::sleep_for(how_long);  // the fault itself, not a wait for something
  resume();
}

int ServiceProcess::wait_exit() {
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace couav::test
