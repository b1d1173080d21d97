// A plausibility and provenance check of a run's INPUT: the recording's samples against the
// description that maps them onto the chain. Shared by `kinfuse run`, `kinfuse compare`,
// `kinfuse calibrate` and the Python package. It sees every frame the driver reads (one pass,
// fixed memory, no allocation per frame) and, after the run, turns what it saw into warnings that
// name the likely cause, the IMU source or segment, and the evidence. Nothing is changed.
//
// Checks:
//  * units: the mean |acc| over the recording near 1 (g under an m_s2 header) or near 96 (m/s^2
//    under a g header); the gyroscope against the magnetometer: a world-fixed vector seen in the
//    IMU frame turns at -w x v, so the slope of its measured change on the one the gyroscope
//    predicts is 1 for consistent units, 57 for rad/s under a deg_s header; without a
//    magnetometer the accelerometer's direction in its place: where it turns by 0.05-0.6 rad in
//    0.1 s, the gyroscope turns 0.1-2.5 times as far (walking, real recordings: linear
//    acceleration turns it too) and 57 times less for rad/s under deg_s, whose rates then stay
//    below 0.3 rad/s (17 deg/s); deg/s under rad_s gives rates beyond 2000 deg/s, or a still IMU
//    reading over 1 rad/s;
//  * handedness: an axis of one sensor whose sign is flipped (a left-handed triad). The gyroscope
//    predicts the turn of the measured gravity and field directions (dv/dt = v x w); with one
//    axis of the accelerometer or magnetometer negated, that axis turns against the prediction,
//    with a gyroscope axis negated the other two do. Seven hypotheses (as recorded, each axis of
//    the direction sensor negated, each gyroscope axis negated) are scored by the correlation of
//    measured and predicted turns over 0.1 s blocks; one that explains the data (correlation
//    >= 0.8, slope 0.7-1.4) with a third of the unexplained variance or less names the column.
//    Where the sensor's direction does not follow the gyroscope as recorded or flipped (the
//    accelerometer in walking, dominated by the segment's own acceleration; a disturbed field)
//    nothing is said by these. A shank's accelerometer in walking: while its foot's IMU turns
//    below 1 rad/s (stance) the ankle is still, so the specific force moved from the IMU to the
//    ankle (a + dw/dt x o + w x (w x o), o = IMU -> ankle from the model's points and q_si) is
//    gravity and turns as the gyroscope predicts; each hypothesis (the flip undone before the
//    lever arm is removed) is scored by the fraction of those turns a unit-slope prediction
//    leaves unexplained, and a sensor axis whose flip leaves 1.4 times less than as recorded
//    (at most 0.5, correlation >= 0.8, slope 0.7-1.4, >= 80 block pairs) is named;
//  * time: a step of the time column over 1 s and 50 median steps (a gap); the IMUs' median slope
//    (magnetometer, else an accelerometer that follows the gyroscope with correlation >= 0.85)
//    below 0.9 or above 1.18 with their spread within 25 % (the time column at another rate);
//  * mounting and wiring: the standing gravity of a leg or trunk segment (Y up in the upright
//    stance) more than 35 deg from its Y under its q_si (a description from another subject or
//    session, the IMU moved); more than 150 deg: upside down when its angular rate also turns
//    against its neighbours' (the correlation of a knee's, hip's or ankle's two segments' rates
//    in the segment frames, positive for a joint), an accelerometer sign flipped when the
//    gyroscope agrees with them; both knees anti-correlated: the thighs swapped between the
//    sides; with insoles, a foot or shank whose IMU turns faster in its own side's single
//    support than in the other's (the other leg's IMU; every one so: the insoles swapped); the
//    same IMU or insole source on two segments; a load-following switching policy whose insoles
//    carry no force at all (the root then never leaves its first foot);
//  * units of the time column and the insoles: a median step of 0.2 s or more (milliseconds or
//    microseconds read as seconds); the insoles' standing weight 1/9.81 of the body mass
//    (kilograms-force); a centre of pressure over 1.5 m from the foot's origin (millimetres);
//  * provenance: the body mass against the insoles' standing weight (outside 0.8-1.25); a
//    calibration (`kinfuse calibrate` writes a `# recorded_from:` line: samples, start, length
//    and a checksum of every IMU sample) used on a recording of another fingerprint.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kinfuse/sensor_driver.hpp"
#include "kinfuse_core/eval/joint_centre_check.hpp"
#include "kinfuse_core/run_assembly.hpp"
#include "kinfuse_core/topology.hpp"

