// A thousand malformed control calls against a running system: every one is refused with a
// client-error status whose message names the field at fault, nothing outside the services'
// folders is created, every service stays SERVING and in the state it was in, and a run started
// afterwards gives the rounds of one started on an untouched system. The calls are drawn from
// a fixed seed, so a failure names a call that can be replayed.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/control/control.grpc.pb.h"
#include "couav/test/configs.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/grpc.hpp"

namespace control = couav::control;
namespace fs = std::filesystem;

namespace {

// One call's outcome and the field its refusal must name.
struct Refusal {
  std::string call;  // what was sent, for the failure message
  grpc::Status status;
  std::string names;
};

template <class Stub, class Request, class Reply>
grpc::Status invoke(Stub& stub,
                    grpc::Status (Stub::*rpc)(grpc::ClientContext*, const Request&, Reply*),
                    const Request& request) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  Reply reply;
  return (stub.*rpc)(&context, request, &reply);
}

// Sets an enum field to a number outside its values (proto3 keeps unknown enum numbers).
void set_enum_number(google::protobuf::Message& m, const std::string& field, int number) {
  m.GetReflection()->SetEnumValue(&m, m.GetDescriptor()->FindFieldByName(field), number);
}

// Inputs that no rule of the services accepts, drawn from `rng`.
class Malformed {
 public:
  explicit Malformed(std::uint32_t seed) : rng_(seed) {}

