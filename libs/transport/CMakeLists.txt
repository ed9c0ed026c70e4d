# Thin wrappers over the middleware: Fast DDS participants, typed writers and readers
# with XML QoS profiles, and gRPC server / client helpers. No torch, no algorithm library.
include(GNUInstallDirs)
couav_add_library(transport
  SOURCES src/checked_type.cpp src/dds.cpp src/dds_security.cpp src/grpc.cpp src/grpc_tls.cpp
  PUBLIC_DEPS couav::msgs couav::security fastrtps gRPC::grpc++
  PRIVATE_DEPS gRPC::grpc++_reflection)
target_compile_definitions(couav_transport PRIVATE
  COUAV_DDS_PROFILES_SOURCE="${PROJECT_SOURCE_DIR}/deploy/dds/profiles.xml"
  COUAV_DDS_PROFILES_INSTALLED="${CMAKE_INSTALL_FULL_DATADIR}/couav/dds/profiles.xml")
install(FILES ${PROJECT_SOURCE_DIR}/deploy/dds/profiles.xml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/couav/dds)
