// Helpers of the csv driver tests: temporary CSV files and reading a whole recording.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "kinfuse/params.hpp"
#include "kinfuse_csv/csv_driver.hpp"

namespace kinfuse::csv::testing {

/// A file in the temporary directory, named after the running test, removed on destruction.
class TempFile {
 public:
  TempFile(const std::string& content, const std::string& suffix = ".csv") {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("kinfuse_csv_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()) + suffix);
    std::ofstream out(path_, std::ios::binary);
    out << content;
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  std::string path() const { return path_.string(); }
  const std::filesystem::path& fs_path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// A csv driver with default parameters.
inline CsvDriver make_driver() {
  return CsvDriver(defaults("csv", CsvDriver::parameters()));
}

/// Opens `path` and reads every frame; returns the number of frames.
inline long read_all(CsvDriver& driver, const std::string& path, Frame* last = nullptr) {
  driver.open(path);
  Frame frame;
  frame.resize_for(driver.layout());
  long rows = 0;
  while (driver.read(frame)) ++rows;
  if (last != nullptr) *last = frame;
  return rows;
}

}  // namespace kinfuse::csv::testing
