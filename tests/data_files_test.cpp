// The shipped data files a default names, found from any working directory (core/data_files.hpp).
#include "core/data_files.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#ifndef MPPI_SOURCE_DIR
#error "MPPI_SOURCE_DIR must point at the repository root"
#endif

namespace mppi {
namespace {

namespace fs = std::filesystem;

/// Runs the test body in a fresh empty folder with MPPI_DATA_DIR unset, and restores both.
class DataFiles : public testing::Test {
 protected:
  void SetUp() override {
    previous_ = fs::current_path();
    folder_ = fs::path(testing::TempDir()) / ("mppi-data-files-" + std::to_string(::getpid()));
    fs::create_directories(folder_);
    fs::current_path(folder_);
    if (const char* env = std::getenv("MPPI_DATA_DIR")) saved_env_ = env;
    ::unsetenv("MPPI_DATA_DIR");
  }
  void TearDown() override {
    fs::current_path(previous_);
    fs::remove_all(folder_);
    if (!saved_env_.empty()) ::setenv("MPPI_DATA_DIR", saved_env_.c_str(), 1);
  }
  fs::path previous_, folder_;
  std::string saved_env_;
};

TEST_F(DataFiles, OutsideTheCheckoutTheBuildsOwnDataIsFound) {
  const std::string found = core::shippedDataFile("airframes/mrs-x500.json");
  EXPECT_TRUE(fs::equivalent(found, fs::path(MPPI_SOURCE_DIR) / "data/airframes/mrs-x500.json")) << found;
}

TEST_F(DataFiles, TheWorkingDirectoryComesFirstThenMppiDataDir) {
  fs::create_directories(folder_ / "mine/tracks");
  std::ofstream(folder_ / "mine/tracks/eval-1.json") << "{}";
  ::setenv("MPPI_DATA_DIR", (folder_ / "mine").c_str(), 1);
  EXPECT_EQ(core::shippedDataFile("tracks/eval-1.json"), (folder_ / "mine/tracks/eval-1.json").string());
  fs::create_directories(folder_ / "data/tracks");
  std::ofstream(folder_ / "data/tracks/eval-1.json") << "{}";
  EXPECT_EQ(core::shippedDataFile("tracks/eval-1.json"), "data/tracks/eval-1.json");
}

TEST_F(DataFiles, AMissingFileNamesEveryPlaceLookedIn) {
  try {
    core::shippedDataFile("airframes/no-such-drone.json");
    ADD_FAILURE() << "a missing file was found";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("data/airframes/no-such-drone.json"), std::string::npos) << message;
    EXPECT_NE(message.find(std::string(MPPI_SOURCE_DIR) + "/data/airframes/no-such-drone.json"), std::string::npos)
        << message;
    EXPECT_NE(message.find("MPPI_DATA_DIR is not set"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mppi
