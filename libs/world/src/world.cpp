#include "couav/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "couav/model/communication.hpp"
#include "couav/model/formulation.hpp"
#include "couav/world/feasibility.hpp"

namespace couav::world {

std::string to_string(UavPhase phase) {
  switch (phase) {
    case UavPhase::kAtDepot: return "at_depot";
    case UavPhase::kIdle: return "idle";
    case UavPhase::kFlyingToTask: return "flying";
    case UavPhase::kCollecting: return "collecting";
    case UavPhase::kReturning: return "returning";
    case UavPhase::kLanded: return "landed";
  }
  return "unknown";
}

std::string to_string(InformationMode mode) {
  switch (mode) {
    case InformationMode::kOwn: return "own";
    case InformationMode::kShared: return "shared";
    case InformationMode::kGlobal: return "global";
  }
  return "unknown";
}

namespace {

// Slack for floating-point comparisons of energies (J), times (s) and bytes.
constexpr double kSlack = kFeasibilitySlack;

bool is_airborne(UavPhase phase) {
  return phase == UavPhase::kIdle || phase == UavPhase::kFlyingToTask ||
         phase == UavPhase::kCollecting || phase == UavPhase::kReturning;
}

// Plain little-endian-host binary fields for save_state(); the reader checks every bound.
class StateWriter {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_arithmetic_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void put(const Vec3& v) {
    put(v.x());
    put(v.y());
    put(v.z());
  }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    for (const T& x : v) put(x);
  }
  [[nodiscard]] std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class StateReader {
 public:
  StateReader(std::string_view in, std::string_view what) : in_(in), what_(what) {}
  template <class T>
  void get(T& value) {
    static_assert(std::is_arithmetic_v<T>);
    if (in_.size() - pos_ < sizeof value) fail("truncated");
    std::memcpy(&value, in_.data() + pos_, sizeof value);
    pos_ += sizeof value;
  }
  void get(Vec3& v) {
    double x = 0;
    double y = 0;
    double z = 0;
    get(x);
    get(y);
    get(z);
    v = Vec3(x, y, z);
  }
  template <class T>
  void get_vector(std::vector<T>& v, std::size_t expected_size, const char* field) {
    std::uint64_t size = 0;
    get(size);
    if (size != expected_size) {
      fail(std::string(field) + " has " + std::to_string(size) + " entries, expected " +
           std::to_string(expected_size));
    }
    v.resize(expected_size);
    for (T& x : v) get(x);
  }
  void finish() const {
    if (pos_ != in_.size()) fail("trailing bytes");
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::invalid_argument(std::string(what_) + ": world state " + why);
  }

 private:
  std::string_view in_;
  std::string_view what_;
  std::size_t pos_ = 0;
};

constexpr std::uint32_t kStateMagic = 0x57535431;  // "WST1"

}  // namespace

struct World::Impl {
  config::Config cfg;
  WorldOptions options;
  Scenario scenario;
  std::unique_ptr<CostModel> costs;
  double encounter_range_m = 0.0;

  std::vector<UavState> uavs;
  std::vector<int> collector;      // per task: UAV that collected it, -1
  std::vector<int> collecting_by;  // per task: UAV collecting it now, -1
  std::vector<double> fraction;    // per task: CR_m, the onboard fraction processed
  std::vector<StationKnowledge> knowledge;
  std::vector<StationObservation> observations;
  std::vector<std::uint8_t> in_range;     // [uav * n + uav] at the previous step
  std::vector<int> claimed_this_step;     // scratch for action validation: per task, claiming UAV
  std::vector<std::uint32_t> claim_bits;  // per task, see update_claims()

  int step = 0;
  double time = 0.0;
  int tasks_collected = 0;
  double total_reward = 0.0;
  int duplicate_visits = 0;
  int encounters = 0;
  int satellite_messages = 0;
  double satellite_bytes = 0.0;
  int decisions = 0;
  std::vector<double> step_rewards;
  std::vector<double> uav_step_rewards;

  Impl(const config::Config& c, WorldOptions o) : cfg(c), options(o) {
    encounter_range_m = model::u2u_range_m(cfg.comm);
  }

  [[nodiscard]] int num_stations() const { return static_cast<int>(scenario.stations.size()); }
  [[nodiscard]] int num_tasks() const { return scenario.num_tasks(); }
  [[nodiscard]] double horizon() const { return cfg.world.max_steps * cfg.world.dt_s; }
  [[nodiscard]] Vec3 cruise_point(int task) const {
    const Vec3& p = scenario.tasks[static_cast<std::size_t>(task)].position;
    return {p.x(), p.y(), cfg.world.z_max_m};
  }

