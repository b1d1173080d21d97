# The 3-segment pendulum of ../shared/data/repoimu (RepoIMU, Szczesna et al. 2016):
#   (fixed pivot) --hinge-- seg1 --hinge-- seg2 --hinge-- seg3 (free end)
# The README: segment 1 is at the pivot, 3 the free end; the three hinge axes are the sensor z
# axes; at rest gravity is along sensor +x (the accelerometers read ~ +9.8 on x), so each
# segment's long axis is its sensor x axis, pointing up (towards the pivot).
# The segment frame is the IMU frame (q_si = identity): orientations and relative orientations
# are directly comparable with the `segK_ref_q` references (sensor -> world).
#
# Lever arms: the README gives no segment lengths. They are ESTIMATED: a link of ~0.20 m,
# each IMU at mid-link on the long axis, so the joint centres lie at +-0.10 m along sensor x
# (the proximal joint up, +x; the distal joint down, -x) and on the hinge line z = 0. An error
# of a few cm changes a1 by |w|^2 * dr, i.e. up to ~1 m/s^2 at 5 rad/s: the pendulum is a
# qualitative chain test (README: time sync between segments is poor).
# Segment 1 is the root through the `pivot` model: the pivot does not accelerate (eq 27) and
# r1 runs from the pivot to the IMU (eq 28 analogue).
kinfuse_topology: 1          # schema version (required, 1)
name: pendulum_repoimu
description: "RepoIMU 3-segment pendulum, root at the fixed pivot"
plugin_paths: []             # extra plugin directories (default: none)

startup:
  still_seconds: 0.5         # initial still period averaged for eqs 12-13, s; the trials start
                             # still for ~1 s (default 1.0)
  heading: common            # per_segment | common: one heading for all, the hinge axes being
                             # parallel (see docs/configuration.md) (default per_segment)

switching:
  policy: fixed              # always seg1
  params: {root: seg1}       # the root's segment name (required)

segments:
  - name: seg1               # at the pivot
    imu: seg1                # IMU source: columns seg1_gyr_x_rad_s, ...
    root: true               # the root
    model: pivot             # hinged to a point fixed in the world
    model_params:
      q_si: [1, 0, 0, 0]     # IMU -> segment, w x y z (identity: segment frame = sensor frame)
      points:                # IMU -> points, segment frame, m (estimated, see above)
        pivot: [0.10, 0.0, 0.0]
        j12: [-0.10, 0.0, 0.0]
      pivot: pivot           # the point fixed in the world (required)
    filter: model_ekf        # Filter plugin
    filter_params: {}        # its parameters (defaults: `kinfuse plugins show model_ekf`)
  - name: seg2
    imu: seg2
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        j12: [0.10, 0.0, 0.0]
        j23: [-0.10, 0.0, 0.0]
    filter: model_ekf
    filter_params: {}
  - name: seg3               # free end
    imu: seg3
    model: rigid
    model_params:
      q_si: [1, 0, 0, 0]
      points:
        j23: [0.10, 0.0, 0.0]
    filter: model_ekf
    filter_params: {}

joints:
  - {name: j12, proximal: seg1, distal: seg2, angles: generic}   # hinge about z: Cardan Z
  - {name: j23, proximal: seg2, distal: seg3, angles: generic}