  template <class T>
  const T& pick(const std::vector<T>& from) {
    return from[std::uniform_int_distribution<std::size_t>(0, from.size() - 1)(rng_)];
  }
  int number(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  std::string tag() { return std::to_string(number(0, 1 << 20)); }

  // Not a run id: too long, or a byte outside [A-Za-z0-9._:@/+-].
  std::string run_id() {
    return pick<std::function<std::string()>>(
        {[&] { return std::string(static_cast<std::size_t>(number(129, 4000)), 'r'); },
         [&] { return "run " + tag(); }, [&] { return "run\n" + tag(); },
         [&] { return "run;" + tag(); }, [&] { return "run'" + tag(); },
         [&] { return "r\xc3\xbcn" + tag(); },
         [&] { return std::string("run") + static_cast<char>(number(1, 31)) + tag(); }})();
  }
  // Not a method or metric name: too long, or a byte outside [A-Za-z0-9._-].
  std::string name() {
    return pick<std::function<std::string()>>(
        {[&] { return std::string(static_cast<std::size_t>(number(65, 500)), 'm'); },
         [&] { return "a b" + tag(); }, [&] { return "a/b" + tag(); },
         [&] { return "a:b" + tag(); }, [&] { return "a\tb" + tag(); }})();
  }
  // A path that leaves the service's folder or names no file it may write.
  std::string path(const fs::path& outside) {
    return pick<std::function<std::string()>>(
        {[&] { return "../escape-" + tag(); }, [&] { return "a/../../escape-" + tag(); },
         [&] { return (outside / ("escape-" + tag())).string(); }, [&] { return std::string(); },
         [&] { return "./x" + tag(); }, [&] { return "x" + tag() + "/"; },
         [&] { return "x" + tag() + std::string(1, '\0') + "y"; }})();
  }
  // An enum number that none of the control enums has (they run from 0 to at most 5).
  int enum_number() { return pick<int>({-1, -1000, 6, 7, 100, 1 << 20}); }
  std::string not_a_number() { return pick<std::string>({"nan", "abc", "", "1e400", "1.2.3"}); }
  std::mt19937& rng() { return rng_; }

 private:
  std::mt19937 rng_;
};

// The services of a small central run, with the stubs of every control API.
struct Stubs {
  explicit Stubs(const couav::cli::EmbeddedSystem& system)
      : run(control::RunControl::NewStub(channel(system.fleet()))),
        link(control::SatelliteControl::NewStub(channel(system.satellite()))),
        station(control::StationControl::NewStub(channel(system.stations()[0]))),
        metrics(control::MetricsQuery::NewStub(channel(system.metrics()))) {
    for (const auto* c :
         {&system.fleet(), &system.satellite(), &system.metrics(), &system.stations()[0]}) {
      lifecycles.push_back(control::Lifecycle::NewStub(channel(*c)));
    }
  }
  static std::shared_ptr<grpc::Channel> channel(const couav::cli::ControlClient& c) {
    return couav::transport::make_channel(c.target());
  }
  std::unique_ptr<control::RunControl::Stub> run;
  std::unique_ptr<control::SatelliteControl::Stub> link;
  std::unique_ptr<control::StationControl::Stub> station;
  std::unique_ptr<control::MetricsQuery::Stub> metrics;
  std::vector<std::unique_ptr<control::Lifecycle::Stub>> lifecycles;
};

using Call = std::function<Refusal(Malformed&, Stubs&)>;

std::vector<Call> lifecycle_and_run_calls() {
  using control::Lifecycle;
  using control::RunControl;
  return {
      [](Malformed& m, Stubs& s) {
        control::ChangeStateRequest r;
        set_enum_number(r, "transition", m.enum_number());
        return Refusal{"ChangeState " + r.ShortDebugString(),
                       invoke(*m.pick(std::vector<Lifecycle::Stub*>{
                                  s.lifecycles[0].get(), s.lifecycles[1].get(),
                                  s.lifecycles[2].get(), s.lifecycles[3].get()}),
                              &Lifecycle::Stub::ChangeState, r),
                       "transition"};
      },
      [](Malformed& m, Stubs& s) {
        control::ConfigureRequest r;
        const auto [override_text, names] = m.pick<std::pair<std::string, std::string>>(
            {{"world.no_such_key=1", "world.no_such_key"},
             {"world.num_tasks=" + m.not_a_number(), "world.num_tasks"},
             {"world.num_tasks=-5", "world.num_tasks"},
             {"rl.batch_size=0", "rl.batch_size"},
             {"seed=abc", "seed"}});
        r.add_overrides(override_text);
        return Refusal{"Configure " + r.ShortDebugString(),
                       invoke(*s.run, &RunControl::Stub::Configure, r), names};
      },
      [](Malformed& m, Stubs& s) {
        control::ConfigureRequest r;
        r.set_config_yaml(m.pick<std::string>({"{{{", "world: [1, 2", "world:\n  num_tasks: x"}));
        return Refusal{"Configure " + r.ShortDebugString(),
                       invoke(*s.run, &RunControl::Stub::Configure, r), "config_yaml"};
      },
      [](Malformed& m, Stubs& s) {
        auto r = couav::cli::start_request("ok-" + m.tag(), "greedy", 0, 1, 1);
        std::string names;
        switch (m.number(0, 4)) {
          case 0: r.set_run_id(m.run_id()), names = "run_id"; break;
          case 1:
            r.set_method(m.pick<std::string>({"no-such-method", m.name()})), names = "method";
            break;
          case 2:
            r.set_episodes(10'000'001U + static_cast<unsigned>(m.number(0, 1 << 30))),
                names = "episodes";
            break;
          case 3: r.set_eval_episodes(10'000'001U), names = "eval_episodes"; break;
          default: r.set_scale(m.pick<int>({-1, 7, 100001, 1 << 30})), names = "scale"; break;
        }
        return Refusal{"Start " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.run, &RunControl::Stub::Start, r), names};
      },
      [](Malformed& m, Stubs& s) {
        control::WatchStatusRequest r;
        std::string names = "run_id";
        if (m.number(0, 1) == 0) {
          r.set_min_interval_ms(m.number(0, 1) == 0
                                    ? 600001U + static_cast<unsigned>(m.number(0, 1 << 30))
                                    : static_cast<unsigned>(m.number(1, 49)));  // below 50 ms
          names = "min_interval_ms";
        } else {
          r.set_run_id(m.run_id());
        }
        grpc::ClientContext context;
        context.set_deadline(couav::transport::default_deadline());
        auto stream = s.run->WatchStatus(&context, r);
        control::StatusReply streamed;
        while (stream->Read(&streamed)) {
        }
        return Refusal{"WatchStatus " + r.ShortDebugString().substr(0, 300), stream->Finish(),
                       names};
      },
      [](Malformed& m, Stubs& s) {
        control::StopRequest r;
        r.set_run_id(m.run_id());
        return Refusal{"Stop", invoke(*s.run, &RunControl::Stub::Stop, r), "run"};
      },
  };
}

