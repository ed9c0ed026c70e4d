#include "couav/station_agent/station_agent_node.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <type_traits>

#include "couav/config/loader.hpp"
#include "couav/methods/methods.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/station_agent/observation_msgs.hpp"
#include "couav/station_agent/resume_record.hpp"
#include "couav/station_agent/station_agent.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"

namespace couav::station_agent {
namespace {

namespace tp = transport::topics;

// Larger than any learner's checkpoint with a full replay buffer (about 0.5 GB at the largest
// configured capacity), smaller than what a device or a runaway file would feed a Restore.
constexpr std::uintmax_t kMaxCheckpointBytes = std::uintmax_t{4} << 30;
constexpr std::uintmax_t kMaxResumeRecordBytes = 4096;
namespace pr = transport::profiles;

// A method's canonical name ("couav-pro" for "couav_pro"); an unknown one as given, which the
// first configure then refuses with the reason.
std::string canonical_name_of(const std::string& method) {
  try {
    return methods::method_info(method).name;
  } catch (const std::invalid_argument&) {
    return method;
  }
}

}  // namespace

struct StationAgentNode::Impl final : service::ManagedNode {
  NodeOptions options;
  std::optional<transport::Reader<msg::Observation>> observation_reader;
  std::optional<transport::Reader<msg::GlobalObservation>> global_reader;
  transport::Writer<msg::Actions> actions_writer;
  transport::Writer<msg::TrainingMetrics> training_writer;

  std::mutex mutex;  // guards agent and the counters
  std::unique_ptr<StationAgent> agent;
  int episode = 0;
  int step = -1;
  std::uint64_t decisions = 0;
  double compute_us_sum = 0.0;
  std::uint64_t observations = 0;
  // Set when the agent threw on a well-formed observation (its learner diverged, say): every
  // later step is answered with this instead of actions, until the next configure.
  std::string failure;
  // Why the last round's checkpoint was not kept (a full disk, say), "" once one is: the agent
  // goes on deciding, and the checkpoint and record kept before are left as they were.
  std::string checkpoint_problem;
  // The checkpoint slot the resume record on disk names (none: no record of this agent): the
  // next checkpoint goes into the other one.
  std::optional<int> kept_slot;
  service::WorkerThread worker;
  bool configured_once = false;  // a resume record is read at the first configure only
  std::uint64_t config_fingerprint = 0;
  config::Config configured;  // the configuration the agent was made with
  // A resume record read at start, taken up at the first observation if it is of the run the
  // record is of, after the record's round; dropped (a fresh agent) otherwise.
  std::optional<ResumeRecord> take_up;

  class ControlService;
  std::unique_ptr<ControlService> control_service;

  explicit Impl(NodeOptions o);
  ~Impl() override { stop(); }

  // What fleet_sim's checked start compares with the run's method.
  [[nodiscard]] std::string announced_method() const override { return canonical_method; }
  std::string canonical_method;

  // fleet_sim's observations and action reader, and the collector's training reader.
  [[nodiscard]] bool peers_missing() const override {
    const int fleet = observation_reader ? observation_reader->matched() : global_reader->matched();
    return fleet == 0 || actions_writer.matched() == 0 || training_writer.matched() == 0;
  }

  // The file an RPC's path names inside the data directory (util::file_inside), or
  // FAILED_PRECONDITION when the station was started without one.
  [[nodiscard]] std::filesystem::path file_in_data_dir(const std::string& requested,
                                                       bool must_exist) const {
    if (options.data_dir.empty()) {
      throw std::logic_error(
          "path: this station agent has no data directory for checkpoints (start it with "
          "--data-dir DIR)");
    }
    return util::file_inside(options.data_dir, requested, "path", must_exist);
  }

