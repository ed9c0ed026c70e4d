# The satellite link emulator's core (docs/SATELLITE_LINK.md): plain C++, no
# middleware; the DDS/gRPC adapter and main.cpp of the satellite_link service build on it.
couav_add_library(satellite_link_core
  SOURCES src/impairments.cpp src/satellite_link.cpp src/link_transit.cpp src/link_control.cpp
  PUBLIC_DEPS couav::config couav::util)
# The service's DDS/gRPC node over the core.
couav_add_library(satellite_link_node
  SOURCES src/satellite_link_node.cpp src/request_checks.cpp
  PUBLIC_DEPS couav::satellite_link_core couav::msgs
  PRIVATE_DEPS couav::service couav::transport couav::util couav::uav_report)
