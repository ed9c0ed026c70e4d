// The foreign participant of the services' integration test (foreign_participant.hpp): its
// endpoints, and the malformed samples of each burst.
#include "foreign_participant.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "couav/cli/embedded.hpp"
#include "couav/transport/topics.hpp"

namespace couav::test {
namespace {

namespace tp = transport::topics;
namespace pr = transport::profiles;
using namespace std::chrono_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string observation_topic(int station) { return tp::station_topic(tp::kObservation, station); }

template <class Sample>
void stamp(Sample& m, const ForeignParticipant::Stamp& s) {
  m.run_id(s.run_id);
  m.phase(s.phase);
  m.episode(s.episode);
  m.step(s.step);
}

template <class Sample>
ForeignParticipant::Stamp stamp_of(const Sample& m) {
  return {m.run_id(), m.phase(), m.episode(), m.step()};
}

// Writes a copy of `base` changed by each of `spoils`.
template <class Sample>
void write_spoiled(transport::Writer<Sample>& writer, const Sample& base,
                   const std::vector<std::function<void(Sample&)>>& spoils) {
  for (const auto& spoil : spoils) {
    Sample m = base;
    spoil(m);
    writer.write(m);
  }
}

msg::Action action(int uav, int choice) {
  msg::Action a;
  a.uav(uav);
  a.choice(choice);
  return a;
}

msg::Metric metric(const std::string& name, double value) {
  msg::Metric m;
  m.name(name);
  m.value(value);
  return m;
}

}  // namespace

ForeignParticipant::ForeignParticipant(std::uint32_t domain, bool centralised,
                                       const config::Config& cfg)
    : centralised_(centralised),
      tasks_(cfg.world.num_tasks),
      uavs_per_station_(cfg.world.uavs_per_station),
      // Beside an EmbeddedSystem, so on its transport: a peer on the same host.
      participant_(domain, cli::embedded_participant_profile(), transport::default_profiles_file(),
                   "foreign_participant"),
      actions_writer_(participant_, actions_topic(), pr::kInProcessKeepAll),
      request_writer_(participant_, tp::kLinkRequest, pr::kInProcessKeepAll),
      response_writer_(participant_, tp::kLinkResponse, pr::kInProcessKeepAll),
      episode_writer_(participant_, tp::kEpisodeMetrics, pr::kMetrics),
      training_writer_(participant_, training_topic(), pr::kMetrics),
      link_metrics_writer_(participant_, tp::kLinkMetrics, pr::kLinkMetrics) {
  if (centralised_) {
    global_reader_.emplace(participant_, tp::kGlobalObservation, pr::kInProcessKeepAll);
    global_writer_.emplace(participant_, tp::kGlobalObservation, pr::kInProcessKeepAll);
    return;
  }
  for (int g = 0; g < cfg.world.num_stations; ++g) {
    observation_readers_.push_back(std::make_unique<transport::Reader<msg::Observation>>(
        participant_, observation_topic(g), pr::kInProcessKeepAll));
    observation_writers_.push_back(std::make_unique<transport::Writer<msg::Observation>>(
        participant_, observation_topic(g), pr::kInProcessKeepAll));
  }
  latest_.resize(observation_readers_.size());
}

ForeignParticipant::~ForeignParticipant() { stop(); }

std::string ForeignParticipant::actions_topic() const {
  return tp::station_topic(tp::kActions, centralised_ ? -1 : 1);  // as attack_actions' station
}

std::string ForeignParticipant::training_topic() const {
  return tp::station_topic(tp::kTrainingMetrics, centralised_ ? -1 : 1);
}

std::string ForeignParticipant::observation_topic(std::size_t index) const {
  return centralised_ ? std::string(tp::kGlobalObservation)
                      : couav::test::observation_topic(static_cast<int>(index));
}

bool ForeignParticipant::wait_for_services(std::chrono::milliseconds timeout) {
  // An observation topic's writer and reader here also match each other: 2 is the service's.
  bool matched = actions_writer_.wait_for_matched(1, timeout) &&
                 request_writer_.wait_for_matched(1, timeout) &&
                 response_writer_.wait_for_matched(1, timeout) &&
                 episode_writer_.wait_for_matched(1, timeout) &&
                 training_writer_.wait_for_matched(1, timeout) &&
                 link_metrics_writer_.wait_for_matched(1, timeout);
  if (centralised_) {
    return matched && global_reader_->wait_for_matched(2, timeout) &&
           global_writer_->wait_for_matched(2, timeout);
  }
  for (std::size_t g = 0; g < observation_readers_.size(); ++g) {
    matched = matched && observation_readers_[g]->wait_for_matched(2, timeout) &&
              observation_writers_[g]->wait_for_matched(2, timeout);
  }
  return matched;
}

bool ForeignParticipant::publish_metrics(std::chrono::milliseconds timeout) {
  msg::EpisodeMetrics round;
  round.run_id("foreign-metrics");
  round.method("greedy");
  round.scale(tasks_);
  round.metrics().push_back(metric("average_reward", 1.0));
  write_spoiled<msg::EpisodeMetrics>(
      episode_writer_, round,
      {[](auto& m) { m.metrics()[0].value(kNaN); }, [](auto& m) { m.method("bad method"); },
       [](auto& m) { m.phase(4); }, [](auto& m) { m.run_id(""); },
       [](auto& m) { m.episode(0xfffffff0U); },
       [](auto& m) { m.metrics().push_back(metric("average_reward", 2.0)); }});
  msg::TrainingMetrics training;
  training.run_id("foreign-metrics");
  training.method("masac");
  training.station(centralised_ ? -1 : 1);  // its topic's: the other spoils are what is refused
  training.metrics().push_back(metric("alpha", 0.2));
  write_spoiled<msg::TrainingMetrics>(
      training_writer_, training,
      {[](auto& m) { m.station(-7); }, [](auto& m) { m.station(2); },  // not its topic's
       [](auto& m) { m.metrics()[0].value(kNaN); }, [](auto& m) { m.run_id("two\nlines"); }});
  msg::LinkMetrics link;
  link.run_id("foreign-metrics");
  link.metrics().push_back(metric("uplink_bytes", 640.0));
  write_spoiled<msg::LinkMetrics>(
      link_metrics_writer_, link,
      {[](auto& m) { m.metrics()[0].value(kNaN); }, [](auto& m) { m.phase(3); },
       [](auto& m) { m.episode(0xffffffffU); },
       [](auto& m) { m.metrics().push_back(metric("latency_s", -1.0)); }});
  return episode_writer_.wait_for_acknowledgments(timeout) &&
         training_writer_.wait_for_acknowledgments(timeout) &&
         link_metrics_writer_.wait_for_acknowledgments(timeout);
}

void ForeignParticipant::start() {
  stopping_ = false;
  thread_ = std::thread([this] { loop(); });
}

void ForeignParticipant::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

void ForeignParticipant::loop() {
  // Waits on data (its timeout only lets a stop end the loop), never sleeps.
  std::vector<transport::FromWriter<msg::Observation>> observations;
  std::vector<transport::FromWriter<msg::GlobalObservation>> globals;
  while (!stopping_) {
    std::vector<Stamp> seen;  // of the real observations taken now, to answer
    if (centralised_) {
      if (!global_reader_->wait_for_data(100ms)) continue;
      globals.clear();
      global_reader_->take_all_with_writers(globals);
      for (const auto& in : globals) {
        if (in.writer == global_writer_->guid()) continue;  // its own
        attack_global(in.sample);
        seen.push_back(stamp_of(in.sample));
      }
    } else {
      if (!observation_readers_[0]->wait_for_data(100ms)) continue;
      for (std::size_t g = 0; g < observation_readers_.size(); ++g) {
        observations.clear();
        observation_readers_[g]->take_all_with_writers(observations);
        for (const auto& in : observations) {
          if (in.writer == observation_writers_[g]->guid()) continue;  // its own
          latest_[g] = in.sample;
          if (g == 0) seen.push_back(stamp_of(in.sample));
        }
      }
      for (std::size_t g = 0; g < latest_.size(); ++g) {
        if (latest_[g] && !seen.empty()) attack_observation(static_cast<int>(g), *latest_[g]);
      }
    }
    for (const Stamp& now : seen) {
      attack_actions(now);
      Stamp next = now;
      ++next.step;
      attack_link(next);
      ++bursts_;
    }
  }
}

// Copies of the station's last real observation stamped with the step it expects next: each
// is refused by a field or by its stamp, whichever reaches the station first.
void ForeignParticipant::attack_observation(int station, const msg::Observation& real) {
  msg::Observation next = real;
  next.step(real.step() + 1);
  const int tasks = tasks_;
  const int other = (station + 1) % static_cast<int>(observation_writers_.size());
  const int other_uav = other * uavs_per_station_;
  write_spoiled<msg::Observation>(
      *observation_writers_[static_cast<std::size_t>(station)], next,
      {[](auto& m) { m.uavs()[0].id(999); }, [](auto& m) { m.uavs()[1].battery_flight_j(kNaN); },
       [](auto& m) { m.masks().push_back(1); }, [](auto& m) { m.num_tasks(7); },
       [](auto& m) { m.uav_rewards()[0] = kInf; },
       [](auto& m) { m.run_id("another-run"), m.step(5); },
       [](auto& m) { m.step(0), m.episode(m.episode() + 50); }, [](auto& m) { m.phase(3); },
       [](auto& m) { m.collected_since().pop_back(); }, [other](auto& m) { m.station(other); },
       [tasks](auto& m) { m.uavs()[0].target_task(tasks + 1000); },
       [tasks, other_uav](auto& m) {
         m.deciding_uavs({other_uav});
         m.masks(std::vector<std::uint8_t>(static_cast<std::size_t>(tasks) + 1, 1));
       }});
}

// The same for the central agent: a world_state of the wrong step or cut short, rewards of the
// wrong size or not finite, stamps off the clock.
void ForeignParticipant::attack_global(const msg::GlobalObservation& real) {
  msg::GlobalObservation next = real;
  next.step(real.step() + 1);
  write_spoiled<msg::GlobalObservation>(
      *global_writer_, next,
      {[](auto& m) { m.world_state().resize(10); }, [](auto& m) { m.uav_rewards().push_back(0.0); },
       [](auto& m) { m.uav_rewards()[0] = kNaN; },
       [](auto& /*unchanged: a world_state of the step before*/) {},
       [](auto& m) { m.run_id("another-run"), m.step(2); }, [](auto& m) { m.phase(5); },
       [](auto& m) { m.step(0), m.episode(m.episode() + 50); }});
}

// Actions for the step being gathered: UAVs and choices out of range, a compute time that is
// not one, a failure of a station that is not a participant; and stamps off the clock.
void ForeignParticipant::attack_actions(const Stamp& now) {
  const int station = centralised_ ? -1 : 1;
  const int own_uav = centralised_ ? 0 : uavs_per_station_;
  const int tasks = tasks_;
  msg::Actions base;
  stamp(base, now);
  base.station(station);
  base.compute_us(10.0);
  write_spoiled<msg::Actions>(
      actions_writer_, base,
      {[](auto& m) { m.actions().push_back(action(999, 0)); },
       [own_uav](auto& m) { m.actions().push_back(action(own_uav, -5)); },
       [own_uav, tasks](auto& m) { m.actions().push_back(action(own_uav, tasks + 7)); },
       [](auto& m) { m.compute_us(kNaN); },
       [](auto& m) { m.station(9), m.failure("an impostor's failure"); },
       [](auto& m) { m.run_id("another-run"); }, [now](auto& m) { m.step(now.step + 100); },
       [](auto& m) { m.phase(9); }});
}

// A LinkRequest and a LinkResponse for the next exchange: stations, tasks and steps out of
// range, counts and doubles that are not ones, another run, a round not begun at step 0.
void ForeignParticipant::attack_link(const Stamp& next) {
  const int tasks = tasks_;
  msg::News news;
  news.from_station(0);
  news.sent_step(next.step);
  news.payload_bytes(64.0);
  msg::LinkRequest request;
  stamp(request, next);
  request.uplinks().push_back(news);
  write_spoiled<msg::LinkRequest>(
      request_writer_, request,
      {[](auto& m) { m.uplinks()[0].from_station(9); },
       [](auto& m) { m.uplinks()[0].payload_bytes(kNaN); },
       [tasks](auto& m) { m.uplinks()[0].collected({tasks + 1000}); },
       [](auto& m) { m.uplinks()[0].sent_step(m.step() + 50); },
       [](auto& m) { m.run_id("another-run"), m.step(3), m.uplinks().clear(); },
       [](auto& m) { m.phase(4); }, [](auto& m) { m.step(-1); },
       [](auto& m) { m.run_id("bad run"); },
       // UAV reports: of another station than the sender, with a phase that is not one.
       [](auto& m) {
         msg::UavReport report;
         report.id(5);
         report.station(1);
         m.uplinks()[0].uavs({report});
       },
       [](auto& m) {
         msg::UavReport report;
         report.phase(9);
         m.uplinks()[0].uavs({report});
       }});
  msg::Delivery delivery;
  delivery.to_station(1);
  delivery.delivery_step(next.step);
  delivery.news(news);
  msg::LinkResponse response;
  stamp(response, next);
  write_spoiled<msg::LinkResponse>(
      response_writer_, response,
      {[](auto& m) { m.bytes(kNaN); }, [](auto& m) { m.cost(-1.0); },
       [](auto& m) { m.messages(0xffffffffU); }, [](auto& m) { m.lost(0x80000000U); },
       [delivery](auto& m) {
         m.deliveries({delivery});
         m.deliveries()[0].to_station(9);
       },
       [delivery](auto& m) {
         m.deliveries({delivery});
         m.deliveries()[0].delivery_step(m.step() + 2);
       },
       [delivery, tasks](auto& m) {
         m.deliveries({delivery});
         m.deliveries()[0].news().collected({tasks + 1000});
       },
       [delivery](auto& m) {
         m.deliveries({delivery});
         msg::UavReport report;
         report.phase(9);
         m.deliveries()[0].news().uavs({report});
       },
       [delivery](auto& m) {
         m.deliveries({delivery});
         msg::UavReport report;
         report.id(5);
         report.station(1);
         m.deliveries()[0].news().uavs({report});
       },
       [](auto& m) { m.run_id("another-run"); }, [](auto& m) { m.step(m.step() + 100); }});
}

}  // namespace couav::test
