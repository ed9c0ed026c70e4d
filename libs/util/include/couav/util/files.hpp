// Durable file output: results and checkpoints are written to a temporary file in the same
// folder, flushed to disk and renamed over the target, so a crash leaves either the old file
// or the new one, never half of one. A checksum lets readers detect a corrupt file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace couav::util {

/// Writes `contents` to `path` atomically (temp file, fsync, rename, fsync of the folder).
/// Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

/// Reads a whole file; throws std::runtime_error naming the path if it cannot.
std::string read_file(const std::filesystem::path& path);

/// The file that `requested`, a path from the wire (an RPC field), names inside `root`, the
/// directory the operator gave the service for its files (it must exist). `requested` must be
/// relative, without empty, "." or ".." components and without NUL bytes; no component below
/// `root` may be a symbolic link; an existing target must be a regular file; with `must_exist`
/// it must exist. Missing directories on the way are created (inside `root`). Throws
/// std::invalid_argument naming `field` and the defect; nothing is changed then.
std::filesystem::path file_inside(const std::filesystem::path& root, std::string_view requested,
                                  std::string_view field, bool must_exist = false);

/// FNV-1a 64-bit hash (not cryptographic: it detects truncation and corruption).
std::uint64_t fnv1a64(std::string_view data);

/// `payload` framed as: magic (8 bytes), payload size (8), payload, FNV-1a of payload (8).
std::string seal(std::string_view magic, std::string_view payload);
/// Inverse of seal: checks magic, size and checksum; throws std::runtime_error naming `what`
/// (e.g. the file) and the defect.
std::string unseal(std::string_view magic, std::string_view sealed, std::string_view what);

}  // namespace couav::util