  void reset(Scenario s) {
    scenario = std::move(s);
    costs = std::make_unique<CostModel>(cfg, scenario);
    const int n = scenario.num_uavs();
    const auto tasks = static_cast<std::size_t>(num_tasks());
    uavs.assign(static_cast<std::size_t>(n), UavState{});
    for (int u = 0; u < n; ++u) {
      UavState& uav = uavs[static_cast<std::size_t>(u)];
      uav.id = u;
      uav.station = scenario.station_of(u);
      uav.position = scenario.stations[static_cast<std::size_t>(uav.station)].position;
      uav.battery_flight_j = cfg.uav.battery_flight_j;
      uav.battery_process_j = cfg.uav.battery_process_j;
      uav.processing_time_left_s = horizon();
      uav.storage_free_bytes = cfg.uav.storage_bytes;
    }
    collector.assign(tasks, -1);
    collecting_by.assign(tasks, -1);
    fraction.assign(tasks, 0.0);
    claimed_this_step.assign(tasks, -1);
    claim_bits.assign(tasks, 0);
    knowledge.assign(
        static_cast<std::size_t>(num_stations()),
        StationKnowledge{std::vector<int>(tasks, -1), std::vector<int>(tasks, -1),
                         std::vector<int>(static_cast<std::size_t>(num_stations()), -1)});
    in_range.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
    step = 0;
    time = 0.0;
    tasks_collected = 0;
    total_reward = 0.0;
    duplicate_visits = 0;
    encounters = 0;
    satellite_messages = 0;
    satellite_bytes = 0.0;
    decisions = 0;
    step_rewards.assign(static_cast<std::size_t>(num_stations()), 0.0);
    uav_step_rewards.assign(static_cast<std::size_t>(n), 0.0);
    observations.assign(static_cast<std::size_t>(num_stations()), StationObservation{});
    if (options.information == InformationMode::kGlobal && !options.external_satellite) {
      share_globally();
    }
    build_observations();
  }

  [[nodiscard]] bool done() const {
    if (step >= cfg.world.max_steps) return true;
    return std::all_of(uavs.begin(), uavs.end(),
                       [](const UavState& u) { return u.phase == UavPhase::kLanded; });
  }

  // --- Knowledge and sharing ---------------------------------------------------------------

  // claim_bits[m]: bit g set when a UAV of station g flies to or collects task m.
  void update_claims() {
    std::fill(claim_bits.begin(), claim_bits.end(), 0);
    for (const UavState& u : uavs) {
      if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
        claim_bits[static_cast<std::size_t>(u.target_task)] |= 1U
                                                               << static_cast<unsigned>(u.station);
      }
    }
  }

  [[nodiscard]] bool claimed_by_domain(int task, int station) const {
    const unsigned bits = claim_bits[static_cast<std::size_t>(task)];
    if (options.information == InformationMode::kGlobal) return bits != 0;
    return ((bits >> static_cast<unsigned>(station)) & 1U) != 0;
  }

  // Station `to` receives what station `from` knows: its collections (own and learned) and
  // the current claims of its own UAVs.
  void merge(int from, int to) {
    if (from == to) return;
    StationKnowledge& dst = knowledge[static_cast<std::size_t>(to)];
    const StationKnowledge& src = knowledge[static_cast<std::size_t>(from)];
    for (std::size_t m = 0; m < dst.collected_since.size(); ++m) {
      if (src.collected_since[m] >= 0 && dst.collected_since[m] < 0) dst.collected_since[m] = step;
    }
    for (const UavState& u : uavs) {
      if (u.station != from) continue;
      if (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) {
        dst.claimed_since[static_cast<std::size_t>(u.target_task)] = step;
      }
    }
    dst.last_heard_step[static_cast<std::size_t>(from)] = step;
  }

  [[nodiscard]] double knowledge_payload_bytes() const {
    return options.knowledge_bytes_per_task * num_tasks() +
           options.knowledge_bytes_per_uav * scenario.uavs_per_station;
  }

