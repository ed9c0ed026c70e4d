# couav run configuration: every key with its unit, allowed range and source.
# Written by couav::config::dump_yaml; see docs/CONFIGURATION.md. Units are SI.
# Per-type sequences are ordered [UAV video, edge video, sensor].
seed: 1                                     # -, range [0, 18446744073709551615], design decision. seed of the run's random streams (task sites, sizes, capacities)
world:                                      # area, stations, UAV fleet, tasks per round, time
  area_m: 1500.0                            # m, range [100, 1e5], Table I. A, side of the A x A area (1500 m)
  num_stations: 4                           # count, range [4, 4], Table I (4 agents; one station per corner). ground stations (agents), at the 4 corners
  uavs_per_station: 4                       # count, range [1, 16], Table I (16 UAVs = 4 stations x 4). UAVs controlled by each station
  num_tasks: 110                            # count, range [1, 1000], Table I (110, 150, 170). |Tk|, task sites per round
  z_min_m: 50.0                             # m, range [1, 1000], Table I. z_min, minimum UAV altitude
  z_max_m: 100.0                            # m, range [1, 1000], Table I. z_max, maximum UAV altitude
  dt_s: 10.0                                # s, range [0.01, 3600], design decision. length of one time step
  max_steps: 150                            # steps, range [1, 1e6], design decision. time steps per round (horizon)
  wall_clock_speedup: 0.0                   # x, range [0, 1e6], design decision (docs/SERVICES.md, Live mode). 0: lockstep (deterministic); x > 0: live, a step lasts dt_s / x of wall time and a later answer is a missed decision
  density: varying                          # -, one of uniform|clustered|varying, design decision (paper §VI-A: varying densities). how task sites are spread in a round
  clustered_share: 0.5                      # probability, range [0, 1], design decision. with density varying, probability that a round is clustered
  clusters_min: 3                           # count, range [1, 100], design decision. fewest clusters in a clustered round
  clusters_max: 6                           # count, range [1, 100], design decision. most clusters in a clustered round
  cluster_sigma_m: 150.0                    # m, range [1, 1e5], design decision. standard deviation of sites around a cluster centre
comm:                                       # U2G and U2U links (paper §III-B)
  bandwidth_u2g_hz: 1.0e+7                  # Hz, range [1000, 1e10], Table I. B^G, UAV-to-ground channel bandwidth
  bandwidth_u2u_hz: 4.0e+7                  # Hz, range [1000, 1e10], Table I. B^U, UAV-to-UAV channel bandwidth
  noise_power_dbm: -100.0                   # dBm, range [-200, 0], Table I. N0, noise power over the channel band (N0 * B)
  tx_power_w: 5.0                           # W, range [0.001, 100], Table I. P_i, UAV transmit power
  carrier_u2g_hz: 2.0e+9                    # Hz, range [1e8, 1e11], Al-Hourani et al. 2014 (2 GHz). f_c, U2G carrier frequency
  carrier_u2u_hz: 5.8e+9                    # Hz, range [1e8, 1e11], design decision (5.8 GHz ISM band). f, U2U carrier frequency
  los_a: 9.61                               # -, range [0.01, 100], Al-Hourani et al. 2014 (urban). a in P_LoS = 1 / (1 + a exp(-b (theta - a)))
  los_b: 0.16                               # 1/deg, range [0.001, 10], Al-Hourani et al. 2014 (urban). b in P_LoS (theta in degrees)
  los_excess_loss_db: 1.0                   # dB, range [0, 100], Al-Hourani et al. 2014 (urban). eta_LoS, excess loss of the LoS component
  nlos_excess_loss_db: 20.0                 # dB, range [0, 100], Al-Hourani et al. 2014 (urban). eta_NLoS, excess loss of the NLoS component
  antenna_gain_tx: 1.0                      # linear, range [0.001, 10000], design decision (isotropic). G_i, transmit antenna gain
  antenna_gain_rx: 1.0                      # linear, range [0.001, 10000], design decision (isotropic). G_j, receive antenna gain
  u2u_min_rate_bps: 5.0e+8                  # bit/s, range [0, 1e12], design decision. U2U rate below which two UAVs are not in range
