// Tests of the configuration loader: defaults (Table I), YAML overlay, every error kind with its
// file:line and key, --set overrides, cross-field validation, and the dump round trip.
#include "couav/config/config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "couav/config/loader.hpp"

namespace couav::config {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The message of the ConfigError `action` throws; a test failure if it throws none.
std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return "<no error>";
}

std::string load_error(const std::string& yaml, const std::string& name = "my.yaml") {
  return error_of([&] { (void)load_config_string(yaml, name); });
}

std::string override_error(const std::string& assignment) {
  Config config;
  return error_of([&] { apply_override(config, assignment); });
}

std::string validate_error(const Config& config) {
  return error_of([&] { validate(config); });
}

// Field-by-field equality, written out independently of the schema so that a key missing from
// the schema or bound to the wrong member shows up here.
void expect_same(const Config& a, const Config& b) {
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.world.area_m, b.world.area_m);
  EXPECT_EQ(a.world.num_stations, b.world.num_stations);
  EXPECT_EQ(a.world.uavs_per_station, b.world.uavs_per_station);
  EXPECT_EQ(a.world.num_tasks, b.world.num_tasks);
  EXPECT_EQ(a.world.z_min_m, b.world.z_min_m);
  EXPECT_EQ(a.world.z_max_m, b.world.z_max_m);
  EXPECT_EQ(a.world.dt_s, b.world.dt_s);
  EXPECT_EQ(a.world.max_steps, b.world.max_steps);
  EXPECT_EQ(a.world.density, b.world.density);
  EXPECT_EQ(a.world.clustered_share, b.world.clustered_share);
  EXPECT_EQ(a.world.clusters_min, b.world.clusters_min);
  EXPECT_EQ(a.world.clusters_max, b.world.clusters_max);
  EXPECT_EQ(a.world.cluster_sigma_m, b.world.cluster_sigma_m);

  EXPECT_EQ(a.comm.bandwidth_u2g_hz, b.comm.bandwidth_u2g_hz);
  EXPECT_EQ(a.comm.bandwidth_u2u_hz, b.comm.bandwidth_u2u_hz);
  EXPECT_EQ(a.comm.noise_power_dbm, b.comm.noise_power_dbm);
  EXPECT_EQ(a.comm.tx_power_w, b.comm.tx_power_w);
  EXPECT_EQ(a.comm.carrier_u2g_hz, b.comm.carrier_u2g_hz);
  EXPECT_EQ(a.comm.carrier_u2u_hz, b.comm.carrier_u2u_hz);
  EXPECT_EQ(a.comm.los_a, b.comm.los_a);
  EXPECT_EQ(a.comm.los_b, b.comm.los_b);
  EXPECT_EQ(a.comm.los_excess_loss_db, b.comm.los_excess_loss_db);
  EXPECT_EQ(a.comm.nlos_excess_loss_db, b.comm.nlos_excess_loss_db);
  EXPECT_EQ(a.comm.antenna_gain_tx, b.comm.antenna_gain_tx);
  EXPECT_EQ(a.comm.antenna_gain_rx, b.comm.antenna_gain_rx);
  EXPECT_EQ(a.comm.u2u_min_rate_bps, b.comm.u2u_min_rate_bps);

  EXPECT_EQ(a.compute.capacity_min_cycles_per_s, b.compute.capacity_min_cycles_per_s);
  EXPECT_EQ(a.compute.capacity_max_cycles_per_s, b.compute.capacity_max_cycles_per_s);
  EXPECT_EQ(a.compute.flops_per_cycle, b.compute.flops_per_cycle);
  EXPECT_EQ(a.compute.overhead_s, b.compute.overhead_s);
  EXPECT_EQ(a.compute.flops_per_byte, b.compute.flops_per_byte);
  EXPECT_EQ(a.compute.compute_power_w, b.compute.compute_power_w);
  EXPECT_EQ(a.compute.max_onboard_fraction, b.compute.max_onboard_fraction);

  EXPECT_EQ(a.uav.mass_kg, b.uav.mass_kg);
  EXPECT_EQ(a.uav.rotors, b.uav.rotors);
  EXPECT_EQ(a.uav.rotor_radius_m, b.uav.rotor_radius_m);
  EXPECT_EQ(a.uav.air_density, b.uav.air_density);
  EXPECT_EQ(a.uav.rotor_solidity, b.uav.rotor_solidity);
  EXPECT_EQ(a.uav.thrust_coefficient, b.uav.thrust_coefficient);
  EXPECT_EQ(a.uav.profile_drag_coefficient, b.uav.profile_drag_coefficient);
  EXPECT_EQ(a.uav.induced_power_correction, b.uav.induced_power_correction);
  EXPECT_EQ(a.uav.flat_plate_area_parallel_m2, b.uav.flat_plate_area_parallel_m2);
  EXPECT_EQ(a.uav.flat_plate_area_perpendicular_m2, b.uav.flat_plate_area_perpendicular_m2);
  EXPECT_EQ(a.uav.cruise_speed_mps, b.uav.cruise_speed_mps);
  EXPECT_EQ(a.uav.cruise_low_speed_mps, b.uav.cruise_low_speed_mps);
  EXPECT_EQ(a.uav.vertical_speed_mps, b.uav.vertical_speed_mps);
  EXPECT_EQ(a.uav.battery_flight_j, b.uav.battery_flight_j);
  EXPECT_EQ(a.uav.battery_process_j, b.uav.battery_process_j);
  EXPECT_EQ(a.uav.storage_bytes, b.uav.storage_bytes);

  EXPECT_EQ(a.tasks.size_min_bytes, b.tasks.size_min_bytes);
  EXPECT_EQ(a.tasks.size_max_bytes, b.tasks.size_max_bytes);
  EXPECT_EQ(a.tasks.priority, b.tasks.priority);
  EXPECT_EQ(a.tasks.mix, b.tasks.mix);
  EXPECT_EQ(a.tasks.video_bytes_per_s, b.tasks.video_bytes_per_s);

  EXPECT_EQ(a.reward.mu, b.reward.mu);
  EXPECT_EQ(a.reward.omega, b.reward.omega);
  EXPECT_EQ(a.reward.epsilon, b.reward.epsilon);
  EXPECT_EQ(a.reward.phi, b.reward.phi);

  EXPECT_EQ(a.objective.alpha, b.objective.alpha);
  EXPECT_EQ(a.objective.beta, b.objective.beta);
  EXPECT_EQ(a.objective.value_exponent, b.objective.value_exponent);
  EXPECT_EQ(a.sharing.sync_interval_steps, b.sharing.sync_interval_steps);
  EXPECT_EQ(a.sharing.decay_lambda, b.sharing.decay_lambda);
  EXPECT_EQ(a.sharing.model_sync_every, b.sharing.model_sync_every);
  EXPECT_EQ(a.sharing.claim_avoid_belief, b.sharing.claim_avoid_belief);
  EXPECT_EQ(a.sharing.critic_extras, b.sharing.critic_extras);
  EXPECT_EQ(a.rl.hidden_units, b.rl.hidden_units);
  EXPECT_EQ(a.rl.actor_lr, b.rl.actor_lr);
  EXPECT_EQ(a.rl.critic_lr, b.rl.critic_lr);
  EXPECT_EQ(a.rl.alpha_lr, b.rl.alpha_lr);
  EXPECT_EQ(a.rl.tau, b.rl.tau);
  EXPECT_EQ(a.rl.gamma, b.rl.gamma);
  EXPECT_EQ(a.rl.batch_size, b.rl.batch_size);
  EXPECT_EQ(a.rl.replay_capacity, b.rl.replay_capacity);
  EXPECT_EQ(a.rl.warmup_transitions, b.rl.warmup_transitions);
  EXPECT_EQ(a.rl.updates_per_decision, b.rl.updates_per_decision);
  EXPECT_EQ(a.rl.initial_alpha, b.rl.initial_alpha);
  EXPECT_EQ(a.rl.target_entropy_ratio, b.rl.target_entropy_ratio);
  EXPECT_EQ(a.rl.candidates, b.rl.candidates);
  EXPECT_EQ(a.rl.dqn_lr, b.rl.dqn_lr);
  EXPECT_EQ(a.rl.dqn_epsilon_start, b.rl.dqn_epsilon_start);
  EXPECT_EQ(a.rl.dqn_epsilon_end, b.rl.dqn_epsilon_end);
  EXPECT_EQ(a.rl.dqn_epsilon_decay_decisions, b.rl.dqn_epsilon_decay_decisions);
  EXPECT_EQ(a.rl.episodes, b.rl.episodes);
  EXPECT_EQ(a.rl.threads, b.rl.threads);
  EXPECT_EQ(a.rl.network, b.rl.network);
  EXPECT_EQ(a.rl.feature_scale, b.rl.feature_scale);
  EXPECT_EQ(a.planners.ga_population, b.planners.ga_population);
  EXPECT_EQ(a.planners.ga_generations, b.planners.ga_generations);
  EXPECT_EQ(a.planners.ga_crossover_rate, b.planners.ga_crossover_rate);
  EXPECT_EQ(a.planners.ga_mutation_rate, b.planners.ga_mutation_rate);
  EXPECT_EQ(a.planners.ga_tournament_size, b.planners.ga_tournament_size);
  EXPECT_EQ(a.planners.ga_elites, b.planners.ga_elites);
  EXPECT_EQ(a.planners.heuristic_iterations, b.planners.heuristic_iterations);
  EXPECT_EQ(a.planners.heuristic_time_limit_s, b.planners.heuristic_time_limit_s);
  EXPECT_EQ(a.planners.heuristic_destroy_min_fraction, b.planners.heuristic_destroy_min_fraction);
  EXPECT_EQ(a.planners.heuristic_destroy_max_fraction, b.planners.heuristic_destroy_max_fraction);
  EXPECT_EQ(a.planners.milp_time_limit_s, b.planners.milp_time_limit_s);
  EXPECT_EQ(a.planners.milp_max_tasks, b.planners.milp_max_tasks);
  EXPECT_EQ(a.satellite.profile, b.satellite.profile);
  EXPECT_EQ(a.satellite.mode, b.satellite.mode);
  EXPECT_EQ(a.satellite.seed_stream, b.satellite.seed_stream);
  for (const auto part : {&SatelliteParams::uplink, &SatelliteParams::downlink}) {
    const SatelliteDirectionParams& x = a.satellite.*part;
    const SatelliteDirectionParams& y = b.satellite.*part;
    SCOPED_TRACE(part == &SatelliteParams::uplink ? "satellite uplink" : "satellite downlink");
    EXPECT_EQ(x.latency_s, y.latency_s);
    EXPECT_EQ(x.jitter_s, y.jitter_s);
    EXPECT_EQ(x.loss_model, y.loss_model);
    EXPECT_EQ(x.loss_probability, y.loss_probability);
    EXPECT_EQ(x.ge_p_good_to_bad, y.ge_p_good_to_bad);
    EXPECT_EQ(x.ge_p_bad_to_good, y.ge_p_bad_to_good);
    EXPECT_EQ(x.ge_loss_good, y.ge_loss_good);
    EXPECT_EQ(x.ge_loss_bad, y.ge_loss_bad);
    EXPECT_EQ(x.bandwidth_bps, y.bandwidth_bps);
    EXPECT_EQ(x.cost_per_byte, y.cost_per_byte);
    EXPECT_EQ(x.cost_per_message, y.cost_per_message);
    EXPECT_EQ(x.outages, y.outages);
  }
}

