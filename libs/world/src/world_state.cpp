// The byte image of a round's dynamic state (World::save_state and World::load_state): plain
// little-endian-host binary fields after a magic number, the UAVs' states, the per-task tables,
// every station's knowledge and the last step's encounter flags and rewards. The reader checks
// every bound and reads into copies, so a malformed state throws and changes nothing.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "couav/world/world.hpp"
#include "world_impl.hpp"

namespace couav::world {
namespace {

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

// 2: every station's knowledge holds the reports of other stations' UAVs (HeardUav).
constexpr std::uint32_t kStateMagic = 0x57535432;  // "WST2"

// A state read into copies, so that a malformed one changes nothing (all or nothing).
struct NextState {
  int step, tasks_collected, duplicate_visits, encounters, satellite_messages, decisions;
  double time, total_reward, satellite_bytes;
  std::vector<UavState> uavs;
  std::vector<int> collector, collecting_by;
  std::vector<double> fraction;
  std::vector<StationKnowledge> knowledge;
  std::vector<std::uint8_t> in_range;
  std::vector<double> step_rewards, uav_step_rewards;
};

// The magic number, and the numbers of UAVs and tasks, which must be this world's.
void read_header(StateReader& r, int uavs, int tasks) {
  std::uint32_t magic = 0;
  r.get(magic);
  if (magic != kStateMagic) r.fail("has a wrong magic number");
  std::int32_t n = 0;
  std::int32_t state_tasks = 0;
  r.get(n);
  r.get(state_tasks);
  if (n != uavs || state_tasks != tasks) {
    r.fail("is of " + std::to_string(n) + " UAVs and " + std::to_string(state_tasks) +
           " tasks, this world has " + std::to_string(uavs) + " and " + std::to_string(tasks));
  }
}

void read_counters(StateReader& r, NextState& next) {
  r.get(next.step);
  r.get(next.time);
  r.get(next.tasks_collected);
  r.get(next.total_reward);
  r.get(next.duplicate_visits);
  r.get(next.encounters);
  r.get(next.satellite_messages);
  r.get(next.satellite_bytes);
  r.get(next.decisions);
}

void read_uav(StateReader& r, UavState& u) {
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
}

// A HeardUav: the step and the fields a report carries (reported()).
void put_heard(StateWriter& w, const HeardUav& h) {
  w.put(h.heard_step);
  w.put(static_cast<std::uint8_t>(h.state.phase));
  w.put(h.state.position);
  w.put(h.state.last_task);
  w.put(h.state.target_task);
  w.put(h.state.battery_flight_j);
  w.put(h.state.battery_process_j);
  w.put(h.state.storage_free_bytes);
}

void read_heard(StateReader& r, HeardUav& h) {
  r.get(h.heard_step);
  std::uint8_t phase = 0;
  r.get(phase);
  if (phase > static_cast<std::uint8_t>(UavPhase::kLanded)) r.fail("has a bad UAV phase");
  h.state.phase = static_cast<UavPhase>(phase);
  r.get(h.state.position);
  r.get(h.state.last_task);
  r.get(h.state.target_task);
  r.get(h.state.battery_flight_j);
  r.get(h.state.battery_process_j);
  r.get(h.state.storage_free_bytes);
}

// The per-task and per-station tables and the counters against the round they claim to be of
// (found by the world_state fuzz target: a UAV collecting task -1 was indexed with it).
void check_tables(const StateReader& r, const NextState& next, int uavs) {
  for (const auto* table : {&next.collector, &next.collecting_by}) {
    for (const int uav : *table) {
      if (uav < -1 || uav >= uavs) r.fail("has a task's UAV out of range");
    }
  }
  for (const double f : next.fraction) {
    if (!(f >= 0.0 && f <= 1.0)) r.fail("has a processed fraction outside [0, 1]");
  }
  for (const StationKnowledge& k : next.knowledge) {
    for (const auto* steps : {&k.collected_since, &k.claimed_since, &k.last_heard_step}) {
      for (const int s : *steps) {
        if (s < -1 || s > next.step) r.fail("has a knowledge step outside [-1, step]");
      }
    }
    for (const HeardUav& h : k.uavs) {
      if (h.heard_step < -1 || h.heard_step > next.step) {
        r.fail("has a heard UAV's step outside [-1, step]");
      }
    }
  }
  for (const auto* rewards : {&next.step_rewards, &next.uav_step_rewards}) {
    for (const double v : *rewards) {
      if (!std::isfinite(v)) r.fail("has a reward that is not finite");
    }
  }
  if (!std::isfinite(next.time) || next.time < 0.0 || !std::isfinite(next.total_reward) ||
      !std::isfinite(next.satellite_bytes) || next.satellite_bytes < 0.0) {
    r.fail("has a time or total that is not finite and >= 0");
  }
  for (const int n : {next.tasks_collected, next.duplicate_visits, next.encounters,
                      next.satellite_messages, next.decisions}) {
    if (n < 0) r.fail("has a negative counter");
  }
}

}  // namespace

std::string uav_state_problem(const UavState& u, const config::Config& cfg, int num_tasks) {
  for (const double v :
       {u.position.x(), u.position.y(), u.position.z(), u.leg_start.x(), u.leg_start.y(),
        u.leg_start.z(), u.leg_length_m, u.remaining, u.battery_flight_j, u.battery_process_j,
        u.processing_time_left_s, u.storage_free_bytes, u.flight_energy_j, u.processing_energy_j,
        u.airborne_time_s, u.takeoff_time_s, u.landing_time_s}) {
    if (!std::isfinite(v) || std::abs(v) > kMaxStateMagnitude) {
      return "with a value that is not finite or beyond any of the model";
    }
  }
  const double a = cfg.world.area_m;
  const double z = cfg.world.z_max_m;
  for (const Vec3& p : {u.position, u.leg_start}) {
    if (p.x() < -a || p.x() > 2 * a || p.y() < -a || p.y() > 2 * a || p.z() < -z || p.z() > 2 * z) {
      return "at a position outside the area by more than its side";
    }
  }
  if (u.last_task < -1 || u.last_task >= num_tasks || u.target_task < -1 ||
      u.target_task >= num_tasks) {
    return "with a task index out of [-1, " + std::to_string(num_tasks) + ")";
  }
  // The claims are indexed by a flying or collecting UAV's task, and an idle UAV's next leg
  // starts at its last task's site (found by the world_state fuzz target).
  if ((u.phase == UavPhase::kFlyingToTask || u.phase == UavPhase::kCollecting) &&
      u.target_task < 0) {
    return "flying to or collecting no task";
  }
  if (u.phase == UavPhase::kIdle && u.last_task < 0) return "idle at no task site";
  if (u.tasks_collected < 0) return "with a negative count of tasks";
  return {};
}

inline std::string World::Impl::save_state() const {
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
    for (const HeardUav& h : k.uavs) put_heard(w, h);
  }
  w.put_vector(in_range);
  w.put_vector(step_rewards);
  w.put_vector(uav_step_rewards);
  return w.take();
}