compute:                                    # onboard computation (paper §III-C)
  capacity_min_cycles_per_s: 1.0e+10        # cycles/s, range [1e6, 1e12], Table I ([10, 20] GigaCycles). lower end of the per-UAV computation capacity
  capacity_max_cycles_per_s: 2.0e+10        # cycles/s, range [1e6, 1e12], Table I ([10, 20] GigaCycles). upper end of the per-UAV computation capacity
  flops_per_cycle: 4.0                      # FLOPs/cycle, range [0.1, 64], Raspberry Pi 4 datasheet (Cortex-A72). eta_f, FLOPs per cycle
  overhead_s: 0.5                           # s, range [0, 3600], design decision. tau_m, per-task system overhead
  flops_per_byte: [3.0e+5, 1.0e+5, 1000.0]  # FLOPs/byte, range [0, 1e9] each, YOLOv5s, 16.5 GFLOPs per 640x640 frame (UAV video); edge video, sensor: design decision. gamma_k per type [UAV video, edge video, sensor]
  compute_power_w: 6.4                      # W, range [0.1, 1000], Raspberry Pi 4 measurements (full load). power drawn while processing onboard
  max_onboard_fraction: 1.0                 # -, range [0, 1], paper §III-C (0 <= beta_m <= 1). upper bound on beta_m, the share processed onboard
uav:                                        # airframe, power model, budgets (paper §III-D, §IV)
  mass_kg: 2.0                              # kg, range [0.1, 100], Zeng et al. 2019 (W = 20 N). UAV mass; weight W = m g
  rotors: 4                                 # count, range [1, 16], Gong et al. 2023 (quadrotor). n_r, number of rotors
  rotor_radius_m: 0.2                       # m, range [0.01, 5], Zeng et al. 2019 (total disc area 0.503 m^2 over 4 rotors). rotor radius; A_rotor = pi r^2 per rotor
  air_density: 1.225                        # kg/m^3, range [0.1, 2], ISA sea level. rho, air density
  rotor_solidity: 0.05                      # -, range [0.001, 1], Zeng et al. 2019 (rotary-wing UAV energy model). s, rotor solidity
  thrust_coefficient: 0.0032                # -, range [1e-5, 0.1], derived: C_T = (W / n_r) / (rho A U_tip^2) at a tip speed of 100 m/s (Zeng et al. 2019 use 120 m/s). C_T, thrust coefficient
  profile_drag_coefficient: 0.012           # -, range [1e-4, 1], Zeng et al. 2019 (rotary-wing UAV energy model). delta, blade profile drag coefficient
  induced_power_correction: 0.1             # -, range [0, 1], Zeng et al. 2019 (rotary-wing UAV energy model). k, incremental correction factor of induced power
  flat_plate_area_parallel_m2: 0.0038       # m^2, range [0, 10], Zeng et al. 2019 fuselage drag d0 s A = 0.0151 m^2, divided by n_r / 2 = 2 for Eq. P_cruise's n_r / 2 factor (1/2 rho S V^3 in Zeng). S_FP||, fuselage equivalent flat-plate area, horizontal flight
  flat_plate_area_perpendicular_m2: 0.05    # m^2, range [0, 10], estimate: projected top area of a 2 kg quadrotor's frame and arms (Gong et al. 2023 model). S_FP_perp, fuselage equivalent flat-plate area, vertical flight
  cruise_speed_mps: 12.0                    # m/s, range [0.1, 50], design decision. V = v_cruise, cruise speed
  cruise_low_speed_mps: 5.0                 # m/s, range [0.1, 50], design decision. v_cruise,low, speed while collecting UAV video
  vertical_speed_mps: 3.0                   # m/s, range [0.1, 20], design decision. v_ascend = v_descend
  battery_flight_j: 55000.0                 # J, range [1, 1e9], calibrated (docs/CALIBRATION.md). B_flight, flight energy budget per round
  battery_process_j: 8000.0                 # J, range [1, 1e9], calibrated (docs/CALIBRATION.md). B_process, processing energy budget per round
  storage_bytes: 1.2e+9                     # bytes, range [1, 1e13], calibrated (docs/CALIBRATION.md). S_i, onboard storage
