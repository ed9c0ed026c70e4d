// A thin RAII layer over the SQLite C API, private to the metrics collector.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace couav::metrics_collector::detail {

/// Throws "<what>: <sqlite message>": StoreBusy for SQLITE_BUSY and SQLITE_LOCKED, StoreFull
/// for SQLITE_FULL, else std::runtime_error.
[[noreturn]] void throw_sqlite(sqlite3* db, std::string_view what);

/// One prepared statement; reset() before reuse. Bind indexes start at 1, columns at 0.
class Statement {
 public:
  Statement() = default;
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind_text(int index, std::string_view text);
  Statement& bind_int64(int index, std::int64_t value);
  Statement& bind_double(int index, double value);
  Statement& bind_blob(int index, std::string_view bytes);

  /// Steps once: true if a row is available, false when done; throws on error.
  bool step();
  /// Steps to completion, expecting no row.
  void run();
  void reset();

  std::int64_t column_int64(int column) const;
  double column_double(int column) const;
  std::string column_text(int column) const;
  std::string column_blob(int column) const;

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

}  // namespace couav::metrics_collector::detail
