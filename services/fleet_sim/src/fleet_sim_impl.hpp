// fleet_sim's node, private to it: its state and the members of its two halves.
// fleet_sim_node.cpp runs the lockstep (observations, actions, the link, metrics);
// run_control.cpp starts, stops and reports runs (RunControl: checked starts, an idempotent
// Start, WatchStatus) and makes the node.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "couav/control/control.grpc.pb.h"
#include "couav/fleet_sim/fleet_sim.hpp"
#include "couav/fleet_sim/fleet_sim_node.hpp"
#include "couav/fleet_sim/run_record.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/service/run_events.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/msgs.hpp"
#include "couav/transport/topics.hpp"
#include "step_timings.hpp"

namespace couav::fleet_sim {

namespace tp = transport::topics;
namespace pr = transport::profiles;
using Clock = std::chrono::steady_clock;

// Where a participant stands among the roles: a station (0..3), the central agent (kCentral)
// or the satellite link.
inline constexpr int kLinkRole = -2;

// A participant the run needs was lost mid-episode (docs/RELIABILITY.md): thrown from a wait
// of the step, caught by run_episode, which abandons the episode and plays it again.
struct ParticipantLost : std::runtime_error {
  ParticipantLost(int lost_role, const std::string& why)
      : std::runtime_error(why), role(lost_role) {}
  int role;
};

struct ParticipantState {
  bool live = true;
  int last_step = -1;
  std::uint64_t missed_steps = 0;
};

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
  bool link_idle = false;  // the last LinkResponse's idle (run thread only)
  // Live mode (world.wall_clock_speedup > 0; run thread only): each step lasts `period` of
  // wall time, its answers are waited for until then, later ones are counted late.
  bool live = false;
  Clock::duration period{};
  std::map<int, int> last_late_step;  // per station, the last step a late answer was counted
  int last_link_request = -1;         // the step of the episode's last LinkRequest
  bool last_link_answered = false;    // whether its LinkResponse has been merged
  std::string previous_run;           // the run before this one: its late answers are not strays
  transport::Writer<msg::EpisodeMetrics> metrics_writer;
  // What every service announced (checked starts), by participant name; guarded by
  // announced_mutex, as the takes of two Starts could interleave.
  transport::Reader<msg::ParticipantInfo> info_reader;
  std::mutex announced_mutex;
  std::map<std::string, msg::ParticipantInfo> announced;
  std::map<std::string, transport::WriterGuid> announced_by;  // the writer of each announcement
  // Faults (docs/RELIABILITY.md; run thread only): the writer of each participant's
  // announcement as the run knows it (a new one is a new process), and the participants not
  // back within the rejoin timeout (no longer waited for as lost).
  std::map<std::string, transport::WriterGuid> run_writers;
  std::set<int> given_up;
  // The run record (run_record.hpp; with options.data_dir): the run in progress's request,
  // serialised, and the fingerprint of fleet_sim's configuration at its Start; the last record
  // written (run thread); the thread that resumes a run found at activation.
  std::string run_request;
  std::uint64_t run_config_fingerprint = 0;
  std::optional<RunRecord> last_record;
  std::thread resume_thread;
  bool resume_looked_for = false;
  bool no_collector = false;  // this run found no collector matched (run thread only)
  // The collector matched but did not acknowledge an episode's metrics within a whole wait
  // (hand_metrics_to_collector; run thread only).
  bool collector_silent = false;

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
  // Why the run record was not kept at the last boundary (StatusReply.run_record_problem).
  std::string run_record_problem;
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
  // Provenance (docs/SERVICES.md): the run's start with its facts, stations going silent and
  // answering again, RecordEvent's events and stops. An event recorded while no run is in
  // progress waits in pending_events (under mutex; at most kMaxPendingEvents) for the next.
  service::RunEventWriter run_events;
  struct PendingEvent {
    std::string kind;
    std::string detail;
    service::RunFacts facts;
  };
  static constexpr std::size_t kMaxPendingEvents = 16;
  std::vector<PendingEvent> pending_events;
  bool start_recorded = false;  // the run in progress has its start event (under mutex)
  // Every run this node started, by run id: its request, serialised (an idempotent Start).
  std::map<std::string, std::string> started_requests;
  // The last status of every run that is over, by run id (a watch of it ends at once).
  std::map<std::string, control::StatusReply> finished;

  class RunControlService;
  std::unique_ptr<RunControlService> run_control;

  explicit Impl(NodeOptions o);
  ~Impl() override;