// Keys in the schema, counted through keys_markdown_table (two header lines).
std::size_t schema_key_count() {
  const std::string table = couav::config::keys_markdown_table();
  return static_cast<std::size_t>(std::count(table.begin(), table.end(), '\n')) - 2;
}

// A valid Config in which every field (but num_stations, fixed at 4) differs from its default,
// with values that are awkward to print (0.1 + 0.2, 1/3, the smallest denormal, 2^64 - 59).
Config non_default_config() {
  Config c;
  c.seed = 18446744073709551557ULL;
  c.world.area_m = 1234.5;
  c.world.uavs_per_station = 7;
  c.world.num_tasks = 170;
  c.world.z_min_m = 42.25;
  c.world.z_max_m = 117.75;
  c.world.dt_s = 2.5;
  c.world.max_steps = 321;
  c.world.wall_clock_speedup = 250.0;
  c.world.density = Density::kClustered;
  c.world.clustered_share = 0.125;
  c.world.clusters_min = 2;
  c.world.clusters_max = 9;
  c.world.cluster_sigma_m = 77.7;

  c.comm.bandwidth_u2g_hz = 12.5e6;
  c.comm.bandwidth_u2u_hz = 33e6;
  c.comm.noise_power_dbm = -97.5;
  c.comm.tx_power_w = 0.1 + 0.2;
  c.comm.carrier_u2g_hz = 2.4e9;
  c.comm.carrier_u2u_hz = 5.2e9;
  c.comm.los_a = 12.08;
  c.comm.los_b = 0.11;
  c.comm.los_excess_loss_db = 1.6;
  c.comm.nlos_excess_loss_db = 23.0;
  c.comm.antenna_gain_tx = 1.5;
  c.comm.antenna_gain_rx = 2.5;
  c.comm.u2u_min_rate_bps = 123456789.125;

  c.compute.capacity_min_cycles_per_s = 11e9;
  c.compute.capacity_max_cycles_per_s = 19e9;
  c.compute.flops_per_cycle = 8.0;
  c.compute.overhead_s = 0.25;
  c.compute.flops_per_byte = {2.5e5, 7.5e4, 333.3};
  c.compute.compute_power_w = 7.2;
  c.compute.max_onboard_fraction = 0.75;

  c.uav.mass_kg = 1.7;
  c.uav.rotors = 6;
  c.uav.rotor_radius_m = 0.15;
  c.uav.air_density = 1.112;
  c.uav.rotor_solidity = 0.07;
  c.uav.thrust_coefficient = 0.0041;
  c.uav.profile_drag_coefficient = 0.015;
  c.uav.induced_power_correction = 0.13;
  c.uav.flat_plate_area_parallel_m2 = 0.02;
  c.uav.flat_plate_area_perpendicular_m2 = 0.04;
  c.uav.cruise_speed_mps = 15.0;
  c.uav.cruise_low_speed_mps = 4.0;
  c.uav.vertical_speed_mps = 2.5;
  c.uav.battery_flight_j = 123456.789;
  c.uav.battery_process_j = 9876.5;
  c.uav.storage_bytes = 2.5e9;

  c.tasks.size_min_bytes = {101e6, 301e6, 2e6};
  c.tasks.size_max_bytes = {199e6, 499e6, 9e6};
  c.tasks.priority = {5.0, 2.5, 1.0 / 3};
  c.tasks.mix = {0.5, 0.3, 0.2};
  c.tasks.video_bytes_per_s = 1e7 / 3;

  c.reward.mu = 2.0;
  c.reward.omega = 1.5;
  c.reward.epsilon = std::numeric_limits<double>::denorm_min();
  c.reward.phi = 0.7;

  c.objective.alpha = 3e-6;
  c.objective.beta = 7e-7;
  c.objective.value_exponent = 1.25;

  c.sharing.sync_interval_steps = 7;
  c.sharing.decay_lambda = 0.035;
  c.sharing.model_sync_every = 3;
  c.sharing.claim_avoid_belief = 0.25;
  c.sharing.critic_extras = 0;

  c.rl.hidden_units = 96;
  c.rl.actor_lr = 3e-4;
  c.rl.critic_lr = 2e-4;
  c.rl.alpha_lr = 5e-4;
  c.rl.tau = 0.01;
  c.rl.gamma = 0.95;
  c.rl.batch_size = 32;
  c.rl.replay_capacity = 5000;
  c.rl.warmup_transitions = 128;
  c.rl.updates_per_decision = 2;
  c.rl.initial_alpha = 0.3;
  c.rl.target_entropy_ratio = 0.7;
  c.rl.candidates = 9;
  c.rl.dqn_lr = 4e-4;
  c.rl.dqn_epsilon_start = 0.9;
  c.rl.dqn_epsilon_end = 0.02;
  c.rl.dqn_epsilon_decay_decisions = 777;
  c.rl.episodes = 12;
  c.rl.threads = 2;
  c.rl.network = couav::config::Network::kSlots;
  c.rl.feature_scale = couav::config::FeatureScale::kPhysical;
  c.planners.ga_population = 60;
  c.planners.ga_generations = 77;
  c.planners.ga_crossover_rate = 0.8;
  c.planners.ga_mutation_rate = 0.25;
  c.planners.ga_tournament_size = 4;
  c.planners.ga_elites = 3;
  c.planners.heuristic_iterations = 123;
  c.planners.heuristic_time_limit_s = 0.5;
  c.planners.heuristic_destroy_min_fraction = 0.15;
  c.planners.heuristic_destroy_max_fraction = 0.45;
  c.planners.milp_time_limit_s = 12.5;
  c.planners.milp_max_tasks = 11;

  c.satellite.profile = SatelliteProfile::kLeo;
  c.satellite.mode = LinkMode::kWallClock;
  c.satellite.seed_stream = 424242;
  SatelliteDirectionParams& up = c.satellite.uplink;
  up.latency_s = 0.0;  // an explicit 0 differs from "profile"
  up.jitter_s = 0.004;
  up.loss_model = LossModel::kRandom;
  up.loss_probability = 0.1 + 0.2 - 0.3;  // 5.551115123125783e-17
  up.ge_p_good_to_bad = 0.003;
  up.ge_p_bad_to_good = 0.4;
  up.ge_loss_good = 0.001;
  up.ge_loss_bad = 0.9;
  up.bandwidth_bps = 2.5e7;
  up.cost_per_byte = 1.0 / 3 * 1e-8;
  up.cost_per_message = 0.02;
  up.outages = {{100.0, 120.5}, {300.25, 310.0}};
  SatelliteDirectionParams& down = c.satellite.downlink;
  down.latency_s = 0.011;
  down.jitter_s = 0.0;
  down.loss_model = LossModel::kGilbertElliott;
  down.loss_probability = 1.0;
  down.ge_p_good_to_bad = 0.0;
  down.ge_p_bad_to_good = 1.0;
  down.ge_loss_good = 0.0;
  down.ge_loss_bad = 0.5;
  down.bandwidth_bps = 0.0;
  down.cost_per_byte = 0.0;
  down.cost_per_message = 1e9;
  down.outages = {{0.0, 1e9}};
  return c;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// "section.key=value" for every key line of a dump (value without its comment).
std::vector<std::string> assignments_of_dump(const std::string& dump) {
  std::vector<std::string> out;
  std::string section;
  for (const std::string& line : lines_of(dump)) {
    if (line.empty() || line[0] == '#') continue;
    const std::string body = line.substr(0, line.find("  #"));
    const auto colon = body.find(':');
    const bool indented = body.starts_with("  ");
    const std::string key = body.substr(indented ? 2 : 0, colon - (indented ? 2 : 0));
    std::string value = body.substr(colon + 1);
    value = value.substr(value.find_first_not_of(' ') == std::string::npos
                             ? value.size()
                             : value.find_first_not_of(' '));
    while (!value.empty() && value.back() == ' ') value.pop_back();
    if (!indented && value.empty()) {
      section = key;
      continue;
    }
    out.push_back((indented ? section + "." : std::string{}) + key + "=" + value);
  }
  return out;
}

std::filesystem::path default_yaml_path() {
  return std::filesystem::path(__FILE__).parent_path() / "../../config/default.yaml";
}

std::filesystem::path configuration_doc_path() {
  return std::filesystem::path(__FILE__).parent_path() / "../../docs/CONFIGURATION.md";
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---------------------------------------------------------------------------------------------
// Defaults

// Found by the config_loader fuzz target: yaml-cpp 0.7 never returned from a document whose
// first token is ',' (a Configure RPC's text held its thread and grew its memory). Refused first.
TEST(ConfigLoader, ADocumentBeginningWithACommaIsRefusedNotParsed) {
  for (const char* text : {",", ", a", "# a comment\n  ,,", "world:\n  num_tasks: 40\n---\n,"}) {
    try {
      (void)load_config_string(text, "rpc");
      ADD_FAILURE() << text << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr("cannot begin with ','")) << text;
    }
  }
  EXPECT_NO_THROW((void)load_config_string("world: {num_tasks: 40, uavs_per_station: 2}", "x"));
}

TEST(ConfigDefaults, MatchTableOne) {
  const Config c;
  EXPECT_EQ(c.world.num_stations, 4);
  EXPECT_EQ(c.world.uavs_per_station, 4);
  EXPECT_EQ(c.world.num_stations * c.world.uavs_per_station, 16);  // 16 UAVs
  EXPECT_EQ(c.world.num_tasks, 110);
  EXPECT_EQ(c.world.area_m, 1500.0);
  EXPECT_EQ(c.world.z_min_m, 50.0);
  EXPECT_EQ(c.world.z_max_m, 100.0);
  EXPECT_EQ(c.comm.bandwidth_u2g_hz, 10e6);
  EXPECT_EQ(c.comm.bandwidth_u2u_hz, 40e6);
  EXPECT_EQ(c.comm.noise_power_dbm, -100.0);
  EXPECT_EQ(c.comm.tx_power_w, 5.0);
  EXPECT_EQ(c.compute.capacity_min_cycles_per_s, 10e9);
  EXPECT_EQ(c.compute.capacity_max_cycles_per_s, 20e9);
}

TEST(ConfigDefaults, TaskSizesFollowSectionVIA) {
  const TaskParams t;
  EXPECT_EQ(t.size_min_bytes, (std::array<double, 3>{100e6, 300e6, 1e6}));
  EXPECT_EQ(t.size_max_bytes, (std::array<double, 3>{200e6, 500e6, 10e6}));
  EXPECT_GT(t.priority[0], t.priority[1]);
  EXPECT_GT(t.priority[1], t.priority[2]);
}

TEST(ConfigDefaults, LiteratureValues) {
  const Config c;
  EXPECT_EQ(c.comm.los_a, 9.61);
  EXPECT_EQ(c.comm.los_b, 0.16);
  EXPECT_EQ(c.comm.los_excess_loss_db, 1.0);
  EXPECT_EQ(c.comm.nlos_excess_loss_db, 20.0);
  EXPECT_EQ(c.uav.rotor_solidity, 0.05);
  EXPECT_EQ(c.uav.profile_drag_coefficient, 0.012);
  EXPECT_EQ(c.uav.induced_power_correction, 0.1);
  EXPECT_EQ(c.uav.air_density, 1.225);
  EXPECT_EQ(c.compute.compute_power_w, 6.4);
  EXPECT_EQ(c.compute.flops_per_cycle, 4.0);
}

TEST(ConfigDefaults, DefaultsAreValid) { EXPECT_NO_THROW(validate(Config{})); }

TEST(ConfigDefaults, EmptyOrCommentOnlyTextGivesDefaults) {
  expect_same(load_config_string("", "empty.yaml"), Config{});
  expect_same(load_config_string("# nothing here\n", "comment.yaml"), Config{});
  expect_same(load_config_string("world:\ncomm:\n", "empty-sections.yaml"), Config{});
}

// ---------------------------------------------------------------------------------------------
// Loading

TEST(ConfigLoad, OverlaysOnlyTheGivenKeys) {
  const Config c = load_config_string(
      "seed: 42\n"
      "world:\n"
      "  num_tasks: 150\n"
      "  density: uniform\n"
      "tasks:\n"
      "  priority: [4, 2, 1]\n"
      "  mix:\n"
      "    - 0.5\n"
      "    - 0.25\n"
      "    - 0.25\n",
      "overlay.yaml");
  Config expected;
  expected.seed = 42;
  expected.world.num_tasks = 150;
  expected.world.density = Density::kUniform;
  expected.tasks.priority = {4.0, 2.0, 1.0};
  expected.tasks.mix = {0.5, 0.25, 0.25};
  expect_same(c, expected);
}

TEST(ConfigLoad, AcceptsNumberSpellings) {
  const Config c = load_config_string(
      "comm:\n  bandwidth_u2g_hz: 20e6\n  bandwidth_u2u_hz: 3.5E+7\n  tx_power_w: +2\n"
      "world:\n  area_m: 1500\n",
      "spellings.yaml");
  EXPECT_EQ(c.comm.bandwidth_u2g_hz, 20e6);
  EXPECT_EQ(c.comm.bandwidth_u2u_hz, 35e6);
  EXPECT_EQ(c.comm.tx_power_w, 2.0);
  EXPECT_EQ(c.world.area_m, 1500.0);
}

TEST(ConfigLoad, SeedTakesTheFullUint64Range) {
  EXPECT_EQ(load_config_string("seed: 18446744073709551615\n", "s.yaml").seed,
            std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(load_config_string("seed: 0\n", "s.yaml").seed, 0U);
}

TEST(ConfigLoad, FromFile) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "couav_config_test_ok.yaml";
  {
    std::ofstream out(path);
    out << "world:\n  num_tasks: 170\n";
  }
  EXPECT_EQ(load_config_file(path).world.num_tasks, 170);
  std::filesystem::remove(path);
}

// ---------------------------------------------------------------------------------------------
// Load errors: file name, 1-based line and dotted key in every message

TEST(ConfigLoadErrors, OutOfRange) {
  EXPECT_EQ(load_error("seed: 3\n"
                       "world:\n"
                       "  area_m: 1500\n"
                       "  num_tasks: 5000\n"),
            "my.yaml:4: world.num_tasks: 5000 is out of range [1, 1000]");
  EXPECT_EQ(load_error("world:\n  num_tasks: 0\n"),
            "my.yaml:2: world.num_tasks: 0 is out of range [1, 1000]");
  EXPECT_EQ(load_error("world:\n  num_stations: 5\n"),
            "my.yaml:2: world.num_stations: 5 is out of range [4, 4]");
  EXPECT_EQ(load_error("comm:\n  tx_power_w: -1\n"),
            "my.yaml:2: comm.tx_power_w: -1 is out of range [0.001, 100]");
  EXPECT_EQ(load_error("world:\n  clustered_share: 1.5\n"),
            "my.yaml:2: world.clustered_share: 1.5 is out of range [0, 1]");
  EXPECT_EQ(load_error("world:\n  area_m: 1e400\n"),
            "my.yaml:2: world.area_m: 1e400 is out of range [100, 1e5]");
  EXPECT_EQ(load_error("world:\n  num_tasks: 99999999999999999999\n"),
            "my.yaml:2: world.num_tasks: 99999999999999999999 is out of range [1, 1000]");
}

TEST(ConfigLoadErrors, UnknownKeySuggestsTheClosest) {
  EXPECT_EQ(load_error("world:\n  area_m: 1500\n  nmu_tasks: 5\n"),
            "my.yaml:3: world.nmu_tasks: unknown key (did you mean world.num_tasks?)");
  EXPECT_EQ(load_error("wrold:\n  num_tasks: 5\n"),
            "my.yaml:1: wrold: unknown key (did you mean world?)");
  EXPECT_EQ(load_error("seed: 1\nnum_tasks: 5\n"),
            "my.yaml:2: num_tasks: unknown key (did you mean world.num_tasks?)");
  EXPECT_EQ(load_error("comm:\n  num_tasks: 5\n"),
            "my.yaml:2: comm.num_tasks: unknown key (did you mean world.num_tasks?)");
  EXPECT_EQ(load_error("world:\n  zzzzzzzzzzzz: 1\n"),
            "my.yaml:2: world.zzzzzzzzzzzz: unknown key");
}

TEST(ConfigLoadErrors, DottedKeyInAFileMustBeNested) {
  EXPECT_EQ(load_error("seed: 1\nworld.num_tasks: 3\n"),
            "my.yaml:2: world.num_tasks: dotted keys are for --set; nest it as world: { "
            "num_tasks: ... }");
}

TEST(ConfigLoadErrors, WrongType) {
  EXPECT_EQ(load_error("uav:\n  rotors: 4\n  mass_kg: heavy\n"),
            "my.yaml:3: uav.mass_kg: expected a number, got \"heavy\"");
  EXPECT_EQ(load_error("uav:\n  mass_kg: [1, 2]\n"),
            "my.yaml:2: uav.mass_kg: expected a number, got a sequence");
  EXPECT_EQ(load_error("uav:\n  mass_kg: {a: 1}\n"),
            "my.yaml:2: uav.mass_kg: expected a number, got a map");
  EXPECT_EQ(load_error("uav:\n  mass_kg: .inf\n"),
            "my.yaml:2: uav.mass_kg: expected a number, got \".inf\"");
  EXPECT_EQ(load_error("uav:\n  mass_kg: 0x10\n"),
            "my.yaml:2: uav.mass_kg: expected a number, got \"0x10\"");
}

TEST(ConfigLoadErrors, IntFieldRejectsFractionsAndExponents) {
  EXPECT_EQ(load_error("world:\n  num_tasks: 3.5\n"),
            "my.yaml:2: world.num_tasks: expected an integer, got \"3.5\"");
  EXPECT_EQ(load_error("world:\n  num_tasks: 1e2\n"),
            "my.yaml:2: world.num_tasks: expected an integer, got \"1e2\"");
  EXPECT_EQ(load_error("uav:\n  rotors: four\n"),
            "my.yaml:2: uav.rotors: expected an integer, got \"four\"");
}

TEST(ConfigLoadErrors, QuotedNumberAndNullAreRejected) {
  EXPECT_EQ(load_error("world:\n  num_tasks: \"150\"\n"),
            "my.yaml:2: world.num_tasks: expected an integer, got the quoted string \"150\"");
  EXPECT_EQ(load_error("world:\n  area_m: 1500\n  num_tasks:\nuav:\n  rotors: 4\n"),
            "my.yaml:3: world.num_tasks: expected an integer, got nothing (null)");
}

TEST(ConfigLoadErrors, SeedMustBeANonNegativeInteger) {
  EXPECT_EQ(load_error("seed: -1\n"),
            "my.yaml:1: seed: expected a non-negative integer, got \"-1\"");
  EXPECT_EQ(load_error("seed: 1.5\n"),
            "my.yaml:1: seed: expected a non-negative integer, got \"1.5\"");
  EXPECT_EQ(load_error("seed: 18446744073709551616\n"),
            "my.yaml:1: seed: 18446744073709551616 is out of range [0, 18446744073709551615]");
}

TEST(ConfigLoadErrors, DensityMustBeANamedValue) {
  EXPECT_EQ(load_error("world:\n  density: dense\n"),
            "my.yaml:2: world.density: expected one of uniform|clustered|varying, got \"dense\"");
  EXPECT_EQ(load_config_string("world:\n  density: clustered\n", "d.yaml").world.density,
            Density::kClustered);
}

TEST(ConfigLoadErrors, SequenceLength) {
  EXPECT_EQ(load_error("compute:\n  flops_per_byte: [1, 2]\n"),
            "my.yaml:2: compute.flops_per_byte: expected a sequence of 3 numbers [UAV video, edge "
            "video, sensor], got 2 elements");
  EXPECT_EQ(load_error("tasks:\n  mix: [1, 1, 1, 1]\n"),
            "my.yaml:2: tasks.mix: expected a sequence of 3 numbers [UAV video, edge video, "
            "sensor], got 4 elements");
  EXPECT_EQ(load_error("tasks:\n  priority: 3\n"),
            "my.yaml:2: tasks.priority: expected a sequence of 3 numbers [UAV video, edge video, "
            "sensor], got \"3\"");
}

TEST(ConfigLoadErrors, SequenceElementNamesIndexAndLine) {
  EXPECT_EQ(load_error("compute:\n"
                       "  flops_per_byte:\n"
                       "    - 1\n"
                       "    - x\n"
                       "    - 3\n"),
            "my.yaml:4: compute.flops_per_byte[1]: expected a number, got \"x\"");
  EXPECT_EQ(load_error("tasks:\n  mix: [0.5, 2, 0.1]\n"),
            "my.yaml:2: tasks.mix[1]: 2 is out of range [0, 1]");
}

TEST(ConfigLoadErrors, SectionMustBeAMap) {
  EXPECT_EQ(load_error("seed: 1\nworld: 5\n"),
            "my.yaml:2: world: expected a map of world.* keys, got \"5\"");
  EXPECT_EQ(load_error("seed: 1\n\nuav: [1, 2]\n"),
            "my.yaml:3: uav: expected a map of uav.* keys, got a sequence");
}

TEST(ConfigLoadErrors, TopLevelMustBeAMap) {
  EXPECT_EQ(load_error("- 1\n- 2\n"),
            "my.yaml:1: expected a map of sections at the top level, got a sequence");
  EXPECT_EQ(load_error("just text\n"),
            "my.yaml:1: expected a map of sections at the top level, got \"just text\"");
}

TEST(ConfigLoadErrors, DuplicateKey) {
  EXPECT_EQ(load_error("world:\n  num_tasks: 1\n  area_m: 1500\n  num_tasks: 2\n"),
            "my.yaml:4: world.num_tasks: duplicate key (first given on line 2)");
  EXPECT_EQ(load_error("world:\n  num_tasks: 1\nworld:\n  area_m: 1500\n"),
            "my.yaml:3: world: duplicate key (first given on line 1)");
}

TEST(ConfigLoadErrors, YamlSyntaxErrorHasFileAndLine) {
  EXPECT_EQ(load_error("world:\n  num_tasks: 1\n\tz_min_m: 3\n", "tab.yaml"),
            "tab.yaml:3: YAML syntax error: illegal tab when looking for indentation");
  EXPECT_EQ(load_error("seed: 1\nworld: a: b\n", "colon.yaml"),
            "colon.yaml:2: YAML syntax error: illegal map value");
  EXPECT_THAT(load_error("world:\n  num_tasks: [1, 2\n", "flow.yaml"), StartsWith("flow.yaml:"));
}

TEST(ConfigLoadErrors, MoreThanOneDocument) {
  EXPECT_EQ(load_error("seed: 1\n---\nseed: 2\n"), "my.yaml: expected one YAML document, got 2");
}

TEST(ConfigLoadErrors, FileNotFound) {
  const std::filesystem::path missing =
      std::filesystem::path(::testing::TempDir()) / "couav_no_such_dir" / "missing.yaml";
  EXPECT_EQ(error_of([&] { (void)load_config_file(missing); }),
            missing.string() + ": cannot open config file: not found");
  EXPECT_EQ(error_of([&] { (void)load_config_file(::testing::TempDir()); }),
            std::filesystem::path(::testing::TempDir()).string() +
                ": cannot open config file: is a directory");
}

TEST(ConfigLoadErrors, FileErrorsNameThePath) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "couav_config_test_bad.yaml";
  {
    std::ofstream out(path);
    out << "world:\n  num_tasks: 110\n  z_min_m: 50\n  z_max_m: tall\n";
  }
  EXPECT_EQ(error_of([&] { (void)load_config_file(path); }),
            path.string() + ":4: world.z_max_m: expected a number, got \"tall\"");
  std::filesystem::remove(path);
}

