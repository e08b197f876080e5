#include "raslam/io/atomic_file.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raslam/core/errors.hpp"
#include "test_support.hpp"

namespace raslam::io {
namespace {

using ::raslam::testing::ReadText;
using ::raslam::testing::WriteText;

using ::testing::HasSubstr;

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  return names;
}

TEST(AtomicFileTest, CommitMovesTheCompleteFileIntoPlace) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/out.txt";
  AtomicFile file(path);
  file.stream() << "hello " << 42 << '\n';
  EXPECT_FALSE(std::filesystem::exists(path));  // nothing under the name before Commit
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"out.txt.tmp." + std::to_string(getpid())});
  file.Commit();
  EXPECT_EQ(ReadText(path), "hello 42\n");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"out.txt"});
  EXPECT_THROW(file.Commit(), std::logic_error);
}

TEST(AtomicFileTest, UncommittedFileLeavesNothingAndKeepsTheOldContents) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/out.txt";
  {
    AtomicFile file(path);
    file.stream() << "partial";
  }
  EXPECT_TRUE(Entries(dir).empty());

  WriteFileAtomically(path, "old\n");
  {
    AtomicFile file(path);
    file.stream() << "new but abandoned";
  }
  EXPECT_EQ(ReadText(path), "old\n");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFileTest, WriteFileAtomicallyReplacesTheFile) {
  const std::string path = testing::MakeTempDir() + "/out.txt";
  WriteFileAtomically(path, "first");
  WriteFileAtomically(path, std::string("second\0binary", 13));
  EXPECT_EQ(ReadText(path), std::string("second\0binary", 13));
}

TEST(AtomicFileTest, MissingDirectoryIsAnOutputErrorAndLeavesNoFile) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/missing/out.txt";
  try {
    AtomicFile file(path);
    FAIL() << "no OutputError";
  } catch (const OutputError& error) {
    EXPECT_EQ(error.file(), path);
    EXPECT_THAT(error.what(), HasSubstr("cannot write: No such file or directory"));
  }
  EXPECT_THROW(WriteFileAtomically(path, "x"), OutputError);
  EXPECT_TRUE(Entries(dir).empty());
}

TEST(AtomicFileTest, FailedStreamIsDetectedAtCommit) {
  const std::string dir = testing::MakeTempDir();
  const std::string path = dir + "/out.txt";
  {
    AtomicFile file(path);
    file.stream() << "data";
    file.stream().setstate(std::ios::badbit);  // as a failed write leaves it
    EXPECT_THROW(file.Commit(), OutputError);
  }
  EXPECT_TRUE(Entries(dir).empty());
}

// Writes 1 MiB under a 4 KiB file-size limit and exits 0 when that was an OutputError that left
// `dir` empty.
[[noreturn]] void WriteOverTheSizeLimit(const std::string& dir) {
  std::signal(SIGXFSZ, SIG_IGN);  // write(2) then fails with EFBIG instead of killing us
  const rlimit limit{4096, 4096};
  setrlimit(RLIMIT_FSIZE, &limit);
  try {
    WriteFileAtomically(dir + "/big.txt", std::string(1 << 20, 'x'));
  } catch (const OutputError& error) {
    std::fprintf(stderr, "%s\n", error.what());
    std::exit(std::filesystem::is_empty(dir) ? 0 : 2);
  }
  std::exit(1);
}

// A real failing write, as on a full disk (ENOSPC), here through the file-size limit (EFBIG).
// Runs in a child process so that the limit does not leak into other tests.
TEST(AtomicFileDeathTest, FailedWriteIsAnOutputErrorAndLeavesNoFile) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const std::string dir = testing::MakeTempDir();
  EXPECT_EXIT(WriteOverTheSizeLimit(dir), ::testing::ExitedWithCode(0), "cannot write: File too large");
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
}  // namespace raslam::io