  // The first activation looks for a run record to resume (faults.cpp).
  void on_activate() override;
  void on_deactivate() override { stop_run = true; }
  void on_shutdown() override { stop_run = true; }

  // Ends a run in progress and joins its thread; no run starts after it (ManagedNode::stop).
  void on_stop() override;

  void set_state(control::RunState s, std::string message = {});

  // Keeps the status now as an event and wakes the watchers. Under mutex.
  void record_event();

  // The run id of the earlier run `request` repeats ("" if it names none); RunExists when
  // it names one with another request (service::AlreadyExistsError). Under mutex.
  [[nodiscard]] std::string repeated_run(const control::StartRequest& request) const;

  // Takes the announcements received so far into `announced` (a malformed one is dropped and
  // counted); returns how many it took. Under announced_mutex.
  std::size_t take_announcements();

  // Checked starts: waits, until `deadline`, for every participant a run of `method` needs
  // (its station agents and satellite_link) to have announced itself active, and checks them
  // and every other announced service but idle station agents against `run_cfg`. Throws
  // std::logic_error (FAILED_PRECONDITION) naming the first that disagrees, or one still
  // missing at the deadline, when the node stops or when `cancelled` says the client went.
  // Returns the participants it checked.
  std::vector<std::string> check_participants(const std::string& method,
                                              const config::Config& run_cfg,
                                              Clock::time_point deadline,
                                              const std::function<bool()>& cancelled);

  // Starts the run `request` asks for, once its participants are checked (until `deadline`),
  // and returns its id; a repeated Start returns the run it repeats.
  std::string start(const control::StartRequest& request, Clock::time_point deadline,
                    const std::function<bool()>& cancelled);

  void fill_status(control::StatusReply& reply) const;

  // Where the run in progress stands (under mutex; spec set).
  [[nodiscard]] service::RunPoint run_point_locked() const;

  // The start event of run `s` with its provenance facts, then the events pending, at step 0.
  void record_start(const RunSpec& s, const config::Config& cfg,
                    const std::vector<std::string>& checked);

  // RunControl.RecordEvent: `kind` one of service::kRecordableKinds, recorded in the run in
  // progress at its step, or held for the next run (reply.pending). std::invalid_argument
  // names a bad field; std::logic_error when kMaxPendingEvents are held already.
  void record_requested(const control::RecordEventRequest& request,
                        control::RecordEventReply& reply);

  void fill_status_locked(control::StatusReply& reply) const;

  // A WatchStatus stream: the status at once, then every event (a change of state or
  // episode) in order, and a step's progress at most every `interval`, until the watched run
  // (`run_id`, "" the current) is over; `send` false means the client went away.
  grpc::Status watch(const std::string& run_id, std::chrono::milliseconds interval,
                     const std::function<bool(const control::StatusReply&)>& send,
                     const std::function<bool()>& cancelled);

  // --- The lockstep run ----------------------------------------------------------------------

  void wait_for_participants(const FleetSim& sim);

  // Whether `m` is for the step in progress; a stray sample is counted on `topic` (a late
  // answer of a real participant to an earlier step is normal in lockstep, and only dropped).
  template <class T>
  [[nodiscard]] bool is_for_this_step(const transport::FromWriter<T>& in, std::string_view field,
                                      std::string_view topic, const FleetSim& sim);

  // One LinkRequest/LinkResponse round trip: this step's uplinks up, what is due at it down.
  // Skipped when the link said it is idle (simulated time, nothing in flight) and there is
  // nothing to send: its answer would be empty, so the step's deliveries and traffic are the
  // same, and a step costs one round trip (observations/actions) instead of two. The first
  // step of a round always asks: it starts the round's random streams in the link.
  void exchange_with_link(FleetSim& sim);

  // Live mode: the step's LinkRequest written, and the responses that have arrived by now
  // merged (merge_link_responses; the run loop merges again at the next step's start), so
  // real delay on the link's packets makes the news late by whole steps. Never waits.
  void exchange_with_link_live(FleetSim& sim);
  // Live mode: merges the LinkResponses of this episode that have arrived (a malformed one
  // dropped and counted, one of another episode counted late); whether the answer to the
  // episode's last request is in.
  bool merge_link_responses(FleetSim& sim);
  // Live mode, at an episode's end: merges responses until the last request's is in, or for
  // at most a period.
  void await_last_link_response(FleetSim& sim);
  // Live mode: a late answer counted (late_decisions) once per station and step, if it is of
  // this episode and of a station of the run.
  void note_late_answer(FleetSim& sim, const msg::Actions& a);

