// The whole run configuration as plain data. Units are SI throughout (m, s, W, J, bytes, Hz,
// FLOPs); the YAML keys carry the unit in their name. Defaults reproduce the paper's Table I;
// every default the paper does not give is documented with its source in schema.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace couav::config {

/// How task sites are spread over the area in a round (paper §VI-A: "varying densities").
enum class Density { kUniform, kClustered, kVarying };

/// Three task categories of §III (Tk^1, Tk^2, Tk^3); index 0, 1, 2.
inline constexpr int kNumTaskTypes = 3;

struct CommParams {
  double bandwidth_u2g_hz = 10e6;     // B^G, Table I
  double bandwidth_u2u_hz = 40e6;     // B^U, Table I
  double noise_power_dbm = -100.0;    // N0 * B, Table I
  double tx_power_w = 5.0;            // P_i, Table I
  double carrier_u2g_hz = 2e9;        // f_c
  double carrier_u2u_hz = 5.8e9;      // f of the U2U link
  double los_a = 9.61;                // Al-Hourani 2014, urban
  double los_b = 0.16;                // Al-Hourani 2014, urban
  double los_excess_loss_db = 1.0;    // eta_LoS, Al-Hourani 2014, urban
  double nlos_excess_loss_db = 20.0;  // eta_NLoS, Al-Hourani 2014, urban
  double antenna_gain_tx = 1.0;       // G_i (isotropic)
  double antenna_gain_rx = 1.0;       // G_j (isotropic)
  double u2u_min_rate_bps = 500e6;    // rate below which two UAVs are not "in range"
};

struct ComputeParams {
  double capacity_min_cycles_per_s = 10e9;  // Table I: [10, 20] GigaCycles
  double capacity_max_cycles_per_s = 20e9;
  double flops_per_cycle = 4.0;  // eta_f, Cortex-A72 (Raspberry Pi 4) NEON FP64 FMA
  double overhead_s = 0.5;       // tau_m
  // gamma_k, FLOPs per byte of task data (YOLOv5s ~16.5 GFLOP per frame).
  std::array<double, kNumTaskTypes> flops_per_byte = {3.0e5, 1.0e5, 1.0e3};
  double compute_power_w = 6.4;       // Raspberry Pi 4 under full load
  double max_onboard_fraction = 1.0;  // upper bound on beta_m
};

struct UavParams {
  double mass_kg = 2.0;
  int rotors = 4;                                  // n_r
  double rotor_radius_m = 0.2;                     // A_rotor = pi r^2 per rotor
  double air_density = 1.225;                      // rho, ISA sea level
  double rotor_solidity = 0.05;                    // s, Zeng 2019
  double thrust_coefficient = 0.0032;              // C_T
  double profile_drag_coefficient = 0.012;         // delta, Zeng 2019
  double induced_power_correction = 0.1;           // k, Zeng 2019
  double flat_plate_area_parallel_m2 = 0.0038;     // S_FP||
  double flat_plate_area_perpendicular_m2 = 0.05;  // S_FP_perp
  double cruise_speed_mps = 12.0;                  // V
  double cruise_low_speed_mps = 5.0;               // v_cruise,low
  double vertical_speed_mps = 3.0;                 // v_ascend = v_descend
  double battery_flight_j = 55e3;                  // B_flight (calibrated, docs/CALIBRATION.md)
  double battery_process_j = 8e3;                  // B_process (calibrated)
  double storage_bytes = 1.2e9;                    // S_i (calibrated)
};

struct TaskParams {
  // Sizes per type in bytes, §VI-A: UAV video 100-200 MB, edge video 300-500 MB, sensor 1-10 MB.
  std::array<double, kNumTaskTypes> size_min_bytes = {100e6, 300e6, 1e6};
  std::array<double, kNumTaskTypes> size_max_bytes = {200e6, 500e6, 10e6};
  std::array<double, kNumTaskTypes> priority = {3.0, 2.0, 1.0};         // Pr^1 > Pr^2 > Pr^3
  std::array<double, kNumTaskTypes> mix = {1.0 / 3, 1.0 / 3, 1.0 / 3};  // share of each type
  double video_bytes_per_s = 100e6 / 60.0;  // 100-200 MB for 1-2 min (§VI-A)
};

