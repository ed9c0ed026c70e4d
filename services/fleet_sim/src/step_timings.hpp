// The wall-clock timings of a run's lockstep steps that fleet_sim reports in
// RunControl.Status (step_timing): a constant-memory histogram per leg of the step. Private to
// the fleet_sim node.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "couav/control/control.pb.h"

namespace couav::fleet_sim {

// Durations in microseconds in bins 1 % wide (1 us .. ~10 min): constant memory, no allocation
// per step, quantiles within 1 %.
class TimingHistogram {
 public:
  void add(double us) {
    const double v = std::max(us, 0.0);
    const auto bin =
        v < 1.0
            ? std::size_t{0}
            : std::min(kBins - 1, 1 + static_cast<std::size_t>(std::log(v) / std::log(kGrowth)));
    ++counts_[bin];
    ++count_;
    sum_ += v;
    max_ = std::max(max_, v);
  }
  // The q-quantile (0..1): the geometric middle of its bin.
  [[nodiscard]] double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += counts_[b];
      if (seen >= std::max<std::uint64_t>(rank, 1)) {
        if (b == 0) return std::min(max_, 0.5);
        return std::min(max_, std::pow(kGrowth, static_cast<double>(b) - 0.5));
      }
    }
    return max_;
  }
  void put(const std::string& name, google::protobuf::Map<std::string, double>& out) const {
    out[name + "_p50"] = quantile(0.5);
    out[name + "_p90"] = quantile(0.9);
    out[name + "_mean"] = count_ > 0 ? sum_ / static_cast<double>(count_) : 0.0;
    out[name + "_max"] = max_;
  }
  [[nodiscard]] std::uint64_t count() const { return count_; }

 private:
  static constexpr double kGrowth = 1.01;
  static constexpr std::size_t kBins = 2048;
  std::array<std::uint64_t, kBins> counts_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
};

// Wall-clock timings of a run's lockstep steps, for RunControl.Status (step_timing) and the
// lockstep benchmark (bench/lockstep_bench.cpp, docs/PERFORMANCE.md). A decision step runs from
// writing its LinkRequest to having every live participant's Actions; the participants' own
// compute (Actions.compute_us) is excluded on the critical path: the step ends, for this
// measure, when the last participant would have answered had its policy taken no time.
struct StepTimings {
  TimingHistogram step;         // LinkRequest written -> every Actions taken, compute excluded
  TimingHistogram raw_step;     // the same, compute included
  TimingHistogram compute;      // the slowest participant's compute_us of the step
  TimingHistogram link;         // LinkRequest written -> its LinkResponse taken and delivered
  TimingHistogram observe;      // building and writing the step's observations
  TimingHistogram actions;      // observations written -> every Actions taken (compute included)
  TimingHistogram advance;      // FleetSim::advance (the world)
  TimingHistogram episode_end;  // the done observations and EpisodeMetrics of an episode
  double startup_s = 0.0;       // waiting for the participants to be matched
  double run_s = 0.0;           // the run loop, after startup
  double world_s = 0.0;         // FleetSim::begin_episode + advance
  double compute_critical_s = 0.0;  // sum over steps of the slowest participant's compute
  double compute_reported_s = 0.0;  // sum of every Actions.compute_us

  void put(control::StatusReply& reply) const {
    auto& out = *reply.mutable_step_timing();
    out["steps"] = static_cast<double>(step.count());
    out["episodes"] = static_cast<double>(episode_end.count());
    step.put("step_us", out);
    raw_step.put("raw_step_us", out);
    compute.put("compute_us", out);
    link.put("link_us", out);
    observe.put("observe_us", out);
    actions.put("actions_us", out);
    advance.put("advance_us", out);
    episode_end.put("episode_end_us", out);
    out["startup_s"] = startup_s;
    out["run_s"] = run_s;
    out["world_s"] = world_s;
    out["compute_critical_s"] = compute_critical_s;
    out["compute_reported_s"] = compute_reported_s;
  }
};

}  // namespace couav::fleet_sim
