#include "couav/fleet_sim/fleet_sim_node.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "couav/config/loader.hpp"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/messages.hpp"
#include "couav/fleet_sim/sample_checks.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/util/wire.hpp"
#include "couav/fleet_sim/participant_checks.hpp"
#include "run_request.hpp"
#include "step_timings.hpp"

namespace couav::fleet_sim {
namespace {

namespace tp = transport::topics;
namespace pr = transport::profiles;
using Clock = std::chrono::steady_clock;

struct ParticipantState {
  bool live = true;
  int last_step = -1;
  std::uint64_t missed_steps = 0;
};

constexpr std::uint32_t kMaxWatchIntervalMs = 600000;
constexpr std::size_t kRecentEvents = 1024;  // a run's every episode start, a few runs' states

double micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

}  // namespace


struct FleetSimNode::Impl final : service::ManagedNode {
  NodeOptions options;
  transport::Writer<msg::Clock> clock_writer;
  std::vector<std::unique_ptr<transport::Writer<msg::Observation>>> observation_writers;
  transport::Writer<msg::GlobalObservation> global_writer;
  // One Actions topic per station and one for the central agent (topics::station_topic):
  // DDS Security lets station g write only its own. Declared before the readers it wakes.
  transport::DataSignal actions_arrived;
  std::vector<std::unique_ptr<transport::Reader<msg::Actions>>> actions_readers;  // kStationRoles
  transport::Reader<msg::Actions>& actions_reader_of(int role) {
    return *actions_readers[tp::station_role_index(role)];
  }
  transport::Writer<msg::LinkRequest> link_writer;
  transport::Reader<msg::LinkResponse> link_reader;
  bool link_idle = false;    // the last LinkResponse's idle (run thread only)
  std::string previous_run;  // the run before this one: its late answers are not strays
  transport::Writer<msg::EpisodeMetrics> metrics_writer;
  // What every service announced (checked starts), by participant name; guarded by
  // announced_mutex, as the takes of two Starts could interleave.
  transport::Reader<msg::ParticipantInfo> info_reader;
  std::mutex announced_mutex;
  std::map<std::string, msg::ParticipantInfo> announced;

  // Run state, guarded by mutex.
  mutable std::mutex mutex;
  std::condition_variable changed;
  // The status at each change of state or episode, newest last, for WatchStatus: `events`
  // counts every one recorded, `recent` keeps the last kRecentEvents (a watcher that falls
  // further behind misses the older ones; it still gets the newest).
  std::uint64_t events = 0;
  std::deque<control::StatusReply> recent;
  control::RunState run_state = control::RUN_STATE_IDLE;
  std::string failure;
  std::optional<RunSpec> spec;
  Phase phase = Phase::kTrain;
  int episode = 0;
  int step = 0;
  std::uint64_t missed_decisions = 0;
  std::map<int, ParticipantState> participants;  // by station id (kCentral = -1)
  StepTimings timings;                           // of the current (or last) run
  std::atomic<bool> stop_run{false};
  std::atomic<bool> closing{false};  // the node is stopping: WatchStatus streams end
  // The run's thread, started by a Start RPC's thread and joined by stop() from another (a
  // signal's, the destructor's): both under thread_mutex, and no run starts once stopping.
  std::mutex thread_mutex;
  std::thread run_thread;
  bool stopping = false;
  int run_counter = 0;
  // Every run this node started, by run id: its request, serialised (an idempotent Start).
  std::map<std::string, std::string> started_requests;

  class RunControlService;
  std::unique_ptr<RunControlService> run_control;

  explicit Impl(NodeOptions o);
  ~Impl() override { stop(); }

  void on_deactivate() override { stop_run = true; }
  void on_shutdown() override { stop_run = true; }

