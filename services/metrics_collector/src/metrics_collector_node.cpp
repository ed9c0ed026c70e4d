#include "couav/metrics_collector/metrics_collector_node.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <type_traits>

#include "couav/metrics_collector/export.hpp"
#include "couav/metrics_collector/http_server.hpp"
#include "couav/metrics_collector/query_cache.hpp"
#include "couav/metrics_collector/sample_records.hpp"
#include "couav/metrics_collector/store.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"
#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"
#include "query_replies.hpp"

namespace couav::metrics_collector {
namespace {

namespace tp = transport::topics;
namespace pr = transport::profiles;

}  // namespace

struct MetricsCollectorNode::Impl final : service::ManagedNode {
  NodeOptions options;
  MetricsStore store;
  HttpServer http;
  transport::DataSignal arrived;  // raised by every reader below, declared before them
  transport::Reader<msg::EpisodeMetrics> episode_reader;
  // One training topic per station and one for the central agent (topics::kStationRoles):
  // DDS Security lets station g write only its own.
  std::vector<std::unique_ptr<transport::Reader<msg::TrainingMetrics>>> training_readers;
  transport::Reader<msg::LinkMetrics> link_reader;
  transport::Reader<msg::RunEvent> event_reader;  // runs' provenance
  service::WorkerThread worker;

  class QueryService;
  std::unique_ptr<QueryService> query_service;

  explicit Impl(NodeOptions o);
  ~Impl() override { stop(); }

  // fleet_sim's round metrics and satellite_link's link metrics (the stations' training
  // metrics: their own check, as the collector does not know which stations run).
  [[nodiscard]] bool peers_missing() const override {
    return episode_reader.matched() == 0 || link_reader.matched() == 0;
  }

  // The file an ExportCsv path names inside the data directory (util::file_inside), never
  // the database or its journal; FAILED_PRECONDITION without an export directory.
  [[nodiscard]] std::filesystem::path export_file(const std::string& requested) const {
    if (options.data_dir.empty()) {
      throw std::logic_error(
          "path: this collector has no data directory (start it with "
          "--data-dir DIR, or give --db a file: its folder is the default)");
    }
    auto path = util::file_inside(options.data_dir, requested, "path");
    if (options.database_path != ":memory:") {
      std::error_code ec;
      const auto db = std::filesystem::weakly_canonical(options.database_path, ec);
      if (!ec && path.parent_path() == db.parent_path() &&
          path.filename().string().rfind(db.filename().string(), 0) == 0) {
        throw std::invalid_argument("path: '" + requested +
                                    "' is the collector's database or one of its journals");
      }
    }
    return path;
  }

  // The default data directory: the database file's folder ("" for an in-memory store).
  static NodeOptions with_data_dir(NodeOptions o) {
    if (o.data_dir.empty() && o.database_path != ":memory:" && !o.database_path.empty()) {
      o.data_dir = std::filesystem::absolute(o.database_path).parent_path().string();
    }
    return o;
  }

  static HttpServerOptions http_options(const std::string& address) {
    HttpServerOptions h;
    const auto colon = address.rfind(':');
    h.address = colon == std::string::npos ? address : address.substr(0, colon);
    if (h.address.empty()) h.address = "127.0.0.1";
    if (colon != std::string::npos) {
      const int port = std::stoi(address.substr(colon + 1));
      if (port < 0 || port > 65535) throw std::invalid_argument("http address: bad port");
      h.port = static_cast<std::uint16_t>(port);
    }
    return h;
  }

  // Drains the readers into the store, a batch per topic per pass. Runs from construction, so
  // nothing published (even before activation) is lost.
  void serve() {
    while (worker.running()) {
      const transport::DataSignal::Mark mark = arrived.mark();
      if (!drain()) arrived.wait_since(mark, std::chrono::milliseconds(50));
    }
    drain();
  }

