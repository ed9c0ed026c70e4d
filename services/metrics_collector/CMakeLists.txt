# The metrics collector's core: SQLite store (exactly-once, durable), CSV and Prometheus exports,
# a minimal HTTP /metrics server. No middleware here; the DDS/gRPC adapter wraps it.
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

couav_add_library(metrics_collector_core
  SOURCES src/store_schema.cpp src/store_ingest.cpp src/store_queries.cpp src/sqlite.cpp
          src/export.cpp src/http_server.cpp
  PUBLIC_DEPS couav::util Threads::Threads
  PRIVATE_DEPS SQLite::SQLite3)
# The service's DDS/gRPC node over the core.
couav_add_library(metrics_collector_node
  SOURCES src/metrics_collector_node.cpp src/query_cache.cpp src/query_replies.cpp src/sample_records.cpp
  PUBLIC_DEPS couav::metrics_collector_core couav::msgs couav::control_proto
  PRIVATE_DEPS couav::service couav::transport)
