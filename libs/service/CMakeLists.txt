# What every service shares: the managed-node lifecycle over gRPC, the node base class
# (participant, gRPC server, stop, wait), signals, config logging.
couav_add_library(service
  SOURCES src/lifecycle.cpp src/managed_node.cpp
  PUBLIC_DEPS couav::config couav::control_proto couav::transport
  PRIVATE_DEPS couav::util)
