# The 5-segment arm-like chain of ../shared/data/diodem_arm (DIODEM / RING supplementary data):
#   seg1 (free base) --spherical j12-- seg2 --hinge(x) j23-- seg3 --hinge(y) j34-- seg4
#   --hinge(z) j45-- seg5
# Rigid IMUs only (columns segK_...; the foam-mounted segKnr_ IMUs are not used). The segment
# frame is the rigid IMU frame (q_si = identity), as in the optical reference.
# Lever arms: the README's least-squares table (vectors from the rigid IMU centre to the joint
# centre, in that IMU's frame, m; RMS residual 0.4-1.6 mm).
# seg1 is moved by hand: a free base without a contact point, so its filter runs without a1
# (a1_known = false) and the chain continues from its estimate.
# The magnetic field around the chain is strongly inhomogeneous (README: 13-28 deg of heading
# spread within a segment): the filters run WITHOUT the magnetometer (use_magnetometer: false)
# and the start-up heading is `common` (one heading for all segments, see
# docs/configuration.md). Measured on trial1 (median relative-orientation error per joint,
# model_ekf): with the magnetometer j34 goes to ~99 deg (the field pulls seg3/seg4 apart);
# without it 1.7-4.1 deg on every joint. The price: heading drifts with the gyros.
kinfuse_topology: 1          # schema version (required, 1)
name: diodem_arm
description: "DIODEM 5-segment arm, seg1 a free base"
plugin_paths: []             # extra plugin directories (default: none)

startup:
  still_seconds: 0.6         # initial still period averaged for eqs 12-13, s (default 1.0);
                             # trial1 is still only for its first ~0.7 s (seg1 starts moving)
  heading: common            # per_segment | common (default per_segment)

switching:
  policy: fixed              # always seg1
  params: {root: seg1}       # the root's segment name (required)

segments:
  - name: seg1               # free base
    imu: seg1                # IMU source: columns seg1_gyr_x_rad_s, ...
    root: true               # the root (rigid: no contact, so a free base)
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]     # IMU -> segment, w x y z
      points: {j12: [0.128, 0.000, -0.032]}          # IMU -> joint centre, m (README table)
    filter: model_ekf        # Filter plugin
    filter_params:           # its parameters (defaults: `kinfuse plugins show model_ekf`)
      use_magnetometer: false  # default true; off here: the field is disturbed (see above)
  - name: seg2
    imu: seg2
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        j12: [-0.166, -0.001, -0.034]
        j23: [0.122, -0.001, -0.033]
    filter: model_ekf
    filter_params: {use_magnetometer: false}
  - name: seg3
    imu: seg3
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        j23: [-0.171, 0.000, -0.032]
        j34: [0.119, 0.002, -0.033]
    filter: model_ekf
    filter_params: {use_magnetometer: false}
  - name: seg4
    imu: seg4
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        j34: [-0.151, 0.002, -0.032]
        j45: [0.119, 0.000, -0.023]
    filter: model_ekf
    filter_params: {use_magnetometer: false}
  - name: seg5
    imu: seg5
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points: {j45: [-0.152, 0.000, -0.022]}
    filter: model_ekf
    filter_params: {use_magnetometer: false}

joints:                      # proximal = towards the base
  - {name: j12, proximal: seg1, distal: seg2, angles: generic}   # spherical
  - {name: j23, proximal: seg2, distal: seg3, angles: generic}   # hinge about x
  - {name: j34, proximal: seg3, distal: seg4, angles: generic}   # hinge about y
  - {name: j45, proximal: seg4, distal: seg5, angles: generic}   # hinge about z
