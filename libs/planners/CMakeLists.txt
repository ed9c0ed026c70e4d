# Planners and baselines that speak world::Policy: RND and greedy, the GA of paper §VI-A, the
# ALNS routing heuristic and the exact MILP of the SMD-MTSP (COIN-OR CBC). docs/PLANNERS.md.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc)
couav_add_library(planners
  SOURCES src/baselines.cpp src/route_evaluator.cpp src/plan_policy.cpp src/genetic.cpp src/alns.cpp
          src/alns_route_moves.cpp src/alns_destroy.cpp src/milp.cpp src/milp_arcs.cpp
          src/milp_routes.cpp
  PUBLIC_DEPS couav::world couav::util
  PRIVATE_DEPS PkgConfig::CBC)