  // Every station learns everything (satellite sync, or the centralised methods' global view).
  void share_globally() {
    const int g = num_stations();
    // Merge through a common view so the result does not depend on the order of stations.
    std::vector<StationKnowledge> before = knowledge;
    for (int to = 0; to < g; ++to) {
      for (int from = 0; from < g; ++from) {
        if (from == to) continue;
        StationKnowledge& dst = knowledge[static_cast<std::size_t>(to)];
        const StationKnowledge& src = before[static_cast<std::size_t>(from)];
        for (std::size_t m = 0; m < dst.collected_since.size(); ++m) {
          if (src.collected_since[m] >= 0 && dst.collected_since[m] < 0) {
            dst.collected_since[m] = step;
          }
        }
        for (const UavState& u : uavs) {
          if (u.station == from &&
              (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting)) {
            dst.claimed_since[static_cast<std::size_t>(u.target_task)] = step;
          }
        }
        dst.last_heard_step[static_cast<std::size_t>(from)] = step;
      }
    }
    // Each station uploads its news once; the satellite relays one copy to each other station
    // (as the satellite_link service counts them).
    satellite_messages += g + g * (g - 1);
    satellite_bytes += static_cast<double>(g + g * (g - 1)) * knowledge_payload_bytes();
  }

  [[nodiscard]] bool sync_due() const {
    if (options.information == InformationMode::kGlobal) return true;
    return options.information == InformationMode::kShared && step > 0 &&
           step % cfg.sharing.sync_interval_steps == 0;
  }

  [[nodiscard]] std::vector<StationNews> news() const {
    std::vector<StationNews> all(static_cast<std::size_t>(num_stations()));
    for (int g = 0; g < num_stations(); ++g) {
      StationNews& n = all[static_cast<std::size_t>(g)];
      n.from_station = g;
      n.sent_step = step;
      n.payload_bytes = knowledge_payload_bytes();
      const StationKnowledge& k = knowledge[static_cast<std::size_t>(g)];
      for (int m = 0; m < num_tasks(); ++m) {
        if (k.collected_since[static_cast<std::size_t>(m)] >= 0) n.collected.push_back(m);
      }
      for (const UavState& u : uavs) {
        if (u.station == g &&
            (u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting)) {
          n.claimed.push_back(u.target_task);
        }
      }
    }
    return all;
  }

  // The merge of share_globally(), from news that crossed an external link.
  void receive(std::span<const NewsDelivery> deliveries) {
    const int g = num_stations();
    for (std::size_t i = 0; i < deliveries.size(); ++i) {
      const NewsDelivery& d = deliveries[i];
      const std::string where = "delivery " + std::to_string(i) + ": ";
      if (d.to_station < 0 || d.to_station >= g) {
        throw std::invalid_argument(where + "to_station " + std::to_string(d.to_station) +
                                    " is not a station");
      }
      if (d.news.from_station < 0 || d.news.from_station >= g ||
          d.news.from_station == d.to_station) {
        throw std::invalid_argument(where + "news.from_station " +
                                    std::to_string(d.news.from_station) + " is invalid");
      }
      if (d.news.sent_step < 0 || d.news.sent_step > step) {
        throw std::invalid_argument(where + "news.sent_step " + std::to_string(d.news.sent_step) +
                                    " is not in [0, " + std::to_string(step) + "]");
      }
      for (const std::vector<int>* list : {&d.news.collected, &d.news.claimed}) {
        for (int m : *list) {
          if (m < 0 || m >= num_tasks()) {
            throw std::invalid_argument(where + "news task " + std::to_string(m) +
                                        " is out of range");
          }
        }
      }
    }
    for (const NewsDelivery& d : deliveries) {
      StationKnowledge& dst = knowledge[static_cast<std::size_t>(d.to_station)];
      for (int m : d.news.collected) {
        if (dst.collected_since[static_cast<std::size_t>(m)] < 0) {
          dst.collected_since[static_cast<std::size_t>(m)] = step;
        }
      }
      for (int m : d.news.claimed) dst.claimed_since[static_cast<std::size_t>(m)] = step;
      int& heard = dst.last_heard_step[static_cast<std::size_t>(d.news.from_station)];
      heard = std::max(heard, d.news.sent_step);
    }
    build_observations();
  }

  void detect_encounters() {
    const int n = scenario.num_uavs();
    const double range2 = encounter_range_m * encounter_range_m;
    for (int i = 0; i < n; ++i) {
      const UavState& a = uavs[static_cast<std::size_t>(i)];
      for (int j = i + 1; j < n; ++j) {
        const UavState& b = uavs[static_cast<std::size_t>(j)];
        auto& was = in_range[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                             static_cast<std::size_t>(j)];
        const bool now = range2 > 0.0 && a.station != b.station && is_airborne(a.phase) &&
                         is_airborne(b.phase) && (a.position - b.position).squaredNorm() <= range2;
        if (now && !was) ++encounters;
        was = now ? 1 : 0;
        if (now && options.information == InformationMode::kShared) {
          merge(a.station, b.station);
          merge(b.station, a.station);
        }
      }
    }
  }

