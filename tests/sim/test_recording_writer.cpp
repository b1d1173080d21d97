// Tests of the wide-CSV recording writer: header, values, missing values, atomic commit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "kinfuse/errors.hpp"
#include "kinfuse_core/recording_writer.hpp"
#include "kinfuse_sim/walker.hpp"

namespace kinfuse::core {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("kinfuse_test_sim_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

RecordingLayout small_layout() {
  RecordingLayout l;
  l.imu_sources = {"r_shank"};
  l.insole_sources = {"r_insole"};
  l.reference_quats = {"r_shank"};
  l.reference_scalars = {"r_knee_ref_angle_flex_deg"};
  return l;
}

TEST(SimRecordingWriter, WritesHeaderValuesDegreesAndNanForMissing) {
  const fs::path dir = temp_dir("values");
  const RecordingLayout layout = small_layout();
  Frame f;
  f.resize_for(layout);
  f.t = 0.01;
  f.imus[0].gyr = Vec3(0.5, -1.25, 2.0);
  f.imus[0].acc = Vec3(0.0, 9.81, 0.0);
  f.imus[0].mag = Vec3(20.0, -40.0, 0.0);
  f.insoles[0].force = 0.0;  // unloaded: COP missing
  f.reference_quats[0].q = Quat(0.5, 0.5, 0.5, 0.5);
  f.reference_quats[0].valid = true;
  f.reference_scalars[0] = std::numbers::pi / 4.0;
  {
    RecordingWriter w(dir / "trial.csv", layout);
    w.write(f);
    w.commit();
  }
  const std::string text = slurp(dir / "trial.csv");
  std::istringstream lines(text);
  std::string header, row;
  std::getline(lines, header);
  std::getline(lines, row);
  EXPECT_EQ(header,
            "t_s,r_shank_gyr_x_rad_s,r_shank_gyr_y_rad_s,r_shank_gyr_z_rad_s,r_shank_acc_x_m_s2,"
            "r_shank_acc_y_m_s2,r_shank_acc_z_m_s2,r_shank_mag_x_uT,r_shank_mag_y_uT,"
            "r_shank_mag_z_uT,r_insole_force_n,r_insole_cop_x_m,r_insole_cop_y_m,"
            "r_insole_cop_z_m,r_shank_ref_qw,r_shank_ref_qx,r_shank_ref_qy,r_shank_ref_qz,"
            "r_knee_ref_angle_flex_deg");
  EXPECT_EQ(row, "0.01,0.5,-1.25,2,0,9.81,0,20,-40,0,0,nan,nan,nan,0.5,0.5,0.5,0.5,45");
  // Nothing but the committed file is left (no temporary beside it).
  std::vector<fs::path> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename());
  EXPECT_EQ(left, std::vector<fs::path>{"trial.csv"});
}

TEST(SimRecordingWriter, LeavesNothingBehindWithoutCommit) {
  const fs::path dir = temp_dir("nocommit");
  {
    RecordingWriter w(dir / "trial.csv", small_layout());
    Frame f;
    f.resize_for(small_layout());
    w.write(f);
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(SimRecordingWriter, RejectsFrameOfAnotherLayoutAndUnwritablePath) {
  const fs::path dir = temp_dir("bad");
  RecordingWriter w(dir / "trial.csv", small_layout());
  Frame f;  // not sized
  EXPECT_THROW(w.write(f), DataError);
  EXPECT_THROW(RecordingWriter(dir / "no_such_dir" / "x.csv", small_layout()), DataError);
}

TEST(SimRecordingWriter, SameSeedGivesTheSameRecordingBytes) {
  const fs::path dir = temp_dir("bytes");
  auto write = [&](const std::string& name, std::uint64_t seed) {
    sim::WalkConfig c;
    c.duration_s = 8.0;
    c.seed = seed;
    sim::Walker walker(c);
    Frame f;
    f.resize_for(walker.layout());
    RecordingWriter w(dir / name, walker.layout());
    while (walker.next(f)) w.write(f);
    w.commit();
    write_text_file_atomic(dir / (name + ".yaml"), walker.description_yaml());
    return slurp(dir / name) + slurp(dir / (name + ".yaml"));
  };
  const std::string a = write("a.csv", 5), b = write("b.csv", 5), c = write("c.csv", 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_GT(a.size(), 100000u);
}

}  // namespace
}  // namespace kinfuse::core
