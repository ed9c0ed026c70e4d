# Every test binary is GoogleTest; ctest labels select a subset (ctest -L unit).
# SERIAL: the binary's tests run alone (ctest RUN_SERIAL), for tests that kill and restart
# services and must not share the 2 cores with others.
function(couav_add_test name)
  cmake_parse_arguments(ARG "SERIAL" "LABEL" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} couav_test_support GTest::gtest_main GTest::gmock couav::warnings)
  set(serial FALSE)
  if(ARG_SERIAL)
    set(serial TRUE)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${ARG_LABEL} RUN_SERIAL ${serial}
    DISCOVERY_TIMEOUT 60)
endfunction()

# The collector's tests hold its database's lock from a second connection.
find_package(SQLite3 REQUIRED)

# What the tests share (tests/support): small configurations, temporary folders, services
# started as child processes.
add_library(couav_test_support STATIC support/service_process.cpp)
target_include_directories(couav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(couav_test_support PUBLIC couav::config GTest::gtest PRIVATE couav::warnings)

couav_add_test(model_test LABEL unit SOURCES unit/model_test.cpp DEPS couav::model)
couav_add_test(util_test LABEL unit SOURCES unit/util_test.cpp DEPS couav::util)
couav_add_test(security_test LABEL unit SOURCES unit/security_test.cpp DEPS couav::security couav::util)
couav_add_test(config_test LABEL unit SOURCES unit/config_test.cpp DEPS couav::config)
couav_add_test(world_test LABEL unit SOURCES unit/world_test.cpp DEPS couav::planners)
couav_add_test(invariants_test LABEL unit SOURCES unit/invariants_test.cpp DEPS couav::planners)
couav_add_test(rl_test LABEL unit SOURCES unit/rl_test.cpp DEPS couav::rl_torch)
couav_add_test(networks_test LABEL unit SOURCES unit/networks_test.cpp DEPS couav::rl_torch)
couav_add_test(agents_test LABEL unit SOURCES unit/agents_test.cpp DEPS couav::agents couav::knowledge couav::util)
couav_add_test(learning_test LABEL integration SOURCES integration/learning_test.cpp DEPS couav::agents couav::planners)
couav_add_test(planners_test LABEL unit SOURCES unit/planners_test.cpp DEPS couav::planners)
couav_add_test(run_events_test LABEL unit SOURCES unit/run_events_test.cpp
  DEPS couav::metrics_collector_node couav::service SQLite::SQLite3)
couav_add_test(query_cache_test LABEL unit SOURCES unit/query_cache_test.cpp
  DEPS couav::metrics_collector_node)
couav_add_test(link_attempts_test LABEL unit SOURCES unit/link_attempts_test.cpp
  DEPS couav::metrics_collector_core SQLite::SQLite3)
couav_add_test(metrics_collector_test LABEL unit SOURCES unit/metrics_collector_test.cpp DEPS couav::metrics_collector_core
  SQLite::SQLite3)
couav_add_test(services_core_test LABEL unit SOURCES unit/services_core_test.cpp DEPS couav::fleet_sim_core
  couav::station_agent_core couav::fleet_sim_lockstep couav::methods couav::agents couav::msgs)
couav_add_test(replay_test LABEL unit SOURCES unit/replay_test.cpp DEPS couav::fleet_sim_core
  couav::fleet_sim_node couav::station_agent_core couav::station_agent_node couav::fleet_sim_lockstep
  couav::agents couav::util)
couav_add_test(participant_checks_test LABEL unit SOURCES unit/participant_checks_test.cpp
  DEPS couav::fleet_sim_node couav::service couav::config)
couav_add_test(interface_compat_test LABEL unit SOURCES unit/interface_compat_test.cpp
  support/interface_compat.cpp DEPS couav::control_proto)
target_compile_definitions(interface_compat_test PRIVATE COUAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
couav_add_test(lifecycle_test LABEL unit SOURCES unit/lifecycle_test.cpp DEPS couav::service)
couav_add_test(managed_node_test LABEL unit SOURCES unit/managed_node_test.cpp DEPS couav::service couav::transport)
couav_add_test(rejected_samples_test LABEL unit SOURCES unit/rejected_samples_test.cpp DEPS couav::service
  couav::transport couav::metrics_collector_core)
couav_add_test(bounds_test LABEL unit SOURCES unit/bounds_test.cpp DEPS couav::transport couav::world)
couav_add_test(transport_test LABEL unit SOURCES unit/transport_test.cpp DEPS couav::transport couav::msgs couav::control_proto)
couav_add_test(grpc_tls_test LABEL unit SOURCES unit/grpc_tls_test.cpp DEPS couav::transport couav::security couav::util)
couav_add_test(dds_security_test LABEL unit SOURCES unit/dds_security_test.cpp DEPS couav::transport couav::security)
couav_add_test(satellite_link_test LABEL unit SOURCES unit/satellite_link_test.cpp DEPS couav::satellite_link_core)
couav_add_test(progress_test LABEL unit SOURCES unit/progress_test.cpp DEPS couav::ctl)
couav_add_test(malformed_calls_test LABEL integration SOURCES integration/malformed_calls_test.cpp
  DEPS couav::cli couav::transport)
couav_add_test(services_test LABEL integration SOURCES integration/services_test.cpp
  integration/foreign_participant.cpp DEPS couav::cli couav::agents couav::methods couav::transport
  couav::service)
couav_add_test(secured_run_test LABEL integration SOURCES integration/secured_run_test.cpp
  integration/foreign_participant.cpp DEPS couav::cli couav::transport couav::security couav::service)
target_compile_definitions(services_test PRIVATE COUAV_BINARY="$<TARGET_FILE:couav>")
add_dependencies(services_test couav)
couav_add_test(faults_test LABEL integration SERIAL SOURCES integration/faults_test.cpp
  DEPS couav::cli couav::transport)
target_compile_definitions(faults_test PRIVATE COUAV_BINARY="$<TARGET_FILE:couav>")
add_dependencies(faults_test couav)
couav_add_test(live_mode_test LABEL integration SOURCES integration/live_mode_test.cpp
  DEPS couav::cli couav::transport)
couav_add_test(provenance_test LABEL integration SOURCES integration/provenance_test.cpp
  DEPS couav::cli couav::transport)
couav_add_test(control_plane_test LABEL integration SOURCES integration/control_plane_test.cpp
  DEPS couav::cli couav::transport couav::service)
target_compile_definitions(control_plane_test PRIVATE COUAV_BINARY="$<TARGET_FILE:couav>")
add_dependencies(control_plane_test couav)
couav_add_test(collector_node_test LABEL integration SOURCES integration/collector_node_test.cpp
  DEPS couav::metrics_collector_node couav::transport SQLite::SQLite3)
couav_add_test(experiment_test LABEL integration SOURCES integration/experiment_test.cpp DEPS couav::cli couav::util)
# The experiment report (figures, CIs, claim lines) on synthetic results: Debian's python3.
add_test(NAME report_script COMMAND /usr/bin/python3 -B ${PROJECT_SOURCE_DIR}/tests/scripts/test_report.py)
set_tests_properties(report_script PROPERTIES LABELS unit TIMEOUT 120)
add_test(NAME report_gaps_script
         COMMAND /usr/bin/python3 -B ${PROJECT_SOURCE_DIR}/tests/scripts/test_report_gaps.py)
set_tests_properties(report_gaps_script PROPERTIES LABELS unit TIMEOUT 60)
# The Python client (clients/python) against `couav run --serve`, with its generated stubs; in
# plaintext, and with mutual TLS under the name the TLS tests share (scripts/sanitize.sh leaves
# them out under ThreadSanitizer: gRPC 1.51's TLS channel races in frames with no symbol).
foreach(case IN ITEMS "python_client_script;test_the_example_runs_watches_and_tabulates"
                      "ControlTls.python_client;test_the_example_speaks_mutual_tls")
  list(GET case 0 name)
  list(GET case 1 method)
  add_test(NAME ${name} COMMAND /usr/bin/python3 -B
           ${PROJECT_SOURCE_DIR}/tests/scripts/test_python_client.py PythonClientTest.${method})
  set_tests_properties(${name} PROPERTIES LABELS integration TIMEOUT 300
    ENVIRONMENT "COUAV_BINARY=$<TARGET_FILE:couav>;COUAV_PYTHON_STUBS=${CMAKE_BINARY_DIR}/clients/python")
endforeach()
# The benchmark regression gate's verdicts (bench/callgrind_gate.py) on synthetic counts.
add_test(NAME callgrind_gate_script
         COMMAND /usr/bin/python3 -B ${PROJECT_SOURCE_DIR}/tests/scripts/test_callgrind_gate.py)
set_tests_properties(callgrind_gate_script PROPERTIES LABELS unit TIMEOUT 60)

# Sanitizer canaries (label canary): deliberate bugs that pass only when the sanitizer of the
# preset reports them (PASS_REGULAR_EXPRESSION), so CI fails if a sanitizer is not live.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  foreach(kind asan ubsan)
    add_executable(canary_${kind} sanitizers/canary_${kind}.cpp)
    add_test(NAME canary_${kind} COMMAND canary_${kind})
  endforeach()
  set_tests_properties(canary_asan PROPERTIES LABELS canary
    PASS_REGULAR_EXPRESSION "ERROR: AddressSanitizer: heap-use-after-free")
  set_tests_properties(canary_ubsan PROPERTIES LABELS canary
    PASS_REGULAR_EXPRESSION "runtime error: signed integer overflow")
elseif(CMAKE_CXX_FLAGS MATCHES "-fsanitize=thread")
  add_executable(canary_tsan sanitizers/canary_tsan.cpp)
  add_test(NAME canary_tsan COMMAND canary_tsan)
  set_tests_properties(canary_tsan PROPERTIES LABELS canary
    PASS_REGULAR_EXPRESSION "WARNING: ThreadSanitizer: data race")
endif()

# End-to-end (label e2e): the compose stack in Docker, from the couav built here. The script
# installs docker.io, docker-compose and debootstrap and starts dockerd when they are missing
# (root or sudo; without either it is skipped), builds the images, checks the containers'
# hardening (non-root, no capabilities, no-new-privileges, read-only root, memory and pids
# limits; netem through its helper), runs a short experiment through the gRPC client and
# compares it with the embedded run. RUN_SERIAL: seven containers
# on a 2-core machine would disturb the timing-sensitive tests beside it.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_test(NAME e2e_compose COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/compose_test.sh $<TARGET_FILE:couav>)
  set_tests_properties(e2e_compose PROPERTIES LABELS e2e TIMEOUT 1200 RUN_SERIAL TRUE
                                              SKIP_RETURN_CODE 77)
  # The stack on a single-node Docker swarm (deploy/stack.yaml, deploy/swarm.sh): a short
  # experiment through the runner against the embedded run; the swarm left as it was found
  # (about 70 s).
  add_test(NAME e2e_swarm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/swarm_test.sh $<TARGET_FILE:couav>)
  set_tests_properties(e2e_swarm PROPERTIES LABELS e2e TIMEOUT 1200 RUN_SERIAL TRUE
                                            SKIP_RETURN_CODE 77)
  # The same on a swarm of three simulated nodes (two Docker-in-Docker workers,
  # tests/e2e/swarm_nodes.sh): the stations on more than one node; 2-3 minutes, most of it loading
  # the image into the workers. Label slow: `ctest --test-dir build/release -L slow -R nodes`.
  add_test(NAME e2e_swarm_nodes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/swarm_test.sh $<TARGET_FILE:couav>)
  set_tests_properties(e2e_swarm_nodes PROPERTIES LABELS slow TIMEOUT 1200 RUN_SERIAL TRUE
                                                  SKIP_RETURN_CODE 77
                                                  ENVIRONMENT COUAV_E2E_SWARM_NODES=2)
  # Network faults between the containers (loss and delay, a 15 s partition): label slow,
  # which CI's test preset leaves out (about 35 minutes); run by hand with
  # `ctest --test-dir build/release -L slow`.
  add_test(NAME e2e_network_faults
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/e2e/network_faults_test.sh $<TARGET_FILE:couav>)
  set_tests_properties(e2e_network_faults PROPERTIES LABELS slow TIMEOUT 3600 RUN_SERIAL TRUE
                                                     SKIP_RETURN_CODE 77)
endif()