// ---------------------------------------------------------------------------------------------
// Overrides (--set)

TEST(ConfigOverride, SetsScalarsSequencesAndEnums) {
  Config c;
  apply_override(c, "world.num_tasks=150");
  apply_override(c, " world.area_m = 2000 ");
  apply_override(c, "tasks.priority=[5, 4, 3]");
  apply_override(c, "world.density=clustered");
  apply_override(c, "seed=7");
  Config expected;
  expected.world.num_tasks = 150;
  expected.world.area_m = 2000.0;
  expected.tasks.priority = {5.0, 4.0, 3.0};
  expected.world.density = Density::kClustered;
  expected.seed = 7;
  expect_same(c, expected);
}

TEST(ConfigOverride, ErrorsSayCommandLineAndNameTheKey) {
  EXPECT_EQ(override_error("world.num_tasks=5000"),
            "(command line): world.num_tasks: 5000 is out of range [1, 1000]");
  EXPECT_EQ(override_error("world.num_tasks=3.5"),
            "(command line): world.num_tasks: expected an integer, got \"3.5\"");
  EXPECT_EQ(override_error("uav.mass_kg=heavy"),
            "(command line): uav.mass_kg: expected a number, got \"heavy\"");
  EXPECT_EQ(override_error("world.nmu_tasks=5"),
            "(command line): world.nmu_tasks: unknown key (did you mean world.num_tasks?)");
  EXPECT_EQ(override_error("tasks.priority=[1, 2]"),
            "(command line): tasks.priority: expected a sequence of 3 numbers [UAV video, edge "
            "video, sensor], got 2 elements");
  EXPECT_EQ(override_error("tasks.priority=[1, 2"),
            "(command line): tasks.priority: cannot parse value \"[1, 2\": end of sequence flow "
            "not found");
  EXPECT_EQ(override_error("world.num_tasks="),
            "(command line): world.num_tasks: expected an integer, got nothing (null)");
  EXPECT_EQ(override_error("world=3"),
            "(command line): world: is a section; set one of its keys, e.g. world.<key>=value");
  EXPECT_EQ(override_error("world.num_tasks"),
            "(command line): expected dotted.key=value, got \"world.num_tasks\"");
  EXPECT_EQ(override_error("=3"), "(command line): expected dotted.key=value, got \"=3\"");
}