  void on_configure(const config::Config& cfg) override {
    auto fresh = std::make_unique<StationAgent>(cfg, options.method, options.station, cfg.seed);
    fresh->keep_round_starts(options.keep_round_starts);
    std::optional<ResumeRecord> record;
    if (!options.checkpoint_path.empty()) {
      // At start, the record is read; a later configure makes a fresh agent, which the files of
      // the one before no longer describe.
      if (!configured_once) {
        record = read_resume_record(cfg);
      } else {
        std::error_code ignored;
        std::filesystem::remove(round_path(), ignored);
      }
    }
    configured_once = true;
    ManagedNode::on_configure(cfg);
    const std::lock_guard lock(mutex);
    agent = std::move(fresh);
    configured = cfg;
    config_fingerprint = util::fnv1a64(config::dump_yaml(cfg));
    kept_slot = record ? std::optional<int>(record->checkpoint_slot) : std::nullopt;
    take_up = std::move(record);
    failure.clear();
    checkpoint_problem.clear();  // of the agent before
  }

  void on_activate() override {
    worker.start([this] { serve(); }, worker_failure_handler());
  }
  void on_deactivate() override { worker.stop(); }
  void on_shutdown() override { worker.request_stop(); }
  void on_stop() override { worker.stop(); }

  // Answers an observation with the agent's actions; an observation the agent refuses is
  // dropped and counted on `topic`.
  template <class T>
  void answer(const transport::FromWriter<T>& in, std::string_view topic,
              const std::function<std::vector<world::Action>(StationAgent&)>& act) {
    const T& m = in.sample;
    const std::lock_guard lock(mutex);
    if (take_up) take_up_run(m);
    const auto start = std::chrono::steady_clock::now();
    std::vector<world::Action> actions;
    if (failure.empty()) {
      try {
        actions = act(*agent);
      } catch (const std::invalid_argument& e) {
        rejected_samples().reject(topic, in.writer, e.what());
        return;
      } catch (const std::exception& e) {
        failure = name() + " (" + agent->method() + ") failed at " +
                  (m.phase() == 0 ? "training" : "evaluation") + " episode " +
                  std::to_string(m.episode()) + ", step " + std::to_string(m.step()) + ": " +
                  e.what();
        std::cerr << failure << "; it decides nothing more until it is configured again\n";
      }
    }
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    episode = static_cast<int>(m.episode());
    step = m.step();
    ++observations;
    compute_us_sum += us;
    if (m.done() && failure.empty()) {
      publish_training_metrics(m);
      keep_round_end(m);
      return;
    }
    msg::Actions out;
    out.run_id(m.run_id());
    out.episode(m.episode());
    out.attempt(m.attempt());
    out.phase(m.phase());
    out.step(m.step());
    out.station(options.station);
    for (const auto& a : actions) {
      msg::Action x;
      x.uav(a.uav);
      x.choice(a.choice);
      out.actions().push_back(x);
    }
    decisions += actions.size();
    out.compute_us(us);
    out.failure(failure.substr(0, transport::kMaxStringBytes));  // the fleet fails the run with it
    actions_writer.write(out);
  }

  template <class T>
  void publish_training_metrics(const T& m) {
    agents::Learner* learner = agent->learner();
    if (learner == nullptr) return;
    const auto& stats = learner->stats();
    msg::TrainingMetrics t;
    t.run_id(m.run_id());
    t.method(agent->method());
    t.station(options.station);
    // Training and evaluation episodes are numbered apart; evaluation ones are offset so the
    // key (run, station, episode) stays unique.
    t.episode(m.phase() == 0 ? m.episode() : (1U << 24U) + m.episode());
    t.attempt(m.attempt());
    t.updates(stats.updates);
    auto add = [&t](const char* key, double value) {
      msg::Metric metric;
      metric.name(key);
      metric.value(value);
      t.metrics().push_back(metric);
    };
    add("episodes_trained", static_cast<double>(stats.episodes));
    add("decisions", static_cast<double>(stats.decisions));
    add("transitions", static_cast<double>(stats.transitions));
    add("updates", static_cast<double>(stats.updates));
    add("critic_loss_mean",
        stats.updates > 0 ? stats.critic_loss_sum / static_cast<double>(stats.updates) : 0.0);
    add("alpha", stats.alpha);
    unsent_samples().write(training_writer, t);
  }

  [[nodiscard]] std::filesystem::path round_path() const {
    return options.checkpoint_path + ".round";
  }

