// Credential files as both the server and the clients read them (core/text_file.hpp).
#include "core/text_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace mppi {
namespace {

std::string writeTemp(const std::string& name, const std::string& text) {
  std::string path = testing::TempDir() + "/mppi-" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(TextFile, ATokenIsTheFirstLineWithoutItsLineEnd) {
  const std::string path = writeTemp("token", "s3cret\r\nsecond line\n");
  EXPECT_EQ(core::readFirstLine(path, "--token-file"), "s3cret");
  EXPECT_EQ(core::readTextFile(path, "--token-file"), "s3cret\r\nsecond line\n");
  std::remove(path.c_str());
}

TEST(TextFile, AnEmptyFirstLineOrAMissingFileIsRefusedNamingTheFlag) {
  const std::string path = writeTemp("empty-token", "\nsecond line\n");
  try {
    core::readFirstLine(path, "--token-file");
    ADD_FAILURE() << "an empty token was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "--token-file " + path + ": empty");
  }
  std::remove(path.c_str());
  try {
    core::readTextFile(path, "--tls-ca");
    ADD_FAILURE() << "a missing file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "--tls-ca " + path + ": cannot read");
  }
}

}  // namespace
}  // namespace mppi