struct WorldParams {
  double area_m = 1500.0;    // A, Table I
  int num_stations = 4;      // Table I: 4 agents, stations at the corners
  int uavs_per_station = 4;  // 16 UAVs
  int num_tasks = 110;       // |Tk|, Table I: 110, 150, 170
  double z_min_m = 50.0;     // Table I
  double z_max_m = 100.0;    // Table I
  double dt_s = 10.0;        // length of one time step
  int max_steps = 150;       // round horizon
  // The clock fleet_sim runs (docs/SERVICES.md, "Live mode"): 0, lockstep (a step waits for
  // every answer; deterministic); x > 0, live: a step lasts dt_s / x of wall time, and an
  // answer later than that is a missed decision (real latency changes the allocation).
  double wall_clock_speedup = 0.0;
  Density density = Density::kVarying;
  double clustered_share = 0.5;  // in kVarying mode, probability that a round is clustered
  int clusters_min = 3;
  int clusters_max = 6;
  double cluster_sigma_m = 150.0;
};

struct RewardParams {
  double mu = 1.0;  // Eq. (reward)
  double omega = 1.0;
  double epsilon = 1e-4;  // per joule of processing energy
  double phi = 1.0;
};

struct ObjectiveParams {
  double alpha = 1e-5;          // per joule of flight energy, §IV objective
  double beta = 1e-5;           // per joule of processing energy
  double value_exponent = 1.0;  // tau in v_m = k_m (1 + r_m^tau)
};

/// Information sharing between stations (paper §V-C, Algorithm 1).
struct SharingParams {
  int sync_interval_steps = 10;  // T0, Table I
  double decay_lambda = 0.01;    // lambda of Algorithm 1's decay model
  int model_sync_every = 0;      // satellite syncs between parameter averagings; 0 = off
  // Learners: a candidate task another station probably holds (Algorithm 1 belief in its claim
  // at least this) is offered only when nothing else is feasible; 0 = off (the paper).
  double claim_avoid_belief = 0.0;
  // CoUAV-Pro's critic also takes what the station heard of the other stations' UAVs (paper
  // §V's Q(s, a_1..a_n), docs/LEARNING.md); 0 = off, the ablation.
  int critic_extras = 1;
};

/// Learning agents: discrete SAC (Christodoulou 2019) and DQN.
/// The learners' networks (docs/LEARNING.md). kMlp: the paper's reproduction, two hidden layers
/// over the flat observation. kSlots: one scorer shared by every candidate slot (DeepSets style),
/// with a context of the UAV's features and the mean over the filled slots.
enum class Network { kMlp, kSlots };
inline constexpr std::array<Network, 2> kNetworks = {Network::kMlp, Network::kSlots};
/// What the learners' features are divided by (docs/LEARNING.md). kConfigured: the run's own
/// maxima (its area, batteries, storage, horizon, |Tk|), the reproduction. kPhysical: fixed
/// constants (Table I's values and |Tk| = 110, whatever the run's), so that one network sees the
/// same numbers for the same physical state across areas, batteries and task counts.
enum class FeatureScale { kConfigured, kPhysical };
inline constexpr std::array<FeatureScale, 2> kFeatureScales = {FeatureScale::kConfigured,
                                                               FeatureScale::kPhysical};

struct RlParams {
  int hidden_units = 256;   // two hidden layers of this width
  double actor_lr = 1e-3;   // Table I
  double critic_lr = 1e-3;  // Table I
  double alpha_lr = 1e-3;   // temperature learning rate
  double tau = 0.005;       // Table I soft update
  double gamma = 0.99;      // Table I discount
  int batch_size = 64;      // Table I
  int replay_capacity = 100000;
  int warmup_transitions = 500;  // no update before the buffer holds this many
  int updates_per_decision = 1;  // gradient updates per new transition
  double initial_alpha = 0.1;
  double target_entropy_ratio = 0.5;  // target entropy = ratio * log(feasible actions)
  int candidates = 12;                // tasks offered to the network per decision
  double dqn_lr = 1e-3;
  double dqn_epsilon_start = 1.0;
  double dqn_epsilon_end = 0.05;
  int dqn_epsilon_decay_decisions = 20000;
  int episodes = 400;  // paper §VI-B: models saved after 400 episodes
  int threads = 1;     // torch intra-op threads (fixed for determinism)
  Network network = Network::kMlp;
  FeatureScale feature_scale = FeatureScale::kConfigured;
};

