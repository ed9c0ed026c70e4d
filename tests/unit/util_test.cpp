// The wire rules of couav::util: paths from RPC fields resolved inside a service's own folder
// (util::file_inside) and run ids (util::run_id_problem). Each bad input is refused naming
// the field and the defect, and leaves the file system as it was.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include "couav/util/files.hpp"
#include "couav/util/wire.hpp"

namespace fs = std::filesystem;
using couav::util::file_inside;

namespace {

class FileInside : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("couav-util-test-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "sub");
    std::ofstream(root_ / "sub" / "old.csv") << "old";
    outside_ = root_.parent_path() / (root_.filename().string() + "-outside");
    fs::create_directories(outside_);
  }
  void TearDown() override {
    fs::remove_all(root_);
    fs::remove_all(outside_);
  }
  // The message of what file_inside throws for `path`, or "" if it is accepted.
  std::string refusal(const std::string& path, bool must_exist = false) {
    try {
      (void)file_inside(root_, path, "path", must_exist);
      return {};
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  }
  fs::path root_, outside_;
};

}  // namespace

TEST_F(FileInside, NamesInsideTheFolderAreAcceptedAndTheirFoldersCreated) {
  EXPECT_EQ(file_inside(root_, "run.csv", "path"), fs::canonical(root_) / "run.csv");
  EXPECT_EQ(file_inside(root_, "sub/old.csv", "path", true),
            fs::canonical(root_) / "sub" / "old.csv");
  const auto nested = file_inside(root_, "paper/sac@110/seed3.csv", "path");
  EXPECT_TRUE(fs::is_directory(nested.parent_path()));
  EXPECT_FALSE(fs::exists(nested));
}

TEST_F(FileInside, EscapesSymlinksDevicesAndDirectoriesAreRefusedNamingTheDefect) {
  fs::create_symlink(outside_, root_ / "link");
  fs::create_symlink("/dev/null", root_ / "null");
  ASSERT_EQ(::mkfifo((root_ / "fifo").c_str(), 0600), 0);
  const std::pair<std::string, std::string> cases[] = {
      {"", "path: empty"},
      {"/etc/passwd", "is absolute"},
      {"../escape.csv", "has a '..' component"},
      {"sub/../../escape.csv", "has a '..' component"},
      {"./run.csv", "has a '.' component"},
      {"link/run.csv", "goes through a symbolic link"},
      {"null", "goes through a symbolic link"},
      {"fifo", "is not a regular file"},
      {"sub", "is not a regular file"},
      {"sub/old.csv/x", "goes through a file that is not a folder"},
      {"sub/", "names a directory"},
      {std::string("a\0b", 3), "contains a NUL byte"},
  };
  for (const auto& [path, says] : cases) {
    const auto message = refusal(path);
    EXPECT_NE(message.find(says), std::string::npos) << "'" << path << "': " << message;
    EXPECT_EQ(message.rfind("path: ", 0), 0U) << message;
  }
  EXPECT_NE(refusal("missing.ckpt", true).find("does not exist"), std::string::npos);
  // Nothing was created outside, and no folder for a refused path.
  EXPECT_TRUE(fs::is_empty(outside_));
  EXPECT_FALSE(fs::exists(root_ / "escape.csv"));
  EXPECT_EQ(refusal("x", false).size(), 0U);
  EXPECT_THROW((void)file_inside(root_ / "absent", "x", "path"), std::invalid_argument);
}

TEST_F(FileInside, AtomicWritesAreOwnerOnlyAndLeaveNoTemporaryFileWhenTheyFail) {
  const auto path = root_ / "sub" / "new.csv";
  couav::util::write_file_atomically(path, "a,b\n");
  EXPECT_EQ(couav::util::read_file(path), "a,b\n");
  EXPECT_EQ(fs::status(path).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  // A rename over a folder fails: the error names it and the temporary file is gone.
  fs::create_directories(root_ / "sub" / "folder" / "inner");
  EXPECT_THROW(couav::util::write_file_atomically(root_ / "sub" / "folder", "x"),
               std::runtime_error);
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(root_ / "sub")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
    ++entries;
  }
  EXPECT_EQ(entries, 3U);  // old.csv, new.csv, folder
}

TEST(RunId, PrintableNamesUpToTheLimitAreAcceptedOthersNamed) {
  EXPECT_EQ(couav::util::run_id_problem("paper/couav-pro@110:slots/seed3"), "");
  EXPECT_EQ(couav::util::run_id_problem(std::string(couav::util::kMaxRunIdBytes, 'r')), "");
  EXPECT_EQ(couav::util::run_id_problem(""), "run_id: empty");
  EXPECT_EQ(couav::util::run_id_problem(std::string(129, 'r')), "run_id: 129 bytes, at most 128");
  EXPECT_NE(couav::util::run_id_problem("my run", "request.run_id")
                .find("request.run_id: byte 2 is 0x20"),
            std::string::npos);
  EXPECT_NE(couav::util::run_id_problem("\xff").find("byte 0 is 0xff"), std::string::npos);
}

TEST(Count, OnlyFiniteNonNegativeExactValuesAreCounts) {
  EXPECT_EQ(couav::util::as_count(640.0), 640U);
  EXPECT_EQ(couav::util::as_count(2.9), 2U);
  EXPECT_EQ(couav::util::as_count(couav::util::kMaxCount), 9007199254740992ULL);
  for (const double bad : {std::nan(""), -1.0, 1e300, std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE(couav::util::as_count(bad).has_value()) << bad;
  }
}