  // After a restart (docs/RELIABILITY.md): the resume record beside the checkpoint, if it is of
  // this configuration; one that is not, or does not read, is said on stderr and left.
  std::optional<ResumeRecord> read_resume_record(const config::Config& cfg) const {
    const auto path = round_path();
    std::error_code error;
    if (!std::filesystem::exists(path, error)) return std::nullopt;
    try {
      if (!std::filesystem::is_regular_file(path) ||
          std::filesystem::file_size(path) > kMaxResumeRecordBytes) {
        throw std::invalid_argument(path.string() + " is not a resume record (a small file)");
      }
      ResumeRecord r = parse_resume_record(util::read_file(path), path.string());
      if (r.config_fingerprint != util::fnv1a64(config::dump_yaml(cfg))) {
        throw std::invalid_argument(path.string() + " is of another configuration");
      }
      return r;
    } catch (const std::exception& e) {
      std::cerr << name() << ": not resuming (" << e.what() << "): starting afresh\n";
      return std::nullopt;
    }
  }

  // The first observation after a restart: the record's run taken up (its checkpoint loaded)
  // when the observation begins a round of that run later than the record's; else the agent
  // stays fresh, as it started (another run, or a run begun anew under the same id). Under
  // `mutex`.
  template <class T>
  void take_up_run(const T& m) {
    const ResumeRecord r = *take_up;
    take_up.reset();
    const bool training = m.phase() == 0;
    const bool later = std::pair{training ? 0 : 1, static_cast<std::int64_t>(m.episode())} >
                       std::pair{r.training ? 0 : 1, static_cast<std::int64_t>(r.episode)};
    if (m.run_id() != r.run_id || m.step() != 0 || !later) {
      std::cerr << name() << ": not resuming run " << r.run_id << " (the first observation is of "
                << (training ? "training" : "evaluation") << " episode " << m.episode() << ", step "
                << m.step() << " of another run or before the record's end)\n";
      return;
    }
    try {
      if (agents::Learner* learner = agent->learner(); learner != nullptr) {
        const std::string file = checkpoint_file(options.checkpoint_path, r.checkpoint_slot);
        learner->load(file);
        if (learner->stats().episodes != r.episodes_trained) {
          throw std::invalid_argument(file + " holds " + std::to_string(learner->stats().episodes) +
                                      " trained episodes, its record " +
                                      std::to_string(r.episodes_trained));
        }
      }
      agent->resume_after({r.run_id, r.training, r.episode});
      std::cerr << name() << ": took up run " << r.run_id << " after its "
                << (r.training ? "training" : "evaluation") << " episode " << r.episode << "\n";
    } catch (const std::exception& e) {
      std::cerr << name() << ": not resuming (" << e.what() << "): starting afresh\n";
      agent = std::make_unique<StationAgent>(configured, options.method, options.station,
                                             configured.seed);
      agent->keep_round_starts(options.keep_round_starts);
    }
  }

  // At a round's end: the checkpoint (after an evaluation round too: its decisions count),
  // then where the run stands. Either failing (a full disk) is said in Status and on stderr and
  // does not stop the agent: both files are written atomically, the checkpoint into the slot
  // the kept record does not name, and the record only after it, so the pair kept before stays
  // whole. Under `mutex`.
  template <class T>
  void keep_round_end(const T& m) {
    if (options.checkpoint_path.empty()) return;
    try {
      save_round_end(m);
    } catch (const std::exception& e) {
      const bool first = checkpoint_problem.empty();
      checkpoint_problem = std::string("the checkpoint after ") +
                           (m.phase() == 0 ? "training" : "evaluation") + " episode " +
                           std::to_string(m.episode()) + " was not kept: " + e.what();
      if (first) std::cerr << name() << ": " << checkpoint_problem << "\n";
      return;
    }
    if (!checkpoint_problem.empty()) {
      std::cerr << name() << ": checkpoints are kept again (before: " << checkpoint_problem
                << ")\n";
      checkpoint_problem.clear();
    }
  }

