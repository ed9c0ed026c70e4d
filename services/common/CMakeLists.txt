# What more than one service converts alike between the world's types and the DDS samples.
couav_add_library(uav_report
  SOURCES src/uav_report.cpp
  PUBLIC_DEPS couav::world couav::msgs)
