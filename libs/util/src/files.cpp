#include "couav/util/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace couav::util {
namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(errno));
}

void append_u64(std::string& out, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) {
    out.push_back(static_cast<char>((value >> (8U * static_cast<unsigned>(i))) & 0xFFU));
  }
}

std::uint64_t read_u64(std::string_view in, std::size_t at) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < 8; ++i) {
    value |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + i])) << (8U * i);
  }
  return value;
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view contents) {
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  std::filesystem::create_directories(folder);
  // mkstemp: a name nobody can have planted (O_EXCL), created 0600; removed on any failure.
  std::string temp = path.string() + ".tmp.XXXXXX";
  const int fd = ::mkostemp(temp.data(), O_CLOEXEC);
  if (fd < 0) fail(temp, "cannot create");
  auto give_up = [&](const char* what) {
    const int saved = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    errno = saved;
    fail(temp, what);
  };
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      give_up("cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) give_up("cannot sync");
  ::close(fd);
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(temp.c_str());
    errno = saved;
    fail(path, "cannot rename into place");
  }
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::uint64_t fnv1a64(std::string_view data) {
  std::uint64_t hash = 0xCBF29CE484222325ULL;
  for (char c : data) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001B3ULL;
  }
  return hash;
}

std::string seal(std::string_view magic, std::string_view payload) {
  std::string out(magic.substr(0, 8));
  out.resize(8, ' ');
  append_u64(out, payload.size());
  out.append(payload);
  append_u64(out, fnv1a64(payload));
  return out;
}

std::string unseal(std::string_view magic, std::string_view sealed, std::string_view what) {
  std::string expected(magic.substr(0, 8));
  expected.resize(8, ' ');
  auto defect = [&](const std::string& text) {
    return std::runtime_error(std::string(what) + ": " + text);
  };
  if (sealed.size() < 24 || sealed.substr(0, 8) != expected) {
    throw defect("not a " + std::string(magic) + " file");
  }
  const std::uint64_t size = read_u64(sealed, 8);
  if (sealed.size() != 24 + size) throw defect("truncated or padded (size does not match)");
  const std::string_view payload = sealed.substr(16, size);
  if (read_u64(sealed, 16 + size) != fnv1a64(payload)) throw defect("checksum mismatch (corrupt)");
  return std::string(payload);
}

}  // namespace couav::util

namespace couav::util {

std::filesystem::path file_inside(const std::filesystem::path& root, std::string_view requested,
                                  std::string_view field, bool must_exist) {
  namespace fs = std::filesystem;
  const std::string name(field);
  // The path as the message shows it: control bytes (a NUL would cut the message short, a
  // newline would forge a log line) as '?', and at most 256 bytes of it.
  std::string shown(requested.substr(0, 256));
  for (char& c : shown) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (requested.size() > shown.size()) shown += "...";
  auto refuse = [&](const std::string& why) {
    return std::invalid_argument(name + ": '" + shown + "' " + why);
  };
  if (requested.empty()) throw std::invalid_argument(name + ": empty");
  if (requested.find('\0') != std::string_view::npos) throw refuse("contains a NUL byte");
  const fs::path relative(requested);
  if (relative.is_absolute() || requested.front() == '/') {
    throw refuse("is absolute: give a path relative to the service's directory");
  }
  if (requested.back() == '/') throw refuse("names a directory, not a file");
  std::vector<fs::path> parts;
  for (const auto& part : relative) {
    const std::string text = part.string();
    if (text.empty() || text == "." || text == "..") {
      throw refuse("has a '" + text + "' component: only names inside the service's directory");
    }
    parts.push_back(part);
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec || !fs::is_directory(base)) {
    throw std::invalid_argument(name + ": the service's directory " + root.string() +
                                " does not exist");
  }
  // Every component below the root, checked before anything is created.
  fs::path at = base;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    at /= parts[i];
    const auto status = fs::symlink_status(at, ec);
    if (ec && ec != std::errc::no_such_file_or_directory) throw refuse("cannot be inspected");
    if (fs::is_symlink(status)) throw refuse("goes through a symbolic link");
    if (!fs::exists(status)) {
      if (must_exist) throw refuse("does not exist");
      continue;
    }
    const bool last = i + 1 == parts.size();
    if (!last && !fs::is_directory(status)) {
      throw refuse("goes through a file that is not a folder");
    }
    if (last && !fs::is_regular_file(status)) throw refuse("is not a regular file");
  }
  fs::create_directories(at.parent_path(), ec);
  if (ec) throw refuse("cannot have its folder created: " + ec.message());
  return at;
}

}  // namespace couav::util