  // --- Feasibility masks ---------------------------------------------------------------------

  void fill_mask(const UavState& uav, std::vector<std::uint8_t>& mask) const {
    const int tasks = num_tasks();
    mask.assign(static_cast<std::size_t>(tasks) + 1U, 0);
    mask[static_cast<std::size_t>(tasks)] = 1;  // return is always feasible
    const StationKnowledge& known = knowledge[static_cast<std::size_t>(uav.station)];
    const DecisionPoint from{uav.station, uav.phase == UavPhase::kAtDepot ? -1 : uav.last_task};
    const double time_left = horizon() - time;
    const Budgets left{uav.battery_flight_j, uav.battery_process_j, uav.processing_time_left_s,
                       uav.storage_free_bytes};
    const DecisionBounds bounds = decision_bounds(*costs, left, time_left, cfg.world.dt_s);
    for (int m = 0; m < tasks; ++m) {
      const auto mi = static_cast<std::size_t>(m);
      // Cheapest tests first: this runs |Tk| times per decision.
      if (known.collected_since[mi] >= 0 || m == uav.last_task) continue;
      if (claimed_by_domain(m, uav.station)) continue;
      if (!can_collect(*costs, scenario, uav.id, m, costs->leg_distance_m(from, m),
                       costs->return_distance_m(m, uav.station), left, bounds)) {
        continue;
      }
      mask[mi] = 1;
    }
  }

  void build_observations() {
    update_claims();
    for (int g = 0; g < num_stations(); ++g) {
      StationObservation& obs = observations[static_cast<std::size_t>(g)];
      obs.station = g;
      obs.step = step;
      obs.time_s = time;
      const auto first =
          static_cast<std::size_t>(g) * static_cast<std::size_t>(scenario.uavs_per_station);
      obs.own_uavs = std::span<const UavState>(uavs).subspan(
          first, static_cast<std::size_t>(scenario.uavs_per_station));
      obs.knowledge = &knowledge[static_cast<std::size_t>(g)];
      obs.deciding_uavs.clear();
      std::size_t k = 0;
      if (!done()) {
        for (const UavState& u : obs.own_uavs) {
          if (u.phase != UavPhase::kAtDepot && u.phase != UavPhase::kIdle) continue;
          obs.deciding_uavs.push_back(u.id);
          if (obs.masks.size() <= k) obs.masks.emplace_back();
          fill_mask(u, obs.masks[k]);
          ++k;
        }
      }
      obs.masks.resize(k);
    }
  }

  // --- Actions -------------------------------------------------------------------------------

  const std::vector<std::uint8_t>& mask_of(int uav) const {
    const UavState& u = uavs[static_cast<std::size_t>(uav)];
    const StationObservation& obs = observations[static_cast<std::size_t>(u.station)];
    for (std::size_t i = 0; i < obs.deciding_uavs.size(); ++i) {
      if (obs.deciding_uavs[i] == uav) return obs.masks[i];
    }
    throw std::invalid_argument("action for UAV " + std::to_string(uav) +
                                ", which is not deciding at step " + std::to_string(step));
  }

  void apply(const Action& action) {
    if (action.uav < 0 || action.uav >= scenario.num_uavs()) {
      throw std::invalid_argument("action.uav " + std::to_string(action.uav) + " out of range");
    }
    const auto& mask = mask_of(action.uav);
    UavState& uav = uavs[static_cast<std::size_t>(action.uav)];
    if (action.choice < 0 || action.choice > num_tasks()) {
      throw std::invalid_argument("action.choice " + std::to_string(action.choice) + " for UAV " +
                                  std::to_string(action.uav) + " out of range");
    }
    if (mask[static_cast<std::size_t>(action.choice)] == 0) {
      throw std::invalid_argument("action.choice " + std::to_string(action.choice) +
                                  " is masked for UAV " + std::to_string(action.uav));
    }
    ++decisions;
    if (action.choice == num_tasks()) {
      if (uav.phase == UavPhase::kAtDepot) {
        uav.phase = UavPhase::kLanded;  // stays home this round
      } else {
        uav.phase = UavPhase::kReturning;
        uav.target_task = -1;
        start_leg(uav, costs->return_distance_m(uav.last_task, uav.station));
      }
      return;
    }
    // Two UAVs of one decision domain may not claim the same task in the same step.
    int& other = claimed_this_step[static_cast<std::size_t>(action.choice)];
    if (other >= 0 && (options.information == InformationMode::kGlobal ||
                       uavs[static_cast<std::size_t>(other)].station == uav.station)) {
      throw std::invalid_argument("action.choice " + std::to_string(action.choice) +
                                  " given to UAV " + std::to_string(action.uav) + " and UAV " +
                                  std::to_string(other) + " in one step");
    }
    other = action.uav;
    const DecisionPoint from{uav.station, uav.phase == UavPhase::kAtDepot ? -1 : uav.last_task};
    if (uav.phase == UavPhase::kAtDepot) uav.takeoff_time_s = time;
    uav.phase = UavPhase::kFlyingToTask;
    uav.target_task = action.choice;
    start_leg(uav, costs->leg_distance_m(from, action.choice));
  }