// RecordEvent: an event of a run's provenance (docs/SERVICES.md, "Provenance").
std::vector<Call> event_calls() {
  using control::RunControl;
  return {
      [](Malformed& m, Stubs& s) {
        control::RecordEventRequest r;
        r.set_kind("note");
        r.set_detail("ok " + m.tag());
        std::string names;
        switch (m.number(0, 2)) {
          case 0:
            r.set_kind(m.pick<std::string>({"start", "stop", "impairment", "", m.name()}));
            names = "kind";
            break;
          case 1:
            r.set_detail(
                m.pick<std::string>({"", "two\nlines", std::string(256, 'd'),
                                     std::string("a") + static_cast<char>(m.number(1, 31))}));
            names = "detail";
            break;
          default: r.set_by(m.run_id()), names = "by"; break;
        }
        return Refusal{"RecordEvent " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.run, &RunControl::Stub::RecordEvent, r), names};
      },
  };
}

std::vector<Call> link_and_station_calls(const fs::path& outside) {
  using control::SatelliteControl;
  using control::StationControl;
  return {
      [](Malformed& m, Stubs& s) {
        control::SetImpairmentsRequest r;
        r.set_profile("no-such-profile-" + m.tag());
        return Refusal{"SetImpairments " + r.ShortDebugString(),
                       invoke(*s.link, &SatelliteControl::Stub::SetImpairments, r), "profile"};
      },
      [](Malformed& m, Stubs& s) {
        control::SetImpairmentsRequest r;
        const std::string field =
            m.pick<std::string>({"uplink_latency_s", "downlink_jitter_s", "uplink_loss_probability",
                                 "downlink_loss_model", "uplink_outages", "no_such_field"});
        (*r.mutable_fields())[field] = m.not_a_number();
        return Refusal{"SetImpairments " + r.ShortDebugString(),
                       invoke(*s.link, &SatelliteControl::Stub::SetImpairments, r),
                       "fields[" + field + "]"};
      },
      [outside](Malformed& m, Stubs& s) {
        control::CheckpointRequest r;
        r.set_path(m.path(outside));
        return Refusal{"Checkpoint " + r.ShortDebugString(),
                       invoke(*s.station, &StationControl::Stub::Checkpoint, r), "path"};
      },
      [outside](Malformed& m, Stubs& s) {
        control::RestoreRequest r;
        r.set_path(m.number(0, 1) == 0 ? m.path(outside) : "missing-" + m.tag() + ".ckpt");
        return Refusal{"Restore " + r.ShortDebugString(),
                       invoke(*s.station, &StationControl::Stub::Restore, r), "path"};
      },
      [](Malformed& m, Stubs& s) {
        control::SetModeRequest r;
        set_enum_number(r, "mode", m.enum_number());
        return Refusal{"SetMode " + r.ShortDebugString(),
                       invoke(*s.station, &StationControl::Stub::SetMode, r), "mode"};
      },
  };
}

