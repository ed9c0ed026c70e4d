// Prints the tables of docs/PLANNERS.md. First the optimality gaps: on small seeded instances
// (4 UAVs, one per station, 12 tasks) the §IV objective every method reaches in the world and its
// % gap to the optimum of the exact MILP, the way routing papers report them. Then the paper's
// scale (16 UAVs, 110/150/170 tasks), where no optimum is known: mean objective, collection and
// completion rates per method. Deterministic (iteration caps, no clocks): the same build prints
// the same tables, except the planning times. Usage: planners_gaps [seeds]  (default 10)
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "couav/cli/command_line.hpp"
#include "couav/planners/alns.hpp"
#include "couav/planners/baselines.hpp"
#include "couav/planners/genetic.hpp"
#include "couav/planners/milp.hpp"
#include "couav/world/policy.hpp"

namespace {

using couav::world::InformationMode;
using couav::world::World;

// A method that reaches the optimum may print a rounding residue of -1e-14 %; show it as 0.
double gap_percent(double optimum, double value) {
  const double gap = 100.0 * (optimum - value) / optimum;
  return std::abs(gap) < 1e-9 ? 0.0 : gap;
}

void print_family(int tasks, double battery_flight_j, int seeds) {
  couav::config::Config cfg;
  cfg.world.uavs_per_station = 1;
  cfg.world.num_tasks = tasks;
  cfg.uav.battery_flight_j = battery_flight_j;
  World world(cfg, {.information = InformationMode::kGlobal});
  couav::planners::RandomPolicy rnd;
  couav::planners::GreedyPolicy greedy;
  couav::planners::GeneticPolicy ga;
  couav::planners::AlnsPolicy alns;
  couav::planners::MilpPolicy milp;
  std::printf("\n%d tasks, 4 UAVs, B_flight = %.0f kJ (other parameters default)\n\n", tasks,
              battery_flight_j / 1e3);
  std::printf(
      "| seed | collected (opt.) | RND | Greedy | GA | ALNS | MILP optimum | MILP s | "
      "RND gap %% | Greedy gap %% | GA gap %% | ALNS gap %% |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<double> sum(4, 0.0);
  std::vector<double> gap_sum(4, 0.0);
  double optimum_sum = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto s = static_cast<std::uint64_t>(seed);
    const double values[4] = {couav::world::run_round(world, rnd, s).objective,
                              couav::world::run_round(world, greedy, s).objective,
                              couav::world::run_round(world, ga, s).objective,
                              couav::world::run_round(world, alns, s).objective};
    const auto m = couav::world::run_round(world, milp, s);
    const auto& r = milp.result();
    const double optimum = r.bound;  // == r.objective when optimal
    std::printf("| %d | %d | %.4f | %.4f | %.4f | %.4f | %.4f%s | %.3f |", seed, m.tasks_collected,
                values[0], values[1], values[2], values[3], optimum,
                r.status == couav::planners::MilpStatus::kOptimal ? "" : " (bound)", r.seconds);
    for (int k = 0; k < 4; ++k) {
      const double g = gap_percent(optimum, values[k]);
      std::printf(" %.2f |", g);
      sum[static_cast<std::size_t>(k)] += values[k];
      gap_sum[static_cast<std::size_t>(k)] += g;
    }
    optimum_sum += optimum;
    std::printf("\n");
  }
  const double n = seeds;
  std::printf("| mean | | %.4f | %.4f | %.4f | %.4f | %.4f | |", sum[0] / n, sum[1] / n, sum[2] / n,
              sum[3] / n, optimum_sum / n);
  for (double g : gap_sum) std::printf(" **%.2f** |", g / n);
  std::printf("\n");
}

template <class PolicyType>
void print_scale_row(const char* name, int tasks, int seeds) {
  couav::config::Config cfg;
  cfg.world.num_tasks = tasks;
  World world(cfg, {.information = InformationMode::kGlobal});
  PolicyType policy;
  double objective = 0.0;
  double collected = 0.0;
  double completed = 0.0;
  const auto started = std::chrono::steady_clock::now();
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto m = couav::world::run_round(world, policy, static_cast<std::uint64_t>(seed));
    objective += m.objective;
    collected += m.collection_rate;
    completed += m.completion_rate;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const double n = seeds;
  std::printf("| %d | %s | %.2f | %.3f | %.3f | %.1f |\n", tasks, name, objective / n,
              collected / n, completed / n, 1e3 * seconds / n);
}

void print_scale(int seeds) {
  std::printf("\n16 UAVs, default configuration, means over seeds 1..%d\n\n", seeds);
  std::printf(
      "| tasks | method | objective | collection rate | completion rate | ms per round |\n");
  std::printf("|---:|---|---:|---:|---:|---:|\n");
  for (const int tasks : {110, 150, 170}) {
    print_scale_row<couav::planners::RandomPolicy>("RND", tasks, seeds);
    print_scale_row<couav::planners::GreedyPolicy>("Greedy", tasks, seeds);
    print_scale_row<couav::planners::GeneticPolicy>("GA", tasks, seeds);
    print_scale_row<couav::planners::AlnsPolicy>("ALNS", tasks, seeds);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("planners_gaps: the optimality-gap tables of docs/PLANNERS.md", "planners_gaps");
  couav::cli::use_conventions(app);
  int seeds = 10;
  couav::cli::add_number_option(app, "seeds", seeds, 1, std::numeric_limits<int>::max(),
                                "seeds 1..N of every mean (default 10)");
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  if (const auto exit = couav::cli::parse_or_exit(app, args, std::cout, std::cerr)) return *exit;
  std::printf("planners_gaps: objective in the world and %% gap to the MILP optimum, seeds 1..%d\n",
              seeds);
  print_family(12, 35e3, seeds);  // selective: not every task fits the batteries
  print_family(12, 55e3, seeds);  // default battery: every task fits, order and processing matter
  print_scale(seeds);
  return 0;
}
