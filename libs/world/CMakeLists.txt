# The world of one round: scenario generator, cost tables, time-stepped dynamics, feasibility
# masks, knowledge and encounters, per-round metrics, and the Policy interface.
couav_add_library(world
  SOURCES src/scenario.cpp src/costs.cpp src/world.cpp src/world_sharing.cpp
          src/world_state.cpp src/world_metrics.cpp src/metrics.cpp src/policy.cpp
  PUBLIC_DEPS couav::model couav::config
  PRIVATE_DEPS couav::util)
