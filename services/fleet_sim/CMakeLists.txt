# fleet_sim: the world and the simulation clock. Core (no middleware) and its DDS/gRPC node.
couav_add_library(fleet_sim_core
  SOURCES src/fleet_sim.cpp
  PUBLIC_DEPS couav::world couav::config
  PRIVATE_DEPS couav::methods couav::agents couav::knowledge)
couav_add_library(fleet_sim_node
  SOURCES src/fleet_sim_node.cpp src/run_control.cpp src/messages.cpp src/participant_checks.cpp
          src/faults.cpp src/run_record.cpp
          src/run_request.cpp src/sample_checks.cpp
  PUBLIC_DEPS couav::fleet_sim_core couav::msgs
  PRIVATE_DEPS couav::service couav::transport couav::methods couav::util couav::uav_report)
# The cores in lockstep without middleware (observations as the topics carry them, the link
# core exchanged as its node does): the reference of the lockstep benchmark and the tests.
couav_add_library(fleet_sim_lockstep
  SOURCES src/lockstep_cores.cpp
  PUBLIC_DEPS couav::fleet_sim_core couav::station_agent_core couav::satellite_link_core
              couav::config
  PRIVATE_DEPS couav::util couav::world)