namespace kinfuse::core::eval {

/// What identifies a recording: its sample count, first and last time and a 64-bit FNV-1a
/// checksum over every frame's time and every IMU's gyroscope and accelerometer values (as the
/// driver delivers them, so a file and the same data in memory agree).
struct RecordingFingerprint {
  std::size_t samples = 0;
  double t_first = 0.0;
  double t_last = 0.0;
  std::uint64_t checksum = 14695981039346656037ull;

  /// Adds one frame (no allocation).
  void add(const Frame& frame);
  /// "samples=N t0_s=T duration_s=D checksum=HEX".
  std::string text() const;
  /// The fingerprint in a description's text: its `# recorded_from: ...` line; nullopt if none.
  static std::optional<RecordingFingerprint> find_in(std::string_view description_text);
};

/// The line a calibration carries (with a trailing newline): "# recorded_from: ...".
std::string recorded_from_line(const RecordingFingerprint& fingerprint);

/// The input check; feed it every frame of the run (add()), then ask for warnings().
class InputCheck {
 public:
  /// `topology` as assembled for the run, `layout` the opened driver's. `recording` names the
  /// recording in messages. Configuration checks run here.
  InputCheck(const Topology& topology, const RecordingLayout& layout, std::string recording);
  /// The description applied to the run, as text, and its name (a file, "<description>"): a
  /// `# recorded_from:` line in it is compared with this recording's fingerprint.
  void expect_recording(std::string description_text, std::string description_name);
  /// The same for the description a run assembly chose (a file is read here).
  void expect_description(const ChosenDescription& description);
  /// One frame, in time order. No allocation.
  void add(const Frame& frame);
  /// After the run: the warnings, one line each, naming the source or segment and the evidence.
  std::vector<std::string> warnings() const;
  const RecordingFingerprint& fingerprint() const { return fingerprint_; }

  /// The slope of the measured on the gyroscope-predicted change of the magnetometer's direction
  /// of layout IMU i (1 when gyroscope, time column and magnetometer agree); NaN without a
  /// magnetometer or enough rotation. Exposed for tests and the documentation's figures.
  double mag_slope(std::size_t imu) const;
  /// The same for the accelerometer's direction (gravity where the IMU moves slowly).
  double acc_slope(std::size_t imu) const;
  /// The correlation of the measured with the gyroscope-predicted turn of the accelerometer's
  /// (sensor 0) or magnetometer's (1) direction of layout IMU i under hypothesis h: 0 as
  /// recorded, 1-3 the sensor's x, y, z negated, 4-6 the gyroscope's; NaN with too few blocks.
  double turn_correlation(std::size_t imu, int sensor, int h) const;
  /// The same for the gravity direction at the pivot of the IMU's segment (a thigh's hip; a
  /// shank's ankle while its foot is still); NaN without a pivot or with too few blocks.
  double pivot_correlation(std::size_t imu, int h) const;
  /// The joint-centre check (joint_centre_check.hpp) of the joints with an IMU on both segments
  /// and the joint's point in both segments' model parameters; nullptr when there is none.
  const JointCentreCheck* joint_centres() const {
    return joint_centres_ ? &*joint_centres_ : nullptr;
  }

