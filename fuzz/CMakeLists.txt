# Fuzz targets: libFuzzer with AddressSanitizer and UndefinedBehaviorSanitizer, built only by the
# `fuzz` preset (clang; every project source it compiles is instrumented) and only the code they
# fuzz (`cmake --build --preset fuzz` builds the target `fuzzers`). Each target is a ctest of
# label `fuzz` that runs for $COUAV_FUZZ_SECONDS (run_fuzzer.sh) from its committed seeds in
# corpus/<target>/; docs/CONTRIBUTING.md, "Fuzzing", says how to run one longer and what to do
# with a crash.
add_custom_target(fuzzers)

function(couav_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} ${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # fuzz_support.hpp: the configuration, the world's types, and CheckedType to decode samples.
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS} couav::config couav::world couav::transport
    couav::warnings)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_${name})
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
            ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

couav_add_fuzzer(http_request DEPS couav::metrics_collector_core)
couav_add_fuzzer(config_loader DEPS couav::config)
couav_add_fuzzer(world_state DEPS couav::world)
couav_add_fuzzer(link_impairments DEPS couav::satellite_link_core)
couav_add_fuzzer(station_samples DEPS couav::station_agent_node)
couav_add_fuzzer(fleet_samples DEPS couav::fleet_sim_node)
couav_add_fuzzer(link_request DEPS couav::satellite_link_node couav::util)
couav_add_fuzzer(metrics_samples DEPS couav::metrics_collector_node)
couav_add_fuzzer(checkpoint DEPS couav::agents couav::util)

# The generated seeds (write_seeds.cpp): `scripts/fuzz.sh --write-seeds`.
add_executable(fuzz_write_seeds write_seeds.cpp)
target_include_directories(fuzz_write_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fuzz_write_seeds PRIVATE couav::fleet_sim_node couav::agents
  couav::transport couav::warnings)
add_dependencies(fuzzers fuzz_write_seeds)
