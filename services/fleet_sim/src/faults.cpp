// fleet_sim's part in surviving a lost participant (docs/RELIABILITY.md): a station agent or
// satellite_link whose DDS participant is gone, or that was started again, while a step waits
// for it, abandons the episode; once it is back (announced active with the run's configuration
// and matched again) the episode is played again from its first step as its next attempt, and
// the stations that were in it go back to their state at its start. One that is only late keeps
// the lockstep's rule: its decisions are missed.
#include <algorithm>
#include <iostream>
#include <thread>

#include "couav/config/loader.hpp"
#include "couav/fleet_sim/participant_checks.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"
#include "fleet_sim_impl.hpp"
#include "run_request.hpp"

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

// Attempts of one episode before a participant lost in each is played without.
constexpr std::uint32_t kMaxAttempts = 5;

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

void FleetSimNode::Impl::hand_metrics_to_collector() {
  // Acknowledgements count only the readers matched: with none (the collector not discovered
  // yet, which can take seconds after a start) the wait would end at once and the metrics
  // would live only in this process. Matched late, the collector receives the writer's
  // history (TRANSIENT_LOCAL), and the acknowledgements then cover it.
  // Waited for once a run: a run without a collector is not slowed at every episode. Both
  // waits in slices, so that a Stop or a shutdown does not wait them out.
  constexpr std::chrono::milliseconds kSlice{200};
  const auto until = Clock::now() + options.step_deadline;
  if (metrics_writer.matched() == 0) {
    if (no_collector) return;
    bool matched = false;
    while (!matched && !stop_run && Clock::now() < until) {
      matched = metrics_writer.wait_for_matched(1, kSlice);
    }
    if (stop_run) return;
    if (!matched) {
      std::cerr << "fleet_sim: no metrics collector matched within "
                << options.step_deadline.count()
                << " ms: the episode metrics wait in this process's history, and a fleet_sim "
                   "lost before one matches loses them\n";
      no_collector = true;
      return;
    }
  }
  // A collector that acknowledged nothing for a whole wait (paused, its database stalled) is
  // not waited for again until it acknowledges: only looked at, so that it does not cost the
  // run a deadline an episode (its metrics wait in the history, or are counted as unsent).
  if (collector_silent) {
    collector_silent = !metrics_writer.wait_for_acknowledgments(std::chrono::milliseconds(0));
    if (!collector_silent) std::cerr << "fleet_sim: the metrics collector acknowledges again\n";
    return;
  }
  bool acknowledged = false;
  while (!acknowledged && !stop_run && Clock::now() < until) {
    acknowledged = metrics_writer.wait_for_acknowledgments(kSlice);
  }
  if (!acknowledged && !stop_run) {
    std::cerr << "fleet_sim: the metrics collector did not acknowledge the episode's metrics "
                 "within "
              << options.step_deadline.count()
              << " ms: not waited for again until it acknowledges\n";
    collector_silent = true;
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
  // The new process must hold the role's endpoints too (DDS Security grants them to the role's
  // identity alone): another participant's announcement under the name is not a loss.
  if (now != announced_by.end() && then != run_writers.end() &&
      !same_participant(now->second, then->second) && endpoints_matched(sim, role, &now->second)) {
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
  // A participant that fails at the same point of every attempt (a crash the episode itself
  // causes) is not waited for forever.
  const bool exhausted = sim.attempt() + 1 >= kMaxAttempts;
  const bool back = !exhausted && await_return(sim, lost.role, cfg);
  const std::string waited =
      exhausted ? "lost in " + std::to_string(kMaxAttempts) + " attempts of the episode"
                : "not back within " + std::to_string(options.rejoin_timeout.count()) + " ms";
  if (!back && lost.role == kLinkRole) {
    throw std::runtime_error(std::string(lost.what()) + " and " + waited);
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
          (back ? " once it was back" : " without it (" + waited + ": its decisions are missed)"));
  std::cerr << "fleet_sim: " << name_of(lost.role) << (back ? " is back" : " is not back") << ": "
            << episode_name(sim) << " is played again\n";
  sim.replay_episode();
  keep_run_record(sim);
  const std::lock_guard lock(mutex);
  step = 0;
  record_event();
}

// --- fleet_sim itself lost: the run record ---------------------------------------------------

namespace {

// Events fleet_sim may have written after the last record it kept (a client's RecordEvents,
// participants' events): a resumed run's ordinals start this far past the record's, so that
// none is taken twice.
constexpr std::uint32_t kEventsAfterRecord = 4096;
constexpr std::uintmax_t kMaxRunRecordBytes = 65536;

}  // namespace

std::filesystem::path FleetSimNode::Impl::run_record_path() const {
  return std::filesystem::path(options.data_dir) / "run.record";
}

void FleetSimNode::Impl::drop_run_record() {
  std::error_code ignored;  // an unlink needs no room on a full disk
  std::filesystem::remove(run_record_path(), ignored);
  last_record.reset();
}

void FleetSimNode::Impl::keep_run_record(const FleetSim& sim) {
  if (options.data_dir.empty()) return;
  RunRecord r;
  r.run_id = sim.spec().run_id;
  r.request = run_request;
  r.config_fingerprint = run_config_fingerprint;
  r.phase = sim.phase();
  r.episode = sim.episode();
  r.attempt = sim.attempt();
  r.next_event = run_events.next_ordinal(r.run_id);
  std::string problem;
  try {
    util::write_file_atomically(run_record_path(), to_text(r));
    last_record = r;
  } catch (const std::exception& e) {
    drop_run_record();  // a record of an earlier boundary must not be resumed from
    problem = "the run record at the start of " + episode_name(sim) + " was not kept (" + e.what() +
              "): the run goes on and is not resumed if fleet_sim is restarted";
  }
  const std::lock_guard lock(mutex);
  if (problem.empty() && !run_record_problem.empty()) {
    std::cerr << "fleet_sim: the run record is kept again\n";
  } else if (!problem.empty() && run_record_problem.empty()) {
    std::cerr << "fleet_sim: " << problem << "\n";
  }
  run_record_problem = std::move(problem);
}

void FleetSimNode::Impl::finish_run_record() {
  if (options.data_dir.empty() || !last_record) return;
  RunRecord over = *last_record;
  over.finished = true;
  try {
    util::write_file_atomically(run_record_path(), to_text(over));
    last_record = over;
  } catch (const std::exception& e) {
    drop_run_record();  // left unfinished, a restart would resume a run that is over
    std::cerr << "fleet_sim: the run record could not be marked finished (" << e.what()
              << "): removed\n";
    const std::lock_guard lock(mutex);
    run_record_problem = std::string("the finished run record was not kept (") + e.what() +
                         "): removed, so that a restart does not resume the run";
  }
}

void FleetSimNode::Impl::on_activate() {
  if (options.data_dir.empty() || resume_looked_for) return;
  resume_looked_for = true;
  resume_thread = std::thread([this] {
    try {
      resume_from_record();
    } catch (const std::exception& e) {
      std::cerr << "fleet_sim: the run record's run was not resumed: " << e.what() << "\n";
      set_state(control::RUN_STATE_FAILED, std::string("resume: ") + e.what());
    }
  });
}

void FleetSimNode::Impl::resume_from_record() {
  const auto path = run_record_path();
  if (!std::filesystem::exists(path)) return;
  if (!std::filesystem::is_regular_file(path) ||
      std::filesystem::file_size(path) > kMaxRunRecordBytes) {
    throw std::invalid_argument(path.string() + " is not a run record (a small file)");
  }
  const RunRecord r = parse_run_record(util::read_file(path), path.string());
  if (r.finished) return;
  // Activation is under way (this thread was started from it): wait for it to end.
  const auto until = Clock::now() + options.startup_timeout;
  while (lifecycle().state() != service::State::kActive) {
    if (stop_run || Clock::now() > until) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  config::Config cfg = lifecycle().config();
  if (util::fnv1a64(config::dump_yaml(cfg)) != r.config_fingerprint) {
    std::cerr << "fleet_sim: not resuming run " << r.run_id << " of " << path.string()
              << ": fleet_sim's configuration is not the one it started the run with\n";
    return;
  }
  control::StartRequest request;
  if (!request.ParseFromString(r.request)) {
    throw std::invalid_argument(path.string() + ": request is not a StartRequest");
  }
  RunSpec s = run_spec_of(request, cfg);
  cfg.seed = s.seed;
  s.run_id = r.run_id;
  std::cerr << "fleet_sim: resuming run " << r.run_id << " at its " << to_string(r.phase)
            << " episode " << r.episode << " (attempt " << r.attempt + 1 << ")\n";
  const std::vector<std::string> checked = check_participants(
      s.method, cfg, Clock::now() + options.rejoin_timeout, [this] { return stop_run.load(); });
  {
    const std::lock_guard lock(mutex);
    if (run_state == control::RUN_STATE_RUNNING || run_state == control::RUN_STATE_STOPPING) {
      throw std::logic_error("a run is in progress: " + spec->run_id);
    }
    started_requests[s.run_id] = r.request;
    spec = s;
    run_state = control::RUN_STATE_RUNNING;
    phase = r.phase;
    episode = r.episode;
    step = 0;
    failure.clear();
    missed_decisions = 0;
    participants.clear();
    timings = StepTimings{};
    start_recorded = true;
    record_event();
  }
  run_request = r.request;
  run_config_fingerprint = r.config_fingerprint;
  const ResumePoint at{r.phase, r.episode, r.attempt + 1};
  launch(cfg, s, "", at, [&] {
    run_events.continue_run(s.run_id, r.next_event + kEventsAfterRecord);
    run_events.record(
        {s.run_id, static_cast<std::uint8_t>(r.phase), static_cast<std::uint32_t>(r.episode), 0},
        "fault",
        "fleet_sim started again: " + to_string(r.phase) + " episode " + std::to_string(r.episode) +
            " (attempt " + std::to_string(r.attempt) + ") played again as attempt " +
            std::to_string(at.attempt) +
            " (participants checked: " + std::to_string(checked.size()) + ")");
  });
}

}  // namespace couav::fleet_sim
