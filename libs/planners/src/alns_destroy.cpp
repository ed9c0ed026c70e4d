// The destroy operators of ALNS (destroy(), alns_operators.hpp): each removes routed tasks so that
// a repair can route them anew. Random removal; worst removal, the tasks that bring the least
// objective per joule first; related (Shaw) removal, the tasks nearest a random one; and route
// removal, whole routes. The worst and related removals are randomised as in Ropke & Pisinger
// (2006).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include "alns_operators.hpp"
#include "alns_solution.hpp"
#include "couav/util/rng.hpp"

namespace couav::planners::alns {
namespace {

// Randomisation of the worst and related removals (Ropke & Pisinger 2006: p = 3 and 6).
constexpr double kWorstRandomness = 3.0;
constexpr double kRelatedRandomness = 6.0;

// Draws an index in [0, n) biased towards 0: floor(y^p n), y uniform (Ropke & Pisinger 2006).
std::size_t biased_index(std::size_t n, double randomness, util::Rng& rng) {
  const auto k =
      static_cast<std::size_t>(std::pow(rng.uniform(), randomness) * static_cast<double>(n));
  return std::min(k, n - 1);
}

}  // namespace

void destroy(Solution& sol, Destroy op, int count, util::Rng& rng,
             std::vector<std::uint8_t>& flagged) {
  flagged.assign(static_cast<std::size_t>(sol.num_tasks()), 0);
  std::vector<int> routed;
  for (int u = 0; u < sol.num_uavs(); ++u) {
    for (int m : sol.route(u).tasks) routed.push_back(m);
  }
  if (routed.empty()) return;
  const auto quota =
      static_cast<std::size_t>(std::min<int>(count, static_cast<int>(routed.size())));
  switch (op) {
    case Destroy::kRandom: {
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = k + rng.below(routed.size() - k);
        std::swap(routed[k], routed[pick]);
        flagged[static_cast<std::size_t>(routed[k])] = 1;
      }
      break;
    }
    case Destroy::kWorst: {
      // Tasks that bring the least objective per joule their visit costs go first.
      std::vector<std::pair<double, int>> ranked;
      std::vector<int> tail;
      for (int u = 0; u < sol.num_uavs(); ++u) {
        const Route& r = sol.route(u);
        for (std::size_t i = 0; i < r.tasks.size(); ++i) {
          tail.assign(r.tasks.begin() + static_cast<std::ptrdiff_t>(i) + 1, r.tasks.end());
          const TailResult without = sol.evaluate(u, i, tail);
          const double worth = without.feasible()
                                   ? (r.objective - without.objective) /
                                         std::max(r.flight_j - without.flight_j, kMinEnergyJ)
                                   : std::numeric_limits<double>::max();
          ranked.emplace_back(worth, r.tasks[i]);
        }
      }
      std::stable_sort(ranked.begin(), ranked.end());
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = biased_index(ranked.size(), kWorstRandomness, rng);
        flagged[static_cast<std::size_t>(ranked[pick].second)] = 1;
        ranked.erase(ranked.begin() + static_cast<std::ptrdiff_t>(pick));
      }
      break;
    }
    case Destroy::kRelated: {
      // Shaw removal: tasks near a random seed task, so its neighbourhood can be re-planned.
      const int seed = routed[rng.below(routed.size())];
      const auto& tasks = sol.evaluator().scenario().tasks;
      const auto& centre = tasks[static_cast<std::size_t>(seed)].position;
      std::vector<std::pair<double, int>> ranked;
      ranked.reserve(routed.size());
      for (int m : routed) {
        ranked.emplace_back((tasks[static_cast<std::size_t>(m)].position - centre).squaredNorm(),
                            m);
      }
      std::stable_sort(ranked.begin(), ranked.end());
      for (std::size_t k = 0; k < quota; ++k) {
        const std::size_t pick = biased_index(ranked.size(), kRelatedRandomness, rng);
        flagged[static_cast<std::size_t>(ranked[pick].second)] = 1;
        ranked.erase(ranked.begin() + static_cast<std::ptrdiff_t>(pick));
      }
      break;
    }
    case Destroy::kRoute: {
      // Empties one UAV's route, and then routes at random until the quota is met.
      std::vector<int> order(static_cast<std::size_t>(sol.num_uavs()));
      std::iota(order.begin(), order.end(), 0);
      for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
      std::size_t removed = 0;
      for (int u : order) {
        if (removed >= quota) break;
        for (int m : sol.route(u).tasks) flagged[static_cast<std::size_t>(m)] = 1;
        removed += sol.route(u).tasks.size();
      }
      break;
    }
  }
  sol.remove(flagged);
}

}  // namespace couav::planners::alns
