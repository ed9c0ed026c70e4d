# What every service shares: the managed-node lifecycle over gRPC, the node base class
# (participant, gRPC server, stop, wait, the record of rejected DDS samples), signals, config
# logging.
couav_add_library(service
  SOURCES src/lifecycle.cpp src/managed_node.cpp src/rejected_samples.cpp
  PUBLIC_DEPS couav::config couav::control_proto couav::transport
  PRIVATE_DEPS couav::util)