  static void start_leg(UavState& uav, double length) {
    uav.leg_start = uav.position;
    uav.leg_length_m = length;
    uav.remaining = length;
  }

  // --- Dynamics ------------------------------------------------------------------------------

  Vec3 leg_end(const UavState& uav) const {
    if (uav.phase == UavPhase::kReturning) {
      return scenario.stations[static_cast<std::size_t>(uav.station)].position;
    }
    return cruise_point(uav.target_task);
  }

  // Position along the current leg, interpolated on the chord by the fraction flown.
  void update_leg_position(UavState& uav) const {
    const double flown = uav.leg_length_m <= 0.0 ? 1.0 : 1.0 - uav.remaining / uav.leg_length_m;
    uav.position = uav.leg_start + flown * (leg_end(uav) - uav.leg_start);
  }

  void spend_flight(UavState& uav, double energy, double seconds) {
    uav.battery_flight_j -= energy;
    uav.flight_energy_j += energy;
    uav.airborne_time_s += seconds;
  }

  void arrive(UavState& uav) {
    const int m = uav.target_task;
    const auto mi = static_cast<std::size_t>(m);
    uav.position = cruise_point(m);
    uav.last_task = m;
    if (collector[mi] >= 0 || collecting_by[mi] >= 0) {
      // Someone else got here first: a wasted trip. The ground node tells the UAV.
      ++duplicate_visits;
      StationKnowledge& known = knowledge[static_cast<std::size_t>(uav.station)];
      if (known.collected_since[mi] < 0) known.collected_since[mi] = step;
      uav.target_task = -1;
      uav.phase = UavPhase::kIdle;
      return;
    }
    collecting_by[mi] = uav.id;
    uav.phase = UavPhase::kCollecting;
    uav.remaining = costs->collection_time_s(m);
  }

  void finish_collection(UavState& uav) {
    const int m = uav.target_task;
    const auto mi = static_cast<std::size_t>(m);
    const Task& task = scenario.tasks[mi];
    collecting_by[mi] = -1;
    collector[mi] = uav.id;
    ++tasks_collected;
    ++uav.tasks_collected;
    // Onboard processing runs in the background with what energy and time remain (lim2, D_m).
    const double p =
        costs->affordable_fraction(m, uav.id, uav.battery_process_j, uav.processing_time_left_s);
    const double energy = p * costs->full_processing_energy_j(m, uav.id);
    uav.battery_process_j -= energy;
    uav.processing_energy_j += energy;
    uav.processing_time_left_s -= costs->processing_time_s(m, uav.id, p);
    uav.storage_free_bytes -= model::stored_bytes(task.size_bytes, p);
    fraction[mi] = p;
    knowledge[static_cast<std::size_t>(uav.station)].collected_since[mi] = step;
    const double collection_rate = static_cast<double>(tasks_collected) / num_tasks();
    const auto& r = cfg.reward;
    const double reward = model::reward_term(collection_rate, p, task.priority, energy, r.mu,
                                             r.omega, r.epsilon, r.phi);
    step_rewards[static_cast<std::size_t>(uav.station)] += reward;
    uav_step_rewards[static_cast<std::size_t>(uav.id)] += reward;
    uav.target_task = -1;
    uav.phase = UavPhase::kIdle;
  }

