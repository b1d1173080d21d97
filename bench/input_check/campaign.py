#!/usr/bin/env python3
"""Detection and false-alarm counts of the input check's flipped-axis and time-rate checks.

Simulated walks (kinfuse simulate; treadmill, stairs loop and walkway, several seeds), each as
written (the nominal description: identity q_si while the true mounting is off by the default
8 deg), with 10 deg mounting and 3 cm lever-arm errors, and with soft tissue as well; every walk
with and without its magnetometer columns. Each is run by `kinfuse run` clean, with one
accelerometer axis negated (thighs and feet, x and z: the vertical y is named by the standing
gravity; without the magnetometer columns), and with the time column scaled (a time column at another rate than the data).
Prints one line per recording and the totals: a flip is detected when the warning names that
column, wrong when a warning names another, and a clean run raises a false alarm when any
flipped-axis or time-rate warning appears.

Usage: bench/input_check/campaign.py [--kinfuse BIN] [--out DIR] [--minutes M] [--quick]
(after a release build; about 6 minutes on two cores).
"""
import argparse
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

WALKS = [("treadmill", 1), ("treadmill", 2), ("treadmill", 3), ("stairs_loop", 1), ("walkway", 1)]
VARIANTS = {
    "nominal": [],
    "mounting": ["--mount-error-deg", "10", "--lever-arm-error-cm", "3"],
    "soft_tissue": ["--mount-error-deg", "10", "--lever-arm-error-cm", "3", "--soft-tissue"],
}
FLIPS = [f"{s}_acc_{a}" for s in ("r_thigh", "l_thigh", "r_foot", "l_foot") for a in ("x", "z")]
RATES = [0.8, 0.9, 1.1, 1.2]


def read(path):
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        rows = [line.split(",") for line in f.read().splitlines()]
    return header, rows


def write(path, header, rows, flip=None, drop_mag=False, time_scale=None):
    keep = [i for i, h in enumerate(header) if not (drop_mag and "_mag_" in h)]
    flips = {i for i, h in enumerate(header) if flip and h.startswith(flip + "_")}
    with open(path, "w") as f:
        f.write(",".join(header[i] for i in keep) + "\n")
        for r in rows:
            c = list(r)
            for i in flips:
                v = c[i]
                if v not in ("nan", ""):
                    c[i] = v[1:] if v.startswith("-") else "-" + v
            if time_scale is not None:
                c[0] = repr(float(c[0]) * time_scale)
            f.write(",".join(c[i] for i in keep) + "\n")


def run(kinfuse, config, rec, desc, out):
    r = subprocess.run([kinfuse, "run", "--quiet", "--config", config, "--recording", rec,
                        "--description", desc, "--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"kinfuse run failed on {rec}: {r.stderr}")
    return [line for line in r.stderr.splitlines() if "warning" in line]


def flipped(warnings):
    out = []
    for w in warnings:
        at = w.find("the sign of ")
        if at >= 0:
            out.append(w[at + len("the sign of "):].split(" ")[0])
    return out


def rate(warnings):
    return any("the time column runs at another rate" in w for w in warnings)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--kinfuse", default=os.path.join(ROOT, "build/release/bin/kinfuse"))
    ap.add_argument("--config", default=os.path.join(ROOT, "configs/lower_body_7.yaml"))
    ap.add_argument("--out", default="out/input_check_campaign")
    ap.add_argument("--minutes", default="1.5")
    ap.add_argument("--quick", action="store_true", help="two walks only")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    walks = WALKS[:1] + WALKS[3:4] if a.quick else WALKS
    tot = {}

    def count(key, ok):
        n, k = tot.get(key, (0, 0))
        tot[key] = (n + 1, k + (1 if ok else 0))

    for condition, seed in walks:
        for variant, extra in VARIANTS.items():
            trial = f"{condition}_s{seed}_{variant}"
            csv = os.path.join(a.out, trial + ".csv")
            desc = os.path.join(a.out, trial + "_description.yaml")
            if not os.path.exists(csv):
                subprocess.run(["nice", a.kinfuse, "simulate", "--condition", condition, "--seed",
                                str(seed), "--minutes", a.minutes, "--trial", trial, "--out",
                                a.out, "--quiet"] + extra, check=True)
            header, rows = read(csv)
            for mag in (True, False):
                tag = trial + ("" if mag else "_nomag")
                line = tag.ljust(34)
                case = os.path.join(a.out, "case.csv")
                outp = os.path.join(a.out, "est", "case")
                write(case, header, rows, drop_mag=not mag)
                w = run(a.kinfuse, a.config, case, desc, outp)
                false_flip, false_rate = flipped(w), rate(w)
                count(("clean flip", variant, mag), not false_flip)
                count(("clean rate", variant, mag), not false_rate)
                line += " clean:" + ("ok" if not (false_flip or false_rate) else
                                     "FALSE " + ",".join(false_flip) + (" rate" if false_rate else ""))
                # The flips are judged from accelerometer and gyroscope alone (the magnetometer
                # only clears the gyroscope): without the magnetometer, the harder case.
                for col in ([] if mag else FLIPS):
                    write(case, header, rows, flip=col, drop_mag=not mag)
                    named = flipped(run(a.kinfuse, a.config, case, desc, outp))
                    seg = col[:-6]
                    count((seg + col[-2:], variant, mag), col in named)
                    wrong = [n for n in named if n != col]
                    count(("wrong names", variant, mag), not wrong)
                    line += f" {col}:" + ("+" if col in named else "-") + \
                        ("!" + ",".join(wrong) if wrong else "")
                for c in RATES:
                    write(case, header, rows, drop_mag=not mag, time_scale=c)
                    hit = rate(run(a.kinfuse, a.config, case, desc, outp))
                    count((f"time x{c}", variant, mag), hit)
                    line += f" t{c}:" + ("+" if hit else "-")
                print(line, flush=True)
    print("\ntotals (cases with the expected outcome / cases): detected for mistakes, no alarm "
          "for clean")
    keys = sorted({k[0] for k in tot})
    print("check".ljust(16) + "".join(f"{v[:11]}{'+mag' if m else '-mag'}".rjust(17)
                                      for v in VARIANTS for m in (True, False)))
    for k in keys:
        cells = []
        for v in VARIANTS:
            for m in (True, False):
                n, ok = tot.get((k, v, m), (0, 0))
                cells.append(f"{ok}/{n}".rjust(17))
        print(k.ljust(16) + "".join(cells))


if __name__ == "__main__":
    main()