/// Classical planners (libs/planners, docs/PLANNERS.md): GA of paper §VI-A, the ALNS routing
/// heuristic and the exact MILP reference.
struct PlannerParams {
  int ga_population = 48;             // individuals (per-round allocation plans)
  int ga_generations = 400;           // generations per round
  double ga_crossover_rate = 0.9;     // probability that two parents are recombined
  double ga_mutation_rate = 0.3;      // probability that a child is mutated
  int ga_tournament_size = 3;         // tournament selection
  int ga_elites = 2;                  // best individuals copied unchanged
  int heuristic_iterations = 300;     // ALNS destroy-and-repair iterations (the cap that binds)
  double heuristic_time_limit_s = 0;  // wall-clock limit; 0 = none (results independent of speed)
  double heuristic_destroy_min_fraction = 0.1;  // of the collected tasks removed per iteration
  double heuristic_destroy_max_fraction = 0.3;
  double milp_time_limit_s = 30;  // CBC time limit; the bound is reported if it is reached
  int milp_max_tasks = 15;        // the MILP refuses larger instances
};

/// Named presets of the satellite link (docs/SATELLITE_LINK.md); kIdeal is the paper's
/// assumption: no latency, no loss, no cost.
enum class SatelliteProfile { kIdeal, kGeo, kMeo, kLeo };
inline constexpr std::array<SatelliteProfile, 4> kSatelliteProfiles = {
    SatelliteProfile::kIdeal, SatelliteProfile::kGeo, SatelliteProfile::kMeo,
    SatelliteProfile::kLeo};

/// How the satellite link applies its delays: in simulated time (steps, deterministic) or
/// against the wall clock (live deployments).
enum class LinkMode { kSimulated, kWallClock };
inline constexpr std::array<LinkMode, 2> kLinkModes = {LinkMode::kSimulated, LinkMode::kWallClock};

/// Loss model of one direction of the satellite link.
enum class LossModel { kNone, kRandom, kGilbertElliott };
inline constexpr std::array<LossModel, 3> kLossModels = {LossModel::kNone, LossModel::kRandom,
                                                         LossModel::kGilbertElliott};

/// A simulated-time interval [start_s, end_s) during which a direction of the link is down.
struct OutageWindow {
  double start_s = 0.0;
  double end_s = 0.0;
  friend bool operator==(const OutageWindow&, const OutageWindow&) = default;
};

/// One direction (uplink station -> satellite, downlink satellite -> station) of the link.
/// An empty optional ("profile" in YAML) takes the value of SatelliteParams::profile; a value
/// overrides it. Outages are not part of a profile.
struct SatelliteDirectionParams {
  std::optional<double> latency_s;         // one-way propagation latency of the hop
  std::optional<double> jitter_s;          // latency varies uniformly in +-jitter_s
  std::optional<LossModel> loss_model;     // none | random | gilbert_elliott
  std::optional<double> loss_probability;  // random model: per message
  std::optional<double> ge_p_good_to_bad;  // Gilbert-Elliott: transition per message
  std::optional<double> ge_p_bad_to_good;
  std::optional<double> ge_loss_good;  // Gilbert-Elliott: loss probability in each state
  std::optional<double> ge_loss_bad;
  std::optional<double> bandwidth_bps;     // serialisation rate; 0 = unlimited
  std::optional<double> cost_per_byte;     // cost units (USD in the profiles) per byte sent
  std::optional<double> cost_per_message;  // cost units per message sent
  std::vector<OutageWindow> outages;       // messages on the hop in these windows are lost
};

/// The satellite link emulator (services/satellite_link, docs/SATELLITE_LINK.md).
struct SatelliteParams {
  SatelliteProfile profile = SatelliteProfile::kIdeal;  // the paper's ideal link
  LinkMode mode = LinkMode::kSimulated;
  std::uint64_t seed_stream = 0x5A7E111EULL;  // the link's random streams: stream of `seed`
  SatelliteDirectionParams uplink;
  SatelliteDirectionParams downlink;
};

struct Config {
  std::uint64_t seed = 1;
  WorldParams world;
  CommParams comm;
  ComputeParams compute;
  UavParams uav;
  TaskParams tasks;
  RewardParams reward;
  ObjectiveParams objective;
  SharingParams sharing;
  RlParams rl;
  PlannerParams planners;
  SatelliteParams satellite;
};

std::string to_string(Density density);
std::string to_string(SatelliteProfile profile);
std::string to_string(LinkMode mode);
std::string to_string(LossModel model);
std::string to_string(Network network);
std::string to_string(FeatureScale scale);
/// The value named `name` ("geo", "wall_clock", "gilbert_elliott"), or nullopt.
std::optional<SatelliteProfile> satellite_profile_from_string(std::string_view name);
std::optional<LinkMode> link_mode_from_string(std::string_view name);
std::optional<LossModel> loss_model_from_string(std::string_view name);

}  // namespace couav::config
