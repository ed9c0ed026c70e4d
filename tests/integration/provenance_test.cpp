// A run's provenance (docs/SERVICES.md, "Provenance"), end to end through the embedded
// services: fleet_sim records the run's start with its facts and the events a client records
// (one held from before the run, one at the step the run has reached), satellite_link an
// impairment change at the first step it applied to, a Stop is recorded, and the collector
// returns them as one timeline and in ListRuns. Bad events are refused naming the field and
// change nothing. Its own DDS domain; waits on the run's status stream and the collector's data.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>

#include "couav/cli/control_client.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/test/configs.hpp"
#include "couav/transport/dds.hpp"

using couav::cli::ControlError;
using couav::cli::EmbeddedSystem;
using couav::cli::start_request;
namespace control = couav::control;

namespace {

control::RecordEventRequest event_request(const std::string& kind, const std::string& detail) {
  control::RecordEventRequest r;
  r.set_kind(kind);
  r.set_detail(detail);
  return r;
}

std::string refusal(const EmbeddedSystem& system, const control::RecordEventRequest& r) {
  try {
    system.fleet().record_event(r);
  } catch (const ControlError& e) {
    return e.what();
  }
  return "accepted";
}

// The collector's timeline of `run_id` once it holds `count` events (a failure guard of 30 s).
control::TimelineReply timeline_of(const EmbeddedSystem& system, const std::string& run_id,
                                   int count) {
  const auto guard = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    control::TimelineReply t = system.metrics().timeline(run_id);
    if (t.events_size() >= count || std::chrono::steady_clock::now() > guard) return t;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

TEST(Provenance, TheTimelineHoldsTheStartTheChangesAtTheirStepsAndTheStop) {
  const auto cfg = couav::test::small_run_config(4);
  couav::cli::EmbeddedOptions options;
  options.domain_id = couav::transport::reserve_free_domain(40);
  options.method = "greedy";
  EmbeddedSystem system(cfg, options);

  // Refused, naming the field, and not kept for the run: the timeline below has one note.
  EXPECT_NE(refusal(system, event_request("start", "x")).find("kind: not one of"),
            std::string::npos);
  EXPECT_NE(refusal(system, event_request("note", "two\nlines")).find("detail: control"),
            std::string::npos);
  EXPECT_NE(refusal(system, event_request("note", "")).find("detail: empty"), std::string::npos);
  control::RecordEventRequest bad_by = event_request("note", "x");
  bad_by.set_by("two words");
  EXPECT_NE(refusal(system, bad_by).find("by"), std::string::npos);
  const auto held = system.fleet().record_event(event_request("note", "before the run"));
  EXPECT_TRUE(held.pending());

  std::optional<control::RecordEventReply> fault;
  std::uint32_t changed_in = 0;
  bool stopped = false;
  system.fleet().start(start_request("traced", "greedy", 0, 400, cfg.seed));
  system.fleet().watch_status(
      "traced", std::chrono::milliseconds(0), [&](const control::StatusReply& s) {
        if (s.state() != control::RUN_STATE_RUNNING) return;
        if (!fault && s.episode() >= 1) {
          control::SetImpairmentsRequest impair;
          (*impair.mutable_fields())["uplink_latency_s"] = "0.6";
          system.satellite().set_impairments(impair);
          changed_in = s.episode();
          fault = system.fleet().record_event(event_request("fault", "station_agent/1 killed"));
        } else if (fault && !stopped && s.episode() >= changed_in + 2) {
          system.fleet().stop("traced");
          stopped = true;
        }
      });
  ASSERT_TRUE(fault.has_value()) << "the run ended before its first episode was over";
  ASSERT_TRUE(stopped) << "the run ended before the changes were made";
  EXPECT_EQ(fault->run_id(), "traced");

  const control::TimelineReply t = timeline_of(system, "traced", 5);
  ASSERT_EQ(t.events_size(), 5) << t.DebugString();
  const control::RunEventRow& start = t.events(0);
  EXPECT_EQ(start.kind(), "start");
  EXPECT_EQ(start.source(), "fleet_sim");
  EXPECT_EQ(start.facts().at("method"), "greedy");
  EXPECT_EQ(start.facts().at("seed"), std::to_string(cfg.seed));
  EXPECT_EQ(start.facts().at("security"), "dds-open+grpc-plaintext");
  EXPECT_EQ(start.facts().at("clock"), "lockstep");
  EXPECT_EQ(start.facts().at("config_fingerprint").rfind("fnv1a64:", 0), 0U);
  EXPECT_FALSE(start.facts().at("commit").empty());
  const control::RunEventRow& note = t.events(1);  // held, then recorded at the start
  EXPECT_EQ(note.kind(), "note");
  EXPECT_EQ(note.detail(), "before the run");
  EXPECT_EQ(note.step(), 0);
  EXPECT_EQ(note.facts().at("by"), "ctl");
  // The fault where the run stood when it was recorded; the impairment at the first link
  // request after the change (the same episode, or the next one's step 0).
  const control::RunEventRow* recorded_fault = nullptr;
  const control::RunEventRow* impairment = nullptr;
  for (const auto& e : t.events()) {
    if (e.kind() == "fault") recorded_fault = &e;
    if (e.kind() == "impairment") impairment = &e;
  }
  ASSERT_NE(recorded_fault, nullptr);
  EXPECT_EQ(recorded_fault->detail(), "station_agent/1 killed");
  EXPECT_EQ(recorded_fault->episode(), fault->episode());
  EXPECT_EQ(recorded_fault->step(), fault->step());
  ASSERT_NE(impairment, nullptr);
  EXPECT_EQ(impairment->source(), "satellite_link");
  EXPECT_NE(impairment->detail().find("uplink_latency_s"), std::string::npos)
      << impairment->detail();
  EXPECT_NE(impairment->detail().find("-> 0.6"), std::string::npos) << impairment->detail();
  EXPECT_GE(impairment->episode(), changed_in);
  EXPECT_LE(impairment->episode(), changed_in + 1);
  EXPECT_EQ(t.events(4).kind(), "stop");

  bool listed = false;
  const control::ListRunsReply runs = system.metrics().list_runs();
  for (const auto& run : runs.runs()) {
    if (run.run_id() != "traced") continue;
    listed = true;
    EXPECT_EQ(run.events(), 5U);
    EXPECT_EQ(run.provenance().at("method"), "greedy");
  }
  EXPECT_TRUE(listed);
}