  // Ends a run in progress and joins its thread; no run starts after it (ManagedNode::stop).
  void on_stop() override {
    {
      std::thread last;
      {
        // Both under the lock, as in service::WorkerThread::stop: a Start between a stop_run
        // set outside it and the lock would clear it again, and the join would wait a run out.
        const std::lock_guard lock(thread_mutex);
        stop_run = true;
        stopping = true;
        last = std::move(run_thread);
      }
      if (last.joinable()) last.join();
    }
    closing = true;
    const std::lock_guard lock(mutex);
    changed.notify_all();
  }

  void set_state(control::RunState s, std::string message = {}) {
    const std::lock_guard lock(mutex);
    run_state = s;
    failure = std::move(message);
    record_event();
  }

  // Keeps the status now as an event and wakes the watchers. Under mutex.
  void record_event() {
    recent.emplace_back();
    fill_status_locked(recent.back());
    if (recent.size() > kRecentEvents) recent.pop_front();
    ++events;
    changed.notify_all();
  }

  // The run id of the earlier run `request` repeats ("" if it names none); RunExists when
  // it names one with another request (service::AlreadyExistsError). Under mutex.
  [[nodiscard]] std::string repeated_run(const control::StartRequest& request) const {
    if (request.run_id().empty()) return {};
    const auto it = started_requests.find(request.run_id());
    if (it == started_requests.end()) return {};
    if (it->second != request.SerializeAsString()) {
      throw service::AlreadyExistsError("run_id: run " + request.run_id() +
                      " exists with another request (a Start is repeated only as it was)");
    }
    return request.run_id();
  }

  // Takes the announcements received so far into `announced` (a malformed one is dropped and
  // counted). Under announced_mutex.
  void take_announcements() {
    std::vector<transport::FromWriter<msg::ParticipantInfo>> received;
    info_reader.take_all_with_writers(received);
    for (auto& in : received) {
      if (auto problem = participant_info_problem(in.sample); !problem.empty()) {
        rejected_samples().reject(info_reader.topic(), in.writer, problem);
        continue;
      }
      announced[in.sample.participant()] = std::move(in.sample);
    }
  }

  // Checked starts: waits, until `deadline`, for every participant a run of `method` needs
  // (its station agents and satellite_link) to have announced itself active, and checks them
  // and every other announced service but idle station agents against `run_cfg`. Throws
  // std::logic_error (FAILED_PRECONDITION) naming the first that disagrees, or one still
  // missing at the deadline.
  void check_participants(const std::string& method, const config::Config& run_cfg,
                          Clock::time_point deadline) {
    std::vector<std::string> needed = {"satellite_link"};
    for (int role : FleetSim::participants_of(method, run_cfg)) {
      needed.push_back(tp::station_participant(role));
    }
    const std::lock_guard lock(announced_mutex);
    for (;;) {
      take_announcements();
      std::string waiting_for;
      for (const auto& name : needed) {
        const auto it = announced.find(name);
        if (it == announced.end()) {
          waiting_for = name + " has not announced itself";
        } else if (it->second.state() != msg::lifecycle::kActive) {
          waiting_for = disagreement(it->second, method, run_cfg);
        } else if (auto problem = disagreement(it->second, method, run_cfg); !problem.empty()) {
          throw std::logic_error("checked start: " + problem);
        }
      }
      for (const auto& [name, info] : announced) {
        if (info.role() == "station_agent" || info.role() == "fleet_sim" ||
            info.state() != msg::lifecycle::kActive) {
          continue;
        }
        if (auto problem = disagreement(info, method, run_cfg); !problem.empty()) {
          throw std::logic_error("checked start: " + problem);
        }
      }
      if (waiting_for.empty()) return;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) {
        throw std::logic_error("checked start: " + waiting_for + " (is every service running on DDS domain " +
                               std::to_string(options.domain_id) + " and configured?)");
      }
      info_reader.wait_for_data(std::min(left, std::chrono::milliseconds(200)));
    }
  }

