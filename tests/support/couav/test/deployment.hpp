// Every service of a run in its own process on loopback (test::ServiceProcess), as the
// integration tests start them; a service can be killed and started again with the same
// command line, as a supervisor (compose's restart policy) would.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "couav/test/service_process.hpp"

namespace couav::test {

struct DeploymentOptions {
  std::string binary;  // the couav executable
  std::uint32_t domain = 0;
  std::string method;
  int stations = 4;               // 0: one central agent
  std::vector<std::string> sets;  // --set KEY=VALUE of every service
  int step_deadline_ms = 10000;
  std::vector<std::string> fleet_args;    // more of fleet_sim's options
  std::string collector_db = ":memory:";  // the collector's --db
  // More options of station agent g (-1: the central one), e.g. its --checkpoint.
  std::function<std::vector<std::string>(int)> station_args;
};

class Deployment {
 public:
  explicit Deployment(DeploymentOptions o) : options_(std::move(o)) {
    metrics = add({"metrics_collector", "--db", options_.collector_db, "--http", "127.0.0.1:0"});
    link = add({"satellite_link"});
    for (int g = 0; g < options_.stations; ++g) {
      stations.push_back(add(station_command(g)));
    }
    if (options_.stations == 0) stations.push_back(add(station_command(-1)));
    std::vector<std::string> fleet_command = {"fleet_sim", "--step-deadline-ms",
                                              std::to_string(options_.step_deadline_ms)};
    fleet_command.insert(fleet_command.end(), options_.fleet_args.begin(),
                         options_.fleet_args.end());
    fleet = add(fleet_command);
  }

  /// Kills `service` with SIGKILL (a crash) and starts it again with the same command line;
  /// the pointers of this deployment then name the new process.
  void kill_and_restart(ServiceProcess*& service) { restart(service, /*gently=*/false); }
  /// The same after SIGTERM (ServiceProcess::terminate): a stop, as `docker stop` does.
  void terminate_and_restart(ServiceProcess*& service) { restart(service, /*gently=*/true); }

  [[nodiscard]] const std::string& method() const { return options_.method; }

  ServiceProcess* fleet = nullptr;
  ServiceProcess* metrics = nullptr;
  ServiceProcess* link = nullptr;
  std::vector<ServiceProcess*> stations;

 private:
  void restart(ServiceProcess*& service, bool gently) {
    ServiceProcess* const old = service;
    for (auto& slot : services_) {
      if (slot.process.get() != old) continue;
      if (gently) {
        slot.process->terminate();
      } else {
        slot.process->kill_hard();
      }
      slot.process = std::make_unique<ServiceProcess>(options_.binary, slot.args);
      ServiceProcess* const fresh = slot.process.get();
      for (ServiceProcess** named : {&fleet, &metrics, &link}) {
        if (*named == old) *named = fresh;
      }
      for (auto*& s : stations) {
        if (s == old) s = fresh;
      }
      service = fresh;
      return;
    }
  }

  struct Slot {
    std::vector<std::string> args;
    std::unique_ptr<ServiceProcess> process;
  };

  std::vector<std::string> station_command(int g) {
    std::vector<std::string> command = {"station_agent", "--method", options_.method};
    if (g >= 0) {
      command.insert(command.end(), {"--station", std::to_string(g)});
    } else {
      command.emplace_back("--central");
    }
    if (options_.station_args) {
      const auto more = options_.station_args(g);
      command.insert(command.end(), more.begin(), more.end());
    }
    return command;
  }

  ServiceProcess* add(std::vector<std::string> args) {
    args.insert(args.end(), {"--domain", std::to_string(options_.domain)});
    for (const auto& s : options_.sets) args.insert(args.end(), {"--set", s});
    auto process = std::make_unique<ServiceProcess>(options_.binary, args);
    services_.push_back({std::move(args), std::move(process)});
    return services_.back().process.get();
  }

  DeploymentOptions options_;
  std::vector<Slot> services_;
};

}  // namespace couav::test
