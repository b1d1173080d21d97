// The cost of the joint constraints. Time per 7-segment chain step of
// configs/lower_body_7.yaml with every joint unconstrained (`joints.*.constraint=none`, the
// paper's chain) and with hinge knees and ankles, spherical hips and the feet's magnetometers
// withheld (docs/joint_constraints.md), in the same run; `default_config` is the file as it
// stands (hinges, feet and shanks `magnetometer: auto`), `hinge_every_step` the default with
// the hinge corrections fused every step (`update_interval=0`, as before the decimation).
// `mag_auto_every_segment`: the default with `magnetometer: auto` on every segment;
// `mag_off_feet_shanks`: the default before (feet and shanks `off`, no field test);
// `mag_off_every_segment` / `mag_off_heading_gauge`: no field at all, without / with the gauge.
// `insole_contacts` / `imu_contacts`: the default with switching policy imu_stance on a
// recording with insoles (toe_off's decisions) and on one without (contacts from the IMUs).
// Target: constrained <= 1.5x unconstrained; imu_contacts <= 1.1x insole_contacts.
#include "chain_step_loop.hpp"

namespace {

void chain_step(benchmark::State& state, std::vector<std::string> overrides) {
  kinfuse::bench::run_chain_steps(state, std::move(overrides));
}

const std::vector<std::string> kNone = {"joints.*.constraint=none", "*.magnetometer=use"};
const std::vector<std::string> kHinges = {
    "joints.*.constraint=spherical",   "joints.r_knee.constraint=hinge",
    "joints.l_knee.constraint=hinge",  "joints.r_ankle.constraint=hinge",
    "joints.l_ankle.constraint=hinge", "r_foot.magnetometer=off",
    "l_foot.magnetometer=off"};
BENCHMARK_CAPTURE(chain_step, unconstrained, kNone)->Unit(benchmark::kMicrosecond);
const std::vector<std::string> kDefault = {};
const std::vector<std::string> kEveryStep = {"joints.r_knee.constraint_params.update_interval=0",
                                             "joints.l_knee.constraint_params.update_interval=0",
                                             "joints.r_ankle.constraint_params.update_interval=0",
                                             "joints.l_ankle.constraint_params.update_interval=0"};
BENCHMARK_CAPTURE(chain_step, hinge_knees_ankles, kHinges)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(chain_step, default_config, kDefault)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(chain_step, hinge_every_step, kEveryStep)->Unit(benchmark::kMicrosecond);
// `magnetometer: auto` (docs/joint_constraints.md section 3): every segment's field tested each
// step against the trusted segments' before it is handed on (hinges as the default).
const std::vector<std::string> kAutoAll = {"*.magnetometer=auto"};
const std::vector<std::string> kOffLow = {"r_foot.magnetometer=off", "l_foot.magnetometer=off",
                                          "r_shank.magnetometer=off", "l_shank.magnetometer=off"};
BENCHMARK_CAPTURE(chain_step, mag_auto_every_segment, kAutoAll)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(chain_step, mag_off_feet_shanks, kOffLow)->Unit(benchmark::kMicrosecond);
// The magnetometer-free chain (every field withheld) without and with the heading gauge
// (configs/lower_body_7_magfree.yaml's `heading_gauge: {mode: gyro}`): the gauge's excess per
// segment every step and the common turn every 0.1 s.
const std::vector<std::string> kMagOff = {"*.magnetometer=off"};
const std::vector<std::string> kGauge = {"*.magnetometer=off", "heading_gauge.mode=gyro"};
BENCHMARK_CAPTURE(chain_step, mag_off_every_segment, kMagOff)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(chain_step, mag_off_heading_gauge, kGauge)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {

void contacts_step(benchmark::State& state, bool insoles) {
  kinfuse::bench::run_chain_steps(state, {"switching.policy=imu_stance"}, insoles);
}
BENCHMARK_CAPTURE(contacts_step, insole_contacts, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(contacts_step, imu_contacts, false)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