  // Starts the run `request` asks for, once its participants are checked (until `deadline`),
  // and returns its id; a repeated Start returns the run it repeats.
  std::string start(const control::StartRequest& request, Clock::time_point deadline) {
    if (lifecycle().state() != service::State::kActive) {
      throw std::logic_error("Start needs the fleet_sim active (it is " +
                             service::to_string(lifecycle().state()) + ")");
    }
    config::Config cfg = lifecycle().config();
    RunSpec s = run_spec_of(request, cfg);
    cfg.seed = s.seed;
    {
      const std::lock_guard lock(mutex);
      if (auto existing = repeated_run(request); !existing.empty()) return existing;
    }
    check_participants(s.method, cfg, deadline);
    {
      // Refused before anything changes; the check after the join below closes the race with
      // a stop() that begins in between.
      const std::lock_guard lock(thread_mutex);
      if (stopping) throw std::logic_error("fleet_sim is shutting down: no run starts");
    }
    std::string last_run;
    {
      const std::lock_guard lock(mutex);
      if (run_state == control::RUN_STATE_RUNNING || run_state == control::RUN_STATE_STOPPING) {
        throw std::logic_error("a run is in progress: " + spec->run_id);
      }
      if (auto existing = repeated_run(request); !existing.empty()) return existing;
      if (spec) last_run = spec->run_id;
      s.run_id =
          request.run_id().empty() ? "run-" + std::to_string(++run_counter) : request.run_id();
      if (!request.run_id().empty()) started_requests[s.run_id] = request.SerializeAsString();
      spec = s;
      run_state = control::RUN_STATE_RUNNING;
      failure.clear();
      missed_decisions = 0;
      participants.clear();
      timings = StepTimings{};
      record_event();
    }
    std::thread previous;
    {
      const std::lock_guard lock(thread_mutex);
      previous = std::move(run_thread);
    }
    if (previous.joinable()) previous.join();
    const std::lock_guard lock(thread_mutex);
    if (stopping) {
      set_state(control::RUN_STATE_IDLE, "fleet_sim is shutting down");
      throw std::logic_error("fleet_sim is shutting down: no run starts");
    }
    stop_run = false;
    run_thread = std::thread([this, cfg, s, last_run] {
      try {
        run(cfg, s, last_run);
        set_state(stop_run ? control::RUN_STATE_IDLE : control::RUN_STATE_DONE);
      } catch (const std::exception& e) {
        if (stop_run) {  // a Stop (or shutdown) in the middle of a step: not a failure
          set_state(control::RUN_STATE_IDLE, std::string("stopped: ") + e.what());
          return;
        }
        std::cerr << "fleet_sim: run " << s.run_id << " failed: " << e.what() << "\n";
        set_state(control::RUN_STATE_FAILED, e.what());
      }
    });
    return s.run_id;
  }

  void fill_status(control::StatusReply& reply) const {
    const std::lock_guard lock(mutex);
    fill_status_locked(reply);
  }

  void fill_status_locked(control::StatusReply& reply) const {
    reply.set_state(run_state);
    reply.set_message(failure);
    rejected_samples().put(*reply.mutable_rejected_samples());
    if (!spec) return;
    reply.set_run_id(spec->run_id);
    reply.set_method(spec->method);
    reply.set_phase(phase == Phase::kTrain ? control::PHASE_TRAIN : control::PHASE_EVAL);
    reply.set_episode(static_cast<std::uint32_t>(episode));
    reply.set_episodes(static_cast<std::uint32_t>(spec->train_episodes));
    reply.set_eval_episodes(static_cast<std::uint32_t>(spec->eval_episodes));
    reply.set_step(step);
    reply.set_missed_decisions(missed_decisions);
    timings.put(reply);
    for (const auto& [id, p] : participants) {
      auto* s = reply.add_participants();
      s->set_participant(tp::station_participant(id));
      s->set_role("station_agent");
      s->set_last_step(p.last_step);
      s->set_missed_steps(p.missed_steps);
      s->set_live(p.live);
      s->set_state(control::STATE_ACTIVE);
    }
  }

