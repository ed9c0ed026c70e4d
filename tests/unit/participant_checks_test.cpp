// Checked starts (couav/fleet_sim/participant_checks.hpp): what a participant announced against
// the run's method and fleet_sim's configuration, and what a malformed announcement is.
#include "couav/fleet_sim/participant_checks.hpp"

#include <gtest/gtest.h>

#include <string>

#include "couav/config/loader.hpp"
#include "couav/service/managed_node.hpp"

namespace {

using couav::fleet_sim::disagreement;
using couav::fleet_sim::participant_info_problem;
using couav::service::announcement_of;
using couav::service::State;

couav::config::Config run_config() {
  couav::config::Config cfg;
  cfg.seed = 3;
  cfg.world.num_tasks = 40;
  return cfg;
}

couav::msg::ParticipantInfo station(const couav::config::Config& cfg,
                                    const std::string& method = "masac",
                                    State state = State::kActive) {
  return announcement_of("station_agent/2", "station_agent", state, method, cfg);
}

TEST(ParticipantChecks, AStationOfTheRunsMethodAndConfigurationAgrees) {
  const auto cfg = run_config();
  EXPECT_EQ(participant_info_problem(station(cfg)), "");
  EXPECT_EQ(disagreement(station(cfg), "masac", cfg), "");
  const auto link = announcement_of("satellite_link", "satellite_link", State::kActive, "", cfg);
  EXPECT_EQ(disagreement(link, "masac", cfg), "");
}

TEST(ParticipantChecks, AnotherMethodIsNamed) {
  const auto cfg = run_config();
  const std::string why = disagreement(station(cfg, "dqn"), "masac", cfg);
  EXPECT_NE(why.find("station_agent/2 runs method 'dqn', the run's is 'masac'"), std::string::npos)
      << why;
}

TEST(ParticipantChecks, TheFirstDifferingKeyIsNamedWithBothValues) {
  const auto cfg = run_config();
  auto other = cfg;
  other.world.area_m = 2000.0;
  other.rl.batch_size = 32;  // later in schema order: not the one named
  const std::string why = disagreement(station(other), "masac", cfg);
  EXPECT_NE(why.find("station_agent/2's configuration differs from fleet_sim's at world.area_m: "
                     "2000.0 (fleet_sim: 1500.0)"),
            std::string::npos)
      << why;
}

TEST(ParticipantChecks, AnotherSeedIsNamedWithTheRunsSeed) {
  const auto cfg = run_config();
  auto other = cfg;
  other.seed = 1;
  const std::string why = disagreement(station(other), "masac", cfg);
  EXPECT_NE(why.find("station_agent/2 is configured with seed 1, the run's seed is 3"),
            std::string::npos)
      << why;
}

TEST(ParticipantChecks, AParticipantThatIsNotActiveIsNamedWithItsState) {
  const auto cfg = run_config();
  EXPECT_EQ(disagreement(station(cfg, "masac", State::kInactive), "masac", cfg),
            "station_agent/2 is inactive");
}

TEST(ParticipantChecks, AConfigurationOfAnotherSchemaIsNamedAsAnotherVersion) {
  const auto cfg = run_config();
  auto info = station(cfg);
  info.config_fingerprint(1);
  info.config()[1].key("world.renamed_key");
  EXPECT_NE(disagreement(info, "masac", cfg).find("another couav version"), std::string::npos);
  info = station(cfg);
  info.config().pop_back();
  info.config_fingerprint(1);
  EXPECT_NE(disagreement(info, "masac", cfg).find("keys, fleet_sim's"), std::string::npos);
}

// A value longer than an announcement carries (forty outage windows) goes as its hash: the
// announcement stays well-formed and agrees, and another list of windows is told apart.
TEST(ParticipantChecks, AValueTooLongToCarryIsComparedByItsHash) {
  auto cfg = run_config();
  std::string windows = "satellite.uplink_outages=[";
  for (int w = 0; w < 40; ++w) {
    windows += (w == 0 ? "[" : ", [") + std::to_string(100 * w) + ", " +
               std::to_string(100 * w + 50) + "]";
  }
  couav::config::apply_override(cfg, windows + "]");
  const auto info = station(cfg);
  EXPECT_EQ(participant_info_problem(info), "");
  EXPECT_EQ(disagreement(info, "masac", cfg), "");
  auto other = cfg;
  couav::config::apply_override(other, windows + ", [9000, 9001]]");
  const std::string why = disagreement(station(other), "masac", cfg);
  EXPECT_NE(why.find("differs from fleet_sim's at satellite.uplink_outages: fnv1a64:"),
            std::string::npos)
      << why;
}

TEST(ParticipantChecks, MalformedAnnouncementsAreNamedByField) {
  const auto cfg = run_config();
  auto info = station(cfg);
  info.participant("");
  EXPECT_EQ(participant_info_problem(info), "participant_info.participant: empty");
  info = station(cfg);
  info.role("station agent");
  EXPECT_NE(participant_info_problem(info).find("participant_info.role"), std::string::npos);
  info = station(cfg);
  info.state(9);
  EXPECT_NE(participant_info_problem(info).find("participant_info.state: 9"), std::string::npos);
  info = station(cfg);
  info.config().clear();
  EXPECT_NE(participant_info_problem(info).find("participant_info.config: empty"),
            std::string::npos);
  info = station(cfg);
  info.config()[4].value(std::string(300, 'x'));
  EXPECT_NE(participant_info_problem(info).find("participant_info.config[4].value: 300 bytes"),
            std::string::npos);
  info = station(cfg);
  info.config()[0].key("se\ned");
  EXPECT_NE(participant_info_problem(info).find("participant_info.config[0].key"),
            std::string::npos);
  // An unconfigured participant carries no configuration, and that is well-formed.
  EXPECT_EQ(participant_info_problem(station(cfg, "masac", State::kUnconfigured)), "");
}

}  // namespace