TEST(ConfigOverride, FailedOverrideLeavesConfigUnchanged) {
  Config c;
  EXPECT_THROW(apply_override(c, "tasks.mix=[0.5, 0.5, 7]"), ConfigError);
  EXPECT_THROW(apply_override(c, "world.num_tasks=5000"), ConfigError);
  expect_same(c, Config{});
}

TEST(ConfigOverride, DoesNotValidateAcrossFieldsSoOrderDoesNotMatter) {
  // z_min 120 > z_max 100 in between; validate() is the caller's step after all overrides.
  Config c;
  apply_override(c, "world.z_min_m=120");
  apply_override(c, "world.z_max_m=200");
  EXPECT_NO_THROW(validate(c));
  EXPECT_EQ(c.world.z_min_m, 120.0);
  EXPECT_EQ(c.world.z_max_m, 200.0);
}

TEST(ConfigOverride, EveryDumpedKeyCanBeOverridden) {
  const Config target = non_default_config();
  const std::vector<std::string> assignments = assignments_of_dump(dump_yaml(target));
  EXPECT_EQ(assignments.size(), schema_key_count());  // every field of config.hpp
  EXPECT_GT(assignments.size(), 80U);
  Config c;
  for (const std::string& a : assignments) {
    SCOPED_TRACE(a);
    apply_override(c, a);
  }
  expect_same(c, target);
}

