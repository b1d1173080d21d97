// The csv driver at scale: a header of many columns is planned whole (its time: bench/csv), a
// line without a newline is bounded (a DataError naming the file and line, not a buffer without
// limit).
#include <gtest/gtest.h>

#include <string>

#include "csv_test_util.hpp"
#include "kinfuse/errors.hpp"
#include "wide_recording.hpp"

namespace kinfuse::csv {
namespace {

using testing::make_driver;
using testing::TempFile;
using testing::wide_recording_text;

// The time this takes, against the width, is bench/csv (linear).
TEST(CsvScale, HeaderOf200000ColumnsOpensWithEveryImuAndEveryOtherColumnFound) {
  const TempFile file(wide_recording_text(200000 / 7));  // 28571 IMUs: 200,000 columns
  CsvDriver driver = make_driver();
  driver.open(file.path());
  ASSERT_EQ(driver.layout().imu_sources.size(), 28571u);
  EXPECT_EQ(driver.layout().imu_sources.back(), "s28570");
  EXPECT_EQ(driver.layout().reference_scalars.size(), 28571u);
}

TEST(CsvScale, DuplicateColumnAmongManyIsStillNamed) {
  std::string text = wide_recording_text(3000);
  text.insert(text.find('\n'), std::string(",s17_gyr_y_rad_s"));
  const TempFile file(text);
  CsvDriver driver = make_driver();
  try {
    driver.open(file.path());
    FAIL() << "a duplicate column was accepted";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("'s17_gyr_y_rad_s' appears more than once"),
              std::string::npos)
        << e.what();
  }
}

TEST(CsvScale, LineLongerThanTheBoundIsADataErrorNamingFileAndLine) {
  LineReader reader;
  reader.set_max_line_bytes(1024);
  const TempFile file("t_s\n0\n" + std::string(5000, '1'));
  reader.open(file.path());
  std::string_view line;
  bool terminated = false;
  ASSERT_TRUE(reader.next(line, terminated));
  ASSERT_TRUE(reader.next(line, terminated));
  try {
    reader.next(line, terminated);
    FAIL() << "a line of 5000 bytes passed a bound of 1024";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.path() + ":3: a line of more than 1024 bytes without a newline"),
              std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace kinfuse::csv