  // A WatchStatus stream: the status at once, then every event (a change of state or
  // episode) in order, and a step's progress at most every `interval`, until the watched run
  // (`run_id`, "" the current) is over; `send` false means the client went away.
  grpc::Status watch(const std::string& run_id, std::chrono::milliseconds interval,
                     const std::function<bool(const control::StatusReply&)>& send,
                     const std::function<bool()>& cancelled) {
    const auto over = [&](const control::StatusReply& s) {
      return (s.state() == control::RUN_STATE_DONE || s.state() == control::RUN_STATE_FAILED ||
              s.state() == control::RUN_STATE_IDLE) &&
             (run_id.empty() || s.run_id() == run_id);
    };
    std::uint64_t next = 0;  // the first event not sent yet
    std::int32_t last_step = -1;
    auto sent_at = Clock::now();
    for (bool first = true;; first = false) {
      std::vector<control::StatusReply> batch;
      {
        std::unique_lock lock(mutex);
        if (!first) {
          changed.wait_for(lock, std::min(interval, std::chrono::milliseconds(1000)));
        }
        if (closing) return {grpc::StatusCode::UNAVAILABLE, "fleet_sim is stopping"};
        if (first) {
          next = events;
        } else {
          const std::uint64_t oldest = events - recent.size();
          for (std::uint64_t e = std::max(next, oldest); e < events; ++e) {
            batch.push_back(recent[static_cast<std::size_t>(e - oldest)]);
          }
          next = events;
        }
        if (batch.empty() && (first || (step != last_step && Clock::now() - sent_at >= interval))) {
          batch.emplace_back();
          fill_status_locked(batch.back());
        }
      }
      for (const auto& status : batch) {
        if (!send(status)) return grpc::Status::OK;
        last_step = status.step();
        sent_at = Clock::now();
        if (over(status)) return grpc::Status::OK;
      }
      if (cancelled()) return {grpc::StatusCode::CANCELLED, "the client cancelled the watch"};
    }
  }

  // --- The lockstep run ----------------------------------------------------------------------

  void wait_for_participants(const FleetSim& sim) {
    const auto timeout = options.startup_timeout;
    auto need = [&](bool ok, const std::string& what) {
      if (!ok) {
        throw std::runtime_error("no " + what + " within " + std::to_string(timeout.count()) +
                                 " ms (is every service running on DDS domain " +
                                 std::to_string(options.domain_id) + "?)");
      }
    };
    if (sim.centralised()) {
      need(global_writer.wait_for_matched(1, timeout), "central station agent");
    } else {
      for (int g : sim.participants()) {
        need(observation_writers[static_cast<std::size_t>(g)]->wait_for_matched(1, timeout),
             "station agent " + std::to_string(g));
      }
    }
    for (int p : sim.participants()) {
      need(actions_reader_of(p).wait_for_matched(1, timeout),
           "actions from " + std::string(p == kCentral ? "the central station agent"
                                                       : "station agent " + std::to_string(p)));
    }
    need(link_writer.wait_for_matched(1, timeout) && link_reader.wait_for_matched(1, timeout),
         "satellite_link");
  }

  // Whether `m` is for the step in progress; a stray sample is counted on `topic` (a late
  // answer of a real participant to an earlier step is normal in lockstep, and only dropped).
  template <class T>
  [[nodiscard]] bool is_for_this_step(const transport::FromWriter<T>& in, std::string_view field,
                                      std::string_view topic, const FleetSim& sim) {
    const Arrival arrival = arrival_of(field, in.sample, sim, previous_run);
    if (arrival.kind == Arrival::Kind::kStray) {
      rejected_samples().reject(topic, in.writer, arrival.why);
    }
    return arrival.kind == Arrival::Kind::kCurrent;
  }

