// fleet_sim's part in surviving a lost participant (docs/RELIABILITY.md): a station agent or
// satellite_link whose DDS participant is gone, or that was started again, while a step waits
// for it, abandons the episode; once it is back (announced active with the run's configuration
// and matched again) the episode is played again from its first step as its next attempt, and
// the stations that were in it go back to their state at its start. One that is only late keeps
// the lockstep's rule: its decisions are missed.
#include <algorithm>
#include <iostream>

#include "couav/fleet_sim/participant_checks.hpp"
#include "fleet_sim_impl.hpp"

namespace couav::fleet_sim {
namespace {

std::string name_of(int role) {
  return role == kLinkRole ? std::string("satellite_link") : tp::station_participant(role);
}

// A GUID's first 12 bytes are its DDS participant's prefix.
bool same_participant(const transport::WriterGuid& a, const transport::WriterGuid& b) {
  constexpr std::size_t kPrefix = 12;
  return std::equal(a.bytes.begin(), a.bytes.begin() + kPrefix, b.bytes.begin());
}

std::string episode_name(const FleetSim& sim) {
  return (sim.phase() == Phase::kTrain ? "training episode " : "evaluation episode ") +
         std::to_string(sim.episode()) + " (attempt " + std::to_string(sim.attempt()) + ")";
}

}  // namespace

void FleetSimNode::Impl::remember_run_writers(const FleetSim& sim) {
  const std::lock_guard lock(announced_mutex);
  take_announcements();
  run_writers.clear();
  given_up.clear();
  std::vector<int> roles = sim.participants();
  roles.push_back(kLinkRole);
  for (int role : roles) {
    const auto it = announced_by.find(name_of(role));
    if (it != announced_by.end()) run_writers[name_of(role)] = it->second;
  }
}

bool FleetSimNode::Impl::endpoints_matched(const FleetSim& sim, int role,
                                           const transport::WriterGuid* of) const {
  auto has = [of](const auto& endpoint) {
    return of != nullptr ? endpoint.matches_participant_of(*of) : endpoint.matched() > 0;
  };
  if (role == kLinkRole) return has(link_writer) && has(link_reader);
  const bool observes = sim.centralised()
                            ? has(global_writer)
                            : has(*observation_writers[static_cast<std::size_t>(role)]);
  return observes && has(*actions_readers[tp::station_role_index(role)]);
}

std::string FleetSimNode::Impl::lost_reason(const FleetSim& sim, int role) {
  if (given_up.count(role) != 0) return {};
  const std::string name = name_of(role);
  if (!endpoints_matched(sim, role, nullptr)) {
    return name + " lost (its DDS participant is gone)";
  }
  // A Start's checks can hold the announcements for a while: look again at the next wake.
  const std::unique_lock lock(announced_mutex, std::try_to_lock);
  if (!lock.owns_lock()) return {};
  take_announcements();
  const auto now = announced_by.find(name);
  const auto then = run_writers.find(name);
  if (now != announced_by.end() && then != run_writers.end() &&
      !same_participant(now->second, then->second)) {
    return name + " lost (a new process announced itself under its name)";
  }
  return {};
}

bool FleetSimNode::Impl::await_return(const FleetSim& sim, int role, const config::Config& cfg) {
  const std::string name = name_of(role);
  const auto until = Clock::now() + options.rejoin_timeout;
  while (!stop_run && Clock::now() < until) {
    {
      const std::lock_guard lock(announced_mutex);
      take_announcements();
      const auto info = announced.find(name);
      const auto by = announced_by.find(name);
      if (info != announced.end() && by != announced_by.end() &&
          info->second.state() == msg::lifecycle::kActive &&
          disagreement(info->second, sim.spec().method, cfg).empty() &&
          endpoints_matched(sim, role, &by->second)) {
        run_writers[name] = by->second;
        return true;
      }
    }
    info_reader.wait_for_data(std::chrono::milliseconds(50));
  }
  if (stop_run) throw std::runtime_error("stopped");
  return false;
}

void FleetSimNode::Impl::replay_after(FleetSim& sim, const config::Config& cfg,
                                      const ParticipantLost& lost) {
  service::RunPoint at;
  {
    const std::lock_guard lock(mutex);
    at = run_point_locked();
  }
  const std::string where = episode_name(sim) + " abandoned at step " + std::to_string(sim.step());
  std::cerr << "fleet_sim: " << lost.what() << ": " << where
            << "; it is played again once the participant is back\n";
  const bool back = await_return(sim, lost.role, cfg);
  const std::string waited = std::to_string(options.rejoin_timeout.count()) + " ms";
  if (!back && lost.role == kLinkRole) {
    throw std::runtime_error(std::string(lost.what()) + " and not back within " + waited);
  }
  if (!back) {
    given_up.insert(lost.role);
    const std::lock_guard lock(mutex);
    participants[lost.role].live = false;
  }
  run_events.record(
      at, "fault",
      std::string(lost.what()) + ": " + where + ", played again as attempt " +
          std::to_string(sim.attempt() + 1) +
          (back ? " once it was back"
                : " without it (not back within " + waited + ": its decisions are missed)"));
  std::cerr << "fleet_sim: " << name_of(lost.role) << (back ? " is back" : " is not back") << ": "
            << episode_name(sim) << " is played again\n";
  sim.replay_episode();
  const std::lock_guard lock(mutex);
  step = 0;
  record_event();
}

}  // namespace couav::fleet_sim