std::vector<Call> metrics_calls(const fs::path& outside) {
  using control::MetricsQuery;
  return {
      [](Malformed& m, Stubs& s) {
        control::QueryRequest r;
        std::string names;
        switch (m.number(0, 5)) {
          case 0: r.set_run_id(m.run_id()), names = "run_id"; break;
          case 1: r.set_method(m.name()), names = "method"; break;
          case 2: r.set_metric(m.name()), names = "metric"; break;
          case 3: set_enum_number(r, "source", m.enum_number()), names = "source"; break;
          case 4: set_enum_number(r, "phase", m.enum_number()), names = "phase"; break;
          default:
            r.set_episode_from(static_cast<unsigned>(m.number(1, 1000)));
            r.set_episode_to(r.episode_from() - 1);
            names = "episode";
            break;
        }
        return Refusal{"Query " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.metrics, &MetricsQuery::Stub::Query, r), names};
      },
      [](Malformed& m, Stubs& s) {
        control::CountRequest r;
        const bool id = m.number(0, 1) == 0;
        if (id) {
          r.set_run_id(m.run_id());
        } else {
          set_enum_number(r, "phase", m.enum_number());
        }
        return Refusal{"Count " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.metrics, &MetricsQuery::Stub::Count, r), id ? "run_id" : "phase"};
      },
      [](Malformed& m, Stubs& s) {
        control::TimelineRequest r;
        r.set_run_id(m.pick<std::string>({"", m.run_id()}));
        return Refusal{"Timeline " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.metrics, &MetricsQuery::Stub::Timeline, r), "run_id"};
      },
      [outside](Malformed& m, Stubs& s) {
        control::ExportCsvRequest r;
        r.set_path("ok-" + m.tag() + ".csv");
        std::string names = "path";
        switch (m.number(0, 3)) {
          case 0: r.set_path(m.path(outside)); break;
          case 1:
            r.set_path(m.pick<std::string>({"metrics.sqlite", "metrics.sqlite-journal"}));
            break;
          case 2: r.set_run_id(m.run_id()), names = "run_id"; break;
          default: set_enum_number(r, "source", m.enum_number()), names = "source"; break;
        }
        return Refusal{"ExportCsv " + r.ShortDebugString().substr(0, 300),
                       invoke(*s.metrics, &MetricsQuery::Stub::ExportCsv, r), names};
      },
  };
}

// What a malformed call must not change, read through the ordinary clients.
std::string observable_state(const couav::cli::EmbeddedSystem& system) {
  std::string s;
  for (const auto* c :
       {&system.fleet(), &system.satellite(), &system.metrics(), &system.stations()[0]}) {
    auto state = c->get_state();
    state.clear_rejected_samples();
    s += state.ShortDebugString() + "\n";
  }
  auto status = system.fleet().status();
  status.clear_step_timing();
  s += status.ShortDebugString() + "\n";
  s += system.satellite().list_impairments().ShortDebugString() + "\n";
  auto station = system.stations()[0].station_status();
  station.clear_mean_compute_us();
  s += station.ShortDebugString() + "\n";
  s += system.metrics().count({}).ShortDebugString() + "\n";
  s += system.metrics().list_runs().ShortDebugString() + "\n";
  return s;
}

std::set<std::string> files_under(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) files.insert(e.path().string());
  return files;
}

bool serving(const couav::cli::ControlClient& c) {
  auto health = couav::transport::ServingStatus::kUnknown;
  return couav::transport::health_check(couav::transport::make_channel(c.target()), "", health)
             .ok() &&
         health == couav::transport::ServingStatus::kServing;
}

// The per-round metrics of a run, once the collector holds all `rounds` of them (they arrive
// over DDS after the run ends; the Count RPC is polled, DDS is not).
std::map<std::pair<int, int>, std::string> rounds_of(const couav::cli::ControlClient& metrics,
                                                     const std::string& run_id, int rounds) {
  control::CountRequest c;
  c.set_run_id(run_id);
  for (int i = 0; i < 400 && metrics.count(c).episode_samples() < static_cast<unsigned>(rounds);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  control::QueryRequest q;
  q.set_run_id(run_id);
  q.set_source(control::METRIC_SOURCE_EPISODE);
  std::map<std::pair<int, int>, std::string> by_round;
  const auto reply = metrics.query(q);
  for (const auto& row : reply.rows()) {
    by_round[{row.phase(), static_cast<int>(row.episode())}] +=
        row.metric() + "=" + std::to_string(row.value()) + " ";
  }
  return by_round;
}

}  // namespace

