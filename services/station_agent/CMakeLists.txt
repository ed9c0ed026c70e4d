# station_agent: one station's agent (or the central one). Core (no middleware) and its node.
couav_add_library(station_agent_core
  SOURCES src/station_agent.cpp
  PUBLIC_DEPS couav::agents couav::world couav::config
  PRIVATE_DEPS couav::methods)
couav_add_library(station_agent_node
  SOURCES src/station_agent_node.cpp src/observation_msgs.cpp src/resume_record.cpp
  PUBLIC_DEPS couav::station_agent_core couav::msgs
  PRIVATE_DEPS couav::service couav::transport couav::util couav::uav_report couav::methods)
