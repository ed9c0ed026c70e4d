// Per-round metrics: the paper's six criteria plus what it argues but never measures.
#pragma once

#include <string>
#include <vector>

namespace couav::world {

struct RoundMetrics {
  double total_reward = 0.0;       // sum of Eq. (reward) over all stations and steps
  double average_reward = 0.0;     // total_reward / number of stations (per-agent return)
  double collection_rate = 0.0;    // unique tasks collected / |Tk|
  double completion_rate = 0.0;    // tasks fully processed onboard / |Tk|
  double processing_time_s = 0.0;  // take-off of the first UAV to landing of the last
  double energy_per_uav_j = 0.0;   // mean flight + processing energy over all UAVs
  double uav_utilisation = 0.0;    // airborne time / (|U| * processing_time_s)
  int tasks_collected = 0;
  int tasks_completed = 0;
  int duplicate_visits = 0;  // arrivals at a task another station's UAV already took
  int encounters = 0;        // pairs of UAVs of different stations coming into U2U range
  int satellite_messages = 0;
  double satellite_bytes = 0.0;
  int steps = 0;
  int decisions = 0;
  double objective = 0.0;  // §IV objective: sum v_m - alpha E_flight - beta E_process
};

/// Column names and values in a fixed order, for tables and CSV.
std::vector<std::string> metric_names();
std::vector<double> metric_values(const RoundMetrics& m);

}  // namespace couav::world
