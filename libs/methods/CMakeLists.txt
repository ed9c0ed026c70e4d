# Every method by name, behind world::Policy: the one place that maps a method's
# name to its implementation, for the CLI, the station agents and the experiments.
couav_add_library(methods
  SOURCES src/methods.cpp
  PUBLIC_DEPS couav::world couav::config couav::agents
  PRIVATE_DEPS couav::planners)