TEST(MalformedCalls, AThousandAreRefusedNamingTheFieldAndChangeNothing) {
  const couav::test::TempDir tmp;
  const fs::path data = tmp.path() / "data";
  fs::create_directories(data / "models");
  couav::cli::EmbeddedOptions options;
  options.domain_id = couav::transport::reserve_free_domain(10);
  options.method = "sac";
  options.database_path = (data / "metrics.sqlite").string();
  options.station_data_dir = (data / "models").string();
  const auto cfg = couav::test::small_run_config(5);
  couav::cli::EmbeddedSystem system(cfg, options);
  // One run first, so that the store, the learner and the link have state to lose.
  system.run(couav::cli::start_request("before", "sac", 1, 1, cfg.seed));
  // Its metrics and its start event reach the collector over DDS after the run is done: the
  // state compared below is taken once they are stored.
  control::CountRequest count;
  count.set_run_id("before");
  for (int i = 0; i < 400; ++i) {
    const auto c = system.metrics().count(count);
    if (c.episode_samples() >= 2 && c.training_samples() >= 2 &&
        system.metrics().timeline("before").events_size() >= 1) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }

  std::vector<Call> calls = lifecycle_and_run_calls();
  for (auto more : {event_calls(), link_and_station_calls(tmp.path()), metrics_calls(tmp.path())}) {
    calls.insert(calls.end(), more.begin(), more.end());
  }
  const std::string before = observable_state(system);
  const auto files_before = files_under(tmp.path());
  Stubs stubs(system);
  Malformed malformed(20261223);
  const std::set<grpc::StatusCode> client_errors = {
      grpc::StatusCode::INVALID_ARGUMENT,   grpc::StatusCode::FAILED_PRECONDITION,
      grpc::StatusCode::OUT_OF_RANGE,       grpc::StatusCode::NOT_FOUND,
      grpc::StatusCode::RESOURCE_EXHAUSTED, grpc::StatusCode::PERMISSION_DENIED};
  int refused = 0;
  for (int i = 0; i < 1000; ++i) {
    const Refusal r = malformed.pick(calls)(malformed, stubs);
    const std::string said = r.status.error_message();
    EXPECT_TRUE(client_errors.count(r.status.error_code()) != 0)
        << "call " << i << ": " << r.call << " -> code " << r.status.error_code() << " " << said;
    EXPECT_NE(said.find(r.names), std::string::npos)
        << "call " << i << ": " << r.call << " -> " << said << " (does not name " << r.names << ")";
    refused += r.status.ok() ? 0 : 1;
  }
  EXPECT_EQ(refused, 1000);
  EXPECT_EQ(observable_state(system), before);
  EXPECT_EQ(files_under(tmp.path()), files_before);
  for (const auto* c :
       {&system.fleet(), &system.satellite(), &system.metrics(), &system.stations()[0]}) {
    EXPECT_TRUE(serving(*c)) << c->target();
  }
  // The system still runs, and as one that saw none of those calls: a learner's run after them
  // gives the rounds of the same runs on an untouched system.
  system.run(couav::cli::start_request("after", "sac", 1, 1, cfg.seed));
  couav::cli::EmbeddedOptions untouched_options = options;
  untouched_options.domain_id = couav::transport::reserve_free_domain(10);
  untouched_options.database_path = ":memory:";
  untouched_options.station_data_dir.clear();
  couav::cli::EmbeddedSystem untouched(cfg, untouched_options);
  untouched.run(couav::cli::start_request("before", "sac", 1, 1, cfg.seed));
  untouched.run(couav::cli::start_request("after", "sac", 1, 1, cfg.seed));
  const auto got = rounds_of(system.metrics(), "after", 2);
  EXPECT_EQ(got.size(), 2U);
  EXPECT_EQ(got, rounds_of(untouched.metrics(), "after", 2));
}
