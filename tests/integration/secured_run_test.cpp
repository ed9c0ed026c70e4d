// The embedded system with DDS Security, and the embedded default's isolation (docs/SECURITY.md):
// a secured run gives exactly the rounds of an unsecured one; a participant without the
// keystore's identity, hammering every topic during a secured run, reaches no service and
// changes nothing; the default embedded system cannot be reached over the network at all;
// with mutual TLS on the control APIs, every verb of `couav ctl` works with the ctl identity,
// and none without it; a service that asks to be made anew (a stalled handshake) is made again
// on its port.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "couav/cli/ctl.hpp"
#include "couav/cli/embedded.hpp"
#include "couav/cli/experiment.hpp"
#include "couav/cli/serve.hpp"
#include "couav/security/keystore.hpp"
#include "couav/service/managed_node.hpp"
#include "couav/test/configs.hpp"
#include "couav/test/run_rounds.hpp"
#include "couav/test/temp_dir.hpp"
#include "couav/transport/dds.hpp"
#include "couav/transport/dds_security.hpp"
#include "couav/transport/topics.hpp"
#include "foreign_participant.hpp"

namespace {

using couav::cli::EmbeddedOptions;
using couav::cli::EmbeddedSystem;
using couav::cli::start_request;
using couav::test::Rounds;
using couav::test::rounds_of;
using couav::test::wait_for_samples;
namespace tp = couav::transport;

std::uint32_t fresh_domain() { return tp::reserve_free_domain(30); }

EmbeddedOptions options(std::uint32_t domain, const std::string& method,
                        const std::string& keystore = {}) {
  EmbeddedOptions o;
  o.domain_id = domain;
  o.method = method;
  o.keystore = keystore;
  return o;
}

// One keystore of couav's identities for the whole test process.
const std::string& keystore() {
  static const couav::test::TempDir* dir = [] {
    auto* d = new couav::test::TempDir();  // lives for the process
    static_cast<void>(
        couav::security::init_keystore(d->path(), tp::keystore_spec(tp::couav_grants()), false));
    return d;
  }();
  static const std::string path = dir->path().string();
  return path;
}

Rounds run(const couav::config::Config& cfg, const std::string& method, const std::string& id,
           const std::string& keystore_dir) {
  EmbeddedSystem system(cfg, options(fresh_domain(), method, keystore_dir));
  const auto status = system.run(start_request(id, method, 2, 1, cfg.seed));
  EXPECT_EQ(status.missed_decisions(), 0U);
  wait_for_samples(system.metrics(), id, 3);
  return rounds_of(system.metrics(), id);
}

TEST(SecuredRun, GivesExactlyTheRoundsOfAnUnsecuredOne) {
  const auto cfg = couav::test::small_run_config(5);
  for (const std::string method : {"couav-pro", "sac"}) {
    const Rounds plain = run(cfg, method, "plain", {});
    const Rounds secured = run(cfg, method, "secured", keystore());
    ASSERT_EQ(plain.size(), 3U) << method;
    EXPECT_EQ(secured, plain) << method;
  }
}

// Every sample the foreign participant writes is malformed: the unsecured system counts their
// rejection (services_test); a secured one never even receives them.
TEST(SecuredRun, AParticipantWithoutTheKeystoresIdentityReachesNoService) {
  const auto cfg = couav::test::small_run_config(5);
  const Rounds expected = run(cfg, "couav-pro", "undisturbed", {});
  const std::uint32_t domain = fresh_domain();
  EmbeddedSystem system(cfg, options(domain, "couav-pro", keystore()));
  couav::test::ForeignParticipant foreign(domain, false, cfg);
  foreign.start();
  system.run(start_request("attacked", "couav-pro", 2, 1, cfg.seed));
  foreign.stop();
  wait_for_samples(system.metrics(), "attacked", 3);
  EXPECT_EQ(rounds_of(system.metrics(), "attacked"), expected);
  EXPECT_EQ(foreign.bursts(), 0U) << "the foreign participant received observations";
  EXPECT_FALSE(foreign.wait_for_services(std::chrono::milliseconds(0)));
  const auto no_rejections = [](const auto& counts) {
    for (const auto& [topic, count] : counts) EXPECT_EQ(count, 0U) << topic;
  };
  no_rejections(system.fleet().get_state().rejected_samples());
  no_rejections(system.satellite().get_state().rejected_samples());
  no_rejections(system.metrics().get_state().rejected_samples());
  for (const auto& station : system.stations())
    no_rejections(station.get_state().rejected_samples());
}

// The default embedded system uses shared memory only: a participant over UDP on the same
// domain never discovers it, while one on its transport does.
TEST(EmbeddedDefault, IsNotReachableOverTheNetwork) {
  const auto cfg = couav::test::small_run_config(5);
  const std::uint32_t domain = fresh_domain();
  EmbeddedSystem system(cfg, options(domain, "greedy"));
  tp::Participant local(domain, couav::cli::embedded_participant_profile(),
                        tp::default_profiles_file(), "local");
  tp::Participant remote(domain, std::string(tp::profiles::kParticipantUdp),
                         tp::default_profiles_file(), "remote");
  tp::Reader<couav::msg::EpisodeMetrics> local_reader(local, tp::topics::kEpisodeMetrics,
                                                      tp::profiles::kMetrics);
  tp::Reader<couav::msg::EpisodeMetrics> remote_reader(remote, tp::topics::kEpisodeMetrics,
                                                       tp::profiles::kMetrics);
  system.run(start_request("isolated", "greedy", 0, 2, cfg.seed));
  std::vector<couav::msg::EpisodeMetrics> got;
  ASSERT_TRUE(local_reader.wait_take(got, 2, std::chrono::seconds(30)));
  EXPECT_EQ(remote_reader.matched(), 0);
  EXPECT_FALSE(remote_reader.take().has_value());
}

// One `couav ctl` call with --tls (the keystore) and `extra`: its exit code and output.
struct CtlResult {
  int code = 0;
  std::string out, err;
};
CtlResult ctl(const std::string& target, const std::vector<std::string>& extra,
              const std::string& tls) {
  std::vector<std::string> words = {"ctl", "--target", target};
  if (!tls.empty()) words.insert(words.end(), {"--tls", tls});
  words.insert(words.end(), extra.begin(), extra.end());
  const std::vector<std::string_view> args(words.begin(), words.end());
  std::ostringstream out, err;
  const int code = couav::cli::ctl_main(args, out, err);
  return {code, out.str(), err.str()};
}

TEST(ControlTls, EveryVerbOfCtlWorksWithTheClientIdentityAndNoneWithoutIt) {
  const auto cfg = couav::test::small_run_config(5);
  const couav::test::TempDir data;
  EmbeddedOptions o = options(fresh_domain(), "couav-pro");
  o.tls = keystore();  // mutual TLS only: DDS Security is the other tests'
  o.station_data_dir = data.path().string();
  o.collector_data_dir = data.path().string();
  EmbeddedSystem system(cfg, o);
  const std::string fleet = system.fleet().target();
  const std::string link = system.satellite().target();
  const std::string station = system.stations()[0].target();
  const std::string metrics = system.metrics().target();
  struct Call {
    const std::string& target;
    std::vector<std::string> args;  // the verb first
    std::string expect;             // in the output
  };
  const std::vector<Call> calls = {
      {fleet, {"health"}, "SERVING"},
      {fleet, {"state"}, "STATE_ACTIVE"},
      {link, {"impairments"}, "geo"},
      {link, {"impair", "--field", "uplink_latency_s=0.5"}, ""},
      {link, {"reset-impairments"}, ""},
      {link, {"link-stats"}, ""},
      {fleet,
       {"start", "--method", "couav-pro", "--episodes", "1", "--eval-episodes", "1", "--run-id",
        "tls", "--seed", "5"},
       "tls"},
      {fleet, {"wait", "--quiet"}, "RUN_STATE_DONE"},
      {fleet, {"status"}, "RUN_STATE_DONE"},
      {fleet, {"stop", "--run-id", "tls"}, "tls"},
      {station, {"station-status"}, ""},
      {station, {"mode", "eval"}, "PHASE_EVAL"},
      {station, {"mode", "train"}, "couav-pro"},  // PHASE_TRAIN is proto3's default: not printed
      {station, {"checkpoint", "model.pt"}, "model.pt"},
      {station, {"restore", "model.pt"}, ""},
      {metrics, {"runs"}, "tls"},
      {metrics, {"count", "--run-id", "tls"}, ""},
      {metrics, {"query", "--run-id", "tls"}, "tls"},
      {metrics, {"export", "tls.csv", "--run-id", "tls"}, "tls.csv"},
      {link, {"deactivate"}, "STATE_INACTIVE"},
      {link, {"activate"}, "STATE_ACTIVE"},
      {link, {"deactivate"}, "STATE_INACTIVE"},
      {link, {"cleanup"}, "STATE_UNCONFIGURED"},
      {link, {"configure"}, "STATE_ACTIVE"},
      {link, {"shutdown"}, "STATE_FINALIZED"},
  };
  std::set<std::string> verbs;
  for (const auto& call : calls) {
    // Refused first (the service is still in the state the next call expects): in plaintext,
    // and with an identity of the same CA that is not the operator's.
    const CtlResult plaintext = ctl(call.target, call.args, "");
    EXPECT_EQ(plaintext.code, 1) << call.args[0] << ": " << plaintext.out;
    std::vector<std::string> as_station = {"--identity", "station_agent_1"};
    as_station.insert(as_station.end(), call.args.begin(), call.args.end());
    const CtlResult denied = ctl(call.target, as_station, keystore());
    EXPECT_EQ(denied.code, 1) << call.args[0] << ": " << denied.out;
    EXPECT_NE(denied.err.find("'station_agent_1' may not call"), std::string::npos)
        << call.args[0] << ": " << denied.err;

    const CtlResult r = ctl(call.target, call.args, keystore());
    EXPECT_EQ(r.code, 0) << call.args[0] << ": " << r.err;
    EXPECT_NE(r.out.find(call.expect), std::string::npos) << call.args[0] << ": " << r.out;
    verbs.insert(call.args[0]);
  }
  EXPECT_EQ(verbs.size(), 23U) << "every verb of couav ctl";
}

// A node that serve() makes: the first asks to be made anew, as after a stalled handshake
// (ManagedNode's watchdog, with its stalled_peers faked); the next ones never do.
class RestartingNode final : public couav::service::ManagedNode {
 public:
  RestartingNode(std::uint32_t domain, const std::string& grpc, bool stall)
      : ManagedNode("satellite_link", "test",
                    {domain, grpc, "", "", "", /*insecure=*/true,
                     stall ? std::chrono::milliseconds(100) : std::chrono::milliseconds(0)}) {
    start_serving({});
  }
  ~RestartingNode() override { stop(); }