  void advance(UavState& uav) {
    double budget = cfg.world.dt_s;
    const double speed = costs->cruise_speed_mps();
    while (budget > 0.0) {
      switch (uav.phase) {
        case UavPhase::kAtDepot:
        case UavPhase::kLanded: return;
        case UavPhase::kIdle: {
          // Hover until the next decision point (the mask reserved this energy).
          spend_flight(uav, costs->hover_power_w() * budget, budget);
          budget = 0.0;
          break;
        }
        case UavPhase::kFlyingToTask:
        case UavPhase::kReturning: {
          const double needed = uav.remaining / speed;
          const double t = std::min(needed, budget);
          spend_flight(uav, costs->flight_energy_j(t * speed), t);
          budget -= t;
          if (needed <= t) {
            uav.remaining = 0.0;
            if (uav.phase == UavPhase::kReturning) {
              uav.position = scenario.stations[static_cast<std::size_t>(uav.station)].position;
              uav.phase = UavPhase::kLanded;
              uav.landing_time_s = time + (cfg.world.dt_s - budget);
              return;
            }
            arrive(uav);
          } else {
            uav.remaining -= t * speed;
            update_leg_position(uav);
          }
          break;
        }
        case UavPhase::kCollecting: {
          const int m = uav.target_task;
          const double total = costs->collection_time_s(m);
          const double t = std::min(uav.remaining, budget);
          const double power = total > 0.0 ? costs->collection_energy_j(m) / total : 0.0;
          spend_flight(uav, power * t, t);
          budget -= t;
          uav.remaining -= t;
          if (uav.remaining <= kSlack) {
            uav.remaining = 0.0;
            finish_collection(uav);
          }
          break;
        }
      }
    }
  }

  StepResult step_once(std::span<const Action> actions) {
    if (done()) throw std::logic_error("World::step called after the round is done");
    std::fill(claimed_this_step.begin(), claimed_this_step.end(), -1);
    std::size_t expected = 0;
    for (const auto& obs : observations) expected += obs.deciding_uavs.size();
    std::vector<std::uint8_t> seen(static_cast<std::size_t>(scenario.num_uavs()), 0);
    for (const Action& a : actions) {
      if (a.uav >= 0 && a.uav < scenario.num_uavs()) {
        if (seen[static_cast<std::size_t>(a.uav)]++) {
          throw std::invalid_argument("two actions for UAV " + std::to_string(a.uav));
        }
      }
      apply(a);
    }
    if (actions.size() != expected) {
      throw std::invalid_argument("expected " + std::to_string(expected) + " actions, got " +
                                  std::to_string(actions.size()));
    }
    std::fill(step_rewards.begin(), step_rewards.end(), 0.0);
    std::fill(uav_step_rewards.begin(), uav_step_rewards.end(), 0.0);
    for (UavState& uav : uavs) advance(uav);
    time += cfg.world.dt_s;
    detect_encounters();
    ++step;
    if (sync_due() && !options.external_satellite) share_globally();
    StepResult result;
    result.rewards = step_rewards;
    result.uav_rewards = uav_step_rewards;
    for (double r : step_rewards) total_reward += r;
    build_observations();
    result.done = done();
    return result;
  }

  [[nodiscard]] std::string save_state() const {
    StateWriter w;
    w.put(kStateMagic);
    w.put(static_cast<std::int32_t>(scenario.num_uavs()));
    w.put(static_cast<std::int32_t>(num_tasks()));
    w.put(step);
    w.put(time);
    w.put(tasks_collected);
    w.put(total_reward);
    w.put(duplicate_visits);
    w.put(encounters);
    w.put(satellite_messages);
    w.put(satellite_bytes);
    w.put(decisions);
    for (const UavState& u : uavs) {
      w.put(static_cast<std::uint8_t>(u.phase));
      w.put(u.position);
      w.put(u.last_task);
      w.put(u.target_task);
      w.put(u.leg_start);
      w.put(u.leg_length_m);
      w.put(u.remaining);
      w.put(u.battery_flight_j);
      w.put(u.battery_process_j);
      w.put(u.processing_time_left_s);
      w.put(u.storage_free_bytes);
      w.put(u.flight_energy_j);
      w.put(u.processing_energy_j);
      w.put(u.airborne_time_s);
      w.put(u.takeoff_time_s);
      w.put(u.landing_time_s);
      w.put(u.tasks_collected);
    }
    w.put_vector(collector);
    w.put_vector(collecting_by);
    w.put_vector(fraction);
    for (const StationKnowledge& k : knowledge) {
      w.put_vector(k.collected_since);
      w.put_vector(k.claimed_since);
      w.put_vector(k.last_heard_step);
    }
    w.put_vector(in_range);
    w.put_vector(step_rewards);
    w.put_vector(uav_step_rewards);
    return w.take();
  }

