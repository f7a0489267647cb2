#include "runner/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace needlebench::runner {
namespace {

namespace fs = std::filesystem;

TEST(AtomicFile, AtomicWriteReplacesWithoutLeftovers) {
  const fs::path dir = fs::temp_directory_path() / ("nb_report_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  writeFileAtomic(dir / "x.md", "one");
  writeFileAtomic(dir / "x.md", "two");
  std::ifstream in(dir / "x.md");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "two");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

// A write that cannot finish (here the file-size limit, as a full disk would) leaves the old
// file as it was and no temporary file behind.
TEST(AtomicFile, AFailedAtomicWriteLeavesNoTemporaryFile) {
  const fs::path dir = fs::temp_directory_path() / ("nb_report_full_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  writeFileAtomic(dir / "x.md", "old");
  struct rlimit saved {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
  struct rlimit small = saved;
  small.rlim_cur = 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    writeFileAtomic(dir / "x.md", std::string(64 * 1024, 'x'));
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous);
  EXPECT_NE(error.find("write failed"), std::string::npos) << error;
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  EXPECT_EQ(names, std::vector<std::string>{"x.md"});
  std::ifstream in(dir / "x.md");
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "old");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace needlebench::runner
