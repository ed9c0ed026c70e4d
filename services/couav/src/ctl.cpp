#include "couav/cli/ctl.hpp"

#include <CLI/CLI.hpp>
#include <array>
#include <memory>
#include <ostream>
#include <utility>

#include "couav/cli/control_client.hpp"
#include "couav/cli/progress.hpp"
#include "couav/cli/service_options.hpp"
#include "couav/config/loader.hpp"

namespace couav::cli {
namespace {

constexpr const char* kCtlDescription =
    "call one control RPC of one service (--target HOST:PORT) with a\n"
    "deadline ($COUAV_GRPC_TIMEOUT_MS, default 5000); also couavctl";

control::Phase parse_phase(const std::string& text, std::string_view flag) {
  if (text == "train") return control::PHASE_TRAIN;
  if (text == "eval") return control::PHASE_EVAL;
  throw UsageError(std::string(flag) + ": expected train or eval, got '" + text + "'");
}

control::MetricSource parse_source(const std::string& text) {
  if (text.empty() || text == "all") return control::METRIC_SOURCE_ALL;
  if (text == "episode") return control::METRIC_SOURCE_EPISODE;
  if (text == "training") return control::METRIC_SOURCE_TRAINING;
  if (text == "link") return control::METRIC_SOURCE_LINK;
  throw UsageError("--source: expected all, episode, training or link, got '" + text + "'");
}

// One verb's call: the options, the client of --target, and where the reply goes.
struct VerbCall {
  const ServiceOptions& o;
  const ControlClient& client;
  std::ostream& out;
  std::ostream& err;

