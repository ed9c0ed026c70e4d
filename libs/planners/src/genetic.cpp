#include "couav/planners/genetic.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "couav/util/rng.hpp"

namespace couav::planners {
namespace {

constexpr std::uint64_t kGaStream = 0x4741;  // "GA"
constexpr int kUnallocated = -1;
// Share of a reallocation mutation that takes the task out of every route instead.
constexpr double kDropShare = 0.2;

struct Individual {
  std::vector<int> order;  // permutation of the tasks
  std::vector<int> owner;  // per task: UAV or kUnallocated
  double fitness = 0.0;
};

// Decodes individuals into routes and scores them; owns the scratch routes.
class Decoder {
 public:
  explicit Decoder(const RouteEvaluator& evaluator)
      : evaluator_(evaluator), routes_(static_cast<std::size_t>(evaluator.num_uavs())) {}

  // The decoded plan's objective after the repair (masked tasks dropped), as the world scores it.
  double fitness(const Individual& individual) {
    decode(individual);
    double total = 0.0;
    for (int u = 0; u < evaluator_.num_uavs(); ++u) {
      RouteState state = evaluator_.start(u);
      for (int task : routes_[static_cast<std::size_t>(u)]) {
        evaluator_.try_visit(u, state, task);
      }
      total += evaluator_.objective(u, state);
    }
    return total;
  }

  Plan plan(const Individual& individual) {
    decode(individual);
    return evaluator_.repaired(Plan{routes_});
  }

 private:
  void decode(const Individual& individual) {
    for (auto& route : routes_) route.clear();
    for (int task : individual.order) {
      const int uav = individual.owner[static_cast<std::size_t>(task)];
      if (uav != kUnallocated) routes_[static_cast<std::size_t>(uav)].push_back(task);
    }
  }

