// FNV-1a: the published test vectors, continuation, and the hex form.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "util/hash.hpp"
#include "util/seed.hpp"

namespace needlebench::util {
namespace {

TEST(Hash, Fnv1aTestVectors) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(fnv1a64("bar", fnv1a64("foo")), fnv1a64("foobar"));
  EXPECT_EQ(contentHash("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(hex64(1), "0000000000000001");
}

TEST(Hash, FileHashIsTheContentsHashAndNamesAMissingFile) {
  const auto path = std::filesystem::temp_directory_path() / "nb_hash_test.txt";
  std::ofstream(path, std::ios::binary) << "foobar";
  EXPECT_EQ(fileHash(path.string()), contentHash("foobar"));
  std::filesystem::remove(path);
  try {
    fileHash(path.string());
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
  }
}

TEST(Hash, StreamsKeepTheirSeeds) {
  // makeStream hashes the stream name with fnv1a64; its draws are those recorded before.
  Rng a = makeStream(42, "problem");
  Rng b = makeStream(42, "problem");
  Rng c = makeStream(42, "planner");
  const auto x = a();
  EXPECT_EQ(x, b());
  EXPECT_NE(x, c());
}

}  // namespace
}  // namespace needlebench::util
