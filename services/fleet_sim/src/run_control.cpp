// fleet_sim's RunControl and the node's making (fleet_sim_impl.hpp): a Start checked against
// what every participant announced, repeated Starts, Stop, Status and the WatchStatus stream.
#include <algorithm>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "couav/config/loader.hpp"
#include "couav/fleet_sim/participant_checks.hpp"
#include "couav/service/build_info.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"
#include "fleet_sim_impl.hpp"
#include "run_request.hpp"

namespace couav::fleet_sim {
namespace {

constexpr std::uint32_t kMaxWatchIntervalMs = 600000;
// A step is sent at most every 50 ms: a watcher cannot wake the lockstep's lock more often.
constexpr std::uint32_t kMinWatchIntervalMs = 50;
constexpr std::size_t kRecentEvents = 1024;
// How long a Start waits for an announcement newer than one that disagrees (test: a station
// reconfigured just before the Start).
constexpr std::chrono::milliseconds kSettle{1000};
// How often a checked start that waits says what for.
constexpr std::chrono::milliseconds kWaitReport{5000};

}  // namespace

void FleetSimNode::Impl::on_stop() {
  stop_run = true;  // a resume waiting for its participants gives up
  if (resume_thread.joinable()) resume_thread.join();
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

void FleetSimNode::Impl::set_state(control::RunState s, std::string message) {
  const std::lock_guard lock(mutex);
  run_state = s;
  failure = std::move(message);
  record_event();
}

void FleetSimNode::Impl::record_event() {
  recent.emplace_back();
  fill_status_locked(recent.back());
  const control::StatusReply& now = recent.back();
  if (spec && (now.state() == control::RUN_STATE_DONE || now.state() == control::RUN_STATE_FAILED ||
               now.state() == control::RUN_STATE_IDLE)) {
    finished[spec->run_id] = now;  // a later watch of this run gets it at once
  }
  if (recent.size() > kRecentEvents) recent.pop_front();
  ++events;
  changed.notify_all();
}

std::string FleetSimNode::Impl::repeated_run(const control::StartRequest& request) const {
  if (request.run_id().empty()) return {};
  const auto it = started_requests.find(request.run_id());
  if (it == started_requests.end()) return {};
  if (it->second != request.SerializeAsString()) {
    throw service::AlreadyExistsError(
        "run_id: run " + request.run_id() +
        " exists with another request (a Start is repeated only as it was)");
  }
  return request.run_id();
}

std::size_t FleetSimNode::Impl::take_announcements() {
  std::vector<transport::FromWriter<msg::ParticipantInfo>> received;
  const std::size_t taken = info_reader.take_all_with_writers(received);
  for (auto& in : received) {
    if (auto problem = participant_info_problem(in.sample); !problem.empty()) {
      rejected_samples().reject(info_reader.topic(), in.writer, problem);
      continue;
    }
    announced_by[in.sample.participant()] = in.writer;
    announced[in.sample.participant()] = std::move(in.sample);
  }
  return taken;
}

std::vector<std::string> FleetSimNode::Impl::check_participants(
    const std::string& method, const config::Config& run_cfg, Clock::time_point deadline,
    const std::function<bool()>& cancelled) {
  std::vector<std::string> needed = {"satellite_link"};
  for (int role : FleetSim::participants_of(method, run_cfg)) {
    needed.push_back(tp::station_participant(role));
  }
  const std::lock_guard lock(announced_mutex);
  // A disagreement is refused once no newer announcement has come for kSettle: the one taken
  // may be older than a reconfiguration whose announcements are still on the way.
  auto settled_at = Clock::now() + kSettle;
  // A long wait says what it waits for (an operator sees why a run, or a resume, has not begun).
  auto report_at = Clock::now() + kWaitReport;
  for (;;) {
    if (take_announcements() > 0) settled_at = Clock::now() + kSettle;
    std::string waiting_for;
    std::string refusal;
    for (const auto& name : needed) {
      const auto it = announced.find(name);
      if (it == announced.end()) {
        if (waiting_for.empty()) waiting_for = name + " has not announced itself";  // the first
      } else if (it->second.state() != msg::lifecycle::kActive) {
        if (waiting_for.empty()) waiting_for = disagreement(it->second, method, run_cfg);
      } else if (auto problem = disagreement(it->second, method, run_cfg);
                 !problem.empty() && refusal.empty()) {
        refusal = problem;  // the first in the order above
      }
    }
    for (const auto& [name, info] : announced) {
      if (info.role() == "station_agent" || info.role() == "fleet_sim" ||
          info.state() != msg::lifecycle::kActive || !refusal.empty()) {
        continue;
      }
      refusal = disagreement(info, method, run_cfg);
    }
    // Refused once every participant is there (so that the one named is the first in a fixed
    // order, whichever came up first) and nothing newer came; or at the deadline.
    const bool all_there = waiting_for.empty();
    if (!refusal.empty() &&
        ((all_there && Clock::now() >= settled_at) || Clock::now() >= deadline)) {
      throw std::logic_error("checked start: " + refusal);
    }
    if (!refusal.empty() && all_there) waiting_for = refusal;
    if (waiting_for.empty()) return needed;
    if (closing || cancelled()) {
      throw std::logic_error("checked start: " + waiting_for + " when the " +
                             (closing ? "node began to stop" : "client cancelled the Start"));
    }
    if (Clock::now() >= report_at) {
      std::cerr << "fleet_sim: checked start still waiting: " << waiting_for << "\n";
      report_at = Clock::now() + kWaitReport;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      throw std::logic_error("checked start: " + waiting_for +
                             " (is every service running on DDS domain " +
                             std::to_string(options.domain_id) + " and configured?)");
    }
    info_reader.wait_for_data(std::min(left, std::chrono::milliseconds(200)));
  }
}

std::string FleetSimNode::Impl::start(const control::StartRequest& request,
                                      Clock::time_point deadline,
                                      const std::function<bool()>& cancelled) {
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
  const std::vector<std::string> checked = check_participants(s.method, cfg, deadline, cancelled);
  {
    // Refused before anything changes; the check after the join below closes the race with
    // a stop() that begins in between.
    const std::lock_guard lock(thread_mutex);
    if (stopping) throw std::logic_error("fleet_sim is shutting down: no run starts");
  }
  std::string last_run;
  {
    const std::lock_guard lock(mutex);
    // Before the check of a run in progress: a Start retried while its first is running is
    // that run, not a refusal.
    if (auto existing = repeated_run(request); !existing.empty()) return existing;
    if (run_state == control::RUN_STATE_RUNNING || run_state == control::RUN_STATE_STOPPING) {
      throw std::logic_error("a run is in progress: " + spec->run_id);
    }
    if (spec) last_run = spec->run_id;
    s.run_id = request.run_id();
    while (s.run_id.empty() || started_requests.count(s.run_id) != 0) {
      s.run_id = "run-" + std::to_string(++run_counter);  // never an id a run already has
    }
    // An id fleet_sim picked is kept with the request that had none: a later Start naming
    // it is another request (ALREADY_EXISTS), not a second run under one id.
    started_requests[s.run_id] = request.SerializeAsString();
    spec = s;
    run_state = control::RUN_STATE_RUNNING;
    phase = Phase::kTrain;  // the new run's progress, not the last one's
    episode = 0;
    step = 0;
    failure.clear();
    run_record_problem.clear();
    missed_decisions = 0;
    participants.clear();
    timings = StepTimings{};
    start_recorded = false;  // RecordEvent holds its events until the start is written
    record_event();
  }
  run_request = request.SerializeAsString();
  run_config_fingerprint = util::fnv1a64(config::dump_yaml(lifecycle().config()));
  // The run will run: its start first in its timeline.
  launch(cfg, s, last_run, std::nullopt, [&] { record_start(s, cfg, checked); });
  return s.run_id;
}

void FleetSimNode::Impl::launch(const config::Config& cfg, const RunSpec& s,
                                const std::string& last_run, std::optional<ResumePoint> resume,
                                const std::function<void()>& before) {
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
  before();
  run_thread = std::thread([this, cfg, s, last_run, resume] {
    control::RunState end = control::RUN_STATE_DONE;
    std::string why;
    try {
      run(cfg, s, last_run, resume);
      if (stop_run) end = control::RUN_STATE_IDLE;
    } catch (const std::exception& e) {
      if (stop_run) {  // a Stop (or shutdown) in the middle of a step: not a failure
        end = control::RUN_STATE_IDLE;
        why = std::string("stopped: ") + e.what();
      } else {
        std::cerr << "fleet_sim: run " << s.run_id << " failed: " << e.what() << "\n";
        end = control::RUN_STATE_FAILED;
        why = e.what();
      }
    }
    // Before the state says the run is over: a client that sees it over finds its record so.
    finish_run_record();
    set_state(end, std::move(why));
  });
}

service::RunPoint FleetSimNode::Impl::run_point_locked() const {
  return {spec->run_id, static_cast<std::uint8_t>(phase), static_cast<std::uint32_t>(episode),
          step};
}

void FleetSimNode::Impl::record_start(const RunSpec& s, const config::Config& cfg,
                                      const std::vector<std::string>& checked) {
  std::ostringstream fingerprint;
  fingerprint << "fnv1a64:" << std::hex << util::fnv1a64(config::dump_yaml(cfg));
  std::ostringstream speedup;
  speedup << cfg.world.wall_clock_speedup;
  std::string names;
  for (const auto& name : checked) {
    if (!names.empty()) names += ' ';
    names += name;
  }
  const service::RunFacts facts = {
      {"commit", service::git_commit()},
      {"version", service::kVersion},
      {"config_fingerprint", fingerprint.str()},
      {"security", security_mode()},
      {"clock", cfg.world.wall_clock_speedup > 0.0 ? "wall" : "lockstep"},
      {"wall_clock_speedup", speedup.str()},
      {"deterministic", cfg.world.wall_clock_speedup > 0.0 ? "no" : "yes"},
      {"method", s.method},
      {"seed", std::to_string(s.seed)},
      {"eval_seed", std::to_string(s.eval_seed != 0 ? s.eval_seed : s.seed)},
      {"train_episodes", std::to_string(s.train_episodes)},
      {"eval_episodes", std::to_string(s.eval_episodes)},
      {"num_tasks", std::to_string(cfg.world.num_tasks)},
      {"participants", names}};
  const service::RunPoint start{s.run_id, 0, 0, 0};
  run_events.record(start, "start",
                    "run " + s.run_id + " of " + s.method + ", seed " + std::to_string(s.seed) +
                        ", commit " + service::git_commit() + ", " + security_mode(),
                    facts);
  std::vector<PendingEvent> pending;
  {
    const std::lock_guard lock(mutex);
    pending.swap(pending_events);
    start_recorded = true;
  }
  for (const auto& e : pending) run_events.record(start, e.kind, e.detail, e.facts);
}

void FleetSimNode::Impl::record_requested(const control::RecordEventRequest& request,
                                          control::RecordEventReply& reply) {
  const bool recordable =
      std::any_of(std::begin(service::kRecordableKinds), std::end(service::kRecordableKinds),
                  [&](const char* k) { return request.kind() == k; });
  if (!recordable) {
    throw std::invalid_argument(
        "kind: not one of netem|fault|note (the others are written by "
        "the services)");
  }
  if (auto p = service::event_text_problem(request.detail(), "detail"); !p.empty()) {
    throw std::invalid_argument(p);
  }
  if (request.detail().empty()) throw std::invalid_argument("detail: empty");
  if (!request.by().empty()) {
    if (auto p = util::run_id_problem(request.by(), "by"); !p.empty()) {
      throw std::invalid_argument(p);
    }
  }
  PendingEvent event{
      request.kind(), request.detail(), {{"by", request.by().empty() ? "ctl" : request.by()}}};
  service::RunPoint at;
  {
    const std::lock_guard lock(mutex);
    if (!spec || run_state != control::RUN_STATE_RUNNING || !start_recorded) {
      if (pending_events.size() >= kMaxPendingEvents) {
        throw std::logic_error(std::to_string(kMaxPendingEvents) +
                               " events wait for a run already: start one");
      }
      pending_events.push_back(std::move(event));
      reply.set_pending(true);
      return;
    }
    at = run_point_locked();
  }
  run_events.record(at, event.kind, event.detail, event.facts);
  reply.set_run_id(at.run_id);
  reply.set_phase(at.phase == 0 ? control::PHASE_TRAIN : control::PHASE_EVAL);
  reply.set_episode(at.episode);
  reply.set_step(at.step);
}

void FleetSimNode::Impl::fill_status(control::StatusReply& reply) const {
  const std::lock_guard lock(mutex);
  fill_status_locked(reply);
}

void FleetSimNode::Impl::fill_status_locked(control::StatusReply& reply) const {
  reply.set_state(run_state);
  reply.set_message(failure);
  reply.set_run_record_problem(run_record_problem);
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

grpc::Status FleetSimNode::Impl::watch(const std::string& run_id,
                                       std::chrono::milliseconds interval,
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
      if (first) {
        next = events;
        const auto done = run_id.empty() ? finished.end() : finished.find(run_id);
        const bool current = spec && spec->run_id == run_id;
        if (done != finished.end() && !current) batch.push_back(done->second);  // ends at once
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
    // After what was due is sent: a clean stop's last events still reach the watcher.
    if (closing) return {grpc::StatusCode::UNAVAILABLE, "fleet_sim is stopping"};
    if (cancelled()) return {grpc::StatusCode::CANCELLED, "the client cancelled the watch"};
  }
}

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
      reply->set_run_id(impl_.start(*request, deadline, [&] { return context->IsCancelled(); }));
      return grpc::Status::OK;
    });
  }

  grpc::Status Stop(grpc::ServerContext* /*context*/, const control::StopRequest* request,
                    control::StopReply* reply) override {
    std::optional<service::RunPoint> at;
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
        impl_.record_event();
        at = impl_.run_point_locked();
      }
    }
    impl_.stop_run = true;
    if (at) impl_.run_events.record(*at, "stop", "stopped by a Stop request");
    return grpc::Status::OK;
  }

  grpc::Status Status(grpc::ServerContext* /*context*/, const control::StatusRequest* /*request*/,
                      control::StatusReply* reply) override {
    impl_.fill_status(*reply);
    return grpc::Status::OK;
  }

  grpc::Status WatchStatus(grpc::ServerContext* context, const control::WatchStatusRequest* request,
                           grpc::ServerWriter<control::StatusReply>* writer) override {
    const std::uint32_t ms = request->min_interval_ms();
    if (ms > kMaxWatchIntervalMs || (ms != 0 && ms < kMinWatchIntervalMs)) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "min_interval_ms: " + std::to_string(ms) +
                                                      ", not 0 or in [" +
                                                      std::to_string(kMinWatchIntervalMs) + ", " +
                                                      std::to_string(kMaxWatchIntervalMs) + "]"};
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

  grpc::Status RecordEvent(grpc::ServerContext* /*context*/,
                           const control::RecordEventRequest* request,
                           control::RecordEventReply* reply) override {
    return service::guarded([&] {
      impl_.record_requested(*request, *reply);
      return grpc::Status::OK;
    });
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
      info_reader(participant(), tp::kParticipantInfo, pr::kLatestState),
      run_events(participant(), "fleet_sim", &unsent_samples()) {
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
  unsent_samples().track(metrics_writer.topic());
  rejected_samples().track(info_reader);
  run_control = std::make_unique<RunControlService>(*this);
  start_serving({run_control.get()});
}

FleetSimNode::Impl::~Impl() { stop(); }

}  // namespace couav::fleet_sim