tasks:                                      # task data per type [UAV video, edge video, sensor] (paper §VI-A)
  size_min_bytes: [1.0e+8, 3.0e+8, 1.0e+6]  # bytes, range [1, 1e12] each, paper §VI-A. smallest task per type [UAV video, edge video, sensor]
  size_max_bytes: [2.0e+8, 5.0e+8, 1.0e+7]  # bytes, range [1, 1e12] each, paper §VI-A. largest task per type [UAV video, edge video, sensor]
  priority: [3.0, 2.0, 1.0]                 # -, range [1e-6, 1e6] each, design decision (paper §III-A only requires Pr1 > Pr2 > Pr3). Pr^CT per type [UAV video, edge video, sensor]
  mix: [0.3333333333333333, 0.3333333333333333, 0.3333333333333333]  # -, range [0, 1] each, design decision. share of each type [UAV video, edge video, sensor], normalised
  video_bytes_per_s: 1666666.6666666667     # bytes/s, range [1, 1e11], paper §VI-A (100-200 MB per 1-2 min). video data rate; collection time = size / rate
reward:                                     # per-step reward r^t (paper §V-C)
  mu: 1.0                                   # -, range [0, 1e6], design decision (the paper leaves mu unspecified). mu, reward scale
  omega: 1.0                                # -, range [0, 100], design decision (the paper leaves omega unspecified). omega, completion-rate exponent
  epsilon: 1.0e-4                           # 1/J, range [0, 1000], design decision (the paper leaves epsilon unspecified). epsilon, weight of processing energy
  phi: 1.0                                  # -, range [0, 1e6], design decision (the paper leaves Phi unspecified). Phi, overall reward scale
objective:                                  # objective weights (paper §IV)
  alpha: 1.0e-5                             # 1/J, range [0, 1000], design decision (the paper leaves alpha unspecified). alpha, weight of flight energy
  beta: 1.0e-5                              # 1/J, range [0, 1000], design decision (the paper leaves beta unspecified). beta, weight of processing energy
  value_exponent: 1.0                       # -, range [0, 100], design decision (the paper leaves tau unspecified). tau in v_m = k_m (1 + r_m^tau)
sharing:                                    # information sharing between stations (paper §V-C, Algorithm 1)
  sync_interval_steps: 10                   # steps, range [1, 1e6], Table I. T0, steps between satellite syncs of all stations
  decay_lambda: 0.01                        # 1/step, range [0, 100], design decision (Algorithm 1 leaves lambda unspecified). lambda of the decay model I_n(T) = I_n(T-1) exp(-lambda (T - T_recent))
  model_sync_every: 0                       # syncs, range [0, 1e6], design decision (optional, docs/LEARNING.md). satellite syncs between parameter averagings of the stations' networks; 0 = never
  claim_avoid_belief: 0.0                   # belief, range [0, 1], design decision (docs/LEARNING.md; 0 = the paper). learners skip a candidate another station's claim on which they believe at least this, unless nothing else is feasible; 0 = never
  critic_extras: 1                          # flag, range [0, 1], paper §V (the critic's Q(s, a_1..a_n); docs/LEARNING.md). 1: CoUAV-Pro's critics also take what the station heard of the other stations' UAVs; 0: off (ablation)