  template <class T>
  void save_round_end(const T& m) {
    agents::Learner* learner = agent->learner();
    const int slot = next_checkpoint_slot(kept_slot);
    if (learner != nullptr) learner->save(checkpoint_file(options.checkpoint_path, slot));
    ResumeRecord r;
    r.run_id = m.run_id();
    r.training = m.phase() == 0;
    r.episode = static_cast<int>(m.episode());
    r.episodes_trained = learner != nullptr ? learner->stats().episodes : 0;
    r.config_fingerprint = config_fingerprint;
    r.checkpoint_slot = slot;
    util::write_file_atomically(round_path(), to_text(r));
    kept_slot = slot;
  }

  void serve() {
    std::vector<transport::FromWriter<msg::Observation>> observations_in;
    std::vector<transport::FromWriter<msg::GlobalObservation>> globals_in;
    while (worker.running()) {
      if (observation_reader) {
        if (!observation_reader->wait_for_data(std::chrono::milliseconds(100))) continue;
        observations_in.clear();
        observation_reader->take_all_with_writers(observations_in);
        for (const auto& in : observations_in) take(*observation_reader, in);
      } else {
        if (!global_reader->wait_for_data(std::chrono::milliseconds(100))) continue;
        globals_in.clear();
        global_reader->take_all_with_writers(globals_in);
        for (const auto& in : globals_in) take(*global_reader, in);
      }
    }
  }

  // One observation taken from `reader`: converted (a sample that does not convert is dropped
  // and counted), then answered.
  template <class Sample>
  void take(const transport::Reader<Sample>& reader, const transport::FromWriter<Sample>& in) {
    decltype(from_msg(in.sample)) data;
    try {
      data = from_msg(in.sample);
    } catch (const std::invalid_argument& e) {
      rejected_samples().reject(reader.topic(), in.writer, e.what());
      return;
    }
    answer(in, reader.topic(), [&data](StationAgent& a) {
      if constexpr (std::is_same_v<Sample, msg::Observation>) {
        return a.on_observation(data);
      } else {
        return a.on_global_observation(data);
      }
    });
  }
};

class StationAgentNode::Impl::ControlService final : public control::StationControl::Service {
 public:
  explicit ControlService(Impl& impl) : impl_(impl) {}

  grpc::Status Checkpoint(grpc::ServerContext* /*context*/,
                          const control::CheckpointRequest* request,
                          control::CheckpointReply* reply) override {
    if (request->path().empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "path: empty"};
    return service::guarded([&]() -> grpc::Status {
      const std::lock_guard lock(impl_.mutex);
      auto* learner = impl_.agent ? impl_.agent->learner() : nullptr;
      if (learner == nullptr) {
        return {grpc::StatusCode::FAILED_PRECONDITION,
                impl_.agent ? impl_.agent->method() + " is a planner: nothing to checkpoint"
                            : "not configured"};
      }
      const auto path = impl_.file_in_data_dir(request->path(), false);
      learner->save(path);
      reply->set_path(path.string());
      reply->set_bytes(std::filesystem::file_size(path));
      reply->set_episode(static_cast<std::uint32_t>(learner->stats().episodes));
      reply->set_updates(learner->stats().updates);
      return grpc::Status::OK;
    });
  }

  grpc::Status Restore(grpc::ServerContext* /*context*/, const control::RestoreRequest* request,
                       control::RestoreReply* reply) override {
    if (request->path().empty()) return {grpc::StatusCode::INVALID_ARGUMENT, "path: empty"};
    return service::guarded([&]() -> grpc::Status {
      const std::lock_guard lock(impl_.mutex);
      auto* learner = impl_.agent ? impl_.agent->learner() : nullptr;
      if (learner == nullptr) return {grpc::StatusCode::FAILED_PRECONDITION, "no learner"};
      const auto path = impl_.file_in_data_dir(request->path(), true);
      const auto bytes = std::filesystem::file_size(path);
      if (bytes > kMaxCheckpointBytes) {
        return {grpc::StatusCode::INVALID_ARGUMENT,
                "path: " + path.string() + " has " + std::to_string(bytes) +
                    " bytes, more than a checkpoint's limit of " +
                    std::to_string(kMaxCheckpointBytes)};
      }
      try {
        learner->load(path);
      } catch (const std::exception& e) {
        return {grpc::StatusCode::INVALID_ARGUMENT, std::string("path: ") + e.what()};
      }
      reply->set_path(path.string());
      reply->set_episode(static_cast<std::uint32_t>(learner->stats().episodes));
      reply->set_updates(learner->stats().updates);
      return grpc::Status::OK;
    });
  }

