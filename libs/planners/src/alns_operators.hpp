// The operators of ALNS that live outside the driver (private to couav::planners): the destroys
// that remove routed tasks (alns_destroy.cpp) and the local search's moves between routes
// (alns_route_moves.cpp). Each is entered once per iteration or per round of the local search,
// and does its work in its own source with the Solution moves of alns_solution.hpp inlined
// into it. The repairs, the moves within a route and the driver that calls them every
// iteration stay together in alns.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "alns_solution.hpp"
#include "couav/util/rng.hpp"

namespace couav::planners::alns {

// --- Local search: moves between routes --------------------------------------------------------

class RouteMoves {
 public:
  // Moves one task to its best place in another route.
  bool relocate(Solution& sol);
  // Exchanges two tasks of different routes, each taking the other's place.
  bool swap(Solution& sol);
  // Replaces a collected task by an unvisited one at the same place (a swap with the pool).
  bool replace(Solution& sol);

 private:
  std::vector<int> tail_;
  std::vector<int> other_;
};

// --- Destroy: removal of collected tasks -------------------------------------------------------

enum class Destroy : std::uint8_t { kRandom, kWorst, kRelated, kRoute };
inline constexpr std::array<Destroy, 4> kDestroys = {Destroy::kRandom, Destroy::kWorst,
                                                     Destroy::kRelated, Destroy::kRoute};

// Removes `count` routed tasks from `sol` by operator `op` (all of them if fewer are routed; the
// route removal empties whole routes until it has removed at least `count`). `flagged` is
// scratch, per task.
void destroy(Solution& sol, Destroy op, int count, util::Rng& rng,
             std::vector<std::uint8_t>& flagged);

}  // namespace couav::planners::alns