// ---------------------------------------------------------------------------------------------
// Cross-field validation

// A speed-up so small that a live step lasts more than a day (its period would overflow the
// clock's count at 1e-9) is refused; 0 (lockstep) and 1e-3 (10 s steps in 10 000 s) are not.
TEST(ConfigValidate, ALiveStepLastsAtMostADay) {
  Config c;
  c.world.wall_clock_speedup = 1e-9;
  EXPECT_NE(validate_error(c).find("world.wall_clock_speedup (1e-9) makes a live step last"),
            std::string::npos)
      << validate_error(c);
  c.world.wall_clock_speedup = 1e-3;
  EXPECT_NO_THROW(validate(c));
  c.world.wall_clock_speedup = 0.0;
  EXPECT_NO_THROW(validate(c));
}

TEST(ConfigValidate, AltitudesMustBeOrdered) {
  Config c;
  c.world.z_min_m = 100.0;
  EXPECT_EQ(validate_error(c), "world.z_min_m (100) must be less than world.z_max_m (100)");
  EXPECT_EQ(load_error("world:\n  num_tasks: 110\n  z_min_m: 120\n"),
            "my.yaml:3: world.z_min_m (120) must be less than world.z_max_m (100)");
  EXPECT_EQ(load_error("world:\n  z_max_m: 40\n"),
            "my.yaml:2: world.z_min_m (50) must be less than world.z_max_m (40)");
}

