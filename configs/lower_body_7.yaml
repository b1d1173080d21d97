# The paper's 7-segment lower body (Slajpah et al. 2014, section 2.4): right foot, right shank,
# right thigh, HAT (head-arms-trunk, IMU on the lower back), left thigh, left shank, left foot.
# Root: the foot in stance (eq 27), switched at the rear leg's toe-off; r1 of the root foot from
# the insole centre of pressure (eq 28).
#
# Geometry: a 1.78 m, 74 kg subject (the paper's S1), segment lengths from standard
# anthropometric ratios of body height H (Winter 2009): thigh (hip-knee) 0.245 H = 0.436 m,
# shank (knee-ankle) 0.246 H = 0.438 m, ankle height 0.039 H = 0.07 m, hip joint centres
# +-0.085 m from the midline, 0.10 m anterior and 0.08 m inferior of a sacral IMU.
# IMUs: shank and thigh on the lateral side 0.20 m below the proximal joint (0.05 m / 0.07 m
# lateral, 0.02 m anterior of the long axis), foot IMU on the instep 0.06 m anterior of the
# ankle and 0.05 m above the sole.
# Frames (method notes section 1): ISB segment frames, origin at the proximal joint centre,
# X anterior, Y superior, Z to the subject's right, on both sides. Every `points` entry is the
# vector from the IMU to the named joint centre in the segment frame, in m; the IMU axes are
# taken as aligned with the segment axes (q_si = identity). Real recordings give their own
# mounting and lever arms in <trial>_description.yaml (merged key by key over these).
kinfuse_topology: 1          # schema version (required, 1)
name: lower_body_7           # free text, shown in outputs
description: "The paper's 7-segment lower body, root switched between the feet at toe-off"
plugin_paths: []             # extra plugin directories, relative to this file (default: none)

startup:
  still_seconds: 1.0         # initial still period averaged for eqs 12-13, s (default 1.0)
  heading: common            # per_segment: eq 13 on each segment (paper) | common: one heading
                             # for all (see docs/configuration.md) (default per_segment); common
                             # here so the bent field at the feet never sets a start-up heading
# Issue 12 (docs/joint_constraints.md): the feet and shanks, within half a metre of the floor,
# use their magnetometers only while the field agrees with the one the HAT and the thighs saw at
# start-up (`magnetometer: auto`: heading, dip and norm of the field rotated to Earth with the
# segment's prior orientation, section 3); while withheld their headings come from the
# gyroscopes, the joint accelerations handed on (eqs 8-11) and the hinge constraints of knees and
# ankles. The HAT and the thighs keep theirs (`use`: the trusted reference). `off` withholds a
# field always (the default before, e.g. --set r_foot.magnetometer=off). `--set
# '*.magnetometer=use' --set 'joints.*.constraint=none' --set startup.heading=per_segment`
# gives the paper's chain (configs/lower_body_7_paper.yaml also has the paper's filters).
# Magnetometer-free: configs/lower_body_7_magfree.yaml (this chain with every magnetometer off
# and model_ekf's gyroscope bias estimated in motion; docs/joint_constraints.md section 4).

