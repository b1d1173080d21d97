#!/usr/bin/env python3
"""Writes the results table (docs/results.md) from the outputs of tools/results.sh.

Reads OUT/compare/<case>/metrics.csv (whole-trial rows), OUT/sim/*/*.calib_time,
OUT/memory.time and OUT/bench_*.json. Exits 1 when a case the script ran has no scores, so
`tools/results.sh --ci` fails when the pipeline breaks.
"""
import argparse
import csv
import json
import os
import re
import statistics
import sys

JOINTS = ("ankle", "knee", "hip")

# case directory -> (what it is, description mode)
SIM_CASES = [
    ("ideal_homogeneous", "ideal: exact mounting, homogeneous field"),
    ("ideal_gait_lab", "ideal: exact mounting, gait-lab field"),
    ("lab_nominal", "lab-like: strap-on mounting, nominal description (not calibrated)"),
    ("lab_calibrated", "lab-like: strap-on mounting, `kinfuse calibrate`"),
    ("lab_soft_tissue_calibrated", "lab-like with soft tissue, `kinfuse calibrate`"),
]
CHAINS = {
    "default": "`lower_body_7.yaml`",
    "default_offline": "`lower_body_7.yaml`, offline (`mode=offline`)",
    "paper": "`lower_body_7_paper.yaml`",
    "magfree": "`lower_body_7_magfree.yaml`",
}
# A variant NAME_offline is NAME estimated offline (docs/offline.md): the headline shows it in
# the offline column beside NAME's causal figure.
OFFLINE = "_offline"


def whole_trial_rows(path):
    with open(path, newline="") as f:
        return [r for r in csv.DictReader(f) if r["window"] == "all" and r["median"] != ""]


def sim_summary(rows, variant):
    """Means and worsts over the walks of a case for one variant."""
    mine = [r for r in rows if r["variant"] == variant]
    joint = lambda axis: [float(r["median"]) for r in mine
                          if r["axis"] == axis and r["target"].split("_")[-1] in JOINTS]
    segs = [float(r["median"]) for r in mine if r["axis"] == "orientation"]
    flex, add, rot = joint("flex"), joint("add"), joint("rot")
    if not flex or not segs:
        return None
    walks = len({r["recording"] for r in mine})
    return {
        "walks": walks,
        "flex": f"{statistics.mean(flex):.2f} / {max(flex):.2f}",
        "add": f"{max(add):.2f}" if add else "–",
        "rot": f"{max(rot):.2f}" if rot else "–",
        "seg": f"{statistics.mean(segs):.2f} / {max(segs):.2f}",
    }


def variants_of(rows):
    seen = []
    for r in rows:
        if r["variant"] not in seen:
            seen.append(r["variant"])
    return seen


