// The embedded system with DDS Security, and the embedded default's isolation (docs/SECURITY.md):
// a secured run gives exactly the rounds of an unsecured one; a participant without the
// keystore's identity, hammering every topic during a secured run, reaches no service and
// changes nothing; the default embedded system cannot be reached over the network at all.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "couav/cli/embedded.hpp"
#include "couav/cli/experiment.hpp"
#include "couav/security/keystore.hpp"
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

}  // namespace