  // One LinkRequest/LinkResponse round trip: this step's uplinks up, what is due at it down.
  // Skipped when the link said it is idle (simulated time, nothing in flight) and there is
  // nothing to send: its answer would be empty, so the step's deliveries and traffic are the
  // same, and a step costs one round trip (observations/actions) instead of two. The first
  // step of a round always asks: it starts the round's random streams in the link.
  void exchange_with_link(FleetSim& sim) {
    if (!sim.link_exchange_needed(link_idle)) {
      sim.deliver({}, 0, 0.0, 0.0, 0);
      return;
    }
    msg::LinkRequest request;
    stamp(request, sim);
    for (const auto& n : sim.uplinks()) request.uplinks().push_back(to_msg(n));
    link_writer.write(request);
    const auto deadline = Clock::now() + options.step_deadline;
    std::vector<transport::FromWriter<msg::LinkResponse>> responses;
    std::string rejected;  // why the last response of this step was dropped
    for (;;) {
      responses.clear();
      link_reader.take_all_with_writers(responses);
      for (const auto& r : responses) {
        if (deliver_response(sim, r, rejected)) return;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (stop_run) throw std::runtime_error("stopped");
      if (left.count() <= 0) {
        throw std::runtime_error(
            "satellite_link did not answer step " + std::to_string(sim.step()) +
            " within the step deadline" +
            (rejected.empty() ? std::string() : " (a response was rejected: " + rejected + ")"));
      }
      link_reader.wait_for_data(std::min(left, std::chrono::milliseconds(200)));
    }
  }

  // Merges a LinkResponse of this step into the world; false if it is not of this step or is
  // malformed (dropped and counted, `rejected` says why): the step then waits for another.
  bool deliver_response(FleetSim& sim, const transport::FromWriter<msg::LinkResponse>& in,
                        std::string& rejected) {
    if (!is_for_this_step(in, "link_response", link_reader.topic(), sim)) return false;
    CheckedResponse checked = check_link_response(in.sample, sim.step());
    if (checked.problem.empty()) {
      try {
        sim.deliver(checked.deliveries, checked.messages, checked.bytes, checked.cost,
                    checked.lost);
      } catch (const std::invalid_argument& e) {
        checked.problem = std::string("link_response.deliveries: ") + e.what();
      }
    }
    if (!checked.problem.empty()) {
      rejected_samples().reject(link_reader.topic(), in.writer, checked.problem);
      rejected = std::move(checked.problem);
      return false;
    }
    link_idle = in.sample.idle();
    return true;
  }

  void publish_observations(const FleetSim& sim) {
    if (sim.centralised()) {
      global_writer.write(global_observation_msg(sim));
      return;
    }
    for (int station : sim.participants()) {
      observation_writers[static_cast<std::size_t>(station)]->write(observation_msg(sim, station));
    }
  }

  // What the step's answers tell about its critical path (StepTimings).
  struct Replies {
    Clock::time_point ready{};  // latest (taken - compute_us) over the answers of the step
    double max_compute_us = 0.0;
    double sum_compute_us = 0.0;
  };

  Replies gather_actions(FleetSim& sim) {
    Replies replies;
    const auto deadline = Clock::now() + options.step_deadline;
    std::vector<transport::FromWriter<msg::Actions>> received;
    // A silent participant is not waited for within an episode (a dead station would cost a
    // deadline a step), but every one is waited for at an episode's first step: one that was
    // only slow (paused, a burst of load) answers it and is live again. Without this a central
    // agent that missed one deadline was never waited for again: fleet_sim raced through the
    // rest of the run with every decision missed.
    const bool first_step = sim.step() == 0;
    auto waiting = [&] {
      const std::lock_guard lock(mutex);
      for (int p : sim.participants()) {
        if (!sim.has_submitted(p) && (participants[p].live || first_step)) return true;
      }
      return false;
    };
    for (;;) {
      const transport::DataSignal::Mark mark = actions_arrived.mark();
      // Every topic, the run's participants' or not: a sample on another is drained and counted.
      for (int role : tp::kStationRoles) {
        received.clear();
        actions_reader_of(role).take_all_with_writers(received);
        const auto taken = Clock::now();
        for (const auto& a : received) take_actions(sim, role, a, taken, replies);
      }
      if (!waiting()) break;
      if (stop_run) throw std::runtime_error("stopped");
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) break;
      actions_arrived.wait_since(mark, std::min(left, std::chrono::milliseconds(200)));
    }
    for (int p : sim.participants()) {
      if (sim.has_submitted(p)) continue;
      const int before = sim.counters().missed_decisions;
      sim.miss(p);
      const std::lock_guard lock(mutex);
      auto& state = participants[p];
      if (state.live) {
        std::cerr << "fleet_sim: station " << p << " silent at step " << sim.step()
                  << "; its deciding UAVs return and it is no longer waited for\n";
      }
      state.live = false;
      ++state.missed_steps;
      missed_decisions += static_cast<std::uint64_t>(sim.counters().missed_decisions - before);
    }
    return replies;
  }