def bench_medians(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        data = json.load(f)
    out = []
    for b in data.get("benchmarks", []):
        if b.get("aggregate_name", "median") != "median" and b.get("run_type") == "aggregate":
            continue
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        out.append((name, b["cpu_time"], b.get("time_unit", "ns")))
    # keep one entry per name (the median when repetitions were aggregated)
    seen, unique = set(), []
    for name, t, unit in out:
        if name not in seen:
            seen.add(name)
            unique.append((name, t, unit))
    return unique


def peak_memory(path):
    if not os.path.exists(path):
        return None
    text = open(path).read()
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    return int(m.group(1)) / 1024 if m else None


def offline_wall_ratio(path):
    """Wall time of the offline variant over the causal one in a compare's cost.csv."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        wall = {r["variant"]: float(r["wall_s"]) for r in csv.DictReader(f)}
    if "default" not in wall or "default" + OFFLINE not in wall or wall["default"] <= 0:
        return None
    return wall["default" + OFFLINE] / wall["default"]


def main():
    ap = argparse.ArgumentParser()
    for k in ("out", "doc", "commit", "date", "machine", "load", "minutes", "ci", "trials"):
        ap.add_argument("--" + k, required=True)
    ap.add_argument("--readme", help="README.md whose results block is rewritten")
    a = ap.parse_args()
    ci = a.ci == "1"
    trials = a.trials.split()
    # headline: (what, {"causal": figures, "offline": figures}) in the order of first mention
    lines, headline, missing = [], [], []

    def put(what, mode, figures):
        for w, modes in headline:
            if w == what:
                modes[mode] = figures
                return
        headline.append((what, {mode: figures}))
    add = lines.append

    add("# Results")
    add("")
    add("Written by `tools/results.sh`" + (" --ci" if ci else "") + "; do not edit by hand.")
    add(f"Commit {a.commit}, {a.date}; machine: {a.machine} (load average at the end "
        f"{a.load}: times are CPU-time medians, compare them within one run).")
    add("")
    add("Errors are whole-trial medians of the absolute error in degrees (`kinfuse compare`, "
        "`metrics.csv` rows with window `all`): joint angles against the reference joint angles, "
        "segment orientations after one constant rotation between reference world and Earth frame "
        "(`docs/evaluation.md`). \"mean / worst\" are over the six joints (or seven segments) and "
        "the walks of a case.")
    add("")
    add(f"## Simulated walks ({a.minutes} min each: {', '.join(trials)})")
    add("")
    add("`kinfuse simulate` writes a walk with exact ground truth (`docs/simulator.md`). *Ideal*: "
        "the description carries the true mounting. *Lab-like*: every IMU is strapped on 10° and "
        "3 cm off the nominal description in the gait-lab magnetic field, and `kinfuse calibrate` "
        "estimates the mounting from the walk's standing start and walking "
        "(`docs/calibration.md`); *soft tissue* adds the simulator's skin-motion artefacts. "
        "For scale, the paper reports median flexion errors of 3.7–3.9° at the knees and "
        "2.3–3.0° at the hips on real treadmill walking at 4 km/h.")
    add("")
    add("| case | chain | walks | flexion mean / worst | adduction worst | rotation worst | "
        "segments mean / worst |")
    add("| --- | --- | --- | --- | --- | --- | --- |")
    for case, what in SIM_CASES:
        path = os.path.join(a.out, "compare", case, "metrics.csv")
        if not os.path.exists(path):
            continue
        rows = whole_trial_rows(path)
        vs = variants_of(rows)
        if not vs:
            missing.append(case)
        for v in vs:
            s = sim_summary(rows, v)
            if s is None:
                missing.append(f"{case}/{v}")
                continue
            row = (f"| {what} | {CHAINS.get(v, v)} | {s['walks']} | {s['flex']} | {s['add']} | "
                   f"{s['rot']} | {s['seg']} |")
            add(row)
            if v in ("default", "default" + OFFLINE) and case in (
                    "ideal_homogeneous", "lab_calibrated", "lab_soft_tissue_calibrated",
                    "lab_nominal"):
                put(what + ", default chain", "offline" if v.endswith(OFFLINE) else "causal",
                    f"flexion {s['flex']}°, segments {s['seg']}°")
    add("")

    calib = []
    for root, _, files in os.walk(os.path.join(a.out, "sim")):
        for f in files:
            if f.endswith(".calib_time"):
                parts = open(os.path.join(root, f)).read().split()
                if len(parts) >= 2:
                    calib.append(float(parts[0]))
    broad = os.path.join(a.out, "compare", "broad", "metrics.csv")
    if os.path.exists(broad):
        rows = [r for r in whole_trial_rows(broad) if r["axis"] == "orientation"]
        trials_b = sorted({r["recording"] for r in rows})
        add("## BROAD, one IMU (`configs/single_segment.yaml`)")
        add("")
        add("Orientation error per trial of the BROAD dataset (Laidig et al. 2021, optical "
            "reference), read in place from `../shared/data/broad`; nothing is tuned on these "
            "files. The published VQF reaches 0.96 / 0.92 / 0.59 / 1.56° on trials 02 / 07 / 16 "
            "/ 30 (Laidig & Seel 2023).")
        add("")
        add("| filter | " + " | ".join(t.split("_")[0] for t in trials_b) + " | mean |")
        add("| --- | " + " | ".join("---" for _ in trials_b) + " | --- |")
        for v in variants_of(rows):
            vals = {r["recording"]: float(r["median"]) for r in rows if r["variant"] == v}
            if not vals:
                missing.append(f"broad/{v}")
                continue
            cells = [f"{vals[t]:.2f}" if t in vals else "–" for t in trials_b]
            mean = statistics.mean(vals.values())
            label = f"`{v[:-len(OFFLINE)]}`, offline" if v.endswith(OFFLINE) else f"`{v}`"
            add(f"| {label} | " + " | ".join(cells) + f" | {mean:.2f} |")
            if v in ("vqf", "vqf" + OFFLINE):
                put("BROAD, one IMU, `vqf`", "offline" if v.endswith(OFFLINE) else "causal",
                    f"mean orientation error {mean:.2f}° over {len(vals)} trials")
        add("")
    arm = os.path.join(a.out, "compare", "diodem_arm", "metrics.csv")
    if os.path.exists(arm):
        rows = [r for r in whole_trial_rows(arm) if r["axis"] == "orientation"]
        add("## DIODEM arm (`configs/diodem_arm.yaml`)")
        add("")
        add("The 5-segment arm of the DIODEM set-up (rigid IMUs, optical reference, 66 s), read in "
            "place from `../shared/data/diodem_arm`: segment orientation error.")
        add("")
        targets = []
        for r in rows:
            if r["target"] not in targets:
                targets.append(r["target"])
        add("| estimate | " + " | ".join(targets) + " | mean |")
        add("| --- | " + " | ".join("---" for _ in targets) + " | --- |")
        for v in variants_of(rows):
            by_target = {r["target"]: float(r["median"]) for r in rows if r["variant"] == v}
            vals = [by_target[t] for t in targets if t in by_target]
            if not vals:
                continue
            mode = "offline" if v.endswith(OFFLINE) else "causal"
            add(f"| {mode} | " + " | ".join(f"{by_target[t]:.2f}" if t in by_target else "–"
                                            for t in targets) +
                f" | {statistics.mean(vals):.2f} |")
            put("DIODEM arm, 5 segments", mode, "segment orientation mean / worst "
                f"{statistics.mean(vals):.2f} / {max(vals):.2f}°")
        if not rows:
            missing.append("diodem_arm")
        add("")

    add("## Cost")
    add("")
    costs = []
    for name, t, unit in bench_medians(os.path.join(a.out, "bench_filters.json")):
        costs.append((f"`{name.replace('BM_', '')}` filter step (`kinfuse_filters_bench`)",
                      f"{t:.0f} {unit}"))
    chain_labels = {"unconstrained": "every joint unconstrained",
                    "default_config": "`lower_body_7.yaml` as shipped",
                    "mag_off_heading_gauge": "no magnetometer, heading gauge"}
    for name, t, unit in bench_medians(os.path.join(a.out, "bench_chain.json")):
        key = name.split("/", 1)[-1]
        unit = "µs" if unit == "us" else unit
        costs.append((f"7-segment chain step, {chain_labels.get(key, key)}", f"{t:.2f} {unit}"))
        if key == "default_config":
            put("7-segment chain step, `lower_body_7.yaml`", "causal", f"{t:.2f} {unit}")
    for name, t, unit in bench_medians(os.path.join(a.out, "bench_calib.json")):
        costs.append(("`kinfuse calibrate` core, 2 min of 7 segments (`bench_calib`)",
                      f"{t:.0f} {unit}"))
    if calib:
        costs.append((f"`kinfuse calibrate`, one {a.minutes}-min walk (wall, median)",
                      f"{statistics.median(calib):.2f} s"))
    mem = peak_memory(os.path.join(a.out, "memory.time"))
    if mem is None:
        missing.append("memory")
    else:
        costs.append((f"peak memory, one `kinfuse compare` job ({a.minutes}-min walk, default "
                      "chain, `/usr/bin/time -v`)", f"{mem:.0f} MB"))
    mem_offline = peak_memory(os.path.join(a.out, "memory_offline.time"))
    if mem_offline is not None:
        costs.append(("peak memory, the same job offline (`mode=offline`)",
                      f"{mem_offline:.0f} MB"))
    walls = offline_wall_ratio(os.path.join(a.out, "offline_cost", "cost.csv"))
    if walls is not None:
        costs.append((f"wall time of an offline `kinfuse compare` job / the causal one "
                      f"({a.minutes}-min walk, default chain, one run)", f"{walls:.2f}"))
    if mem is not None and mem_offline is not None:
        put(f"peak memory, one {a.minutes}-min compare job", "causal", f"{mem:.0f} MB")
        put(f"peak memory, one {a.minutes}-min compare job", "offline", f"{mem_offline:.0f} MB")
    add("| what | cost |")
    add("| --- | --- |")
    for what, c in costs:
        add(f"| {what} | {c} |")
    add("")

    # The headline rows the README shows: the causal estimate (what live use gets) and the
    # offline one (the whole recording, docs/offline.md) side by side.
    head = ["| case | causal | offline |", "| --- | --- | --- |"]
    for what, modes in headline:
        head.append(f"| {what} | {modes.get('causal', '–')} | {modes.get('offline', '–')} |")
    add("## Headline")
    add("")
    lines.extend(head)
    add("")

    os.makedirs(os.path.dirname(os.path.abspath(a.doc)), exist_ok=True)
    with open(a.doc, "w") as f:
        f.write("\n".join(lines))
    if a.readme:
        begin, end = "<!-- results:begin (tools/results.sh writes this block) -->", "<!-- results:end -->"
        text = open(a.readme, encoding="utf-8").read()
        if begin in text and end in text:
            block = [begin, f"Headline rows of [`docs/results.md`](docs/results.md), written by "
                     f"`tools/results.sh` on commit {a.commit} ({a.date}; {a.machine}); whole-trial "
                     "median errors in degrees, mean / worst over the joints or segments and walks "
                     f"({a.minutes}-minute simulated walks):", ""] + head + [end]
            pre, rest = text.split(begin, 1)
            post = rest.split(end, 1)[1]
            with open(a.readme, "w", encoding="utf-8") as f:
                f.write(pre + "\n".join(block) + post)
        else:
            print(f"results: no results block in {a.readme}", file=sys.stderr)
            missing.append("README block")
    if missing:
        print("results: no scores for " + ", ".join(missing), file=sys.stderr)
        return 1
    print(f"results: wrote {a.doc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