  void load_state(std::string_view state, std::string_view what) {
    StateReader r(state, what);
    std::uint32_t magic = 0;
    r.get(magic);
    if (magic != kStateMagic) r.fail("has a wrong magic number");
    std::int32_t n = 0;
    std::int32_t tasks = 0;
    r.get(n);
    r.get(tasks);
    if (n != scenario.num_uavs() || tasks != num_tasks()) {
      r.fail("is of " + std::to_string(n) + " UAVs and " + std::to_string(tasks) +
             " tasks, this world has " + std::to_string(scenario.num_uavs()) + " and " +
             std::to_string(num_tasks()));
    }
    // All or nothing: read into copies, so a malformed state changes nothing.
    struct {
      int step, tasks_collected, duplicate_visits, encounters, satellite_messages, decisions;
      double time, total_reward, satellite_bytes;
      std::vector<UavState> uavs;
      std::vector<int> collector, collecting_by;
      std::vector<double> fraction;
      std::vector<StationKnowledge> knowledge;
      std::vector<std::uint8_t> in_range;
      std::vector<double> step_rewards, uav_step_rewards;
    } next{};
    next.uavs = uavs;
    next.knowledge = knowledge;
    r.get(next.step);
    r.get(next.time);
    r.get(next.tasks_collected);
    r.get(next.total_reward);
    r.get(next.duplicate_visits);
    r.get(next.encounters);
    r.get(next.satellite_messages);
    r.get(next.satellite_bytes);
    r.get(next.decisions);
    for (UavState& u : next.uavs) {
      std::uint8_t phase = 0;
      r.get(phase);
      if (phase > static_cast<std::uint8_t>(UavPhase::kLanded)) r.fail("has a bad UAV phase");
      u.phase = static_cast<UavPhase>(phase);
      r.get(u.position);
      r.get(u.last_task);
      r.get(u.target_task);
      r.get(u.leg_start);
      r.get(u.leg_length_m);
      r.get(u.remaining);
      r.get(u.battery_flight_j);
      r.get(u.battery_process_j);
      r.get(u.processing_time_left_s);
      r.get(u.storage_free_bytes);
      r.get(u.flight_energy_j);
      r.get(u.processing_energy_j);
      r.get(u.airborne_time_s);
      r.get(u.takeoff_time_s);
      r.get(u.landing_time_s);
      r.get(u.tasks_collected);
      if (u.last_task < -1 || u.last_task >= tasks || u.target_task < -1 ||
          u.target_task >= tasks) {
        r.fail("has a UAV task index out of range");
      }
    }
    const auto ntasks = static_cast<std::size_t>(tasks);
    r.get_vector(next.collector, ntasks, "collector");
    r.get_vector(next.collecting_by, ntasks, "collecting_by");
    r.get_vector(next.fraction, ntasks, "fraction");
    for (StationKnowledge& k : next.knowledge) {
      r.get_vector(k.collected_since, ntasks, "collected_since");
      r.get_vector(k.claimed_since, ntasks, "claimed_since");
      r.get_vector(k.last_heard_step, static_cast<std::size_t>(num_stations()), "last_heard_step");
    }
    r.get_vector(next.in_range, in_range.size(), "in_range");
    r.get_vector(next.step_rewards, step_rewards.size(), "step_rewards");
    r.get_vector(next.uav_step_rewards, uav_step_rewards.size(), "uav_step_rewards");
    r.finish();
    if (next.step < 0 || next.step > cfg.world.max_steps) r.fail("has a step out of range");
    step = next.step;
    time = next.time;
    tasks_collected = next.tasks_collected;
    total_reward = next.total_reward;
    duplicate_visits = next.duplicate_visits;
    encounters = next.encounters;
    satellite_messages = next.satellite_messages;
    satellite_bytes = next.satellite_bytes;
    decisions = next.decisions;
    uavs = std::move(next.uavs);
    collector = std::move(next.collector);
    collecting_by = std::move(next.collecting_by);
    fraction = std::move(next.fraction);
    knowledge = std::move(next.knowledge);
    in_range = std::move(next.in_range);
    step_rewards = std::move(next.step_rewards);
    uav_step_rewards = std::move(next.uav_step_rewards);
    build_observations();
  }