rl:                                         # learning agents: discrete SAC and DQN (paper §V-C, Table I)
  hidden_units: 256                         # count, range [1, 4096], design decision (256-256 MLP, docs/LEARNING.md). width of the two hidden layers
  actor_lr: 0.001                           # -, range [0, 1], Table I. actor learning rate
  critic_lr: 0.001                          # -, range [0, 1], Table I. critic learning rate
  alpha_lr: 0.001                           # -, range [0, 1], Christodoulou 2019 (same as the other learning rates). temperature learning rate
  tau: 0.005                                # -, range [0, 1], Table I. soft update parameter of the targets
  gamma: 0.99                               # -, range [0, 1], Table I. discount factor per decision
  batch_size: 64                            # count, range [1, 65536], Table I. minibatch size
  replay_capacity: 100000                   # transitions, range [1, 1e8], design decision (Christodoulou 2019 use 1e6). replay buffer capacity
  warmup_transitions: 500                   # transitions, range [0, 1e8], design decision. transitions collected before the first update
  updates_per_decision: 1                   # count, range [0, 1000], design decision. gradient updates per transition added to the agent's replay buffer
  initial_alpha: 0.1                        # -, range [1e-8, 100], design decision. initial SAC temperature alpha
  target_entropy_ratio: 0.5                 # -, range [0, 1], Christodoulou 2019 (0.98 of the maximum entropy; ours lower, see docs/LEARNING.md). target entropy as a share of log(number of feasible actions)
  candidates: 12                            # count, range [1, 256], design decision (docs/LEARNING.md). feasible tasks offered to the network per decision
  dqn_lr: 0.001                             # -, range [0, 1], design decision (as Table I). DQN learning rate
  dqn_epsilon_start: 1.0                    # probability, range [0, 1], Mnih et al. 2015. initial exploration rate
  dqn_epsilon_end: 0.05                     # probability, range [0, 1], Mnih et al. 2015 (0.1; ours 0.05). final exploration rate
  dqn_epsilon_decay_decisions: 20000        # decisions, range [1, 1e9], design decision. decisions over which epsilon falls linearly
  episodes: 400                             # episodes, range [1, 1e7], paper §VI-B (models saved after 400 episodes). training episodes (rounds)
  threads: 1                                # count, range [1, 256], design decision (fixed for determinism). torch intra-op threads
  network: mlp                              # -, one of mlp|slots, design decision (docs/LEARNING.md; mlp reproduces the paper). the learners' networks: mlp over the flat observation, or slots (one scorer shared by every candidate)
  feature_scale: configured                 # -, one of configured|physical, design decision (docs/LEARNING.md; configured reproduces the paper). what the features are divided by: the run's own maxima (configured), or fixed constants, Table I's values and 110 tasks (physical)
planners:                                   # classical planners: GA, ALNS heuristic, exact MILP (docs/PLANNERS.md)
  ga_population: 48                         # count, range [2, 1e5], design decision (docs/PLANNERS.md). GA: individuals, each a per-round allocation plan
  ga_generations: 400                       # count, range [0, 1e7], design decision (docs/PLANNERS.md). GA: generations per round
  ga_crossover_rate: 0.9                    # probability, range [0, 1], design decision (docs/PLANNERS.md). GA: probability that two parents are recombined (order and uniform crossover)
  ga_mutation_rate: 0.3                     # probability, range [0, 1], design decision (docs/PLANNERS.md). GA: probability that a child mutates
  ga_tournament_size: 3                     # count, range [1, 1000], design decision (docs/PLANNERS.md). GA: tournament size of the selection (at most the population)
  ga_elites: 2                              # count, range [0, 1000], design decision (docs/PLANNERS.md). GA: best individuals copied unchanged to the next generation (fewer than the population)
  heuristic_iterations: 300                 # count, range [0, 1e8], design decision (docs/PLANNERS.md). ALNS: destroy-and-repair iterations per round (the cap that binds by default)
  heuristic_time_limit_s: 0.0               # s, range [0, 1e6], design decision (docs/PLANNERS.md). ALNS: wall-clock limit per round; 0 = none, so results do not depend on machine speed
  heuristic_destroy_min_fraction: 0.1       # -, range [0, 1], Ropke & Pisinger 2006 (ALNS). ALNS: fewest collected tasks removed per iteration, as a share
  heuristic_destroy_max_fraction: 0.3       # -, range [0, 1], Ropke & Pisinger 2006 (ALNS). ALNS: most collected tasks removed per iteration, as a share
  milp_time_limit_s: 30.0                   # s, range [0.01, 1e6], design decision (docs/PLANNERS.md). MILP: CBC time limit; if reached, the best bound is reported with the incumbent
  milp_max_tasks: 15                        # count, range [1, 63], design decision (docs/PLANNERS.md). MILP: largest instance (|Tk|) it accepts; routes are enumerated, so keep it small
