// The lockstep benchmark's shared pieces: its includes, clock and number helpers, targets.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/lockstep_cores.hpp"
#include "couav/methods/methods.hpp"
#include "couav/satellite_link/satellite_link.hpp"
#include "couav/station_agent/station_agent.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/util/rng.hpp"

namespace lockstep_bench {

namespace tp = couav::transport;
using couav::cli::ControlClient;
using couav::fleet_sim::FleetSim;
using couav::fleet_sim::RunSpec;
using Clock = std::chrono::steady_clock;

constexpr double kTargetEmbeddedUs = 150.0;
constexpr double kTargetProcessesUs = 600.0;

inline double micros(Clock::duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}
inline double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}
inline double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

inline std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

}  // namespace lockstep_bench