TEST(ConfigValidate, CapacityRange) {
  Config c;
  c.compute.capacity_min_cycles_per_s = 30e9;
  EXPECT_EQ(validate_error(c),
            "compute.capacity_min_cycles_per_s (3e10) must not exceed "
            "compute.capacity_max_cycles_per_s (2e10)");
  c.compute.capacity_max_cycles_per_s = 30e9;  // equal is allowed
  EXPECT_NO_THROW(validate(c));
}

TEST(ConfigValidate, SizeRangePerType) {
  Config c;
  c.tasks.size_min_bytes[2] = 20e6;
  EXPECT_EQ(validate_error(c),
            "tasks.size_min_bytes[2] (2e7) must not exceed tasks.size_max_bytes[2] (1e7)");
  EXPECT_EQ(load_error("tasks:\n  size_max_bytes: [200e6, 250e6, 10e6]\n"),
            "my.yaml:2: tasks.size_min_bytes[1] (3e8) must not exceed tasks.size_max_bytes[1] "
            "(2.5e8)");
}

TEST(ConfigValidate, ClusterCountRange) {
  Config c;
  c.world.clusters_min = 7;
  EXPECT_EQ(validate_error(c), "world.clusters_min (7) must not exceed world.clusters_max (6)");
}

TEST(ConfigValidate, MixMustHaveAPositiveSum) {
  Config c;
  c.tasks.mix = {0.0, 0.0, 0.0};
  EXPECT_EQ(validate_error(c), "tasks.mix must have a positive sum, got [0, 0, 0]");
  c.tasks.mix = {0.0, 0.0, 1.0};
  EXPECT_NO_THROW(validate(c));
}