satellite:                                  # satellite link emulator: latency, loss, bandwidth, outages, cost (docs/SATELLITE_LINK.md)
  profile: ideal                            # -, one of ideal|geo|meo|leo, design decision (ideal = the paper's assumption; presets in docs/SATELLITE_LINK.md). preset for every per-direction value left at profile
  mode: simulated                           # -, one of simulated|wall_clock, design decision (docs/SATELLITE_LINK.md). simulated: delays in simulated steps (experiments); wall_clock: held in real time (live)
  seed_stream: 1518211358                   # -, range [0, 18446744073709551615], design decision (docs/SATELLITE_LINK.md). stream of `seed` the link draws from (one sub-stream per direction and station)
  uplink_latency_s: profile                 # s, range [0, 100] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): one-way propagation latency of the hop
  uplink_jitter_s: profile                  # s, range [0, 100] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): latency varies uniformly in +-jitter (clamped at 0)
  uplink_loss_model: profile                # -, one of profile|none|random|gilbert_elliott, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): none, random or gilbert_elliott (two-state, bursty)
  uplink_loss_probability: profile          # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): random model: loss probability per message
  uplink_ge_p_good_to_bad: profile          # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): Gilbert-Elliott: p(good -> bad) per message
  uplink_ge_p_bad_to_good: profile          # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): Gilbert-Elliott: p(bad -> good) per message
  uplink_ge_loss_good: profile              # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): Gilbert-Elliott: loss probability, good state
  uplink_ge_loss_bad: profile               # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): Gilbert-Elliott: loss probability, bad state
  uplink_bandwidth_bps: profile             # bit/s, range [0, 1e12] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): serialisation rate (FIFO); 0 = unlimited
  uplink_cost_per_byte: profile             # cost/byte, range [0, 1e6] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): cost per byte sent on the hop (USD in presets)
  uplink_cost_per_message: profile          # cost/message, range [0, 1e9] or profile, satellite.profile (docs/SATELLITE_LINK.md). uplink (station -> satellite): cost per message sent on the hop
  uplink_outages: []                        # s, range [0, 1e9] each, start < end, design decision (docs/SATELLITE_LINK.md). uplink (station -> satellite): windows [[start_s, end_s], ...] losing messages
  downlink_latency_s: profile               # s, range [0, 100] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): one-way propagation latency of the hop
  downlink_jitter_s: profile                # s, range [0, 100] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): latency varies uniformly in +-jitter (clamped at 0)
  downlink_loss_model: profile              # -, one of profile|none|random|gilbert_elliott, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): none, random or gilbert_elliott (two-state, bursty)
  downlink_loss_probability: profile        # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): random model: loss probability per message
  downlink_ge_p_good_to_bad: profile        # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): Gilbert-Elliott: p(good -> bad) per message
  downlink_ge_p_bad_to_good: profile        # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): Gilbert-Elliott: p(bad -> good) per message
  downlink_ge_loss_good: profile            # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): Gilbert-Elliott: loss probability, good state
  downlink_ge_loss_bad: profile             # probability, range [0, 1] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): Gilbert-Elliott: loss probability, bad state
  downlink_bandwidth_bps: profile           # bit/s, range [0, 1e12] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): serialisation rate (FIFO); 0 = unlimited
  downlink_cost_per_byte: profile           # cost/byte, range [0, 1e6] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): cost per byte sent on the hop (USD in presets)
  downlink_cost_per_message: profile        # cost/message, range [0, 1e9] or profile, satellite.profile (docs/SATELLITE_LINK.md). downlink (satellite -> station): cost per message sent on the hop
  downlink_outages: []                      # s, range [0, 1e9] each, start < end, design decision (docs/SATELLITE_LINK.md). downlink (satellite -> station): windows [[start_s, end_s], ...] losing messages
