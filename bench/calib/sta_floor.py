#!/usr/bin/env python3
"""The soft-tissue artefact's own floor (docs/calibration.md, "With soft-tissue artefacts").

Scores a perfect estimator of the skin-borne IMU frames (the `--set reference_imu=true`
reference of the simulator: the IMU's own orientation with its true mean mounting) against the
bones, the way `kinfuse compare` scores a run: per trial the median |error| of each flexion
after removing its mean, and of each segment orientation after removing one constant rotation,
over the walking samples (t >= SKIP s). No estimator that sees only the IMUs can do better
unless it models the artefact. Pure Python (no numpy).

usage: sta_floor.py BONE_DIR IMU_DIR TRIAL [TRIAL ...] [--skip S]
  BONE_DIR/TRIAL.csv: simulated with the bones as reference; IMU_DIR/TRIAL.csv: the same walk
  (same seed and options) with --set reference_imu=true.
"""
import csv
import math
import statistics
import sys

from quaternions import conj, qmul

JOINTS = ["r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle"]
SEGMENTS = ["r_foot", "r_shank", "r_thigh", "hat", "l_thigh", "l_shank", "l_foot"]


def rows(path, skip):
    return [r for r in csv.DictReader(open(path)) if float(r["t_s"]) >= skip]


def floor(bone, imu):
    flex = {}
    for j in JOINTS:
        c = f"{j}_ref_angle_flex_deg"
        e = [float(y[c]) - float(x[c]) for x, y in zip(bone, imu)]
        m = statistics.mean(e)
        flex[j] = statistics.median(abs(v - m) for v in e)
    orient = {}
    for g in SEGMENTS:
        d = []
        for x, y in zip(bone, imu):
            qb = tuple(float(x[f"{g}_ref_q{a}"]) for a in "wxyz")
            qi = tuple(float(y[f"{g}_ref_q{a}"]) for a in "wxyz")
            q = qmul(conj(qb), qi)  # bone -> skin-borne frame, in the bone frame
            d.append(q if q[0] >= 0 else tuple(-v for v in q))
        mean = [statistics.mean(q[k] for q in d) for k in range(4)]
        n = math.sqrt(sum(v * v for v in mean))
        mean = tuple(v / n for v in mean)
        ang = []
        for q in d:
            s = math.sqrt(sum(v * v for v in qmul(conj(mean), q)[1:]))
            ang.append(2.0 * math.degrees(math.asin(min(1.0, s))))
        orient[g] = statistics.median(ang)
    return flex, orient


def main(argv):
    skip = 6.0
    if "--skip" in argv:
        i = argv.index("--skip")
        skip = float(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    if len(argv) < 3:
        sys.exit(__doc__)
    bone_dir, imu_dir, trials = argv[0], argv[1], argv[2:]
    print("| trial | flexion floor (median, deg) | segment orientation floor (median, deg) |")
    print("| --- | --- | --- |")
    for t in trials:
        flex, orient = floor(rows(f"{bone_dir}/{t}.csv", skip), rows(f"{imu_dir}/{t}.csv", skip))
        f = " ".join(f"{j} {v:.2f}" for j, v in flex.items())
        o = " ".join(f"{g} {v:.2f}" for g, v in orient.items())
        print(f"| {t} | {f}; worst {max(flex.values()):.2f} | {o}; worst {max(orient.values()):.2f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