  [[nodiscard]] RoundMetrics metrics() const {
    RoundMetrics m;
    const double tasks = num_tasks();
    m.total_reward = total_reward;
    m.average_reward = total_reward / num_stations();
    m.tasks_collected = tasks_collected;
    m.collection_rate = tasks_collected / tasks;
    double first_takeoff = -1.0;
    double last_landing = -1.0;
    double energy = 0.0;
    double airborne = 0.0;
    double flight_energy = 0.0;
    double processing_energy = 0.0;
    for (const UavState& u : uavs) {
      energy += u.flight_energy_j + u.processing_energy_j;
      flight_energy += u.flight_energy_j;
      processing_energy += u.processing_energy_j;
      airborne += u.airborne_time_s;
      if (u.takeoff_time_s >= 0.0 && (first_takeoff < 0.0 || u.takeoff_time_s < first_takeoff)) {
        first_takeoff = u.takeoff_time_s;
      }
      const double end =
          u.landing_time_s >= 0.0 ? u.landing_time_s : (is_airborne(u.phase) ? time : -1.0);
      last_landing = std::max(last_landing, end);
    }
    double value = 0.0;
    for (std::size_t t = 0; t < collector.size(); ++t) {
      if (collector[t] < 0) continue;
      if (fraction[t] >= 1.0 - kSlack) ++m.tasks_completed;
      value +=
          model::task_value(scenario.tasks[t].priority, fraction[t], cfg.objective.value_exponent);
    }
    m.completion_rate = m.tasks_completed / tasks;
    m.processing_time_s = first_takeoff >= 0.0 ? last_landing - first_takeoff : 0.0;
    m.energy_per_uav_j = energy / scenario.num_uavs();
    m.uav_utilisation =
        m.processing_time_s > 0.0 ? airborne / (scenario.num_uavs() * m.processing_time_s) : 0.0;
    m.duplicate_visits = duplicate_visits;
    m.encounters = encounters;
    m.satellite_messages = satellite_messages;
    m.satellite_bytes = satellite_bytes;
    m.steps = step;
    m.decisions = decisions;
    m.objective = model::objective(value, flight_energy, processing_energy, cfg.objective.alpha,
                                   cfg.objective.beta);
    return m;
  }
};

World::World(const config::Config& cfg, WorldOptions options)
    : impl_(std::make_unique<Impl>(cfg, options)) {
  if (impl_->cfg.sharing.sync_interval_steps < 1) {
    throw std::invalid_argument("sharing.sync_interval_steps must be >= 1");
  }
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::reset(std::uint64_t seed) { impl_->reset(generate_scenario(impl_->cfg, seed)); }
void World::reset(Scenario scenario) { impl_->reset(std::move(scenario)); }
StepResult World::step(std::span<const Action> actions) { return impl_->step_once(actions); }
const std::vector<StationObservation>& World::observations() const { return impl_->observations; }
bool World::done() const { return impl_->done(); }
int World::step_index() const { return impl_->step; }
double World::time_s() const { return impl_->time; }
const Scenario& World::scenario() const { return impl_->scenario; }
const CostModel& World::costs() const { return *impl_->costs; }
const config::Config& World::config() const { return impl_->cfg; }
const WorldOptions& World::options() const { return impl_->options; }
std::span<const UavState> World::uavs() const { return impl_->uavs; }
int World::collector_of(int task) const { return impl_->collector[static_cast<std::size_t>(task)]; }
double World::processed_fraction(int task) const {
  return impl_->fraction[static_cast<std::size_t>(task)];
}
double World::horizon_s() const { return impl_->horizon(); }
double World::encounter_range_m() const { return impl_->encounter_range_m; }
RoundMetrics World::metrics() const { return impl_->metrics(); }
bool World::stations_in_contact(int a, int b) const {
  const Impl& m = *impl_;
  const int n = m.scenario.num_uavs();
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const int si = m.uavs[static_cast<std::size_t>(i)].station;
      const int sj = m.uavs[static_cast<std::size_t>(j)].station;
      if (((si == a && sj == b) || (si == b && sj == a)) &&
          m.in_range[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                     static_cast<std::size_t>(j)] != 0) {
        return true;
      }
    }
  }
  return false;
}

bool World::satellite_sync_due() const { return impl_->sync_due(); }
std::vector<StationNews> World::satellite_news() const { return impl_->news(); }
void World::receive_news(std::span<const NewsDelivery> deliveries) { impl_->receive(deliveries); }
void World::add_satellite_traffic(int messages, double bytes) {
  impl_->satellite_messages += messages;
  impl_->satellite_bytes += bytes;
}
std::string World::save_state() const { return impl_->save_state(); }
void World::load_state(std::string_view state, std::string_view what) {
  impl_->load_state(state, what);
}
void World::feasibility_mask(int uav, std::vector<std::uint8_t>& mask) const {
  impl_->fill_mask(impl_->uavs.at(static_cast<std::size_t>(uav)), mask);
}

}  // namespace couav::world
