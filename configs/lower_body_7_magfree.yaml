# Magnetometer-free 7-segment lower body (issue 12 item 3): the topology of
# configs/lower_body_7.yaml (segments, lever arms, toe-off root switching, hinge knees and ankles,
# spherical hips) with every magnetometer withheld after start-up (`magnetometer: off`; the
# still period still averages the field) and one common start-up heading. The relative
# headings are held by the joint accelerations handed on (eqs 8-11) and the hinge constraints;
# the body's common heading drifts at the rate of gyro integration (reported by kinfuse compare
# as drift_deg_per_min). Geometry, frames and lever arms: see configs/lower_body_7.yaml.
#
# Measured (docs/joint_constraints.md; kinfuse compare, 15-min simulated walks with exact
# description: treadmill 4 km/h gait-lab field seeds 1-5, stairs loop seed 1, 5 km/h seed 6):
# largest growth of any joint angle median from minute 1 to minute 15, worst over the 7 walks,
# 0.31 deg (lower_body_7.yaml with '*.magnetometer=off': 1.84 deg; with quat_process_noise
# 0.008 alone: 0.89 deg); worst adduction/rotation median 1.08 deg (1.51); mean flexion median
# 0.46 deg (0.49); common heading drift -1.5 to +7.0 deg/min (-0.4 to +6.3) before the heading
# gauge (below). Among
# motion_bias_time 30/50/100/200 s x quat_process_noise 0.004/0.006/0.008/0.012 this measured
# best (30 s alone: 0.41 deg growth, 1.19 deg add/rot). On 2-min lab-like walks (10 deg mount
# and 3 cm lever-arm errors, exact description) it is on par with '*.magnetometer=off':
# without soft tissue flexion 0.50 / 0.49 deg mean, add/rot 0.48 / 0.51 mean, 1.11 / 0.96 worst.
# The hinges keep the plugin's weights (heading_std 5 deg, correlation_time 1 s): the heavier
# hinges of lower_body_7.yaml (1 deg, 0.3 s) measured worse here (worst growth 0.64 deg, worst
# add/rot 1.55 deg on the same seven walks).
kinfuse_topology: 1          # schema version (required, 1)
name: lower_body_7_magfree   # free text, shown in outputs
description: "The 7-segment lower body of lower_body_7.yaml without any magnetometer"
plugin_paths: []             # extra plugin directories, relative to this file (default: none)

startup:
  still_seconds: 1.0         # initial still period averaged for eqs 12-13, s (default 1.0)
  heading: common            # per_segment: eq 13 on each segment (paper) | common: one heading
                             # for all (see docs/configuration.md) (default per_segment); common
                             # here so the bent field at the feet never sets a start-up heading
# model_ekf without any field: the gyroscope bias estimated in motion (motion_bias_time 100 s,
# the vertical component only where the chain observes the heading) and quaternion process
# noise 0.008 (the accelerometer and the joint accelerations bound the attitude error sooner);
# acc_noise and acc_adaptive_noise as in lower_body_7.yaml.
# acc_heading_offset_learn 5 s: soft tissue biases the accelerometer rows' heading relative to
# the joint acceleration handed on by a constant (a leg turned 10-24 deg against the pelvis
# within 30 s of walking); over the first 5 s of walking the rows are observed, not fused, while
# the gyroscopes hold the start-up headings, and the offset that explains them is learned and
# then taken out (kinfuse_filters/acc_heading_offset.hpp). It needs start-up headings that are
# right relative to each other: a description from `kinfuse calibrate` or the exact mounting.
# 15-min gait-lab walks with soft tissue and calibration, treadmill seeds 1-3 and stairs, worst
# joint rotation 3.1/14.1/10.7/5.0 -> 2.4/2.3/2.7/3.3 deg; clean 0.5-1.3 -> 0.7-1.2 deg
# (docs/joint_constraints.md, "The accelerometer rows' heading offset").
filter_defaults:
  model_ekf: {acc_noise: 0.7, acc_adaptive_noise: 0.2, quat_process_noise: 0.008,
              motion_bias_time: 100.0, acc_heading_offset_learn: 5.0}

# The body's common heading is not observed by anything here; relative corrections (the joint
# accelerations move the child only) still turned the whole body by 1-9 deg/min. The gauge turns
# every segment back by the mean heading the filters moved beyond their own gyroscopes'
# integration, so the common heading drifts at the rate of gyro integration and the joint angles
# are unchanged (docs/joint_constraints.md, "The heading gauge"). 15-min gait-lab walks, seeds
# 1-3 and stairs: HAT drift +0.1..+0.3 deg/min (none: +1.2..+8.8), worst segment median
# 9.5 deg (none: 67). `mode: none` restores the chain without it.
heading_gauge:
  mode: gyro                 # none (default) | gyro: the common heading follows gyro integration
  interval: 0.1              # s: how often the chain is turned back (default 0.1)

