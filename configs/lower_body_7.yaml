# The paper's 7-segment lower body (Slajpah et al. 2014, section 2.4) as shipped: hinge knees
# and ankles, spherical hips, the magnetometers of feet and shanks used only while their field
# agrees with the trusted ones, one common start-up heading, and model_ekf's robust handling.
# Segments, IMUs, lever arms, joints and root switching: configs/include/lower_body_7.yaml.
kinfuse_topology: 1          # schema version (required, 1)
name: lower_body_7           # free text, shown in outputs
description: "The paper's 7-segment lower body, root switched between the feet at toe-off"
plugin_paths: []             # extra plugin directories, relative to this file (default: none)
include: include/lower_body_7.yaml   # the body (relative to this file)

startup:
  still_seconds: 1.0         # initial still period averaged for eqs 12-13, s (default 1.0)
  heading: common            # per_segment: eq 13 on each segment (paper) | common: one heading
                             # for all (see docs/configuration.md) (default per_segment); common
                             # here so the bent field at the feet never sets a start-up heading
# Magnetometers (docs/joint_constraints.md): the feet and shanks, within half a metre of the floor,
# use their magnetometers only while the field agrees with the one the HAT and the thighs saw at
# start-up (`magnetometer: auto`: heading, dip and norm of the field rotated to Earth with the
# segment's prior orientation, section 3, and a heading change that agrees with the segment's
# gyroscope); while withheld their headings come from the gyroscopes, the joint accelerations
# handed on (eqs 8-11) and the hinge constraints of knees and ankles. A segment whose
# orientation has become too uncertain for these tests (a sensor that stopped and came back)
# re-acquires its field. The HAT and the thighs keep theirs (`use`: the trusted reference). In
# a building whose steel turns the field at hip height too, `--set '*.magnetometer=auto'` puts
# every segment under the tests (the HAT the reference): better there, worse in a lab's field
# (docs/design/magnetometer-auto.md). `off` withholds a field always. `--set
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
# better than the plugin defaults on every aggregate of five simulated sets
# (docs/design/chain-filter-noise.md); `--set filter_defaults.model_ekf={}` gives the plugin
# defaults. These values stay here, not in the plugin: each costs a single IMU or a rigid
# chain (docs/design/default-chain-vs-paper.md).
# Soft tissue (docs/design/model-mean.md): over half a minute a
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

segments:                    # over the body's segments, by name
  - name: r_foot
    filter_params: {acc_model_mean_time: 0}  # over filter_defaults (above): the foot keeps
                             # the paper's rows whole (see the note on filter_defaults)
    magnetometer: auto       # used while its field agrees with the trusted ones
                             # (use (default) | off | auto)
  - name: r_shank
    magnetometer: auto
  - name: hat
    filter_params: {acc_heading: 1}  # the paper's heading rows (see filter_defaults)
  - name: l_shank
    magnetometer: auto
  - name: l_foot
    filter_params: {acc_model_mean_time: 0}  # as r_foot
    magnetometer: auto

joints:                      # over the body's joints, by name
  - name: r_ankle
    constraint: hinge        # none (default, the paper) | hinge | spherical
    constraint_params: {axis_proximal: [0, 0, 1], axis_distal: [0, 0, 1]}  # segment Z (ISB;
                             # `kinfuse calibrate` aligns Z with the axis); the ankle as an
                             # approximate hinge, with the hinge's default weight (heading_std
                             # 1 deg per observation, one observation per 0.3 s: a flexing hinge
                             # whose axis is known to a degree or two fixes the relative heading
                             # that well, and outweighs the heading the accelerometer rows take
                             # from the joint acceleration handed on, which soft tissue biases;
                             # docs/design/hinge-constraints.md). Other keys:
                             # docs/joint_constraints.md
  - {name: r_knee, constraint: hinge}
  - {name: r_hip, constraint: spherical}
  - {name: l_hip, constraint: spherical}
  - {name: l_knee, constraint: hinge}
  - {name: l_ankle, constraint: hinge}