TEST(ConfigValidate, PrioritiesStrictlyDecreasing) {
  Config c;
  c.tasks.priority = {3.0, 2.0, 2.0};
  EXPECT_EQ(validate_error(c),
            "tasks.priority must be strictly decreasing (Pr1 > Pr2 > Pr3, paper §III-A), got "
            "[3, 2, 2]");
  EXPECT_EQ(load_error("tasks:\n  priority: [1, 2, 3]\n"),
            "my.yaml:2: tasks.priority must be strictly decreasing (Pr1 > Pr2 > Pr3, paper "
            "§III-A), got [1, 2, 3]");
}

TEST(ConfigValidate, LowCruiseSpeedNotAboveCruiseSpeed) {
  Config c;
  c.uav.cruise_low_speed_mps = 13.0;
  EXPECT_EQ(validate_error(c),
            "uav.cruise_low_speed_mps (13) must not exceed uav.cruise_speed_mps (12)");
}

TEST(ConfigValidate, VerticalFlatPlateBelowRotorDisc) {
  Config c;
  c.uav.flat_plate_area_perpendicular_m2 = 0.2;
  EXPECT_EQ(validate_error(c),
            "uav.flat_plate_area_perpendicular_m2 (0.2) must be less than the rotor disc area pi * "
            "uav.rotor_radius_m^2 (0.126)");
  c.uav.rotor_radius_m = 0.3;  // disc 0.283 m^2
  EXPECT_NO_THROW(validate(c));
}

TEST(ConfigValidate, ChecksRangesOfConfigsBuiltInCode) {
  Config c;
  c.world.num_tasks = 0;
  EXPECT_EQ(validate_error(c), "world.num_tasks (0) is out of range [1, 1000]");
  c = Config{};
  c.tasks.mix[1] = -0.5;
  EXPECT_EQ(validate_error(c), "tasks.mix[1] (-0.5) is out of range [0, 1]");
  c = Config{};
  c.uav.mass_kg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(validate_error(c), StartsWith("uav.mass_kg (nan) is out of range"));
}

// ---------------------------------------------------------------------------------------------
// The satellite section: enums, "profile" values and outage windows

TEST(ConfigSatellite, DefaultIsTheIdealLinkWithEveryValueLeftToTheProfile) {
  const SatelliteParams s;
  EXPECT_EQ(s.profile, SatelliteProfile::kIdeal);
  EXPECT_EQ(s.mode, LinkMode::kSimulated);
  EXPECT_FALSE(s.uplink.latency_s.has_value());
  EXPECT_FALSE(s.downlink.loss_model.has_value());
  EXPECT_TRUE(s.uplink.outages.empty());
  const std::string dump = dump_yaml(Config{});
  EXPECT_THAT(dump, HasSubstr("  profile: ideal"));
  EXPECT_THAT(dump, HasSubstr("  uplink_latency_s: profile"));
  EXPECT_THAT(dump, HasSubstr("  downlink_loss_model: profile"));
  EXPECT_THAT(dump, HasSubstr("  uplink_outages: []"));
  EXPECT_THAT(dump, HasSubstr("# -, one of ideal|geo|meo|leo, "));
  EXPECT_THAT(dump, HasSubstr("# s, range [0, 100] or profile, "));
}

TEST(ConfigSatellite, LoadsProfilesOverridesAndOutages) {
  const Config c = load_config_string(
      "satellite:\n"
      "  profile: geo\n"
      "  mode: wall_clock\n"
      "  uplink_latency_s: 0.3\n"
      "  uplink_loss_model: gilbert_elliott\n"
      "  downlink_latency_s: profile\n"
      "  downlink_outages: [[100, 120], [300, 310.5]]\n",
      "sat.yaml");
  EXPECT_EQ(c.satellite.profile, SatelliteProfile::kGeo);
  EXPECT_EQ(c.satellite.mode, LinkMode::kWallClock);
  EXPECT_EQ(c.satellite.uplink.latency_s, 0.3);
  EXPECT_EQ(c.satellite.uplink.loss_model, LossModel::kGilbertElliott);
  EXPECT_FALSE(c.satellite.downlink.latency_s.has_value());
  EXPECT_EQ(c.satellite.downlink.outages,
            (std::vector<OutageWindow>{{100.0, 120.0}, {300.0, 310.5}}));
  Config o;
  apply_override(o, "satellite.uplink_outages=[[1, 2]]");
  apply_override(o, "satellite.profile=leo");
  EXPECT_EQ(o.satellite.uplink.outages, (std::vector<OutageWindow>{{1.0, 2.0}}));
  EXPECT_EQ(o.satellite.profile, SatelliteProfile::kLeo);
  apply_override(o, "satellite.uplink_outages=[]");
  EXPECT_TRUE(o.satellite.uplink.outages.empty());
}

