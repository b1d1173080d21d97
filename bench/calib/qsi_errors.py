#!/usr/bin/env python3
"""q_SI errors of calibrations against the simulator's truth, per segment, split into the
inclination (angle between the calibrated and the true segment Y in the IMU frame) and the
heading (signed twist about the segment's Y of the error rotation). Pure Python (no numpy).

usage: qsi_errors.py EXACT_DIR CAL_DIR TRIAL [TRIAL ...]
  EXACT_DIR/TRIAL_description.yaml: written by `kinfuse simulate --exact-description` (same
  seed and options as the calibrated recording); CAL_DIR/TRIAL_cal.yaml: `kinfuse calibrate`.
Prints per trial and segment "total (i inclination h heading)" in degrees, then the worst.
"""
import math
import re
import sys

from quaternions import conj, qmul, rotate


def q_si(path):
    out, seg = {}, None
    for line in open(path):
        if line.lstrip().startswith("#"):
            continue
        m = re.match(r"^  (\w+):\s*$", line)
        if m:
            seg = m.group(1)
        m = re.search(r"q_si:\s*\[([^\]]+)\]", line)
        if m and seg:
            out[seg] = [float(v) for v in m.group(1).split(",")]
    return out


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    exact_dir, cal_dir, trials = sys.argv[1], sys.argv[2], sys.argv[3:]
    worst = {}
    for t in trials:
        c = q_si(f"{cal_dir}/{t}_cal.yaml")
        e = q_si(f"{exact_dir}/{t}_description.yaml")
        row = []
        for g in e:
            if g not in c:
                continue
            d = qmul(c[g], conj(e[g]))  # segment frame: q_cal q_true^-1
            if d[0] < 0:
                d = tuple(-x for x in d)
            total = 2 * math.degrees(math.acos(min(1.0, abs(d[0]))))
            twist = (2 * math.degrees(math.atan2(d[2], d[0])) + 180) % 360 - 180
            y = rotate(d, (0, 1, 0))
            inc = math.degrees(math.acos(max(-1.0, min(1.0, y[1]))))
            row.append(f"{g} {total:.1f} (i {inc:.1f} h {twist:+.1f})")
            w = worst.setdefault(g, [0.0, 0.0, 0.0])
            w[0], w[1], w[2] = max(w[0], total), max(w[1], inc), max(w[2], abs(twist))
        print(t, " ".join(row))
    print("worst", " ".join(f"{g} {w[0]:.1f} (i {w[1]:.1f} h {w[2]:.1f})" for g, w in worst.items()))


if __name__ == "__main__":
    main()
