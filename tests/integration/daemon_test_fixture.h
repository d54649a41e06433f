// A fixture for tests against a real daemon: a fresh directory per test
// (named after the binary and the test, removed afterwards) and three d1
// trajectories of 30 steps to stream.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "sigmad/data/nav2d.h"

namespace sigmad::testing {

class DaemonTest : public ::testing::Test {
 protected:
  explicit DaemonTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    Nav2dOptions options = Nav2dOptions::Preset("d1");
    options.trajectories = 3;
    options.steps = 30;
    options.seed = 7;
    data_ = GenerateNav2d(options);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string prefix_;
  std::filesystem::path dir_;
  Dataset data_;
};

}  // namespace sigmad::testing
