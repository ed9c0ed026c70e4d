#include "couav/fleet_sim/fleet_sim_node.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "couav/fleet_sim/messages.hpp"
#include "couav/fleet_sim/sample_checks.hpp"
#include "fleet_sim_impl.hpp"

namespace couav::fleet_sim {
namespace {

double micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

}  // namespace

void FleetSimNode::Impl::wait_for_participants(const FleetSim& sim) {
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

template <class T>
bool FleetSimNode::Impl::is_for_this_step(const transport::FromWriter<T>& in,
                                          std::string_view field, std::string_view topic,
                                          const FleetSim& sim) {
  const Arrival arrival = arrival_of(field, in.sample, sim, previous_run);
  if (arrival.kind == Arrival::Kind::kStray) {
    rejected_samples().reject(topic, in.writer, arrival.why);
  }
  return arrival.kind == Arrival::Kind::kCurrent;
}

void FleetSimNode::Impl::exchange_with_link_live(FleetSim& sim) {
  msg::LinkRequest request;
  stamp(request, sim);
  for (const auto& n : sim.uplinks()) request.uplinks().push_back(to_msg(n));
  link_writer.write(request);
  last_link_request = sim.step();
  last_link_answered = false;
  merge_link_responses(sim);
}

bool FleetSimNode::Impl::merge_link_responses(FleetSim& sim) {
  std::vector<transport::FromWriter<msg::LinkResponse>> responses;
  link_reader.take_all_with_writers(responses);
  for (const auto& r : responses) {
    const msg::LinkResponse& response = r.sample;
    const Arrival arrival = arrival_of("link_response", response, sim, previous_run);
    if (arrival.kind == Arrival::Kind::kStray) {
      rejected_samples().reject(link_reader.topic(), r.writer, arrival.why);
      continue;
    }
    const bool this_episode = response.run_id() == sim.spec().run_id &&
                              response.phase() == static_cast<std::uint8_t>(sim.phase()) &&
                              static_cast<int>(response.episode()) == sim.episode() &&
                              response.attempt() == sim.attempt();
    if (!this_episode) {
      if (response.run_id() == sim.spec().run_id) sim.note_late_link_response();
      continue;
    }
    CheckedResponse checked = check_link_response(response, response.step());
    if (checked.problem.empty()) {
      try {
        sim.deliver(checked.deliveries, checked.messages, checked.bytes, checked.cost,
                    checked.lost);
      } catch (const std::invalid_argument& e) {
        checked.problem = std::string("link_response.deliveries: ") + e.what();
      }
    }
    if (!checked.problem.empty()) {
      rejected_samples().reject(link_reader.topic(), r.writer, checked.problem);
    } else if (response.step() == last_link_request) {
      last_link_answered = true;
    }
  }
  return last_link_answered;
}

void FleetSimNode::Impl::await_last_link_response(FleetSim& sim) {
  const auto until = Clock::now() + period;
  while (!merge_link_responses(sim) && !stop_run && Clock::now() < until) {
    link_reader.wait_for_data(std::chrono::milliseconds(1));
  }
}

void FleetSimNode::Impl::exchange_with_link(FleetSim& sim) {
  if (live) {
    exchange_with_link_live(sim);
    return;
  }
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
  bool waited = false;   // a lost link is looked for only once a step has waited for it
  for (;;) {
    responses.clear();
    link_reader.take_all_with_writers(responses);
    for (const auto& r : responses) {
      if (deliver_response(sim, r, rejected)) return;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (stop_run) throw std::runtime_error("stopped");
    if (waited) {
      if (std::string lost = lost_reason(sim, kLinkRole); !lost.empty()) {
        throw ParticipantLost(kLinkRole, lost);
      }
    }
    if (left.count() <= 0) {
      throw std::runtime_error(
          "satellite_link did not answer step " + std::to_string(sim.step()) +
          " within the step deadline" +
          (rejected.empty() ? std::string() : " (a response was rejected: " + rejected + ")"));
    }
    link_reader.wait_for_data(std::min(left, std::chrono::milliseconds(200)));
    waited = true;
  }
}

bool FleetSimNode::Impl::deliver_response(FleetSim& sim,
                                          const transport::FromWriter<msg::LinkResponse>& in,
                                          std::string& rejected) {
  if (!is_for_this_step(in, "link_response", link_reader.topic(), sim)) return false;
  CheckedResponse checked = check_link_response(in.sample, sim.step());
  if (checked.problem.empty()) {
    try {
      sim.deliver(checked.deliveries, checked.messages, checked.bytes, checked.cost, checked.lost);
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

void FleetSimNode::Impl::publish_observations(const FleetSim& sim) {
  if (sim.centralised()) {
    global_writer.write(global_observation_msg(sim));
    return;
  }
  for (int station : sim.participants()) {
    observation_writers[static_cast<std::size_t>(station)]->write(observation_msg(sim, station));
  }
}

FleetSimNode::Impl::Replies FleetSimNode::Impl::gather_actions(FleetSim& sim,
                                                               Clock::time_point step_began) {
  Replies replies;
  const bool first_step = sim.step() == 0;
  // Live mode too waits for every answer at an episode's first step (the stations set the
  // round up there): its clock runs from the step after.
  const auto deadline =
      live && !first_step ? step_began + period : Clock::now() + options.step_deadline;
  std::vector<transport::FromWriter<msg::Actions>> received;
  // A silent participant is not waited for within an episode (a dead station would cost a
  // deadline a step), but every one is waited for at an episode's first step: one that was
  // only slow (paused, a burst of load) answers it and is live again. Without this a central
  // agent that missed one deadline was never waited for again: fleet_sim raced through the
  // rest of the run with every decision missed.
  auto waited_for = [&] {
    std::vector<int> roles;
    const std::lock_guard lock(mutex);
    for (int p : sim.participants()) {
      if (!sim.has_submitted(p) && (live || participants[p].live || first_step)) {
        roles.push_back(p);
      }
    }
    return roles;
  };
  bool waited = false;  // a lost participant is looked for only once the step has waited
  for (;;) {
    const transport::DataSignal::Mark mark = actions_arrived.mark();
    // Every topic, the run's participants' or not: a sample on another is drained and counted.
    for (int role : tp::kStationRoles) {
      received.clear();
      actions_reader_of(role).take_all_with_writers(received);
      const auto taken = Clock::now();
      for (const auto& a : received) take_actions(sim, role, a, taken, replies);
    }
    const std::vector<int> missing = waited_for();
    if (missing.empty()) break;
    if (stop_run) throw std::runtime_error("stopped");
    for (int p : waited ? missing : std::vector<int>{}) {
      if (std::string lost = lost_reason(sim, p); !lost.empty()) throw ParticipantLost(p, lost);
    }
    // To the deadline itself, not to the millisecond below it: a live step can be shorter.
    const auto now = Clock::now();
    if (now >= deadline) break;
    actions_arrived.wait_since(
        mark, std::min<std::chrono::nanoseconds>(deadline - now, std::chrono::milliseconds(200)));
    waited = true;
  }
  for (int p : sim.participants()) {
    if (sim.has_submitted(p)) continue;
    const int before = sim.counters().missed_decisions;
    sim.miss(p);
    std::optional<service::RunPoint> fell_silent;
    {
      const std::lock_guard lock(mutex);
      auto& state = participants[p];
      // Live mode: a miss is what a late answer costs, counted in the round's metrics, not
      // an event of the run.
      if (state.live && !live) {
        std::cerr << "fleet_sim: station " << p << " silent at step " << sim.step()
                  << "; its deciding UAVs return and it is no longer waited for\n";
        fell_silent = run_point_locked();
      }
      state.live = false;
      ++state.missed_steps;
      missed_decisions += static_cast<std::uint64_t>(sim.counters().missed_decisions - before);
    }
    if (fell_silent) {
      run_events.record(*fell_silent, "participant",
                        tp::station_participant(p) +
                            " silent past the step deadline: its deciding UAVs return, and it "
                            "is waited for again at the next episode's first step");
    }
  }
  return replies;
}

void FleetSimNode::Impl::note_late_answer(FleetSim& sim, const msg::Actions& a) {
  const auto& roles = sim.participants();
  const bool this_episode =
      a.run_id() == sim.spec().run_id && a.phase() == static_cast<std::uint8_t>(sim.phase()) &&
      static_cast<int>(a.episode()) == sim.episode() && a.attempt() == sim.attempt();
  if (!this_episode || std::find(roles.begin(), roles.end(), a.station()) == roles.end()) return;
  int& counted = last_late_step[a.station()];
  if (a.step() <= counted) return;  // a repeated or older answer
  counted = a.step();
  sim.note_late(static_cast<int>(a.actions().size()));
}

void FleetSimNode::Impl::take_actions(FleetSim& sim, int role,
                                      const transport::FromWriter<msg::Actions>& in,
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
  const Arrival arrival = arrival_of("actions", a, sim, previous_run);
  if (arrival.kind == Arrival::Kind::kStray) {
    rejected_samples().reject(topic, in.writer, arrival.why);
    return;
  }
  if (arrival.kind == Arrival::Kind::kLate) {
    // Normal in lockstep after a deadline; in live mode an answer its step did not wait for,
    // counted once per station and step of this episode, for a station of the run.
    if (live) note_late_answer(sim, a);
    return;
  }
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
  std::optional<service::RunPoint> answers_again;
  {
    const std::lock_guard lock(mutex);
    auto& p = participants[a.station()];
    if (!p.live) answers_again = run_point_locked();
    p.live = true;
    p.last_step = sim.step();
  }
  if (answers_again && !live) {
    run_events.record(*answers_again, "participant",
                      tp::station_participant(a.station()) + " answers again");
  }
}

void FleetSimNode::Impl::pace(FleetSim& sim, Clock::time_point step_began) {
  const auto end = step_began + period;
  if (Clock::now() > end + period / 10) {
    sim.note_overrun();
    return;
  }
  // In slices, so that a Stop is not held up by a long period (speed-up 1: 10 s a step).
  while (!stop_run && Clock::now() < end) {
    std::this_thread::sleep_until(std::min(end, Clock::now() + std::chrono::milliseconds(100)));
  }
}

void FleetSimNode::Impl::run_episode(FleetSim& sim, const config::Config& cfg,
                                     Clock::time_point run_start, bool begun) {
  const auto begin = Clock::now();
  if (!begun) sim.begin_episode();
  const double begin_us = micros(Clock::now() - begin);
  keep_run_record(sim);
  {
    const std::lock_guard lock(mutex);
    phase = sim.phase();
    episode = sim.episode();
    step = 0;
    timings.world_s += begin_us * 1e-6;
    record_event();  // a new episode
  }
  for (;;) {
    try {
      play_attempt(sim, cfg, run_start);
      return;
    } catch (const ParticipantLost& lost) {
      replay_after(sim, cfg, lost);
    }
  }
}

void FleetSimNode::Impl::play_attempt(FleetSim& sim, const config::Config& cfg,
                                      Clock::time_point run_start) {
  last_late_step.clear();
  last_link_request = -1;
  msg::Clock clock;
  clock.run_id(sim.spec().run_id);
  clock.episode(static_cast<std::uint32_t>(sim.episode()));
  clock.attempt(sim.attempt());
  clock.phase(static_cast<std::uint8_t>(sim.phase()));
  clock.step(0);
  clock_writer.write(clock);
  auto t0 = Clock::now();  // the step's LinkRequest is written now
  exchange_with_link(sim);
  auto linked = Clock::now();
  while (!sim.episode_done()) {
    auto step_began = Clock::now();
    const bool first_step = sim.step() == 0;
    if (live) merge_link_responses(sim);  // what arrived while the last step was paced
    publish_observations(sim);
    const auto observed = Clock::now();
    const Replies replies = gather_actions(sim, step_began);
    const auto answered = Clock::now();
    if (first_step) step_began = answered;  // live: the episode's clock starts here
    sim.advance();
    const auto advanced = Clock::now();
    exchange_with_link(sim);
    const auto next_linked = Clock::now();
    std::unique_lock lock(mutex);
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
    if (live) {
      lock.unlock();
      const auto before = Clock::now();
      pace(sim, step_began);
      const auto paused = Clock::now() - before;  // left out of the step timings
      t0 += paused;
      linked += paused;
    }
  }
  // Live: the answer to the episode's last request, waited for up to a period, so that its
  // traffic is in the round (a later one is counted in the next round's late_link_responses).
  if (live) await_last_link_response(sim);
  const auto ending = Clock::now();
  publish_observations(sim);  // done: the last step's rewards
  const bool written = unsent_samples().write(metrics_writer, episode_metrics_msg(sim, cfg));
  // With a run record, the next episode's record says this one is played: its metrics must be
  // with the collector first, or a fleet_sim lost right after would never send them again.
  // Not when the history had no room for them: the collector acknowledges nothing, and they
  // are counted as unsent.
  if (written && !options.data_dir.empty()) hand_metrics_to_collector();
  const auto ended = Clock::now();
  const std::lock_guard lock(mutex);
  timings.episode_end.add(micros(ended - ending));
  timings.run_s = std::chrono::duration<double>(ended - run_start).count();
}

void FleetSimNode::Impl::run(const config::Config& cfg, const RunSpec& run_spec,
                             const std::string& last_run, std::optional<ResumePoint> resume) {
  previous_run = last_run;
  live = cfg.world.wall_clock_speedup > 0.0;
  period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(live ? cfg.world.dt_s / cfg.world.wall_clock_speedup : 0.0));
  FleetSim sim(cfg, run_spec);
  if (resume) sim.resume_at(resume->phase, resume->episode, resume->attempt);

  {
    const std::lock_guard lock(mutex);
    for (int p : sim.participants()) participants[p] = ParticipantState{};
  }
  const auto started = Clock::now();
  wait_for_participants(sim);
  remember_run_writers(sim);
  no_collector = false;
  collector_silent = false;
  const auto run_start = Clock::now();
  {
    const std::lock_guard lock(mutex);
    timings.startup_s = std::chrono::duration<double>(run_start - started).count();
  }
  for (bool begun = resume.has_value(); !sim.finished() && !stop_run; begun = false) {
    run_episode(sim, cfg, run_start, begun);
  }
  clock_writer.write([&] {
    msg::Clock done;
    done.run_id(run_spec.run_id);
    done.done(true);
    return done;
  }());
}

FleetSimNode::FleetSimNode(NodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
FleetSimNode::~FleetSimNode() = default;
int FleetSimNode::grpc_port() const { return impl_->grpc_port(); }
void FleetSimNode::stop() { impl_->stop(); }
void FleetSimNode::wait() { impl_->wait(); }
bool FleetSimNode::restart_requested() const { return impl_->restart_requested(); }

}  // namespace couav::fleet_sim
