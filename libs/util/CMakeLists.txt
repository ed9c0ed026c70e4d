# Small shared helpers: seeded RNG streams, text tables, atomic files and checksums, the rules
# for names that come from the wire.
couav_add_library(util SOURCES src/rng.cpp src/table.cpp src/files.cpp src/wire.cpp
  src/record_file.cpp)