TEST(ConfigSatellite, ErrorsNameTheKeyAndTheValue) {
  EXPECT_EQ(load_error("satellite:\n  profile: heo\n"),
            "my.yaml:2: satellite.profile: expected one of ideal|geo|meo|leo, got \"heo\"");
  EXPECT_EQ(load_error("satellite:\n  uplink_loss_model: bursty\n"),
            "my.yaml:2: satellite.uplink_loss_model: expected one of "
            "profile|none|random|gilbert_elliott, got \"bursty\"");
  EXPECT_EQ(load_error("satellite:\n  uplink_latency_s: -1\n"),
            "my.yaml:2: satellite.uplink_latency_s: -1 is out of range [0, 100]");
  EXPECT_EQ(load_error("satellite:\n  uplink_latency_s: fast\n"),
            "my.yaml:2: satellite.uplink_latency_s: expected a number or profile, got \"fast\"");
  EXPECT_EQ(load_error("satellite:\n  uplink_outages: 100-120\n"),
            "my.yaml:2: satellite.uplink_outages: expected a sequence of [start_s, end_s] pairs "
            "(e.g. [[100, 120]], [] for none), got \"100-120\"");
  EXPECT_EQ(load_error("satellite:\n  uplink_outages:\n    - [1, 2]\n    - [5, 4]\n"),
            "my.yaml:4: satellite.uplink_outages[1]: start 5 must be less than end 4");
  EXPECT_EQ(load_error("satellite:\n  uplink_outages: [[1, 2, 3]]\n"),
            "my.yaml:2: satellite.uplink_outages[0]: expected a pair [start_s, end_s], got 3 "
            "elements");
  EXPECT_EQ(override_error("satellite.downlink_outages=[[1, x]]"),
            "(command line): satellite.downlink_outages[0]: expected a number, got \"x\"");
  Config c;
  c.satellite.uplink.outages = {{3.0, 3.0}};
  EXPECT_EQ(validate_error(c), "satellite.uplink_outages[0] ([3, 3]) must have start < end");
  c = Config{};
  c.satellite.downlink.ge_p_bad_to_good = 1.5;
  EXPECT_EQ(validate_error(c), "satellite.downlink_ge_p_bad_to_good (1.5) is out of range [0, 1]");
}

TEST(ConfigSatellite, DescribeKeysListsASectionWithValues) {
  Config c;
  c.satellite.uplink.latency_s = 0.25;
  const std::vector<KeyInfo> keys = describe_keys(c, "satellite");
  ASSERT_EQ(keys.size(), 27U);
  EXPECT_EQ(keys[0].key, "satellite.profile");
  EXPECT_EQ(keys[0].value, "ideal");
  EXPECT_EQ(keys[0].range, "ideal|geo|meo|leo");
  EXPECT_EQ(keys[3].key, "satellite.uplink_latency_s");
  EXPECT_EQ(keys[3].value, "0.25");
  EXPECT_EQ(keys[3].type, "double or profile");
  EXPECT_EQ(describe_keys(c).size(), schema_key_count());
}

// ---------------------------------------------------------------------------------------------
// Dump

TEST(ConfigDump, RoundTripsDefaults) {
  expect_same(load_config_string(dump_yaml(Config{}), "dump.yaml"), Config{});
}

TEST(ConfigDump, RoundTripsEveryFieldExactly) {
  const Config c = non_default_config();
  ASSERT_NO_THROW(validate(c));
  const Config back = load_config_string(dump_yaml(c), "dump.yaml");
  expect_same(back, c);
  EXPECT_EQ(dump_yaml(back), dump_yaml(c));
}

TEST(ConfigDump, NonDefaultConfigDiffersFromDefaultsInEveryDumpedLine) {
  // Guards the round-trip test: a value equal to its default would hide a broken binding.
  const std::vector<std::string> changed = assignments_of_dump(dump_yaml(non_default_config()));
  const std::vector<std::string> defaults = assignments_of_dump(dump_yaml(Config{}));
  ASSERT_EQ(changed.size(), defaults.size());
  for (std::size_t i = 0; i < changed.size(); ++i) {
    if (defaults[i].starts_with("world.num_stations=")) continue;  // fixed at 4
    EXPECT_NE(changed[i], defaults[i]);
  }
}

TEST(ConfigDump, EveryKeyLineCarriesUnitRangeAndSource) {
  const std::string dump = dump_yaml(Config{});
  int key_lines = 0;
  for (const std::string& line : lines_of(dump)) {
    if (line.empty() || line[0] == '#') continue;
    SCOPED_TRACE(line);
    EXPECT_THAT(line, HasSubstr("  # "));
    if (line.starts_with("  ") || line.starts_with("seed:")) {
      ++key_lines;
      EXPECT_TRUE(line.find(", range [") != std::string::npos ||
                  line.find(", one of ") != std::string::npos);
    }
  }
  EXPECT_EQ(static_cast<std::size_t>(key_lines), schema_key_count());
  EXPECT_THAT(dump, HasSubstr("  num_tasks: 110"));
  EXPECT_THAT(dump, HasSubstr("# count, range [1, 1000], Table I (110, 150, 170)."));
  EXPECT_THAT(dump, HasSubstr("  bandwidth_u2g_hz: 1.0e+7"));
  EXPECT_THAT(dump, HasSubstr("# J, range [1, 1e9], calibrated (docs/CALIBRATION.md)."));
  EXPECT_THAT(dump, HasSubstr("# -, range [0, 1e6], design decision (the paper leaves mu "
                              "unspecified)."));
  EXPECT_THAT(dump, HasSubstr("  density: varying"));
  EXPECT_THAT(dump, HasSubstr("  flops_per_byte: [3.0e+5, 1.0e+5, 1000.0]"));
}

TEST(ConfigDump, CommittedDefaultYamlIsTheDumpOfTheDefaults) {
  const std::filesystem::path path = default_yaml_path();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  EXPECT_EQ(read_file(path), dump_yaml(Config{}))
      << "config/default.yaml is stale: regenerate it from dump_yaml(Config{})";
  expect_same(load_config_file(path), Config{});
}

TEST(ConfigDump, DocumentedDefaultsMatchTheCode) {
  // docs/CONFIGURATION.md has one table row per key: | `key` | type | `default` | ...
  const std::filesystem::path path = configuration_doc_path();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  const std::vector<std::string> doc = lines_of(read_file(path));
  for (const std::string& assignment : assignments_of_dump(dump_yaml(Config{}))) {
    const auto eq = assignment.find('=');
    const std::string row_start = "| `" + assignment.substr(0, eq) + "` |";
    const std::string value = "| `" + assignment.substr(eq + 1) + "` |";
    const auto row = std::find_if(doc.begin(), doc.end(), [&](const std::string& line) {
      return line.starts_with(row_start);
    });
    ASSERT_NE(row, doc.end()) << "docs/CONFIGURATION.md has no row for " << row_start;
    EXPECT_THAT(*row, HasSubstr(value)) << "docs/CONFIGURATION.md: stale default in " << *row;
  }
}

}  // namespace
}  // namespace couav::config
