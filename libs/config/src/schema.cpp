// The schema table. Sources (full citations in docs/CONFIGURATION.md):
//   "Table I"         the paper's Table I (or the paper's text where named, e.g. §VI-A)
//   Zeng 2019         Y. Zeng, J. Xu, R. Zhang, "Energy minimization for wireless communication
//                     with rotary-wing UAV", IEEE TWC 2019
//   Gong 2023         H. Gong et al., closed-form multi-rotor UAV power modelling, 2023 (the
//                     paper's [gong2023modelling])
//   Al-Hourani 2014   A. Al-Hourani, S. Kandeepan, S. Lardner, "Optimal LAP altitude for maximum
//                     coverage", IEEE WCL 2014
//   calibrated        chosen so the problem is hard in the paper's regime (docs/CALIBRATION.md)
//   design decision   the paper gives no value; ours, explained in docs/CONFIGURATION.md
#include "schema.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>

namespace couav::config::schema {
namespace {

template <auto Section, auto Member>
constexpr auto& in(Config& c) {
  return (c.*Section).*Member;
}

template <auto Member>
constexpr auto& top(Config& c) {
  return c.*Member;
}

// A member of a struct inside a section (the satellite link's two directions).
template <auto Section, auto Part, auto Member>
constexpr auto& in_part(Config& c) {
  return ((c.*Section).*Part).*Member;
}

template <auto Part, auto Member>
constexpr auto& sat(Config& c) {
  return in_part<&Config::satellite, Part, Member>(c);
}

template <class E, std::size_t N>
std::string join_names(const std::array<E, N>& all) {
  std::string names;
  for (const E value : all) {
    if (!names.empty()) names += '|';
    names += to_string(value);
  }
  return names;
}

// An enum field by name; Ref returns the member, kAll lists the values.
template <auto Ref, const auto& kAll>
struct EnumChoice {
  static std::string get(Config& c) { return to_string(Ref(c)); }
  static bool set(Config& c, std::string_view name) {
    for (const auto value : kAll) {
      if (to_string(value) == name) {
        Ref(c) = value;
        return true;
      }
    }
    return false;
  }
  static std::string names() { return join_names(kAll); }
  static constexpr ChoiceRef kRef{&get, &set, &names};
};

// An optional enum: `profile` (the empty optional) or one of the values.
template <auto Ref, const auto& kAll>
struct OptionalEnumChoice {
  static std::string get(Config& c) { return Ref(c) ? to_string(*Ref(c)) : "profile"; }
  static bool set(Config& c, std::string_view name) {
    if (name == "profile") {
      Ref(c).reset();
      return true;
    }
    for (const auto value : kAll) {
      if (to_string(value) == name) {
        Ref(c) = value;
        return true;
      }
    }
    return false;
  }
  static std::string names() { return "profile|" + join_names(kAll); }
  static constexpr ChoiceRef kRef{&get, &set, &names};
};

constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr std::string_view kTableI = "Table I";
constexpr std::string_view kSectionVIA = "paper §VI-A";
constexpr std::string_view kZeng = "Zeng et al. 2019 (rotary-wing UAV energy model)";
constexpr std::string_view kGong = "Gong et al. 2023 (multi-rotor power model)";
constexpr std::string_view kAlHourani = "Al-Hourani et al. 2014 (urban)";
constexpr std::string_view kCalibrated = "calibrated (docs/CALIBRATION.md)";
constexpr std::string_view kDesign = "design decision";

using W = WorldParams;
using Cm = CommParams;
using Cp = ComputeParams;
using U = UavParams;
using T = TaskParams;
using R = RewardParams;
using O = ObjectiveParams;
using Sh = SharingParams;
using Rl = RlParams;
using Pl = PlannerParams;
using Sa = SatelliteParams;
using Sd = SatelliteDirectionParams;

constexpr std::string_view kProfile = "satellite.profile (docs/SATELLITE_LINK.md)";
constexpr std::string_view kSatDesign = "design decision (docs/SATELLITE_LINK.md)";

// clang-format off
constexpr Field kFields[] = {
  {"seed", &top<&Config::seed>, 0, 0, "-", kDesign,
   "seed of the run's random streams (task sites, sizes, capacities)"},

  {"world.area_m", &in<&Config::world, &W::area_m>, 100, 1e5, "m", kTableI,
   "A, side of the A x A area (1500 m)"},
  {"world.num_stations", &in<&Config::world, &W::num_stations>, 4, 4, "count",
   "Table I (4 agents; one station per corner)", "ground stations (agents), at the 4 corners"},
  {"world.uavs_per_station", &in<&Config::world, &W::uavs_per_station>, 1, 16, "count",
   "Table I (16 UAVs = 4 stations x 4)", "UAVs controlled by each station"},
  {"world.num_tasks", &in<&Config::world, &W::num_tasks>, 1, 1000, "count",
   "Table I (110, 150, 170)", "|Tk|, task sites per round"},
  {"world.z_min_m", &in<&Config::world, &W::z_min_m>, 1, 1000, "m", kTableI,
   "z_min, minimum UAV altitude"},
  {"world.z_max_m", &in<&Config::world, &W::z_max_m>, 1, 1000, "m", kTableI,
   "z_max, maximum UAV altitude"},
  {"world.dt_s", &in<&Config::world, &W::dt_s>, 0.01, 3600, "s", kDesign,
   "length of one time step"},
  {"world.max_steps", &in<&Config::world, &W::max_steps>, 1, 1e6, "steps", kDesign,
   "time steps per round (horizon)"},
  {"world.density", &in<&Config::world, &W::density>, 0, 0, "-",
   "design decision (paper §VI-A: varying densities)", "how task sites are spread in a round"},
  {"world.clustered_share", &in<&Config::world, &W::clustered_share>, 0, 1, "probability",
   kDesign, "with density varying, probability that a round is clustered"},
  {"world.clusters_min", &in<&Config::world, &W::clusters_min>, 1, 100, "count", kDesign,
   "fewest clusters in a clustered round"},
  {"world.clusters_max", &in<&Config::world, &W::clusters_max>, 1, 100, "count", kDesign,
   "most clusters in a clustered round"},
  {"world.cluster_sigma_m", &in<&Config::world, &W::cluster_sigma_m>, 1, 1e5, "m", kDesign,
   "standard deviation of sites around a cluster centre"},

  {"comm.bandwidth_u2g_hz", &in<&Config::comm, &Cm::bandwidth_u2g_hz>, 1e3, 1e10, "Hz", kTableI,
   "B^G, UAV-to-ground channel bandwidth"},
  {"comm.bandwidth_u2u_hz", &in<&Config::comm, &Cm::bandwidth_u2u_hz>, 1e3, 1e10, "Hz", kTableI,
   "B^U, UAV-to-UAV channel bandwidth"},
  {"comm.noise_power_dbm", &in<&Config::comm, &Cm::noise_power_dbm>, -200, 0, "dBm", kTableI,
   "N0, noise power over the channel band (N0 * B)"},
  {"comm.tx_power_w", &in<&Config::comm, &Cm::tx_power_w>, 1e-3, 100, "W", kTableI,
   "P_i, UAV transmit power"},
  {"comm.carrier_u2g_hz", &in<&Config::comm, &Cm::carrier_u2g_hz>, 1e8, 1e11, "Hz",
   "Al-Hourani et al. 2014 (2 GHz)", "f_c, U2G carrier frequency"},
  {"comm.carrier_u2u_hz", &in<&Config::comm, &Cm::carrier_u2u_hz>, 1e8, 1e11, "Hz",
   "design decision (5.8 GHz ISM band)", "f, U2U carrier frequency"},
  {"comm.los_a", &in<&Config::comm, &Cm::los_a>, 0.01, 100, "-", kAlHourani,
   "a in P_LoS = 1 / (1 + a exp(-b (theta - a)))"},
  {"comm.los_b", &in<&Config::comm, &Cm::los_b>, 1e-3, 10, "1/deg", kAlHourani,
   "b in P_LoS (theta in degrees)"},
  {"comm.los_excess_loss_db", &in<&Config::comm, &Cm::los_excess_loss_db>, 0, 100, "dB",
   kAlHourani, "eta_LoS, excess loss of the LoS component"},
  {"comm.nlos_excess_loss_db", &in<&Config::comm, &Cm::nlos_excess_loss_db>, 0, 100, "dB",
   kAlHourani, "eta_NLoS, excess loss of the NLoS component"},
  {"comm.antenna_gain_tx", &in<&Config::comm, &Cm::antenna_gain_tx>, 1e-3, 1e4, "linear",
   "design decision (isotropic)", "G_i, transmit antenna gain"},
  {"comm.antenna_gain_rx", &in<&Config::comm, &Cm::antenna_gain_rx>, 1e-3, 1e4, "linear",
   "design decision (isotropic)", "G_j, receive antenna gain"},
  {"comm.u2u_min_rate_bps", &in<&Config::comm, &Cm::u2u_min_rate_bps>, 0, 1e12, "bit/s", kDesign,
   "U2U rate below which two UAVs are not in range"},

  {"compute.capacity_min_cycles_per_s", &in<&Config::compute, &Cp::capacity_min_cycles_per_s>,
   1e6, 1e12, "cycles/s", "Table I ([10, 20] GigaCycles)",
   "lower end of the per-UAV computation capacity"},
  {"compute.capacity_max_cycles_per_s", &in<&Config::compute, &Cp::capacity_max_cycles_per_s>,
   1e6, 1e12, "cycles/s", "Table I ([10, 20] GigaCycles)",
   "upper end of the per-UAV computation capacity"},
  {"compute.flops_per_cycle", &in<&Config::compute, &Cp::flops_per_cycle>, 0.1, 64,
   "FLOPs/cycle", "Raspberry Pi 4 datasheet (Cortex-A72)", "eta_f, FLOPs per cycle"},
  {"compute.overhead_s", &in<&Config::compute, &Cp::overhead_s>, 0, 3600, "s", kDesign,
   "tau_m, per-task system overhead"},
  {"compute.flops_per_byte", &in<&Config::compute, &Cp::flops_per_byte>, 0, 1e9, "FLOPs/byte",
   "YOLOv5s, 16.5 GFLOPs per 640x640 frame (UAV video); edge video, sensor: design decision",
   "gamma_k per type [UAV video, edge video, sensor]"},
  {"compute.compute_power_w", &in<&Config::compute, &Cp::compute_power_w>, 0.1, 1000, "W",
   "Raspberry Pi 4 measurements (full load)", "power drawn while processing onboard"},
  {"compute.max_onboard_fraction", &in<&Config::compute, &Cp::max_onboard_fraction>, 0, 1, "-",
   "paper §III-C (0 <= beta_m <= 1)", "upper bound on beta_m, the share processed onboard"},

  {"uav.mass_kg", &in<&Config::uav, &U::mass_kg>, 0.1, 100, "kg", "Zeng et al. 2019 (W = 20 N)",
   "UAV mass; weight W = m g"},
  {"uav.rotors", &in<&Config::uav, &U::rotors>, 1, 16, "count", "Gong et al. 2023 (quadrotor)",
   "n_r, number of rotors"},
  {"uav.rotor_radius_m", &in<&Config::uav, &U::rotor_radius_m>, 0.01, 5, "m",
   "Zeng et al. 2019 (total disc area 0.503 m^2 over 4 rotors)",
   "rotor radius; A_rotor = pi r^2 per rotor"},
  {"uav.air_density", &in<&Config::uav, &U::air_density>, 0.1, 2, "kg/m^3", "ISA sea level",
   "rho, air density"},
  {"uav.rotor_solidity", &in<&Config::uav, &U::rotor_solidity>, 1e-3, 1, "-", kZeng,
   "s, rotor solidity"},
  {"uav.thrust_coefficient", &in<&Config::uav, &U::thrust_coefficient>, 1e-5, 0.1, "-",
   "derived: C_T = (W / n_r) / (rho A U_tip^2) at a tip speed of 100 m/s (Zeng et al. 2019 use 120 m/s)",
   "C_T, thrust coefficient"},
  {"uav.profile_drag_coefficient", &in<&Config::uav, &U::profile_drag_coefficient>, 1e-4, 1, "-",
   kZeng, "delta, blade profile drag coefficient"},
  {"uav.induced_power_correction", &in<&Config::uav, &U::induced_power_correction>, 0, 1, "-",
   kZeng, "k, incremental correction factor of induced power"},
  {"uav.flat_plate_area_parallel_m2", &in<&Config::uav, &U::flat_plate_area_parallel_m2>, 0, 10,
   "m^2",
   "Zeng et al. 2019 fuselage drag d0 s A = 0.0151 m^2, divided by n_r / 2 = 2 for Eq. P_cruise's "
   "n_r / 2 factor (1/2 rho S V^3 in Zeng)",
   "S_FP||, fuselage equivalent flat-plate area, horizontal flight"},
  {"uav.flat_plate_area_perpendicular_m2",
   &in<&Config::uav, &U::flat_plate_area_perpendicular_m2>, 0, 10, "m^2",
   "estimate: projected top area of a 2 kg quadrotor's frame and arms (Gong et al. 2023 model)",
   "S_FP_perp, fuselage equivalent flat-plate area, vertical flight"},
  {"uav.cruise_speed_mps", &in<&Config::uav, &U::cruise_speed_mps>, 0.1, 50, "m/s", kDesign,
   "V = v_cruise, cruise speed"},
  {"uav.cruise_low_speed_mps", &in<&Config::uav, &U::cruise_low_speed_mps>, 0.1, 50, "m/s",
   kDesign, "v_cruise,low, speed while collecting UAV video"},
  {"uav.vertical_speed_mps", &in<&Config::uav, &U::vertical_speed_mps>, 0.1, 20, "m/s", kDesign,
   "v_ascend = v_descend"},
  {"uav.battery_flight_j", &in<&Config::uav, &U::battery_flight_j>, 1, 1e9, "J", kCalibrated,
   "B_flight, flight energy budget per round"},
  {"uav.battery_process_j", &in<&Config::uav, &U::battery_process_j>, 1, 1e9, "J", kCalibrated,
   "B_process, processing energy budget per round"},
  {"uav.storage_bytes", &in<&Config::uav, &U::storage_bytes>, 1, 1e13, "bytes", kCalibrated,
   "S_i, onboard storage"},

  {"tasks.size_min_bytes", &in<&Config::tasks, &T::size_min_bytes>, 1, 1e12, "bytes",
   kSectionVIA, "smallest task per type [UAV video, edge video, sensor]"},
  {"tasks.size_max_bytes", &in<&Config::tasks, &T::size_max_bytes>, 1, 1e12, "bytes",
   kSectionVIA, "largest task per type [UAV video, edge video, sensor]"},
  {"tasks.priority", &in<&Config::tasks, &T::priority>, 1e-6, 1e6, "-",
   "design decision (paper §III-A only requires Pr1 > Pr2 > Pr3)",
   "Pr^CT per type [UAV video, edge video, sensor]"},
  {"tasks.mix", &in<&Config::tasks, &T::mix>, 0, 1, "-", kDesign,
   "share of each type [UAV video, edge video, sensor], normalised"},
  {"tasks.video_bytes_per_s", &in<&Config::tasks, &T::video_bytes_per_s>, 1, 1e11, "bytes/s",
   "paper §VI-A (100-200 MB per 1-2 min)", "video data rate; collection time = size / rate"},

  {"reward.mu", &in<&Config::reward, &R::mu>, 0, 1e6, "-",
   "design decision (the paper leaves mu unspecified)", "mu, reward scale"},
  {"reward.omega", &in<&Config::reward, &R::omega>, 0, 100, "-",
   "design decision (the paper leaves omega unspecified)", "omega, completion-rate exponent"},
  {"reward.epsilon", &in<&Config::reward, &R::epsilon>, 0, 1e3, "1/J",
   "design decision (the paper leaves epsilon unspecified)",
   "epsilon, weight of processing energy"},
  {"reward.phi", &in<&Config::reward, &R::phi>, 0, 1e6, "-",
   "design decision (the paper leaves Phi unspecified)", "Phi, overall reward scale"},

  {"objective.alpha", &in<&Config::objective, &O::alpha>, 0, 1e3, "1/J",
   "design decision (the paper leaves alpha unspecified)", "alpha, weight of flight energy"},
  {"objective.beta", &in<&Config::objective, &O::beta>, 0, 1e3, "1/J",
   "design decision (the paper leaves beta unspecified)", "beta, weight of processing energy"},
  {"objective.value_exponent", &in<&Config::objective, &O::value_exponent>, 0, 100, "-",
   "design decision (the paper leaves tau unspecified)", "tau in v_m = k_m (1 + r_m^tau)"},

  {"sharing.sync_interval_steps", &in<&Config::sharing, &Sh::sync_interval_steps>, 1, 1e6, "steps",
   kTableI, "T0, steps between satellite syncs of all stations"},
  {"sharing.decay_lambda", &in<&Config::sharing, &Sh::decay_lambda>, 0, 100, "1/step",
   "design decision (Algorithm 1 leaves lambda unspecified)",
   "lambda of the decay model I_n(T) = I_n(T-1) exp(-lambda (T - T_recent))"},
  {"sharing.model_sync_every", &in<&Config::sharing, &Sh::model_sync_every>, 0, 1e6, "syncs",
   "design decision (optional, docs/LEARNING.md)",
   "satellite syncs between parameter averagings of the stations' networks; 0 = never"},
  {"sharing.claim_avoid_belief", &in<&Config::sharing, &Sh::claim_avoid_belief>, 0, 1,
   "belief", "design decision (docs/LEARNING.md; 0 = the paper)",
   "learners skip a candidate another station's claim on which they believe at least this, unless nothing else is feasible; 0 = never"},

  {"rl.hidden_units", &in<&Config::rl, &Rl::hidden_units>, 1, 4096, "count",
   "design decision (256-256 MLP, docs/LEARNING.md)", "width of the two hidden layers"},
  {"rl.actor_lr", &in<&Config::rl, &Rl::actor_lr>, 0, 1, "-", kTableI, "actor learning rate"},
  {"rl.critic_lr", &in<&Config::rl, &Rl::critic_lr>, 0, 1, "-", kTableI, "critic learning rate"},
  {"rl.alpha_lr", &in<&Config::rl, &Rl::alpha_lr>, 0, 1, "-",
   "Christodoulou 2019 (same as the other learning rates)", "temperature learning rate"},
  {"rl.tau", &in<&Config::rl, &Rl::tau>, 0, 1, "-", kTableI, "soft update parameter of the targets"},
  {"rl.gamma", &in<&Config::rl, &Rl::gamma>, 0, 1, "-", kTableI, "discount factor per decision"},
  {"rl.batch_size", &in<&Config::rl, &Rl::batch_size>, 1, 65536, "count", kTableI,
   "minibatch size"},
  {"rl.replay_capacity", &in<&Config::rl, &Rl::replay_capacity>, 1, 1e8, "transitions",
   "design decision (Christodoulou 2019 use 1e6)", "replay buffer capacity"},
  {"rl.warmup_transitions", &in<&Config::rl, &Rl::warmup_transitions>, 0, 1e8, "transitions",
   kDesign, "transitions collected before the first update"},
  {"rl.updates_per_decision", &in<&Config::rl, &Rl::updates_per_decision>, 0, 1000, "count",
   kDesign, "gradient updates per transition added to the agent's replay buffer"},
  {"rl.initial_alpha", &in<&Config::rl, &Rl::initial_alpha>, 1e-8, 100, "-", kDesign,
   "initial SAC temperature alpha"},
  {"rl.target_entropy_ratio", &in<&Config::rl, &Rl::target_entropy_ratio>, 0, 1, "-",
   "Christodoulou 2019 (0.98 of the maximum entropy; ours lower, see docs/LEARNING.md)",
   "target entropy as a share of log(number of feasible actions)"},
  {"rl.candidates", &in<&Config::rl, &Rl::candidates>, 1, 256, "count",
   "design decision (docs/LEARNING.md)", "feasible tasks offered to the network per decision"},
  {"rl.dqn_lr", &in<&Config::rl, &Rl::dqn_lr>, 0, 1, "-", "design decision (as Table I)",
   "DQN learning rate"},
  {"rl.dqn_epsilon_start", &in<&Config::rl, &Rl::dqn_epsilon_start>, 0, 1, "probability",
   "Mnih et al. 2015", "initial exploration rate"},
  {"rl.dqn_epsilon_end", &in<&Config::rl, &Rl::dqn_epsilon_end>, 0, 1, "probability",
   "Mnih et al. 2015 (0.1; ours 0.05)", "final exploration rate"},
  {"rl.dqn_epsilon_decay_decisions", &in<&Config::rl, &Rl::dqn_epsilon_decay_decisions>, 1, 1e9,
   "decisions", kDesign, "decisions over which epsilon falls linearly"},
  {"rl.episodes", &in<&Config::rl, &Rl::episodes>, 1, 1e7, "episodes",
   "paper §VI-B (models saved after 400 episodes)", "training episodes (rounds)"},
  {"rl.threads", &in<&Config::rl, &Rl::threads>, 1, 256, "count",
   "design decision (fixed for determinism)", "torch intra-op threads"},
  {"rl.network", EnumChoice<&in<&Config::rl, &Rl::network>, kNetworks>::kRef, 0, 0, "-",
   "design decision (docs/LEARNING.md; mlp reproduces the paper)",
   "the learners' networks: mlp over the flat observation, or slots (one scorer shared by every candidate)"},

  {"planners.ga_population", &in<&Config::planners, &Pl::ga_population>, 2, 100000, "count",
   "design decision (docs/PLANNERS.md)", "GA: individuals, each a per-round allocation plan"},
  {"planners.ga_generations", &in<&Config::planners, &Pl::ga_generations>, 0, 1e7, "count",
   "design decision (docs/PLANNERS.md)", "GA: generations per round"},
  {"planners.ga_crossover_rate", &in<&Config::planners, &Pl::ga_crossover_rate>, 0, 1,
   "probability", "design decision (docs/PLANNERS.md)",
   "GA: probability that two parents are recombined (order and uniform crossover)"},
  {"planners.ga_mutation_rate", &in<&Config::planners, &Pl::ga_mutation_rate>, 0, 1,
   "probability", "design decision (docs/PLANNERS.md)", "GA: probability that a child mutates"},
  {"planners.ga_tournament_size", &in<&Config::planners, &Pl::ga_tournament_size>, 1, 1000,
   "count", "design decision (docs/PLANNERS.md)",
   "GA: tournament size of the selection (at most the population)"},
  {"planners.ga_elites", &in<&Config::planners, &Pl::ga_elites>, 0, 1000, "count",
   "design decision (docs/PLANNERS.md)",
   "GA: best individuals copied unchanged to the next generation (fewer than the population)"},
  {"planners.heuristic_iterations", &in<&Config::planners, &Pl::heuristic_iterations>, 0, 1e8,
   "count", "design decision (docs/PLANNERS.md)",
   "ALNS: destroy-and-repair iterations per round (the cap that binds by default)"},
  {"planners.heuristic_time_limit_s", &in<&Config::planners, &Pl::heuristic_time_limit_s>, 0,
   1e6, "s", "design decision (docs/PLANNERS.md)",
   "ALNS: wall-clock limit per round; 0 = none, so results do not depend on machine speed"},
  {"planners.heuristic_destroy_min_fraction",
   &in<&Config::planners, &Pl::heuristic_destroy_min_fraction>, 0, 1, "-",
   "Ropke & Pisinger 2006 (ALNS)", "ALNS: fewest collected tasks removed per iteration, as a share"},
  {"planners.heuristic_destroy_max_fraction",
   &in<&Config::planners, &Pl::heuristic_destroy_max_fraction>, 0, 1, "-",
   "Ropke & Pisinger 2006 (ALNS)", "ALNS: most collected tasks removed per iteration, as a share"},
  {"planners.milp_time_limit_s", &in<&Config::planners, &Pl::milp_time_limit_s>, 0.01, 1e6, "s",
   "design decision (docs/PLANNERS.md)",
   "MILP: CBC time limit; if reached, the best bound is reported with the incumbent"},
  {"planners.milp_max_tasks", &in<&Config::planners, &Pl::milp_max_tasks>, 1, 63, "count",
   "design decision (docs/PLANNERS.md)",
   "MILP: largest instance (|Tk|) it accepts; routes are enumerated, so keep it small"},

  {"satellite.profile",
   EnumChoice<&in<&Config::satellite, &Sa::profile>, kSatelliteProfiles>::kRef, 0, 0, "-",
   "design decision (ideal = the paper's assumption; presets in docs/SATELLITE_LINK.md)",
   "preset for every per-direction value left at profile"},
  {"satellite.mode", EnumChoice<&in<&Config::satellite, &Sa::mode>, kLinkModes>::kRef, 0, 0,
   "-", "design decision (docs/SATELLITE_LINK.md)",
   "simulated: delays in simulated steps (experiments); wall_clock: held in real time (live)"},
  {"satellite.seed_stream", &in<&Config::satellite, &Sa::seed_stream>, 0, 0, "-", kSatDesign,
   "stream of `seed` the link draws from (one sub-stream per direction and station)"},
  {"satellite.uplink_latency_s",
   &sat<&Sa::uplink, &Sd::latency_s>, 0, 100, "s", kProfile,
   "uplink (station -> satellite): one-way propagation latency of the hop"},
  {"satellite.uplink_jitter_s",
   &sat<&Sa::uplink, &Sd::jitter_s>, 0, 100, "s", kProfile,
   "uplink (station -> satellite): latency varies uniformly in +-jitter (clamped at 0)"},
  {"satellite.uplink_loss_model",
   OptionalEnumChoice<&sat<&Sa::uplink, &Sd::loss_model>, kLossModels>::kRef, 0, 0, "-", kProfile,
   "uplink (station -> satellite): none, random or gilbert_elliott (two-state, bursty)"},
  {"satellite.uplink_loss_probability",
   &sat<&Sa::uplink, &Sd::loss_probability>, 0, 1, "probability", kProfile,
   "uplink (station -> satellite): random model: loss probability per message"},
  {"satellite.uplink_ge_p_good_to_bad",
   &sat<&Sa::uplink, &Sd::ge_p_good_to_bad>, 0, 1, "probability", kProfile,
   "uplink (station -> satellite): Gilbert-Elliott: p(good -> bad) per message"},
  {"satellite.uplink_ge_p_bad_to_good",
   &sat<&Sa::uplink, &Sd::ge_p_bad_to_good>, 0, 1, "probability", kProfile,
   "uplink (station -> satellite): Gilbert-Elliott: p(bad -> good) per message"},
  {"satellite.uplink_ge_loss_good",
   &sat<&Sa::uplink, &Sd::ge_loss_good>, 0, 1, "probability", kProfile,
   "uplink (station -> satellite): Gilbert-Elliott: loss probability, good state"},
  {"satellite.uplink_ge_loss_bad",
   &sat<&Sa::uplink, &Sd::ge_loss_bad>, 0, 1, "probability", kProfile,
   "uplink (station -> satellite): Gilbert-Elliott: loss probability, bad state"},
  {"satellite.uplink_bandwidth_bps",
   &sat<&Sa::uplink, &Sd::bandwidth_bps>, 0, 1e12, "bit/s", kProfile,
   "uplink (station -> satellite): serialisation rate (FIFO); 0 = unlimited"},
  {"satellite.uplink_cost_per_byte",
   &sat<&Sa::uplink, &Sd::cost_per_byte>, 0, 1e6, "cost/byte", kProfile,
   "uplink (station -> satellite): cost per byte sent on the hop (USD in presets)"},
  {"satellite.uplink_cost_per_message",
   &sat<&Sa::uplink, &Sd::cost_per_message>, 0, 1e9, "cost/message", kProfile,
   "uplink (station -> satellite): cost per message sent on the hop"},
  {"satellite.uplink_outages",
   &sat<&Sa::uplink, &Sd::outages>, 0, 1e9, "s", kSatDesign,
   "uplink (station -> satellite): windows [[start_s, end_s], ...] losing messages"},
  {"satellite.downlink_latency_s",
   &sat<&Sa::downlink, &Sd::latency_s>, 0, 100, "s", kProfile,
   "downlink (satellite -> station): one-way propagation latency of the hop"},
  {"satellite.downlink_jitter_s",
   &sat<&Sa::downlink, &Sd::jitter_s>, 0, 100, "s", kProfile,
   "downlink (satellite -> station): latency varies uniformly in +-jitter (clamped at 0)"},
  {"satellite.downlink_loss_model",
   OptionalEnumChoice<&sat<&Sa::downlink, &Sd::loss_model>, kLossModels>::kRef, 0, 0, "-", kProfile,
   "downlink (satellite -> station): none, random or gilbert_elliott (two-state, bursty)"},
  {"satellite.downlink_loss_probability",
   &sat<&Sa::downlink, &Sd::loss_probability>, 0, 1, "probability", kProfile,
   "downlink (satellite -> station): random model: loss probability per message"},
  {"satellite.downlink_ge_p_good_to_bad",
   &sat<&Sa::downlink, &Sd::ge_p_good_to_bad>, 0, 1, "probability", kProfile,
   "downlink (satellite -> station): Gilbert-Elliott: p(good -> bad) per message"},
  {"satellite.downlink_ge_p_bad_to_good",
   &sat<&Sa::downlink, &Sd::ge_p_bad_to_good>, 0, 1, "probability", kProfile,
   "downlink (satellite -> station): Gilbert-Elliott: p(bad -> good) per message"},
  {"satellite.downlink_ge_loss_good",
   &sat<&Sa::downlink, &Sd::ge_loss_good>, 0, 1, "probability", kProfile,
   "downlink (satellite -> station): Gilbert-Elliott: loss probability, good state"},
  {"satellite.downlink_ge_loss_bad",
   &sat<&Sa::downlink, &Sd::ge_loss_bad>, 0, 1, "probability", kProfile,
   "downlink (satellite -> station): Gilbert-Elliott: loss probability, bad state"},
  {"satellite.downlink_bandwidth_bps",
   &sat<&Sa::downlink, &Sd::bandwidth_bps>, 0, 1e12, "bit/s", kProfile,
   "downlink (satellite -> station): serialisation rate (FIFO); 0 = unlimited"},
  {"satellite.downlink_cost_per_byte",
   &sat<&Sa::downlink, &Sd::cost_per_byte>, 0, 1e6, "cost/byte", kProfile,
   "downlink (satellite -> station): cost per byte sent on the hop (USD in presets)"},
  {"satellite.downlink_cost_per_message",
   &sat<&Sa::downlink, &Sd::cost_per_message>, 0, 1e9, "cost/message", kProfile,
   "downlink (satellite -> station): cost per message sent on the hop"},
  {"satellite.downlink_outages",
   &sat<&Sa::downlink, &Sd::outages>, 0, 1e9, "s", kSatDesign,
   "downlink (satellite -> station): windows [[start_s, end_s], ...] losing messages"},
};
// clang-format on

struct SectionInfo {
  std::string_view name;
  std::string_view meaning;
};

constexpr SectionInfo kSections[] = {
    {"world", "area, stations, UAV fleet, tasks per round, time"},
    {"comm", "U2G and U2U links (paper §III-B)"},
    {"compute", "onboard computation (paper §III-C)"},
    {"uav", "airframe, power model, budgets (paper §III-D, §IV)"},
    {"tasks", "task data per type [UAV video, edge video, sensor] (paper §VI-A)"},
    {"reward", "per-step reward r^t (paper §V-C)"},
    {"objective", "objective weights (paper §IV)"},
    {"sharing", "information sharing between stations (paper §V-C, Algorithm 1)"},
    {"rl", "learning agents: discrete SAC and DQN (paper §V-C, Table I)"},
    {"planners", "classical planners: GA, ALNS heuristic, exact MILP (docs/PLANNERS.md)"},
    {"satellite",
     "satellite link emulator: latency, loss, bandwidth, outages, cost (docs/SATELLITE_LINK.md)"},
};

// --- Compile-time guards: every Config member has exactly one schema entry. ---

// Counts an aggregate's members: the largest n for which T{x1, ..., xn} compiles.
struct AnyValue {
  template <class V>
  // NOLINTNEXTLINE(google-explicit-constructor): for member_count; defined because
  // std::optional's converting constructor instantiates a call to it.
  constexpr operator V() const {
    return V{};
  }
};

template <class A, class... Xs>
constexpr std::size_t member_count() {
  if constexpr (requires { A{Xs{}..., AnyValue{}}; }) {
    return member_count<A, Xs..., AnyValue>();
  } else {
    return sizeof...(Xs);
  }
}

constexpr std::string_view section_prefix_of(std::string_view key) {
  const auto dot = key.find('.');
  return dot == std::string_view::npos ? std::string_view{} : key.substr(0, dot);
}

constexpr std::size_t fields_in(std::string_view section) {
  std::size_t n = 0;
  for (const Field& f : kFields) n += section_prefix_of(f.key) == section ? 1 : 0;
  return n;
}

constexpr bool sections_contiguous_and_known() {
  std::string_view previous = "";
  std::size_t changes = 0;
  for (const Field& f : kFields) {
    const std::string_view s = section_prefix_of(f.key);
    if (s != previous) {
      ++changes;
      previous = s;
    }
  }
  // Top-level keys come first; then each section exactly once.
  return section_prefix_of(kFields[0].key).empty() && changes == std::size(kSections);
}

constexpr bool keys_unique() {
  for (std::size_t i = 0; i < std::size(kFields); ++i) {
    for (std::size_t j = i + 1; j < std::size(kFields); ++j) {
      if (kFields[i].key == kFields[j].key) return false;
    }
  }
  return true;
}

static_assert(member_count<WorldParams>() == fields_in("world"), "schema misses a world field");
static_assert(member_count<CommParams>() == fields_in("comm"), "schema misses a comm field");
static_assert(member_count<ComputeParams>() == fields_in("compute"),
              "schema misses a compute field");
static_assert(member_count<UavParams>() == fields_in("uav"), "schema misses a uav field");
static_assert(member_count<TaskParams>() == fields_in("tasks"), "schema misses a tasks field");
static_assert(member_count<RewardParams>() == fields_in("reward"), "schema misses a reward field");
static_assert(member_count<ObjectiveParams>() == fields_in("objective"),
              "schema misses an objective field");
static_assert(member_count<SharingParams>() == fields_in("sharing"),
              "schema misses a sharing field");
static_assert(member_count<RlParams>() == fields_in("rl"), "schema misses an rl field");
static_assert(member_count<PlannerParams>() == fields_in("planners"),
              "schema misses a planners field");
// The satellite section flattens its two SatelliteDirectionParams (uplink_*, downlink_*).
static_assert(member_count<SatelliteParams>() - 2 + 2 * member_count<SatelliteDirectionParams>() ==
                  fields_in("satellite"),
              "schema misses a satellite field");
static_assert(member_count<Config>() == fields_in("") + std::size(kSections),
              "Config has a top-level member or section the schema does not know");
static_assert(sections_contiguous_and_known(), "keep each section's fields together");
static_assert(keys_unique(), "duplicate key in the schema");

std::string shortest(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// Splits "1.5e+07" into mantissa "1.5", sign '+', digits "7" (leading zeros dropped).
struct Parts {
  std::string mantissa;
  char sign = '+';
  std::string exponent;  // empty when there is none
};

Parts split(const std::string& text) {
  Parts p;
  const auto e = text.find('e');
  p.mantissa = text.substr(0, e);
  if (e == std::string::npos) return p;
  std::size_t i = e + 1;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) p.sign = text[i++];
  while (i + 1 < text.size() && text[i] == '0') ++i;
  p.exponent = text.substr(i);
  return p;
}

}  // namespace

std::span<const Field> fields() { return kFields; }

const Field* find(std::string_view key) {
  const auto it = std::find_if(std::begin(kFields), std::end(kFields),
                               [key](const Field& f) { return f.key == key; });
  return it == std::end(kFields) ? nullptr : &*it;
}

bool is_section(std::string_view name) {
  return std::any_of(std::begin(kSections), std::end(kSections),
                     [name](const SectionInfo& s) { return s.name == name; });
}

std::string_view section_meaning(std::string_view section) {
  for (const SectionInfo& s : kSections) {
    if (s.name == section) return s.meaning;
  }
  return {};
}

std::string_view section_of(std::string_view key) { return section_prefix_of(key); }

std::string_view leaf_of(std::string_view key) {
  const auto dot = key.find('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

std::string_view type_name(const Field& field) {
  constexpr std::array<std::string_view, std::variant_size_v<Access>> kNames = {
      "int",
      "double",
      "uint64",
      "enum",
      "double[3]",
      "double or profile",
      "[[double, double], ...]",
      "enum"};
  return kNames[field.access.index()];
}

std::string range_text(const Field& field) {
  if (std::holds_alternative<SeedRef>(field.access)) {
    std::string text = "[0, ";
    return text.append(std::to_string(std::numeric_limits<std::uint64_t>::max())).append("]");
  }
  if (std::holds_alternative<DensityRef>(field.access)) return density_names();
  if (const auto* choice = std::get_if<ChoiceRef>(&field.access)) return choice->names();
  std::string text = "[";
  text.append(pretty_number(field.min)).append(", ").append(pretty_number(field.max)).append("]");
  if (std::holds_alternative<PerTypeRef>(field.access)) text += " each";
  if (std::holds_alternative<OptionalDoubleRef>(field.access)) text += " or profile";
  if (std::holds_alternative<WindowsRef>(field.access)) text += " each, start < end";
  return text;
}

std::string density_names() {
  std::string names;
  for (const Density d : kDensities) {
    if (!names.empty()) names += '|';
    names += to_string(d);
  }
  return names;
}

std::string value_text(const Field& field, Config& config) {
  struct Visitor {
    Config& c;
    std::string operator()(IntRef r) const { return std::to_string(r(c)); }
    std::string operator()(DoubleRef r) const { return yaml_number(r(c)); }
    std::string operator()(SeedRef r) const { return std::to_string(r(c)); }
    std::string operator()(DensityRef r) const { return to_string(r(c)); }
    std::string operator()(PerTypeRef r) const {
      std::string text = "[";
      for (const double v : r(c)) text += (text.size() > 1 ? ", " : "") + yaml_number(v);
      return text + "]";
    }
    std::string operator()(OptionalDoubleRef r) const {
      return r(c) ? yaml_number(*r(c)) : std::string("profile");
    }
    std::string operator()(WindowsRef r) const {
      std::string text = "[";
      for (const OutageWindow& w : r(c)) {
        text += (text.size() > 1 ? ", [" : "[") + yaml_number(w.start_s) + ", " +
                yaml_number(w.end_s) + "]";
      }
      return text + "]";
    }
    std::string operator()(ChoiceRef r) const { return r.get(c); }
  };
  return std::visit(Visitor{config}, field.access);
}

std::string yaml_number(double value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  Parts p = split(shortest(value));
  if (p.mantissa.find('.') == std::string::npos) p.mantissa += ".0";
  if (p.exponent.empty()) return p.mantissa;
  return p.mantissa + "e" + p.sign + p.exponent;
}

std::string pretty_number(double value) {
  if (value == kInf) return "inf";
  if (value == -kInf) return "-inf";
  const Parts p = split(shortest(value));
  if (p.exponent.empty()) return p.mantissa;
  return p.mantissa + "e" + (p.sign == '-' ? "-" : "") + p.exponent;
}

}  // namespace couav::config::schema
