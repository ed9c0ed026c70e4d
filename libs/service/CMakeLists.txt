# What every service shares: the managed-node lifecycle over gRPC, the node base class
# (participant, gRPC server, stop, wait, the record of rejected DDS samples), signals, config
# logging.
couav_add_library(service
  SOURCES src/lifecycle.cpp src/managed_node.cpp src/rejected_samples.cpp src/run_events.cpp src/unsent_samples.cpp
  PUBLIC_DEPS couav::config couav::control_proto couav::transport
  PRIVATE_DEPS couav::util)
# The commit of the build, for versions.txt and a run's provenance: read at every build
# (cmake/GitCommit.cmake), not at configure time.
set(couav_build_info ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_custom_target(couav_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${couav_build_info}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitCommit.cmake
  BYPRODUCTS ${couav_build_info}
  COMMENT "couav: the commit of the build")
target_sources(couav_service PRIVATE ${couav_build_info})
add_dependencies(couav_service couav_git_commit)