switching:
  policy: toe_off            # SwitchingPolicy plugin: toe_off (paper) | max_load | fixed
  params:
    stance_on: 0.05          # foot loaded above this fraction of body weight (default 0.05)
    stance_off: 0.02         # loaded foot unloaded below this fraction (default 0.02; < stance_on)
    initial_root: most_loaded  # root at the first step: a candidate name or most_loaded (default)

segments:                    # configuration order = the RL walk order of the paper
  - name: r_foot             # segment name (unique)
    imu: r_foot              # IMU source in the recording: columns r_foot_gyr_x_rad_s, ...
    insole: r_insole         # insole source: r_insole_force_n, r_insole_cop_{x,y,z}_m (optional)
    root: true               # may act as root (default false)
    model: foot              # SegmentModel plugin: contact at the insole COP (eq 28)
    model_params:
      q_si: [1, 0, 0, 0]     # IMU -> segment quaternion w x y z (default identity)
      points: {r_ankle: [-0.06, 0.02, 0.0]}   # IMU -> ankle joint centre, foot frame, m (required)
      origin: r_ankle        # point at the foot frame origin; the COP is relative to it
      imu_height: 0.05       # height h of the IMU above the sole, m (required, eq 28)
      default_cop: [0.05, 0.0, 0.0]  # COP used when the insole sample is missing, m (default 0)
    filter: model_ekf        # Filter plugin: the paper's EKF
    filter_params: {}        # its own parameters, over filter_defaults (above)
    magnetometer: off        # withheld after start-up
  - name: r_shank
    imu: r_shank
    model: rigid             # rigid segment, no ground contact
    model_params:
      q_si: [1, 0, 0, 0]
      points:                # IMU -> joint centres, shank frame, m
        r_knee: [-0.02, 0.20, -0.05]
        r_ankle: [-0.02, -0.238, -0.05]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up
  - name: r_thigh
    imu: r_thigh
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        r_hip: [-0.02, 0.20, -0.07]
        r_knee: [-0.02, -0.236, -0.07]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up
  - name: hat
    imu: hat                 # IMU on the lower back (sacrum)
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:                # IMU -> hip joint centres, HAT frame (origin mid-hip), m
        r_hip: [0.10, -0.08, 0.085]
        l_hip: [0.10, -0.08, -0.085]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up
  - name: l_thigh
    imu: l_thigh
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:                # mirrored: lateral is -Z on the left
        l_hip: [-0.02, 0.20, 0.07]
        l_knee: [-0.02, -0.236, 0.07]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up
  - name: l_shank
    imu: l_shank
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        l_knee: [-0.02, 0.20, 0.05]
        l_ankle: [-0.02, -0.238, 0.05]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up
  - name: l_foot
    imu: l_foot
    insole: l_insole
    root: true
    model: foot
    model_params:
      q_si: [1, 0, 0, 0]
      points: {l_ankle: [-0.06, 0.02, 0.0]}
      origin: l_ankle
      imu_height: 0.05
      default_cop: [0.05, 0.0, 0.0]
    filter: model_ekf
    filter_params: {}
    magnetometer: off        # withheld after start-up

joints:                      # each joint's centre is the point of that name in both segments
  - name: r_ankle
    proximal: r_shank        # segment names
    distal: r_foot
    angles: ankle_right      # clinical sign preset (dorsiflexion +)
    constraint: hinge        # none (default, the paper) | hinge | spherical (issue 12)
    constraint_params: {axis_proximal: [0, 0, 1], axis_distal: [0, 0, 1]}  # segment Z (ISB;
                             # `kinfuse calibrate` aligns Z with the axis); the ankle as an
                             # approximate hinge; other keys: docs/joint_constraints.md
  - {name: r_knee, proximal: r_thigh, distal: r_shank, angles: knee_right, constraint: hinge}
  - {name: r_hip, proximal: hat, distal: r_thigh, angles: hip_right, constraint: spherical}
  - {name: l_hip, proximal: hat, distal: l_thigh, angles: hip_left, constraint: spherical}
  - {name: l_knee, proximal: l_thigh, distal: l_shank, angles: knee_left, constraint: hinge}
  - {name: l_ankle, proximal: l_shank, distal: l_foot, angles: ankle_left, constraint: hinge}
