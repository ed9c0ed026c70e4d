// World::load_state on any bytes, as the central agent's replica loads a GlobalObservation's
// world_state: a refused state throws std::invalid_argument and changes nothing; an accepted one
// is used as a replica is (masks, metrics, a step of the world with feasible choices).
#include <cstddef>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "couav/world/world.hpp"
#include "fuzz_support.hpp"

namespace {

struct Replica {
  couav::config::Config cfg = couav::fuzz::small_config();
  couav::world::World world{cfg, {}};
  std::string initial;
  Replica() {
    world.reset(3);
    initial = world.save_state();
  }
};

// One feasible choice per deciding UAV of every station, no task twice.
std::vector<couav::world::Action> feasible_actions(const couav::world::World& world) {
  std::vector<couav::world::Action> actions;
  std::set<int> taken;
  for (const auto& obs : world.observations()) {
    for (const auto& a : couav::fuzz::first_feasible(obs, world.return_action(), taken)) {
      actions.push_back(a);
    }
  }
  return actions;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Replica replica;
  couav::world::World& world = replica.world;
  world.load_state(replica.initial, "initial");
  const std::string before = world.save_state();
  try {
    world.load_state(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const std::invalid_argument&) {
    couav::fuzz::require(world.save_state() == before, "a refused state changes nothing");
    return 0;
  }
  std::vector<std::uint8_t> mask;
  for (const auto& uav : world.uavs()) world.feasibility_mask(uav.id, mask);
  (void)world.metrics();
  if (!world.done()) (void)world.step(feasible_actions(world));
  return 0;
}
