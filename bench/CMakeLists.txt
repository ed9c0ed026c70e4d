# Benchmark programs (not run by ctest; see docs/PERFORMANCE.md for how to run them). world_bench,
# rl_bench and planners_bench use the paired harness of support/pairs.hpp (each kernel against a
# fixed reference kernel, and instruction counts under callgrind for bench/callgrind_gate.py).
add_executable(world_bench world_bench.cpp)
target_link_libraries(world_bench PRIVATE couav::planners couav::command_line couav::warnings)

add_executable(rl_bench rl_bench.cpp)
target_link_libraries(rl_bench PRIVATE couav::agents couav::rl couav::planners couav::command_line
  couav::warnings)

add_executable(planners_bench planners_bench.cpp)
target_link_libraries(planners_bench PRIVATE couav::planners couav::command_line couav::warnings)

# Prints the optimality-gap table of docs/PLANNERS.md (every method vs the MILP optimum).
add_executable(planners_gaps planners_gaps.cpp)
target_link_libraries(planners_gaps PRIVATE couav::planners couav::command_line couav::warnings)

# The lockstep step of the services: the cores, the embedded default and one process
# per service on loopback, side by side; a plain program that times whole runs.
add_executable(snapshot_bench snapshot_bench.cpp)
target_link_libraries(snapshot_bench PRIVATE couav::agents couav::command_line couav::warnings)
add_executable(lockstep_bench lockstep_bench.cpp)
target_link_libraries(lockstep_bench PRIVATE couav::cli couav::command_line couav::fleet_sim_core
  couav::station_agent_core couav::satellite_link_core couav::fleet_sim_lockstep
  couav::transport couav::service couav::methods couav::util couav::warnings)
# The control plane (gRPC clients, /metrics scrapes, idle connections) under load in a run.
add_executable(control_load_bench control_load_bench.cpp)
target_link_libraries(control_load_bench PRIVATE couav::cli couav::command_line couav::fleet_sim_core
  couav::station_agent_core couav::satellite_link_core couav::fleet_sim_lockstep
  couav::transport couav::service couav::methods couav::util couav::warnings)
# The resident memory of every service over a long training run.
add_executable(memory_bench memory_bench.cpp)
target_link_libraries(memory_bench PRIVATE couav::cli couav::command_line couav::fleet_sim_core
  couav::station_agent_core couav::satellite_link_core couav::fleet_sim_lockstep
  couav::transport couav::service couav::methods couav::util couav::warnings)
foreach(program world_bench rl_bench planners_bench)
  target_include_directories(${program} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
