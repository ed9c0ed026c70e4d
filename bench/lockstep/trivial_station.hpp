// The lockstep benchmark's trivial station: Observation in, the first feasible task of each
// mask out, as a participant of this process or as a process of its own.
#pragma once

#include "common.hpp"
#include "couav/methods/methods.hpp"
#include "couav/service/managed_node.hpp"

namespace lockstep_bench {

// --- The trivial station ---------------------------------------------------------------------

// Each deciding UAV takes the first task of its mask that no other UAV of the station took at
// this step, else returns: valid actions that keep a round going, for about a microsecond.
template <class Feasible>
std::vector<couav::world::Action> trivial_actions(int num_tasks, const std::vector<int>& deciding,
                                                  Feasible feasible) {
  std::vector<couav::world::Action> actions;
  std::vector<int> taken;
  for (std::size_t i = 0; i < deciding.size(); ++i) {
    int choice = num_tasks;
    for (int m = 0; m < num_tasks; ++m) {
      if (feasible(i, m) && std::find(taken.begin(), taken.end(), m) == taken.end()) {
        choice = m;
        taken.push_back(m);
        break;
      }
    }
    actions.push_back({deciding[i], choice});
  }
  return actions;
}

// A station as a participant of its own: Observation in, Actions out, on a thread. It
// announces itself as station g's agent, active with `method` and `cfg` (fleet_sim's checked
// start refuses a run whose stations have not: docs/SERVICES.md, "Checked starts").
class TrivialStation {
 public:
  // `lockstep_profile`: the deployment's (in_process_keep_all beside an EmbeddedSystem);
  // `participant_profile`: the deployment's (cli::embedded_participant_profile() beside one).
  TrivialStation(std::uint32_t domain, int station, const couav::config::Config& cfg,
                 const std::string& method,
                 std::string_view lockstep_profile = tp::profiles::kReliableKeepAll,
                 const std::string& participant_profile = tp::default_participant_profile())
      : station_(station),
        participant_(domain, participant_profile, tp::default_profiles_file(),
                     "trivial_station/" + std::to_string(station)),
        observations_(participant_, tp::topics::station_topic(tp::topics::kObservation, station),
                      lockstep_profile),
        actions_(participant_, tp::topics::station_topic(tp::topics::kActions, station),
                 lockstep_profile),
        announcer_(participant_, tp::topics::kParticipantInfo, tp::profiles::kLatestState),
        thread_([this] { serve(); }) {
    announcer_.write(couav::service::announcement_of(
        tp::topics::station_participant(station), "station_agent", couav::service::State::kActive,
        couav::methods::method_info(method).name, cfg));
  }
  ~TrivialStation() {
    stop_ = true;
    thread_.join();
  }
  TrivialStation(const TrivialStation&) = delete;
  TrivialStation& operator=(const TrivialStation&) = delete;
  // As StationAgentNode::wait_for_peers: both sides of both matches before a run.
  bool wait_for_peers(std::chrono::milliseconds timeout) {
    return observations_.wait_for_matched(1, timeout) && actions_.wait_for_matched(1, timeout);
  }

 private:
  void serve() {
    std::vector<couav::msg::Observation> in;
    couav::msg::Actions out;
    while (!stop_) {
      if (!observations_.wait_for_data(std::chrono::milliseconds(100))) continue;
      in.clear();
      observations_.take_all(in);
      for (const auto& m : in) {
        if (m.done()) continue;
        const auto t0 = Clock::now();
        const auto row = static_cast<std::size_t>(m.num_tasks()) + 1;
        const auto chosen = trivial_actions(
            m.num_tasks(), m.deciding_uavs(),
            [&](std::size_t i, int task) { return m.masks()[i * row + task] != 0; });
        out.actions().clear();
        for (const auto& a : chosen) {
          couav::msg::Action x;
          x.uav(a.uav);
          x.choice(a.choice);
          out.actions().push_back(x);
        }
        out.compute_us(micros(Clock::now() - t0));
        out.run_id(m.run_id());
        out.episode(m.episode());
        out.phase(m.phase());
        out.step(m.step());
        out.station(station_);
        actions_.write(out);
      }
    }
  }

  int station_;
  tp::Participant participant_;
  tp::Reader<couav::msg::Observation> observations_;
  tp::Writer<couav::msg::Actions> actions_;
  tp::Writer<couav::msg::ParticipantInfo> announcer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// `lockstep_bench --trivial-station G DOMAIN`: one trivial station as a process, until SIGTERM.
inline int trivial_station_process(int station, std::uint32_t domain) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before any thread: all inherit it
  {
    // The bench's configuration is the defaults: its --set overrides are not passed here.
    const TrivialStation trivial(domain, station, couav::config::Config{}, "couav-pro");
    std::cout << "trivial_station/" << station << ": ready, DDS domain " << domain << std::endl;
    int received = 0;
    sigwait(&signals, &received);
  }
  return 0;
}

}  // namespace lockstep_bench