  // Stores what each reader holds, a batch per topic; whether any sample was taken.
  bool drain() {
    const std::size_t episodes = store_from(episode_reader, [](const msg::EpisodeMetrics& m) {
      return std::vector<RoundRecord>{to_record(m)};
    });
    std::size_t trainings = 0;
    for (std::size_t i = 0; i < training_readers.size(); ++i) {
      const int role = tp::kStationRoles[i];
      trainings += store_from(*training_readers[i], [role](const msg::TrainingMetrics& m) {
        if (m.station() != role) {
          throw std::invalid_argument("station: " + std::to_string(m.station()) +
                                      " on the training topic of station " + std::to_string(role));
        }
        return std::vector<TrainingRecord>{to_record(m)};
      });
    }
    const std::size_t links =
        store_from(link_reader, [](const msg::LinkMetrics& m) { return to_records(m); });
    const std::size_t events = store_from(event_reader, [](const msg::RunEvent& m) {
      return std::vector<EventRecord>{to_record(m)};
    });
    return episodes + trainings + links + events > 0;
  }

  // Takes every sample of `reader`, converts each to its records (`convert` throws
  // std::invalid_argument for a sample that does not convert) and stores them in one batch;
  // a sample dropped, by the conversion or by the store, is counted once on the topic.
  // Returns the number of samples taken.
  template <class Sample, class Convert>
  std::size_t store_from(transport::Reader<Sample>& reader, const Convert& convert) {
    std::vector<transport::FromWriter<Sample>> samples;
    reader.take_all_with_writers(samples);
    using Record = typename std::invoke_result_t<Convert, const Sample&>::value_type;
    std::vector<Record> records;
    std::vector<std::size_t> sample_of;  // per record, its sample in `samples`
    for (std::size_t i = 0; i < samples.size(); ++i) {
      try {
        for (auto& record : convert(samples[i].sample)) {
          records.push_back(std::move(record));
          sample_of.push_back(i);
        }
      } catch (const std::invalid_argument& e) {
        rejected_samples().reject(reader.topic(), samples[i].writer, e.what());
      }
    }
    const InsertResult result = insert_retrying(std::span<const Record>(records));
    std::set<std::size_t> counted;  // a link sample is two records: one rejection
    for (std::size_t k = 0; k < result.rejected.size(); ++k) {
      const std::size_t i = sample_of[result.rejected[k]];
      if (counted.insert(i).second) {
        rejected_samples().reject(reader.topic(), samples[i].writer, result.errors[k]);
      }
    }
    return samples.size();
  }

  // store.insert, tried again with back-off while the database refuses the batch as a whole
  // and only for now (the batch changed nothing, and its samples are kept here) for as long as
  // the node runs: StoreBusy (another connection holds it) and StoreFull (its disk is full:
  // the run goes on, its metrics wait here and in the writers' histories until there is room).
  // A spell is logged at its start and its end; any other failure ends the worker (logged,
  // health NOT_SERVING).
  template <class Record>
  InsertResult insert_retrying(std::span<const Record> records) {
    auto delay = kFirstBusyRetry;
    for (int retries = 0;; ++retries) {
      std::string refused;
      try {
        InsertResult result = store.insert(records);
        if (retries > 0) {
          std::cerr << "metrics_collector: the database took the batch after " << retries
                    << " retries\n";
        }
        return result;
      } catch (const StoreBusy& e) {
        refused = e.what();
      } catch (const StoreFull& e) {
        refused = e.what();
      }
      if (!worker.running()) throw std::runtime_error(refused);  // stopping: logged by the worker
      if (retries == 0) {
        std::cerr << "metrics_collector: " << refused << "; retrying every "
                  << kFirstBusyRetry.count() << " to " << kMaxBusyRetry.count()
                  << " ms, the samples are kept\n";
      }
      pause_while_running(delay);
      delay = std::min(delay * 2, kMaxBusyRetry);
    }
  }