  // One Actions sample taken at `taken` from the topic of `role`: submitted if it is this
  // step's, names the topic's station and is valid, else dropped (counted unless it is a late
  // answer); a participant's failure fails the run.
  void take_actions(FleetSim& sim, int role, const transport::FromWriter<msg::Actions>& in,
                    Clock::time_point taken, Replies& replies) {
    const msg::Actions& a = in.sample;
    const std::string& topic = actions_reader_of(role).topic();
    if (a.station() != role) {
      // A station may write only its own topic (DDS Security's permissions), so a sample that
      // names another station is not that station's, whoever wrote it.
      rejected_samples().reject(topic, in.writer,
                                "actions.station " + std::to_string(a.station()) +
                                    " on the topic of station " + std::to_string(role));
      return;
    }
    if (!is_for_this_step(in, "actions", topic, sim)) return;
    const auto& roles = sim.participants();
    const bool participant = std::find(roles.begin(), roles.end(), a.station()) != roles.end();
    std::string problem = compute_problem(a.compute_us());
    if (!a.failure().empty()) {
      if (participant) {
        throw std::runtime_error("station " + std::to_string(a.station()) +
                                 " failed: " + a.failure());
      }
      problem = "actions.failure of station " + std::to_string(a.station()) +
                ", not a participant of the run";
    }
    if (problem.empty()) {
      try {
        sim.submit(a.station(), actions_of(a));  // checks every id and choice before it keeps any
      } catch (const std::invalid_argument& e) {
        problem = e.what();
      }
    }
    if (!problem.empty()) {
      rejected_samples().reject(topic, in.writer, problem);
      return;
    }
    const double compute = a.compute_us();
    replies.ready =
        std::max(replies.ready, taken - std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double, std::micro>(compute)));
    replies.max_compute_us = std::max(replies.max_compute_us, compute);
    replies.sum_compute_us += compute;
    const std::lock_guard lock(mutex);
    auto& p = participants[a.station()];
    p.live = true;
    p.last_step = sim.step();
  }

  void run(const config::Config& cfg, const RunSpec& run_spec, const std::string& last_run) {
    previous_run = last_run;
    FleetSim sim(cfg, run_spec);

    {
      const std::lock_guard lock(mutex);
      for (int p : sim.participants()) participants[p] = ParticipantState{};
    }
    const auto started = Clock::now();
    wait_for_participants(sim);
    const auto run_start = Clock::now();
    {
      const std::lock_guard lock(mutex);
      timings.startup_s = std::chrono::duration<double>(run_start - started).count();
    }
    while (!sim.finished() && !stop_run) {
      const auto begin = Clock::now();
      sim.begin_episode();
      const double begin_us = micros(Clock::now() - begin);
      {
        const std::lock_guard lock(mutex);
        phase = sim.phase();
        episode = sim.episode();
        step = 0;
        timings.world_s += begin_us * 1e-6;
        record_event();  // a new episode
      }
      msg::Clock clock;
      clock.run_id(run_spec.run_id);
      clock.episode(static_cast<std::uint32_t>(sim.episode()));
      clock.phase(static_cast<std::uint8_t>(sim.phase()));
      clock.step(0);
      clock_writer.write(clock);
      auto t0 = Clock::now();  // the step's LinkRequest is written now
      exchange_with_link(sim);
      auto linked = Clock::now();
      while (!sim.episode_done()) {
        publish_observations(sim);
        const auto observed = Clock::now();
        const Replies replies = gather_actions(sim);
        const auto answered = Clock::now();
        sim.advance();
        const auto advanced = Clock::now();
        exchange_with_link(sim);
        const auto next_linked = Clock::now();
        const std::lock_guard lock(mutex);
        step = sim.step();
        StepTimings& t = timings;
        t.step.add(micros(std::max({observed, replies.ready}) - t0));
        t.raw_step.add(micros(answered - t0));
        t.compute.add(replies.max_compute_us);
        t.link.add(micros(linked - t0));
        t.observe.add(micros(observed - linked));
        t.actions.add(micros(answered - observed));
        t.advance.add(micros(advanced - answered));
        t.world_s += micros(advanced - answered) * 1e-6;
        t.compute_critical_s += replies.max_compute_us * 1e-6;
        t.compute_reported_s += replies.sum_compute_us * 1e-6;
        t.run_s = std::chrono::duration<double>(next_linked - run_start).count();
        t0 = advanced;
        linked = next_linked;
      }
      const auto ending = Clock::now();
      publish_observations(sim);  // done: the last step's rewards
      metrics_writer.write(episode_metrics_msg(sim, cfg));
      const auto ended = Clock::now();
      const std::lock_guard lock(mutex);
      timings.episode_end.add(micros(ended - ending));
      timings.run_s = std::chrono::duration<double>(ended - run_start).count();
    }
    clock_writer.write([&] {
      msg::Clock done;
      done.run_id(run_spec.run_id);
      done.done(true);
      return done;
    }());
  }
};