  grpc::Status SetMode(grpc::ServerContext* context, const control::SetModeRequest* request,
                       control::StationStatus* reply) override {
    if (request->mode() != control::PHASE_TRAIN && request->mode() != control::PHASE_EVAL) {
      return {grpc::StatusCode::INVALID_ARGUMENT, "mode: not a phase"};
    }
    {
      const std::lock_guard lock(impl_.mutex);
      if (!impl_.agent) return {grpc::StatusCode::FAILED_PRECONDITION, "not configured"};
      impl_.agent->set_evaluation_only(request->mode() == control::PHASE_EVAL);
    }
    return GetStatus(context, nullptr, reply);
  }

  grpc::Status GetStatus(grpc::ServerContext* /*context*/,
                         const control::GetStatusRequest* /*request*/,
                         control::StationStatus* reply) override {
    // The lifecycle's lock is taken before ours in its hooks: read its state first.
    const auto state = impl_.lifecycle().state();
    const std::lock_guard lock(impl_.mutex);
    reply->set_station(impl_.options.station);
    reply->set_method(impl_.agent ? impl_.agent->method() : impl_.options.method);
    reply->set_mode(impl_.agent && impl_.agent->evaluation_only() ? control::PHASE_EVAL
                                                                  : control::PHASE_TRAIN);
    reply->set_state(static_cast<control::State>(state));
    reply->set_episode(static_cast<std::uint32_t>(impl_.episode));
    reply->set_step(impl_.step);
    auto* learner = impl_.agent ? impl_.agent->learner() : nullptr;
    reply->set_updates(learner != nullptr ? learner->stats().updates : 0);
    reply->set_decisions(impl_.decisions);
    reply->set_mean_compute_us(impl_.observations > 0
                                   ? impl_.compute_us_sum / static_cast<double>(impl_.observations)
                                   : 0.0);
    reply->set_checkpoint_problem(impl_.checkpoint_problem);
    return grpc::Status::OK;
  }

 private:
  Impl& impl_;
};

StationAgentNode::Impl::Impl(NodeOptions o)
    : ManagedNode(participant_name_of(o.station), "station_agent",
                  {o.domain_id, o.grpc_address, o.participant_profile, o.keystore, o.tls,
                   o.insecure, o.handshake_stall}),
      options(std::move(o)),
      actions_writer(participant(), tp::station_topic(tp::kActions, options.station),
                     options.lockstep_profile),
      training_writer(participant(), tp::station_topic(tp::kTrainingMetrics, options.station),
                      pr::kMetrics),
      canonical_method(canonical_name_of(options.method)) {
  if (options.station >= 0) {
    observation_reader.emplace(participant(), tp::station_topic(tp::kObservation, options.station),
                               options.lockstep_profile);
  } else {
    global_reader.emplace(participant(), tp::kGlobalObservation, options.lockstep_profile);
  }
  unsent_samples().track(training_writer.topic());
  if (observation_reader) rejected_samples().track(*observation_reader);
  if (global_reader) rejected_samples().track(*global_reader);
  control_service = std::make_unique<ControlService>(*this);
  start_serving({control_service.get()});
}

StationAgentNode::StationAgentNode(NodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
StationAgentNode::~StationAgentNode() = default;
int StationAgentNode::grpc_port() const { return impl_->grpc_port(); }
std::string StationAgentNode::participant_name() const { return impl_->name(); }
std::string participant_name_of(int station) { return tp::station_participant(station); }

bool StationAgentNode::wait_for_peers(std::chrono::milliseconds timeout) const {
  const bool observations = impl_->observation_reader
                                ? impl_->observation_reader->wait_for_matched(1, timeout)
                                : impl_->global_reader->wait_for_matched(1, timeout);
  return observations && impl_->actions_writer.wait_for_matched(1, timeout);
}
void StationAgentNode::stop() { impl_->stop(); }
void StationAgentNode::wait() { impl_->wait(); }
bool StationAgentNode::restart_requested() const { return impl_->restart_requested(); }

}  // namespace couav::station_agent
