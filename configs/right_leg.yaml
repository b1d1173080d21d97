# A single right leg (issue 16 item 10): right foot, shank and thigh; no HAT, so the thigh's hip
# end is free. The foot is the root (eq 27 at the insole centre of pressure, eq 28) under the
# `fixed` policy; there is no other foot to hand the root to, so in swing the root foot is
# unloaded: see docs/chains.md for what the engine does then and how it measured.
# Geometry as configs/lower_body_7.yaml (a 1.78 m subject); a recording description beside the
# recording (e.g. from `kinfuse simulate`) replaces the mounting and lever arms.
kinfuse_topology: 1
name: right_leg
description: "Right foot, shank and thigh; foot-rooted (fixed), thigh end free"
plugin_paths: []

startup:
  still_seconds: 1.0
  heading: per_segment

switching:
  policy: fixed
  params:
    root: r_foot
    stance_on: 0.05          # also the gait-event thresholds (fraction of body weight)
    stance_off: 0.02

segments:
  - name: r_foot
    imu: r_foot
    insole: r_insole
    root: true
    model: foot
    model_params:
      q_si: [1, 0, 0, 0]
      points: {r_ankle: [-0.06, 0.02, 0.0]}
      origin: r_ankle
      imu_height: 0.05
      default_cop: [0.05, 0.0, 0.0]
    filter: model_ekf
    filter_params: {}
  - name: r_shank
    imu: r_shank
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        r_knee: [-0.02, 0.20, -0.05]
        r_ankle: [-0.02, -0.238, -0.05]
    filter: model_ekf
    filter_params: {}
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

joints:
  - {name: r_ankle, proximal: r_shank, distal: r_foot, angles: ankle_right}
  - {name: r_knee, proximal: r_thigh, distal: r_shank, angles: knee_right}
