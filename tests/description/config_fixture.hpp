// The fixture of the loader's tests (config, grid, experiment_list, overrides, schema): a
// temporary directory to write experiment files into, and the message of a load's InputError.
#pragma once

#include "description/config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "util/error.hpp"

namespace needlebench::description {

namespace fs = std::filesystem;
inline constexpr double kPi = 3.14159265358979323846;

inline fs::path sourceDir() {
  const char* env = std::getenv("NB_SOURCE_DIR");
  return env != nullptr ? fs::path(env) : fs::path(NB_SOURCE_DIR);
}

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("nb_config_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }

  // The message of the InputError thrown by loading `text`.
  std::string errorOf(const std::string& text) {
    const std::string path = write("e.yaml", text);
    try {
      loadExperiment(path);
    } catch (const util::InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
  }

  // Loading `text` fails with a message holding `fragment`.
  void expectError(const std::string& text, const std::string& fragment) {
    const std::string message = errorOf(text);
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }

  fs::path dir_;
};

}  // namespace needlebench::description