  // Merges a LinkResponse of this step into the world; false if it is not of this step or is
  // malformed (dropped and counted, `rejected` says why): the step then waits for another.
  bool deliver_response(FleetSim& sim, const transport::FromWriter<msg::LinkResponse>& in,
                        std::string& rejected);

  void publish_observations(const FleetSim& sim);

  // What the step's answers tell about its critical path (StepTimings).
  struct Replies {
    Clock::time_point ready{};  // latest (taken - compute_us) over the answers of the step
    double max_compute_us = 0.0;
    double sum_compute_us = 0.0;
  };

  // The step's answers, waited for until every participant's is in or the deadline: the step
  // deadline from now under lockstep (a silent participant is then no longer waited for in
  // the episode) and at an episode's first step, else `step_began` + the period in live mode
  // (every participant, every step).
  Replies gather_actions(FleetSim& sim, Clock::time_point step_began);

  // Live mode: waits for the end of the step that began at `step_began`, or counts it as an
  // overrun when its work took more than a tenth of a period longer.
  void pace(FleetSim& sim, Clock::time_point step_began);

  // One Actions sample taken at `taken` from the topic of `role`: submitted if it is this
  // step's, names the topic's station and is valid, else dropped (counted unless it is a late
  // answer); a participant's failure fails the run.
  void take_actions(FleetSim& sim, int role, const transport::FromWriter<msg::Actions>& in,
                    Clock::time_point taken, Replies& replies);

  // One episode of the run: its steps in lockstep (or on the live clock), then its metrics.
  void run_episode(FleetSim& sim, const config::Config& cfg, Clock::time_point run_start,
                   bool begun);
  // One attempt of the episode begun, from its step 0; ParticipantLost when one is lost.
  void play_attempt(FleetSim& sim, const config::Config& cfg, Clock::time_point run_start);

  // --- Faults (faults.cpp, docs/RELIABILITY.md) ------------------------------------------------

  // The participant names of the run (its stations and satellite_link) and the writers of
  // their announcements, kept at the run's start.
  void remember_run_writers(const FleetSim& sim);
  // With a run record, at an episode's end: its metrics acknowledged by the collector (matched
  // first, waited for once a run up to the step deadline), so that they are with it before the
  // record moves past the episode.
  void hand_metrics_to_collector();
  // Whether the endpoints fleet_sim shares with `role` are matched (to the DDS participant of
  // `of`, if given: a restarted service).
  [[nodiscard]] bool endpoints_matched(const FleetSim& sim, int role,
                                       const transport::WriterGuid* of) const;
  // Why `role` is lost ("" if it is not): its endpoints unmatched (its participant left or
  // its lease expired), or another process announced itself under its name. Checked only
  // while a step waits for it.
  [[nodiscard]] std::string lost_reason(const FleetSim& sim, int role);
  // Waits until `role` is back (announced active with the run's configuration, its endpoints
  // matched to it), at most options.rejoin_timeout; false if it is not.
  bool await_return(const FleetSim& sim, int role, const config::Config& cfg);
  // The episode abandoned at a loss: waits for the participant, records the fault, replays
  // the episode (without it if it did not come back; a link that does not fails the run).
  void replay_after(FleetSim& sim, const config::Config& cfg, const ParticipantLost& lost);

  // The run record (run_record.hpp), written atomically when options.data_dir is set: at each
  // episode's and attempt's start (run thread), and finished when the run ends.
  [[nodiscard]] std::filesystem::path run_record_path() const;
  // A record that cannot be written (a full disk) does not fail the run: the stale one is
  // removed (a restart then does not resume from it), the problem said once on stderr and in
  // StatusReply.run_record_problem until a record is kept again.
  void keep_run_record(const FleetSim& sim);
  void finish_run_record();
  // The record removed (when one cannot be written): no restart resumes from a stale one.
  void drop_run_record();
  // At the first activation: a run record of an unfinished run, made with this configuration,
  // is taken up (its episode played again as its next attempt, once its participants pass the
  // checked start); anything else in it is said on stderr and left.
  void resume_from_record();

  // Where a resumed run takes up (a run record's episode, its next attempt).
  struct ResumePoint {
    Phase phase = Phase::kTrain;
    int episode = 0;
    std::uint32_t attempt = 0;
  };
  // Starts the run thread (after the last one ended): `before` once no stop can intervene.
  void launch(const config::Config& cfg, const RunSpec& s, const std::string& last_run,
              std::optional<ResumePoint> resume, const std::function<void()>& before);

  void run(const config::Config& cfg, const RunSpec& run_spec, const std::string& last_run,
           std::optional<ResumePoint> resume);
};

}  // namespace couav::fleet_sim