  const RouteEvaluator& evaluator_;
  std::vector<std::vector<int>> routes_;
};

void shuffle(std::vector<int>& values, util::Rng& rng) {
  for (std::size_t i = values.size(); i > 1; --i) {
    std::swap(values[i - 1], values[rng.below(i)]);
  }
}

// The UAVs of the station whose depot is nearest to each task: a geographic first guess.
std::vector<std::vector<int>> nearest_station_uavs(const RouteEvaluator& evaluator) {
  std::vector<std::vector<int>> uavs_of_station;
  for (int u = 0; u < evaluator.num_uavs(); ++u) {
    const auto g = static_cast<std::size_t>(evaluator.station_of(u));
    if (uavs_of_station.size() <= g) uavs_of_station.resize(g + 1);
    uavs_of_station[g].push_back(u);
  }
  std::vector<std::vector<int>> nearest(static_cast<std::size_t>(evaluator.num_tasks()));
  for (int m = 0; m < evaluator.num_tasks(); ++m) {
    int best_uav = 0;
    for (int u = 1; u < evaluator.num_uavs(); ++u) {
      if (evaluator.return_m(u, m) < evaluator.return_m(best_uav, m)) best_uav = u;
    }
    nearest[static_cast<std::size_t>(m)] =
        uavs_of_station[static_cast<std::size_t>(evaluator.station_of(best_uav))];
  }
  return nearest;
}

Individual random_individual(int tasks, int uavs, bool geographic,
                             const std::vector<std::vector<int>>& nearest, util::Rng& rng) {
  Individual ind;
  ind.order.resize(static_cast<std::size_t>(tasks));
  std::iota(ind.order.begin(), ind.order.end(), 0);
  shuffle(ind.order, rng);
  ind.owner.resize(static_cast<std::size_t>(tasks));
  for (int m = 0; m < tasks; ++m) {
    const auto& near = nearest[static_cast<std::size_t>(m)];
    ind.owner[static_cast<std::size_t>(m)] =
        geographic ? near[rng.below(near.size())]
                   : static_cast<int>(rng.below(static_cast<std::uint64_t>(uavs)));
  }
  return ind;
}

// Order crossover (OX1) on the permutation, uniform crossover on the allocation.
Individual crossover(const Individual& a, const Individual& b, util::Rng& rng,
                     std::vector<std::uint8_t>& used) {
  const std::size_t n = a.order.size();
  Individual child{std::vector<int>(n, 0), std::vector<int>(n, kUnallocated), 0.0};
  used.assign(n, 0);
  std::size_t lo = rng.below(n);
  std::size_t hi = rng.below(n);
  if (lo > hi) std::swap(lo, hi);
  for (std::size_t k = lo; k <= hi; ++k) {
    child.order[k] = a.order[k];
    used[static_cast<std::size_t>(a.order[k])] = 1;
  }
  std::size_t write = (hi + 1) % n;
  for (std::size_t k = 0; k < n; ++k) {
    const int task = b.order[(hi + 1 + k) % n];
    if (used[static_cast<std::size_t>(task)] != 0) continue;
    child.order[write] = task;
    write = (write + 1) % n;
  }
  for (std::size_t m = 0; m < n; ++m) {
    child.owner[m] = (rng.next() & 1U) != 0 ? a.owner[m] : b.owner[m];
  }
  return child;
}

void mutate(Individual& ind, int uavs, util::Rng& rng) {
  const std::size_t n = ind.order.size();
  if (n < 2) return;
  const int operations = 1 + static_cast<int>(rng.below(2));
  for (int op = 0; op < operations; ++op) {
    std::size_t i = rng.below(n);
    std::size_t j = rng.below(n);
    switch (rng.below(4)) {
      case 0:  // swap two tasks in the order
        std::swap(ind.order[i], ind.order[j]);
        break;
      case 1: {  // inversion of a short segment (a 2-opt move on every route through it)
        const std::size_t span = 2 + rng.below(std::max<std::size_t>(2, n / 8));
        j = std::min(n - 1, i + span);
        std::reverse(ind.order.begin() + static_cast<std::ptrdiff_t>(i),
                     ind.order.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        break;
      }
      case 2: {  // reallocate one task to another UAV, or to none
        int& owner = ind.owner[i];
        owner = rng.uniform() < kDropShare
                    ? kUnallocated
                    : static_cast<int>(rng.below(static_cast<std::uint64_t>(uavs)));
        break;
      }
      default: {  // displacement: move one task elsewhere in the order
        const int task = ind.order[i];
        ind.order.erase(ind.order.begin() + static_cast<std::ptrdiff_t>(i));
        ind.order.insert(ind.order.begin() + static_cast<std::ptrdiff_t>(j), task);
        break;
      }
    }
  }
}

const Individual& tournament(const std::vector<Individual>& population, int size, util::Rng& rng) {
  const Individual* best = &population[rng.below(population.size())];
  for (int k = 1; k < size; ++k) {
    const Individual& other = population[rng.below(population.size())];
    if (other.fitness > best->fitness) best = &other;
  }
  return *best;
}

}  // namespace

GeneticPlanner::GeneticPlanner(const config::PlannerParams& params) : params_(params) {
  if (params_.ga_tournament_size > params_.ga_population) {
    throw std::invalid_argument(
        "planners.ga_tournament_size (" + std::to_string(params_.ga_tournament_size) +
        ") exceeds planners.ga_population (" + std::to_string(params_.ga_population) + ")");
  }
  if (params_.ga_elites >= params_.ga_population) {
    throw std::invalid_argument("planners.ga_elites (" + std::to_string(params_.ga_elites) +
                                ") must be below planners.ga_population (" +
                                std::to_string(params_.ga_population) + ")");
  }
}

Plan GeneticPlanner::plan(const RouteEvaluator& evaluator, std::uint64_t seed) const {
  const int tasks = evaluator.num_tasks();
  const int uavs = evaluator.num_uavs();
  if (tasks == 0) return Plan{std::vector<std::vector<int>>(static_cast<std::size_t>(uavs))};
  util::Rng rng(seed, kGaStream);
  Decoder decoder(evaluator);
  const auto nearest = nearest_station_uavs(evaluator);
  const auto population_size = static_cast<std::size_t>(params_.ga_population);

  // Half the initial population allocates each task to a UAV of its nearest station, half at
  // random; every order is random.
  std::vector<Individual> population;
  population.reserve(population_size);
  for (std::size_t k = 0; k < population_size; ++k) {
    population.push_back(random_individual(tasks, uavs, k % 2 == 0, nearest, rng));
    population.back().fitness = decoder.fitness(population.back());
  }
  const auto by_fitness = [](const Individual& a, const Individual& b) {
    return a.fitness > b.fitness;
  };
  std::vector<Individual> next;
  next.reserve(population_size);
  std::vector<std::uint8_t> used;
  for (int generation = 0; generation < params_.ga_generations; ++generation) {
    std::stable_sort(population.begin(), population.end(), by_fitness);
    next.clear();
    for (int e = 0; e < params_.ga_elites; ++e) {
      next.push_back(population[static_cast<std::size_t>(e)]);
    }
    while (next.size() < population_size) {
      const Individual& a = tournament(population, params_.ga_tournament_size, rng);
      const Individual& b = tournament(population, params_.ga_tournament_size, rng);
      Individual child = rng.uniform() < params_.ga_crossover_rate ? crossover(a, b, rng, used) : a;
      if (rng.uniform() < params_.ga_mutation_rate) mutate(child, uavs, rng);
      child.fitness = decoder.fitness(child);
      next.push_back(std::move(child));
    }
    population.swap(next);
  }
  const auto best = std::max_element(
      population.begin(), population.end(),
      [](const Individual& a, const Individual& b) { return a.fitness < b.fitness; });
  return decoder.plan(*best);
}

Plan GeneticPolicy::make_plan(const RouteEvaluator& evaluator, std::uint64_t seed) {
  return GeneticPlanner(params_.value_or(evaluator.config().planners)).plan(evaluator, seed);
}

}  // namespace couav::planners