  // Waits `delay`, or less if the node stops meanwhile.
  void pause_while_running(std::chrono::milliseconds delay) const {
    const auto until = std::chrono::steady_clock::now() + delay;
    while (worker.running() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  static constexpr std::chrono::milliseconds kFirstBusyRetry{50};
  static constexpr std::chrono::milliseconds kMaxBusyRetry{2000};

  // The samples still queued are stored before the thread ends.
  void on_stop() override {
    worker.stop();
    http.stop();
  }
};

class MetricsCollectorNode::Impl::QueryService final : public control::MetricsQuery::Service {
 public:
  explicit QueryService(Impl& impl) : impl_(impl) {}

  grpc::Status Query(grpc::ServerContext* /*context*/, const control::QueryRequest* request,
                     control::QueryReply* reply) override {
    if (auto problem = query_problem(*request); !problem.empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, problem};
    }
    const Counters before = impl_.store.counters();
    if (cache_.find(*request, before, *reply)) return grpc::Status::OK;
    QueryRows rows(*request, *reply);
    const StoredEpisodes stored = stored_episodes(*request);
    const bool all = request->source() == control::METRIC_SOURCE_ALL;
    if (all || request->source() == control::METRIC_SOURCE_EPISODE) {
      query_rounds(impl_.store, *request, rows);
    }
    if (all || request->source() == control::METRIC_SOURCE_TRAINING) {
      query_training(impl_.store, *request, stored, rows);
    }
    if (all || request->source() == control::METRIC_SOURCE_LINK) {
      query_links(impl_.store, *request, stored, rows);
    }
    cache_.keep(*request, before, *reply);
    return grpc::Status::OK;
  }

  grpc::Status ListRuns(grpc::ServerContext* /*context*/,
                        const control::ListRunsRequest* /*request*/,
                        control::ListRunsReply* reply) override {
    for (const auto& run : impl_.store.runs()) {
      auto* out = reply->add_runs();
      out->set_run_id(run.run_id);
      std::string methods;
      for (const auto& m : run.methods) methods += (methods.empty() ? "" : ",") + m;
      out->set_method(methods);
      out->set_scale(run.scale);
      out->set_seed(run.seed);
      out->set_train_episodes(static_cast<std::uint32_t>(run.train_rounds));
      out->set_eval_episodes(static_cast<std::uint32_t>(run.eval_rounds));
      out->set_events(static_cast<std::uint32_t>(run.events));
      for (const auto& [key, value] : run.provenance) (*out->mutable_provenance())[key] = value;
    }
    return grpc::Status::OK;
  }

  grpc::Status Timeline(grpc::ServerContext* /*context*/, const control::TimelineRequest* request,
                        control::TimelineReply* reply) override {
    if (auto problem = util::run_id_problem(request->run_id()); !problem.empty()) {
      return {grpc::StatusCode::INVALID_ARGUMENT, problem};
    }
    for (const EventRecord& e : impl_.store.events(request->run_id())) {
      fill_event_row(e, *reply->add_events());
    }
    return grpc::Status::OK;
  }

  grpc::Status Count(grpc::ServerContext* /*context*/, const control::CountRequest* request,
                     control::CountReply* reply) override {
    auto problem = filter_problem(request->run_id(), {}, {});
    if (problem.empty()) problem = phase_problem(request->has_phase(), request->phase());
    if (!problem.empty()) return {grpc::StatusCode::INVALID_ARGUMENT, problem};
    RoundQuery q;
    if (!request->run_id().empty()) q.run_id = request->run_id();
    if (request->has_phase()) {
      q.phase = request->phase() == control::PHASE_EVAL ? kEvalPhase : kTrainPhase;
    }
    reply->set_episode_samples(impl_.store.count_rounds(q).rounds);
    TrainingQuery t;
    if (!request->run_id().empty()) t.run_id = request->run_id();
    std::set<std::pair<int, int>> samples;  // (station, episode)
    for (const auto& row : impl_.store.training(t)) {
      const bool eval = row.episode >= kEvalEpisodeOffset;
      if (request->has_phase() && (request->phase() == control::PHASE_EVAL) != eval) continue;
      samples.emplace(row.station, row.episode);
    }
    reply->set_training_samples(samples.size());
    LinkQuery l;
    if (!request->run_id().empty()) l.run_id = request->run_id();
    std::uint64_t link_samples = 0;
    for (const auto& rec : impl_.store.links(l)) {
      const bool eval = rec.episode >= kEvalEpisodeOffset;
      if (request->has_phase() && (request->phase() == control::PHASE_EVAL) != eval) continue;
      if (rec.direction == "uplink") ++link_samples;  // one LinkMetrics sample: two records
    }
    reply->set_link_samples(link_samples);
    reply->set_duplicates(impl_.store.counters().duplicates_ignored());
    return grpc::Status::OK;
  }

  grpc::Status ExportCsv(grpc::ServerContext* /*context*/, const control::ExportCsvRequest* request,
                         control::ExportCsvReply* reply) override {
    return service::guarded([&]() -> grpc::Status {
      if (request->source() == control::METRIC_SOURCE_LINK) {
        return {grpc::StatusCode::INVALID_ARGUMENT, "source: link metrics have no CSV export"};
      }
      if (!request->run_id().empty()) {
        if (auto problem = util::run_id_problem(request->run_id()); !problem.empty()) {
          return {grpc::StatusCode::INVALID_ARGUMENT, problem};
        }
      }
      const auto path = impl_.export_file(request->path());
      std::size_t rows = 0;
      if (request->source() == control::METRIC_SOURCE_TRAINING) {
        TrainingQuery q;
        if (!request->run_id().empty()) q.run_id = request->run_id();
        rows = export_training_csv(impl_.store, path, q);
      } else if (request->source() == control::METRIC_SOURCE_ALL ||
                 request->source() == control::METRIC_SOURCE_EPISODE) {
        RoundQuery q;
        if (!request->run_id().empty()) q.run_id = request->run_id();
        rows = export_rounds_csv(impl_.store, path, q);
      } else {
        return {grpc::StatusCode::INVALID_ARGUMENT, "source: not a metric source"};
      }
      reply->set_path(path.string());
      reply->set_rows(rows);
      return grpc::Status::OK;
    });
  }

 private:
  Impl& impl_;
  QueryCache cache_;
};

MetricsCollectorNode::Impl::Impl(NodeOptions o)
    : ManagedNode("metrics_collector", "metrics_collector",
                  {o.domain_id, o.grpc_address, o.participant_profile, o.keystore, o.tls,
                   o.insecure, o.handshake_stall}),
      options(with_data_dir(std::move(o))),
      store(StoreOptions{.path = options.database_path,
                         .busy_timeout_ms = options.database_busy_timeout_ms}),
      http(http_options(options.http_address),
           [this] { return render_prometheus(store, rejected_samples().counts()); }),
      episode_reader(participant(), tp::kEpisodeMetrics, pr::kMetrics),
      link_reader(participant(), tp::kLinkMetrics, pr::kLinkMetrics),
      event_reader(participant(), tp::kRunEvents, pr::kMetrics) {
  for (int role : tp::kStationRoles) {
    training_readers.push_back(std::make_unique<transport::Reader<msg::TrainingMetrics>>(
        participant(), tp::station_topic(tp::kTrainingMetrics, role), pr::kMetrics));
  }
  episode_reader.signal_to(&arrived);
  link_reader.signal_to(&arrived);
  event_reader.signal_to(&arrived);
  rejected_samples().track(episode_reader);
  rejected_samples().track(link_reader);
  rejected_samples().track(event_reader);
  for (auto& reader : training_readers) {
    reader->signal_to(&arrived);
    rejected_samples().track(*reader);
  }
  query_service = std::make_unique<QueryService>(*this);
  http.start();
  worker.start([this] { serve(); }, worker_failure_handler());
  try {
    start_serving({query_service.get()});
  } catch (...) {
    on_stop();  // a busy port: the drain thread must not outlive a node never built
    throw;
  }
}

MetricsCollectorNode::MetricsCollectorNode(NodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
MetricsCollectorNode::~MetricsCollectorNode() = default;
int MetricsCollectorNode::grpc_port() const { return impl_->grpc_port(); }
int MetricsCollectorNode::http_port() const { return impl_->http.port(); }
bool MetricsCollectorNode::wait_for_peers(const std::vector<int>& stations,
                                          std::chrono::milliseconds timeout) const {
  if (!impl_->episode_reader.wait_for_matched(1, timeout) ||
      !impl_->link_reader.wait_for_matched(1, timeout)) {
    return false;
  }
  for (int role : stations) {
    auto& reader = *impl_->training_readers[tp::station_role_index(role)];
    if (!reader.wait_for_matched(1, timeout)) return false;
  }
  return true;
}
void MetricsCollectorNode::stop() { impl_->stop(); }
void MetricsCollectorNode::wait() { impl_->wait(); }
bool MetricsCollectorNode::restart_requested() const { return impl_->restart_requested(); }

}  // namespace couav::metrics_collector