class FleetSimNode::Impl::RunControlService final : public control::RunControl::Service {
 public:
  explicit RunControlService(Impl& impl) : impl_(impl) {}

  grpc::Status Configure(grpc::ServerContext* /*context*/, const control::ConfigureRequest* request,
                         control::ConfigureReply* reply) override {
    return service::guarded([&] {
      // The whole request is read before any transition: a bad one leaves the service as it was.
      const auto cfg = service::Lifecycle::parse(
          request->config_yaml(), {request->overrides().begin(), request->overrides().end()});
      if (impl_.lifecycle().state() == service::State::kActive) impl_.lifecycle().deactivate();
      if (impl_.lifecycle().state() == service::State::kInactive) impl_.lifecycle().cleanup();
      impl_.lifecycle().configure(cfg);
      impl_.lifecycle().activate();
      reply->set_effective_config_yaml(config::dump_yaml(impl_.lifecycle().config()));
      return grpc::Status::OK;
    });
  }

  grpc::Status Start(grpc::ServerContext* context, const control::StartRequest* request,
                     control::StartReply* reply) override {
    // The participants are checked until the startup timeout, or until shortly before the
    // client's deadline, whichever comes first: the answer then still reaches the client.
    const auto client_left = context->deadline() - std::chrono::system_clock::now();
    const auto deadline =
        Clock::now() + std::min<Clock::duration>(impl_.options.startup_timeout,
                                                 client_left - std::chrono::milliseconds(250));
    return service::guarded([&] {
      reply->set_run_id(impl_.start(*request, deadline));
      return grpc::Status::OK;
    });
  }

