# The `couav` command line: the in-process commands (simulate, train, calibrate, config), the
# services (one command each), the embedded default (`run`), experiments, and the gRPC client
# (`ctl`), which is also built alone as `couavctl` (no torch: it starts in milliseconds).

# What every command line shares (couav, couavctl, the benchmarks): the usage error and CLI11.
add_library(couav_command_line src/command_line.cpp)
add_library(couav::command_line ALIAS couav_command_line)
target_include_directories(couav_command_line PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(couav_command_line PUBLIC CLI11::CLI11 PRIVATE couav::warnings)

add_library(couav_ctl src/control_client.cpp src/ctl.cpp src/progress.cpp src/service_options.cpp)
add_library(couav::ctl ALIAS couav_ctl)
target_include_directories(couav_ctl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(couav_ctl PUBLIC couav::control_proto couav::config couav::command_line
  PRIVATE couav::warnings couav::transport)

add_library(couav_cli src/cli.cpp src/services_cli.cpp src/embedded.cpp src/experiment.cpp
  src/experiment_plan.cpp src/experiment_unit.cpp src/process.cpp src/security_cli.cpp)
add_library(couav::cli ALIAS couav_cli)
target_include_directories(couav_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(couav_cli
  PUBLIC couav::agents couav::config couav::planners couav::world couav::util couav::methods
         couav::control_proto couav::ctl
  PRIVATE couav::warnings couav::transport couav::security couav::service couav::fleet_sim_node
          couav::station_agent_node couav::satellite_link_node couav::metrics_collector_node
          yaml-cpp)
# The report script's path goes into the results of `couav experiment` (the commit comes from
# couav::service, libs/service/CMakeLists.txt).
set_source_files_properties(src/experiment.cpp PROPERTIES COMPILE_DEFINITIONS
  "COUAV_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")

add_executable(couav src/main.cpp)
target_link_libraries(couav PRIVATE couav::cli couav::warnings)
set_target_properties(couav PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(couavctl src/ctl_main.cpp)
target_link_libraries(couavctl PRIVATE couav::ctl couav::warnings)
set_target_properties(couavctl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