  // The verb's one argument (checkpoint FILE, restore FILE, mode train|eval, export FILE).
  const std::string& argument(const char* what) const {
    if (o.verb_argument.empty()) throw UsageError(o.verb + ": missing " + what);
    return o.verb_argument;
  }
};

using Verb = void (*)(const VerbCall&);

void change_state(const VerbCall& v, control::Transition transition) {
  v.out << v.client.change_state(transition).DebugString();
}

// From any state: back to unconfigured first, as a reconfiguration. The configuration is loaded
// and validated before that, so a bad one leaves the service as it was.
void configure(const VerbCall& v) {
  const std::string yaml = config::dump_yaml(load(v.o));
  const auto state = v.client.get_state().state();
  if (state == control::STATE_ACTIVE) v.client.change_state(control::TRANSITION_DEACTIVATE);
  if (state == control::STATE_ACTIVE || state == control::STATE_INACTIVE) {
    v.client.change_state(control::TRANSITION_CLEANUP);
  }
  v.client.change_state(control::TRANSITION_CONFIGURE, yaml);
  change_state(v, control::TRANSITION_ACTIVATE);
}

void start(const VerbCall& v) {
  const ServiceOptions& o = v.o;
  if (o.method.empty()) throw UsageError("ctl start: --method is required");
  control::StartRequest r =
      start_request(o.run_id, o.method, o.episodes, o.eval_episodes < 0 ? 1 : o.eval_episodes,
                    o.seed.value_or(0));
  r.set_scale(o.scale);
  v.out << v.client.start(r).DebugString();
}

void wait(const VerbCall& v) {
  ProgressLine progress(v.err, stderr_is_terminal());
  const auto status = wait_for_run(v.client, [&](const control::StatusReply& s) {
    if (!v.o.quiet) progress.update(s);
  });
  progress.finish();
  v.out << status.DebugString();
}

void impair(const VerbCall& v) {
  control::SetImpairmentsRequest r;
  r.set_profile(v.o.profile);
  for (const auto& f : v.o.fields) {
    const auto eq = f.find('=');
    if (eq == std::string::npos) throw UsageError("--field: expected NAME=VALUE, got '" + f + "'");
    (*r.mutable_fields())[f.substr(0, eq)] = f.substr(eq + 1);
  }
  v.out << v.client.set_impairments(r).DebugString();
}

void query(const VerbCall& v) {
  control::QueryRequest r;
  r.set_run_id(v.o.run_id);
  r.set_method(v.o.method);
  r.set_metric(v.o.metric);
  if (!v.o.phase.empty()) r.set_phase(parse_phase(v.o.phase, "--phase"));
  r.set_source(parse_source(v.o.source));
  v.out << v.client.query(r).DebugString();
}

void count(const VerbCall& v) {
  control::CountRequest r;
  r.set_run_id(v.o.run_id);
  if (!v.o.phase.empty()) r.set_phase(parse_phase(v.o.phase, "--phase"));
  v.out << v.client.count(r).DebugString();
}

void export_csv(const VerbCall& v) {
  control::ExportCsvRequest r;
  r.set_path(v.argument("FILE"));
  r.set_run_id(v.o.run_id);
  r.set_source(parse_source(v.o.source));
  v.out << v.client.export_csv(r).DebugString();
}

void record_event(const VerbCall& v) {
  control::RecordEventRequest r;
  r.set_kind(v.o.event_kind);
  r.set_detail(v.argument("DETAIL"));
  r.set_by(v.o.event_by);
  v.out << v.client.record_event(r).DebugString();
}

// Every verb of kCtlVerbsHelp.
constexpr std::array<std::pair<std::string_view, Verb>, 25> kVerbs = {{
    {"health",
     [](const VerbCall& v) {
       v.client.wait_until_serving(std::chrono::seconds(5));
       v.out << "SERVING\n";
     }},
    {"state", [](const VerbCall& v) { v.out << v.client.get_state().DebugString(); }},
    {"configure", configure},
    {"activate", [](const VerbCall& v) { change_state(v, control::TRANSITION_ACTIVATE); }},
    {"deactivate", [](const VerbCall& v) { change_state(v, control::TRANSITION_DEACTIVATE); }},
    {"cleanup", [](const VerbCall& v) { change_state(v, control::TRANSITION_CLEANUP); }},
    {"shutdown", [](const VerbCall& v) { change_state(v, control::TRANSITION_SHUTDOWN); }},
    {"start", start},
    {"stop", [](const VerbCall& v) { v.out << v.client.stop(v.o.run_id).DebugString(); }},
    {"status", [](const VerbCall& v) { v.out << v.client.status().DebugString(); }},
    {"wait", wait},
    {"event", record_event},
    {"impairments", [](const VerbCall& v) { v.out << v.client.list_impairments().DebugString(); }},
    {"impair", impair},
    {"reset-impairments",
     [](const VerbCall& v) { v.out << v.client.reset_impairments().DebugString(); }},
    {"link-stats", [](const VerbCall& v) { v.out << v.client.link_stats().DebugString(); }},
    {"checkpoint",
     [](const VerbCall& v) { v.out << v.client.checkpoint(v.argument("FILE")).DebugString(); }},
    {"restore",
     [](const VerbCall& v) { v.out << v.client.restore(v.argument("FILE")).DebugString(); }},
    {"mode",
     [](const VerbCall& v) {
       const control::Phase phase = parse_phase(v.argument("train|eval"), "mode");
       v.out << v.client.set_mode(phase).DebugString();
     }},
    {"station-status", [](const VerbCall& v) { v.out << v.client.station_status().DebugString(); }},
    {"query", query},
    {"runs", [](const VerbCall& v) { v.out << v.client.list_runs().DebugString(); }},
    {"timeline",
     [](const VerbCall& v) {
       if (v.o.run_id.empty()) throw UsageError("ctl timeline: --run-id is required");
       v.out << v.client.timeline(v.o.run_id).DebugString();
     }},
    {"count", count},
    {"export", export_csv},
}};

int ctl_verb(const ServiceOptions& o, std::ostream& out, std::ostream& err) {
  for (const auto& [name, verb] : kVerbs) {
    if (name != o.verb) continue;
    const ControlClient client(o.target, client_security(o));
    verb(VerbCall{o, client, out, err});
    return 0;
  }
  throw UsageError("unknown verb '" + o.verb + "'");
}

void add_ctl_options(CLI::App& app, ServiceOptions& o) {
  app.add_option("--target", o.target, "gRPC address of the service the verb is for")
      ->type_name("HOST:PORT")
      ->required();
  app.add_option("verb", o.verb, "the call (see the verbs below)")->required();
  app.add_option("argument", o.verb_argument,
                 "FILE of checkpoint, restore, export; train|eval of mode; DETAIL of event");
  add_tls_option(
      app, o, "the client presents the --identity\nenclave's certificate and checks the server's");
  app.add_option("--identity", o.identity, "with --tls: the enclave to present (default ctl)")
      ->type_name("NAME");
  add_config_options(app, o.config_file, o.overrides);
  add_method_option(app, o, "start: the method (required); query: its rows only");
  add_episode_options(app, o, "start: training episodes (default 0; ignored for planners)",
                      "start: evaluation episodes (default 1)");
  add_seed_option(app, o, "start: the run's seed (default 0 = the configuration's)");
  app.add_option("--run-id", o.run_id,
                 "start, stop: the run's id; query, count, export, timeline: its rows")
      ->type_name("ID");
  add_number_option(app, "--scale", o.scale, 1, 100000, "start: |Tk|, the tasks per round");
  app.add_flag("--quiet", o.quiet, "wait: no progress bar");
  app.add_option("--profile", o.profile, "impair: a link profile, e.g. geo")->type_name("NAME");
  app.add_option("--field", o.fields, "impair: one impairment field (repeatable)")
      ->type_name("NAME=VALUE")
      ->allow_extra_args(false);
  app.add_option("--kind", o.event_kind, "event: netem, fault or note (default)")->type_name("K");
  app.add_option("--by", o.event_by, "event: who records it (default ctl)")->type_name("WHO");
  app.add_option("--metric", o.metric, "query: one metric's rows")->type_name("NAME");
  app.add_option("--phase", o.phase, "query, count: train or eval rows")->type_name("P");
  app.add_option("--source", o.source, "query, export: all (default), episode, training or link")
      ->type_name("S");
  app.footer(std::string(kCtlVerbsHelp));
}

int run_ctl(const ServiceOptions& o, std::ostream& out, std::ostream& err) {
  return run_reporting_errors("couav ctl", err, [&] { return ctl_verb(o, out, err); });
}

}  // namespace

int ctl_main(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  CLI::App app(kCtlDescription, "couav ctl");
  use_conventions(app);
  ServiceOptions o;
  add_ctl_options(app, o);
  if (const auto exit = parse_or_exit(app, args.empty() ? args : args.subspan(1), out, err)) {
    return *exit;
  }
  return run_ctl(o, out, err);
}

Command add_ctl_command(CLI::App& couav) {
  CLI::App* app = couav.add_subcommand("ctl", kCtlDescription);
  auto o = std::make_shared<ServiceOptions>();
  add_ctl_options(*app, *o);
  return {app, [o](std::ostream& out, std::ostream& err) { return run_ctl(*o, out, err); }};
}

}  // namespace couav::cli
