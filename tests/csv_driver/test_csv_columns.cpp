// Column names `<source>_<quantity>_<axis>_<unit>` are parsed from the right (docs/data-format.md).
#include <gtest/gtest.h>

#include <numbers>

#include "kinfuse/errors.hpp"
#include "kinfuse_csv/csv_columns.hpp"

namespace kinfuse::csv {
namespace {

ColumnName parse(std::string_view name) {
  return parse_column_name(name, "t_s", "test.csv:1");
}

TEST(CsvColumns, SourceWithUnderscoreAndTwoPartUnit) {
  const ColumnName c = parse("r_foot_gyr_x_rad_s");
  EXPECT_EQ(c.quantity, Quantity::kGyr);
  EXPECT_EQ(c.source, "r_foot");
  EXPECT_EQ(c.axis, 0);
  EXPECT_EQ(c.unit, "rad_s");
  EXPECT_DOUBLE_EQ(c.scale, 1.0);
}

TEST(CsvColumns, UnitScalesToSi) {
  EXPECT_DOUBLE_EQ(parse("imu_gyr_z_deg_s").scale, std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(parse("imu_acc_y_g").scale, 9.80665);
  EXPECT_DOUBLE_EQ(parse("imu_acc_y_m_s2").scale, 1.0);
  EXPECT_DOUBLE_EQ(parse("imu_mag_x_nT").scale, 1e-3);
  EXPECT_DOUBLE_EQ(parse("imu_mag_x_gauss").scale, 100.0);
  EXPECT_DOUBLE_EQ(parse("imu_mag_x_uT").scale, 1.0);
  EXPECT_DOUBLE_EQ(parse("seg2nr_mag_z_au").scale, 1.0);
  EXPECT_DOUBLE_EQ(parse("r_knee_ref_angle_flex_deg").scale, std::numbers::pi / 180.0);
}

TEST(CsvColumns, EveryQuantityOfTheFormat) {
  const ColumnName nr = parse("seg2nr_mag_z_au");
  EXPECT_EQ(nr.quantity, Quantity::kMag);
  EXPECT_EQ(nr.source, "seg2nr");
  EXPECT_EQ(nr.axis, 2);

  const ColumnName fresh = parse("seg1_imu_new");
  EXPECT_EQ(fresh.quantity, Quantity::kImuNew);
  EXPECT_EQ(fresh.source, "seg1");

  const ColumnName force = parse("r_insole_force_n");
  EXPECT_EQ(force.quantity, Quantity::kForce);
  EXPECT_EQ(force.source, "r_insole");

  const ColumnName cop = parse("l_insole_cop_y_m");
  EXPECT_EQ(cop.quantity, Quantity::kCop);
  EXPECT_EQ(cop.source, "l_insole");
  EXPECT_EQ(cop.axis, 1);

  const ColumnName qw = parse("r_shank_ref_qw");
  EXPECT_EQ(qw.quantity, Quantity::kRefQ);
  EXPECT_EQ(qw.source, "r_shank");
  EXPECT_EQ(qw.axis, 0);
  EXPECT_EQ(parse("r_shank_ref_qz").axis, 3);

  const ColumnName pos = parse("seg3_ref_pos_x_m");
  EXPECT_EQ(pos.quantity, Quantity::kRefPos);
  EXPECT_EQ(pos.source, "seg3");

  const ColumnName angle = parse("r_knee_ref_angle_add_deg");
  EXPECT_EQ(angle.quantity, Quantity::kRefAngle);
  EXPECT_EQ(angle.source, "r_knee");

  EXPECT_EQ(parse("t_s").quantity, Quantity::kTime);
  EXPECT_EQ(parse("movement").quantity, Quantity::kOther);
}

TEST(CsvColumns, UnknownUnitIsADataErrorNamingColumnAndUnit) {
  try {
    parse("imu_gyr_x_rpm");
    FAIL() << "no error";
  } catch (const DataError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("test.csv:1"), std::string::npos) << what;
    EXPECT_NE(what.find("imu_gyr_x_rpm"), std::string::npos) << what;
    EXPECT_NE(what.find("'rpm'"), std::string::npos) << what;
    EXPECT_NE(what.find("rad_s"), std::string::npos) << what;
  }
  EXPECT_THROW(parse("r_insole_force_kg"), DataError);
  EXPECT_THROW(parse("l_insole_cop_x_mm"), DataError);
}

TEST(CsvColumns, BadAxisOrMissingUnitIsADataError) {
  EXPECT_THROW(parse("imu_acc_w_m_s2"), DataError);
  EXPECT_THROW(parse("imu_acc_x"), DataError);
}

}  // namespace
}  // namespace kinfuse::csv