 protected:
  [[nodiscard]] bool peers_missing() const override { return true; }
  std::vector<std::string> stalled_peers(std::chrono::milliseconds /*age*/) override {
    return {"01.0f.00.00.00.00.00.00.00.00.00.00"};
  }
};

// How a service in its own process gets past the Fast DDS 2.9.1 handshake stall
// (docs/SECURITY.md): the node is stopped and made again, on the same gRPC port, configured
// and activated as the first was, and it then runs until shut down.
TEST(ServeLoop, AServiceThatAsksToBeMadeAnewIsMadeAgainOnItsPortAndConfigured) {
  const std::uint32_t domain = fresh_domain();
  std::atomic<int> made{0};
  std::atomic<int> first_port{0};
  std::vector<std::string> binds;  // what each node was asked to bind
  const auto make = [&](const std::string& grpc) {
    binds.push_back(grpc);
    auto node = std::make_unique<RestartingNode>(domain, grpc, made == 0);
    if (made++ == 0) first_port = node->grpc_port();
    return node;
  };
  couav::cli::ServiceOptions o;
  o.grpc = "0.0.0.0:0";  // as in a container: the restarted node must bind every interface too
  std::ostringstream out;
  std::thread service([&] { couav::cli::serve(make, o, "satellite_link", out); });
  for (int i = 0; i < 300 && made < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the watchdog's second
  }
  ASSERT_EQ(made, 2);
  const couav::cli::ControlClient again("127.0.0.1:" + std::to_string(first_port));
  again.wait_until_serving(std::chrono::seconds(10));
  for (int i = 0; i < 100 && again.get_state().state() != couav::control::STATE_ACTIVE; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // polling an RPC
  }
  EXPECT_EQ(again.get_state().state(), couav::control::STATE_ACTIVE);
  again.change_state(couav::control::TRANSITION_SHUTDOWN);
  service.join();
  EXPECT_EQ(made, 2);
  EXPECT_EQ(binds,
            (std::vector<std::string>{"0.0.0.0:0", "0.0.0.0:" + std::to_string(first_port)}));
  const std::string printed = out.str();
  EXPECT_NE(printed.find("satellite_link: gRPC on port " + std::to_string(first_port)),
            std::string::npos)
      << printed;
  EXPECT_NE(printed.find("satellite_link: started again with a new participant (1)"),
            std::string::npos)
      << printed;
  EXPECT_NE(printed.find("satellite_link: stopped"), std::string::npos) << printed;
}

}  // namespace