 private:
  struct Slope {
    double num = 0.0, den = 0.0;
    std::size_t n = 0;
  };
  static constexpr int kHypotheses = 7;  // as recorded; sensor x, y, z negated; gyro x, y, z
  /// Measured (d) against gyroscope-predicted (p_h) turns of a direction, per hypothesis.
  struct Turns {
    std::array<double, kHypotheses> dp{}, pp{};
    double dd = 0.0;
    Vec3 dp_axis = Vec3::Zero(), dd_axis = Vec3::Zero(), pp_axis = Vec3::Zero();  // as recorded
    std::size_t n = 0;
    void add(const Vec3& a, const Vec3& b, const Vec3& theta);
    double correlation(int h) const;
    double slope(int h) const;
  };
  /// The same for the gravity direction at a pivot (the specific force moved from the IMU to a
  /// joint centre that is momentarily still: a + dw/dt x o + w x (w x o), o = IMU -> joint):
  /// each hypothesis has its own measured directions (the flip undone before the lever arm is
  /// removed), so each has its own dd.
  struct PivotTurns {
    std::array<double, kHypotheses> dp{}, pp{}, dd{};
    Vec3 dp_axis = Vec3::Zero(), dd_axis = Vec3::Zero(), pp_axis = Vec3::Zero();  // as recorded
    std::size_t n = 0;
    double correlation(int h) const;
    double slope(int h) const;
    /// sum |d - p_h|^2 / sum |d|^2: the fraction of the measured turns the prediction leaves.
    double unexplained(int h) const;
  };
  /// What the handedness check found for one IMU.
  struct Flip {
    int sensor = -1;  // 0 accelerometer, 1 magnetometer, 2 gyroscope; -1 none
    int axis = -1;
    bool from_turns = true;  // the evidence: directions' turns; else the joint centres
    std::string evidence;
  };
  struct Imu {
    // whole recording
    std::size_t n = 0;
    double sum_acc_norm = 0.0;
    std::size_t fast_gyr = 0;  // |w| > 2000 deg/s
    double max_gyr = 0.0;
    // standing (the start-up still period)
    std::size_t n_still = 0;
    Vec3 sum_acc = Vec3::Zero(), sum_gyr = Vec3::Zero();
    double sum_acc_norm2 = 0.0, sum_gyr_norm = 0.0;
    // blocks of kBlock s for the slopes
    Vec3 block_acc = Vec3::Zero(), block_mag = Vec3::Zero(), block_theta = Vec3::Zero();
    std::size_t block_n = 0;
    bool block_mag_ok = true;
    bool prev_ok = false;
    Vec3 prev_acc = Vec3::Zero(), prev_mag = Vec3::Zero(), prev_theta = Vec3::Zero();
    bool prev_mag_ok = false;
    Slope mag_slope{};
    Turns acc_turns{}, mag_turns{};
    std::size_t acc_turn_blocks = 0;                      // turning 0.05-0.6 rad
    std::array<std::uint32_t, 64> acc_turn_ratio_bins{};  // log2 ratio in 1/4 octaves from 2^-10
    std::array<std::uint32_t, 64> rate_bins{};            // |w| in 1/4 octaves from 2^-10 rad/s
    double sum_mag_norm = 0.0;
    std::size_t n_mag = 0;
    // the pivot: its shank's ankle while the foot is still (o in the IMU frame; none: pivot < 0)
    int pivot = -1;      // segment index
    int quiet_imu = -1;  // layout index of the foot IMU that must be still
    std::string pivot_joint;
    Vec3 o = Vec3::Zero();
    Vec3 prev_gyr = Vec3::Zero();
    bool prev_gyr_ok = false;
    bool pivot_block_ok = true;     // every sample of the block at a still pivot
    std::array<Vec3, 4> block_k{};  // sum of dw/dt x o + w x (w x o): as recorded, gyro x/y/z
    bool prev_pivot_ok = false;
    std::array<Vec3, 4> prev_k{};
    PivotTurns pivot_turns{};
    // single support of each side (insoles): sum |w| and count, [0] right, [1] left
    std::array<double, 2> support_gyr{};
    std::array<std::size_t, 2> support_n{};
  };
  struct Segment {
    std::string name, where;
    int imu = -1;     // layout index
    int insole = -1;  // layout index
    int side = 0;     // +1 right, -1 left
    int level = -1;   // 0 trunk/pelvis, 1 thigh, 2 shank, 3 foot, -1 other
    Quat q_si = Quat::Identity();
  };
  struct Joint {
    std::string name;
    int proximal = -1, distal = -1;  // segment indices
    double dot = 0.0, pp = 0.0, dd = 0.0;
    std::size_t n = 0;
  };
  struct Standing {  // an IMU over the start-up still period
    bool known = false, still = false;
    Vec3 acc = Vec3::Zero();
    double norm = 0.0, gyr = 0.0;
  };
  struct Against {  // a joint whose segments' rates are anti-correlated
    const Joint* joint = nullptr;
    double c = 0.0;
    bool explained = false;  // by an upside-down segment
  };
  void close_block(Imu& imu);
  Flip flip_of(std::size_t imu) const;
  Flip pivot_flip(std::size_t imu, bool gyro_cleared) const;  // gravity at a still pivot
  Flip joint_flip(std::size_t imu, bool gyro_cleared) const;  // the joint centres' norms
  /// The joint centres' smallest cost over the IMU's hypotheses (gyroscope axes unless cleared)
  /// and in `best` the hypothesis; NaN when not judged.
  double joint_best(std::size_t imu, bool gyro_cleared, int& best) const;
  std::string flip_warning(std::size_t imu, const Flip& flip) const;
  double acc_turn_ratio(std::size_t imu) const;  // median gyro / accelerometer turn; NaN if few
  double rate_percentile(std::size_t imu, double p) const;  // of |w|, rad/s
  Standing standing(std::size_t imu) const;
  double median_step() const;
  double mean_step() const;
  std::vector<Against> against() const;
  void provenance_warnings(std::vector<std::string>& w) const;
  void time_warnings(std::vector<std::string>& w) const;
  void unit_warnings(std::vector<std::string>& w, std::size_t imu, bool& acc_unit_wrong,
                     bool& gyr_unit_wrong, const Flip& flip) const;
  bool gravity_warning(std::vector<std::string>& w, std::size_t imu, const Segment& segment,
                       std::vector<Against>& against) const;
  bool rate_warning(std::vector<std::string>& w, std::vector<double> slopes,
                    std::size_t from_acc) const;               // true when it warned
  void joint_rate_warning(std::vector<std::string>& w) const;  // from the joint centres
  void joint_warnings(std::vector<std::string>& w, const std::vector<Against>& against) const;
  void insole_warnings(std::vector<std::string>& w) const;
  void side_warnings(std::vector<std::string>& w) const;
  double correlation(const Joint& joint) const;  // of its segments' rates; NaN if unknown