  grpc::Status Stop(grpc::ServerContext* /*context*/, const control::StopRequest* request,
                    control::StopReply* reply) override {
    {
      const std::lock_guard lock(impl_.mutex);
      if (!impl_.spec) return {grpc::StatusCode::FAILED_PRECONDITION, "no run"};
      if (!request->run_id().empty() && request->run_id() != impl_.spec->run_id) {
        return {grpc::StatusCode::INVALID_ARGUMENT,
                "run_id: '" + request->run_id() + "' is not the current run"};
      }
      reply->set_run_id(impl_.spec->run_id);
      reply->set_episode(static_cast<std::uint32_t>(impl_.episode));
      reply->set_step(impl_.step);
      if (impl_.run_state == control::RUN_STATE_RUNNING) {
        impl_.run_state = control::RUN_STATE_STOPPING;
      }
    }
    impl_.stop_run = true;
    return grpc::Status::OK;
  }

  grpc::Status Status(grpc::ServerContext* /*context*/, const control::StatusRequest* /*request*/,
                      control::StatusReply* reply) override {
    impl_.fill_status(*reply);
    return grpc::Status::OK;
  }

  grpc::Status WatchStatus(grpc::ServerContext* context, const control::WatchStatusRequest* request,
                           grpc::ServerWriter<control::StatusReply>* writer) override {
    if (request->min_interval_ms() > kMaxWatchIntervalMs) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "min_interval_ms: " + std::to_string(request->min_interval_ms()) + ", at most " +
                  std::to_string(kMaxWatchIntervalMs)};
    }
    if (!request->run_id().empty()) {
      if (auto problem = util::run_id_problem(request->run_id()); !problem.empty()) {
        return {grpc::StatusCode::INVALID_ARGUMENT, problem};
      }
    }
    const std::chrono::milliseconds interval(
        request->min_interval_ms() == 0 ? 1000 : request->min_interval_ms());
    return impl_.watch(
        request->run_id(), interval,
        [&](const control::StatusReply& reply) { return writer->Write(reply); },
        [&] { return context->IsCancelled(); });
  }

 private:
  Impl& impl_;
};

FleetSimNode::Impl::Impl(NodeOptions o)
    : ManagedNode("fleet_sim", "fleet_sim",
                  {o.domain_id, o.grpc_address, o.participant_profile, o.keystore, o.tls,
                   o.insecure, o.handshake_stall}),
      options(std::move(o)),
      clock_writer(participant(), tp::kClock, options.lockstep_profile),
      global_writer(participant(), tp::kGlobalObservation, options.lockstep_profile),
      link_writer(participant(), tp::kLinkRequest, options.lockstep_profile),
      link_reader(participant(), tp::kLinkResponse, options.lockstep_profile),
      metrics_writer(participant(), tp::kEpisodeMetrics, pr::kMetrics),
      info_reader(participant(), tp::kParticipantInfo, pr::kLatestState) {
  for (int g = 0; g < 4; ++g) {
    observation_writers.push_back(std::make_unique<transport::Writer<msg::Observation>>(
        participant(), tp::station_topic(tp::kObservation, g), options.lockstep_profile));
  }
  for (int role : tp::kStationRoles) {
    actions_readers.push_back(std::make_unique<transport::Reader<msg::Actions>>(
        participant(), tp::station_topic(tp::kActions, role), options.lockstep_profile));
    actions_readers.back()->signal_to(&actions_arrived);
    rejected_samples().track(*actions_readers.back());
  }
  rejected_samples().track(link_reader);
  rejected_samples().track(info_reader);
  run_control = std::make_unique<RunControlService>(*this);
  start_serving({run_control.get()});
}

FleetSimNode::FleetSimNode(NodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
FleetSimNode::~FleetSimNode() = default;
int FleetSimNode::grpc_port() const { return impl_->grpc_port(); }
void FleetSimNode::stop() { impl_->stop(); }
void FleetSimNode::wait() { impl_->wait(); }
bool FleetSimNode::restart_requested() const { return impl_->restart_requested(); }

}  // namespace couav::fleet_sim
