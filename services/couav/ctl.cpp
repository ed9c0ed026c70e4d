#include "ctl.hpp"

#include <ostream>

#include "control_client.hpp"
#include "couav/config/loader.hpp"
#include "service_options.hpp"

namespace couav::cli {
namespace {

constexpr std::string_view kCtlUsage =
    R"(usage: couav ctl --target HOST:PORT <verb> [options]   (or couavctl ...)

)";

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

int ctl_verb(const ServiceOptions& o, std::ostream& out, std::ostream& err) {
  if (o.target.empty()) throw UsageError("ctl: --target HOST:PORT is required");
  if (o.positional.empty()) throw UsageError("ctl: missing verb");
  const std::string& verb = o.positional[0];
  auto arg = [&](const char* what) -> const std::string& {
    if (o.positional.size() < 2) throw UsageError("ctl " + verb + ": missing " + what);
    return o.positional[1];
  };
  const ControlClient c(o.target);
  if (verb == "health") {
    c.wait_until_serving(std::chrono::seconds(5));
    out << "SERVING\n";
  } else if (verb == "state") {
    out << c.get_state().DebugString();
  } else if (verb == "configure") {
    // From any state: back to unconfigured first, as a reconfiguration. The configuration is
    // loaded and validated before that, so a bad one leaves the service as it was.
    const std::string yaml = config::dump_yaml(load(o));
    const auto state = c.get_state().state();
    if (state == control::STATE_ACTIVE) c.change_state(control::TRANSITION_DEACTIVATE);
    if (state == control::STATE_ACTIVE || state == control::STATE_INACTIVE) {
      c.change_state(control::TRANSITION_CLEANUP);
    }
    c.change_state(control::TRANSITION_CONFIGURE, yaml);
    out << c.change_state(control::TRANSITION_ACTIVATE).DebugString();
  } else if (verb == "activate") {
    out << c.change_state(control::TRANSITION_ACTIVATE).DebugString();
  } else if (verb == "deactivate") {
    out << c.change_state(control::TRANSITION_DEACTIVATE).DebugString();
  } else if (verb == "cleanup") {
    out << c.change_state(control::TRANSITION_CLEANUP).DebugString();
  } else if (verb == "shutdown") {
    out << c.change_state(control::TRANSITION_SHUTDOWN).DebugString();
  } else if (verb == "start") {
    if (o.method.empty()) throw UsageError("ctl start: --method is required");
    control::StartRequest r =
        start_request(o.run_id, o.method, o.episodes, o.eval_episodes < 0 ? 1 : o.eval_episodes,
                      o.seed.value_or(0));
    r.set_scale(o.scale);
    out << c.start(r).DebugString();
  } else if (verb == "stop") {
    out << c.stop(o.run_id).DebugString();
  } else if (verb == "status") {
    out << c.status().DebugString();
  } else if (verb == "wait") {
    const auto status = wait_for_run(c, [&](const control::StatusReply& s) {
      if (!o.quiet) print_progress(s, err);
    });
    if (!o.quiet) err << "\n";
    out << status.DebugString();
  } else if (verb == "impairments") {
    out << c.list_impairments().DebugString();
  } else if (verb == "impair") {
    control::SetImpairmentsRequest r;
    r.set_profile(o.profile);
    for (const auto& f : o.fields) {
      const auto eq = f.find('=');
      if (eq == std::string::npos)
        throw UsageError("--field: expected NAME=VALUE, got '" + f + "'");
      (*r.mutable_fields())[f.substr(0, eq)] = f.substr(eq + 1);
    }
    out << c.set_impairments(r).DebugString();
  } else if (verb == "reset-impairments") {
    out << c.reset_impairments().DebugString();
  } else if (verb == "link-stats") {
    out << c.link_stats().DebugString();
  } else if (verb == "checkpoint") {
    out << c.checkpoint(arg("FILE")).DebugString();
  } else if (verb == "restore") {
    out << c.restore(arg("FILE")).DebugString();
  } else if (verb == "mode") {
    out << c.set_mode(parse_phase(arg("train|eval"), "mode")).DebugString();
  } else if (verb == "station-status") {
    out << c.station_status().DebugString();
  } else if (verb == "query") {
    control::QueryRequest r;
    r.set_run_id(o.run_id);
    r.set_method(o.method);
    r.set_metric(o.metric);
    if (!o.phase.empty()) r.set_phase(parse_phase(o.phase, "--phase"));
    r.set_source(parse_source(o.source));
    out << c.query(r).DebugString();
  } else if (verb == "runs") {
    out << c.list_runs().DebugString();
  } else if (verb == "count") {
    control::CountRequest r;
    r.set_run_id(o.run_id);
    if (!o.phase.empty()) r.set_phase(parse_phase(o.phase, "--phase"));
    out << c.count(r).DebugString();
  } else if (verb == "export") {
    control::ExportCsvRequest r;
    r.set_path(arg("FILE"));
    r.set_run_id(o.run_id);
    r.set_source(parse_source(o.source));
    out << c.export_csv(r).DebugString();
  } else {
    throw UsageError("ctl: unknown verb '" + verb + "'");
  }
  return 0;
}

}  // namespace

int ctl_main(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  try {
    const ServiceOptions o = parse_service_options(args);
    if (o.help) {
      out << kCtlUsage << kCtlVerbsHelp;
      return 0;
    }
    return ctl_verb(o, out, err);
  } catch (const UsageError& e) {
    err << "couav ctl: " << e.what() << "\n\n" << kCtlUsage << kCtlVerbsHelp;
    return 2;
  } catch (const std::exception& e) {
    err << "couav ctl: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace couav::cli
