// fleet_sim's checks of the Actions and LinkResponse samples it reads (sample_checks.hpp):
// pure functions of a sample and the run's clock, so a refused sample changes nothing.
#include "couav/fleet_sim/sample_checks.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "couav/fleet_sim/messages.hpp"
#include "couav/util/wire.hpp"

namespace couav::fleet_sim {
namespace {

// The longest compute time an answer may claim: an hour, far above any step deadline.
constexpr double kMaxComputeUs = 3.6e9;

std::string describe(int phase, std::int64_t episode, std::uint32_t attempt, int step) {
  return "step " + std::to_string(step) + " of " + (phase == 0 ? "training" : "evaluation") +
         " episode " + std::to_string(episode) +
         (attempt > 0 ? " (attempt " + std::to_string(attempt) + ")" : std::string());
}

}  // namespace

Arrival arrival_of(std::string_view field, const std::string& run_id, std::uint8_t phase,
                   std::uint32_t episode, std::uint32_t attempt, std::int32_t step,
                   const FleetSim& sim, const std::string& previous_run) {
  const std::string name(field);
  if (run_id != sim.spec().run_id) {
    if (!previous_run.empty() && run_id == previous_run) return {Arrival::Kind::kLate, {}};
    return {Arrival::Kind::kStray, name + ".run_id: neither the run in progress nor the last one"};
  }
  if (phase > 1) {
    return {Arrival::Kind::kStray, name + ".phase " + std::to_string(phase) + " is not a phase"};
  }
  if (step < 0) {
    return {Arrival::Kind::kStray, name + ".step " + std::to_string(step) + " is negative"};
  }
  // Training episodes come before evaluation ones, an episode's attempts in order (a replay
  // after a fault), steps in order within an attempt.
  using Point = std::tuple<int, std::int64_t, std::uint32_t, int>;
  const Point at{phase, episode, attempt, step};
  const Point now{static_cast<int>(sim.phase()), sim.episode(), sim.attempt(), sim.step()};
  if (at == now) return {};
  if (at < now) return {Arrival::Kind::kLate, {}};
  return {Arrival::Kind::kStray,
          name + ": " + describe(phase, episode, attempt, step) + " is ahead of the run, at " +
              describe(std::get<0>(now), std::get<1>(now), std::get<2>(now), std::get<3>(now))};
}

std::vector<world::Action> actions_of(const msg::Actions& actions) {
  std::vector<world::Action> out;
  out.reserve(actions.actions().size());
  for (const auto& x : actions.actions()) out.push_back({x.uav(), x.choice()});
  return out;
}

std::string compute_problem(double compute_us) {
  if (std::isfinite(compute_us) && compute_us >= 0.0 && compute_us <= kMaxComputeUs) return {};
  return "actions.compute_us " + std::to_string(compute_us) +
         " is not a compute time (finite, 0 to 3.6e9 us)";
}

CheckedResponse check_link_response(const msg::LinkResponse& response, int step) {
  CheckedResponse out;
  constexpr auto kMaxInt = static_cast<std::uint32_t>(std::numeric_limits<int>::max());
  if (response.messages() > kMaxInt || response.lost() > kMaxInt) {
    out.problem = "link_response.messages / lost: " + std::to_string(response.messages()) + " / " +
                  std::to_string(response.lost()) + " do not fit a count";
    return out;
  }
  if (!util::as_count(response.bytes())) {
    out.problem = "link_response.bytes " + std::to_string(response.bytes()) +
                  " is not a byte count (finite, >= 0)";
    return out;
  }
  if (!std::isfinite(response.cost()) || response.cost() < 0.0) {
    out.problem =
        "link_response.cost " + std::to_string(response.cost()) + " is not finite and >= 0";
    return out;
  }
  out.deliveries.reserve(response.deliveries().size());
  for (std::size_t i = 0; i < response.deliveries().size(); ++i) {
    const auto& d = response.deliveries()[i];
    if (d.delivery_step() != step) {
      out.problem = "link_response.deliveries[" + std::to_string(i) + "].delivery_step " +
                    std::to_string(d.delivery_step()) + " at step " + std::to_string(step);
      return out;
    }
    try {
      out.deliveries.push_back({d.to_station(), from_msg(d.news())});
    } catch (const std::invalid_argument& e) {  // a UAV report's phase that is not one
      out.problem = "link_response.deliveries[" + std::to_string(i) + "]." + e.what();
      return out;
    }
  }
  out.messages = static_cast<int>(response.messages());
  out.lost = static_cast<int>(response.lost());
  out.bytes = response.bytes();
  out.cost = response.cost();
  return out;
}

}  // namespace couav::fleet_sim