inline void World::Impl::load_state(std::string_view state, std::string_view what) {
  StateReader r(state, what);
  const int tasks = num_tasks();
  read_header(r, scenario.num_uavs(), tasks);
  // All or nothing: read into copies, so a malformed state changes nothing.
  NextState next{};
  next.uavs = uavs;
  next.knowledge = knowledge;
  read_counters(r, next);
  for (UavState& u : next.uavs) {
    read_uav(r, u);
    if (const std::string problem = uav_state_problem(u, cfg, tasks); !problem.empty()) {
      r.fail("has UAV " + std::to_string(u.id) + " " + problem);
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
    for (HeardUav& h : k.uavs) {
      read_heard(r, h);
      if (const std::string problem = uav_state_problem(h.state, cfg, tasks); !problem.empty()) {
        r.fail("has a heard UAV " + std::to_string(h.state.id) + " " + problem);
      }
    }
  }
  r.get_vector(next.in_range, in_range.size(), "in_range");
  r.get_vector(next.step_rewards, step_rewards.size(), "step_rewards");
  r.get_vector(next.uav_step_rewards, uav_step_rewards.size(), "uav_step_rewards");
  r.finish();
  if (next.step < 0 || next.step > cfg.world.max_steps) r.fail("has a step out of range");
  check_tables(r, next, scenario.num_uavs());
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

// --- World ---------------------------------------------------------------------------------

std::string World::save_state() const { return impl_->save_state(); }
void World::load_state(std::string_view state, std::string_view what) {
  impl_->load_state(state, what);
}

}  // namespace couav::world