  std::string recording_;
  std::string switching_policy_;
  double still_s_ = 1.0;
  double body_mass_kg_ = kMissing;
  std::vector<std::string> imu_names_, insole_names_;
  std::vector<Imu> imus_;
  std::vector<Segment> segments_;
  std::vector<Joint> joints_;
  std::vector<std::string> config_warnings_;
  int right_insole_ = -1, left_insole_ = -1;  // layout indices of each side's insole

  std::optional<JointCentreCheck> joint_centres_;  // joints with an IMU on both segments

  RecordingFingerprint fingerprint_;
  std::optional<RecordingFingerprint> expected_;
  std::string expected_name_;

  // time
  static constexpr int kDtBins = 400;  // 1/8 octave from 2^-20 s
  std::array<std::uint32_t, kDtBins> dt_bins_{};
  double t_prev_ = 0.0, t_first_ = 0.0, block_start_ = 0.0;
  std::size_t frames_ = 0;
  double max_dt_ = 0.0, max_dt_at_ = 0.0;
  std::size_t gaps_ = 0;   // steps over 1 s
  double sum_step_ = 0.0;  // the steps up to 1 s
  std::size_t steps_ = 0;
  // insoles
  std::vector<double> still_force_sum_;
  std::vector<std::size_t> still_force_n_;
  std::vector<std::size_t> force_seen_;  // samples with |force| > 1 N
  std::vector<double> cop_sum_;          // sum |cop| while loaded (> 20 N), m
  std::vector<std::size_t> cop_n_;
  std::vector<std::uint8_t> gyr_ok_;  // per IMU, this frame (sized once)
};

}  // namespace kinfuse::core::eval
