# Run configuration: the parameter structs, the YAML schema (types, ranges, sources) and loader.
couav_add_library(config
  SOURCES src/config.cpp src/schema.cpp src/loader.cpp src/parse.cpp src/messages.cpp
          src/validate.cpp src/dump.cpp
  PRIVATE_DEPS yaml-cpp)