# Parameters of every segment whose filter is model_ekf, beneath its own filter_params
# (`kinfuse plugins show model_ekf` lists them; another filter, e.g. --set '*.filter=mekf',
# ignores these). The accelerometer rows carry model error beyond the sensor's (lever arms, soft
# tissue, the joint acceleration handed on): sigma 0.7 m/s^2 with adaptive noise 0.2 (the row
# variance grows with the innovation, so impacts and wobble weigh less); quaternion process noise
# 0.004 lets the heading of a segment without magnetometer follow the gyro-bias walk. Measured
# better than the plugin defaults on every aggregate of five simulated sets (README, "What was
# measured"); `--set filter_defaults.model_ekf={}` gives the plugin defaults.
# Soft tissue (docs/joint_constraints.md, "Model error with a mean"): over half a minute a
# walking body point does not accelerate on average, so the mean of the modelled IMU
# acceleration (E_a1 + lever-arm terms, eq 2) is model error, and acc_model_mean_time 30 takes
# it out of the accelerometer rows (the paper: 0). The feet keep it in: a root foot's stance
# prediction (a1 = 0 at the contact, eq 27) needs no correction, and a mean over the whole cycle
# would move swing-phase error into it (measured worse). acc_heading 0.1: the leg segments'
# accelerometer rows keep a tenth of their heading sensitivity (soft tissue biases the a1 handed
# along the leg; their headings come from magnetometers and hinges, and the tenth bounds the
# drift of a leg whose field is withheld); the HAT keeps the paper's rows (1).
filter_defaults:
  model_ekf: {acc_noise: 0.7, acc_adaptive_noise: 0.2, quat_process_noise: 0.004,
              acc_model_mean_time: 30, acc_heading: 0.1}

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
    filter_params: {acc_model_mean_time: 0}  # over filter_defaults (above): the foot keeps
                             # the paper's rows whole (see the note on filter_defaults)
    magnetometer: auto       # used while its field agrees with the trusted ones (issue 12;
                             # use (default) | off | auto)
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
    magnetometer: auto       # used while its field agrees with the trusted ones (issue 12;
                             # use (default) | off | auto)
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
  - name: hat
    imu: hat                 # IMU on the lower back (sacrum)
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:                # IMU -> hip joint centres, HAT frame (origin mid-hip), m
        r_hip: [0.10, -0.08, 0.085]
        l_hip: [0.10, -0.08, -0.085]
    filter: model_ekf
    filter_params: {acc_heading: 1}  # the paper's heading rows (see filter_defaults)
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
    magnetometer: auto       # used while its field agrees with the trusted ones (issue 12;
                             # use (default) | off | auto)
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
    filter_params: {acc_model_mean_time: 0}  # as r_foot
    magnetometer: auto       # used while its field agrees with the trusted ones (issue 12;
                             # use (default) | off | auto)

joints:                      # each joint's centre is the point of that name in both segments
  - name: r_ankle
    proximal: r_shank        # segment names
    distal: r_foot
    angles: ankle_right      # clinical sign preset (dorsiflexion +)
    constraint: hinge        # none (default, the paper) | hinge | spherical (issue 12)
    constraint_params: {axis_proximal: [0, 0, 1], axis_distal: [0, 0, 1],  # segment Z (ISB;
                        heading_std: 0.0175, correlation_time: 0.3}
                             # `kinfuse calibrate` aligns Z with the axis); the ankle as an
                             # approximate hinge. heading_std 1 deg per observation, one
                             # independent observation per 0.3 s (plugin defaults 5 deg, 1 s):
                             # a flexing hinge whose axis is known to a degree or two fixes the
                             # relative heading that well, and it must outweigh the heading the
                             # accelerometer rows take from the joint acceleration handed on,
                             # which soft-tissue motion of the IMUs biases. Measured
                             # (docs/joint_constraints.md, "Hinge weight"; joint medians, mean /
                             # worst): 10 walks with soft tissue, rotation 3.16/8.56 -> 1.99/8.46,
                             # adduction 1.26/3.14 -> 1.06/2.34, segments 1.67/3.14 -> 1.53/2.94;
                             # 16 without, flexion 0.47/1.12 -> 0.47/1.13, rotation 0.35/1.13 ->
                             # 0.30/1.36, segments 0.52/1.45 -> 0.59/1.26. Other keys:
                             # docs/joint_constraints.md
  - {name: r_knee, proximal: r_thigh, distal: r_shank, angles: knee_right, constraint: hinge,
     constraint_params: {heading_std: 0.0175, correlation_time: 0.3}}
  - {name: r_hip, proximal: hat, distal: r_thigh, angles: hip_right, constraint: spherical}
  - {name: l_hip, proximal: hat, distal: l_thigh, angles: hip_left, constraint: spherical}
  - {name: l_knee, proximal: l_thigh, distal: l_shank, angles: knee_left, constraint: hinge,
     constraint_params: {heading_std: 0.0175, correlation_time: 0.3}}
  - {name: l_ankle, proximal: l_shank, distal: l_foot, angles: ankle_left, constraint: hinge,
     constraint_params: {heading_std: 0.0175, correlation_time: 0.3}}
