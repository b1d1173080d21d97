"""The shipped chain with switching policy imu_stance on a simulated walk without insoles: contacts and gait events from the foot
IMUs, one note saying so, every heel strike and toe-off within 30 ms of the simulator's truth
(the insole's contact on the same walk), and a load-only policy refused naming the insole.

usage: imu_contacts_cli.py KINFUSE SOURCE_DIR WORK_DIR
"""
import csv
import os
import re
import shutil
import subprocess
import sys

kinfuse, source, work = sys.argv[1:4]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
failures = []


def run(args, ok=True):
    p = subprocess.run([kinfuse] + args, capture_output=True, text=True)
    if ok and p.returncode != 0:
        sys.exit("kinfuse %s failed (%d): %s" % (" ".join(args), p.returncode, p.stderr))
    return p


run(["simulate", "--condition", "walkway", "--minutes", "0.5", "--seed", "2", "--trial", "walk",
     "--out", work, "-q"])
# The same walk without insoles: no insole columns, no insole in the description.
with open(os.path.join(work, "walk.csv")) as f, \
        open(os.path.join(work, "bare.csv"), "w", newline="") as g:
    rows = csv.reader(f)
    header = next(rows)
    keep = [i for i, n in enumerate(header) if "_insole_" not in n]
    out = csv.writer(g)
    out.writerow([header[i] for i in keep])
    truth_rows = []
    cop = {s: header.index(s + "_insole_cop_x_m") for s in ("r", "l")}
    for row in rows:
        out.writerow([row[i] for i in keep])
        truth_rows.append((float(row[0]), row[cop["r"]] != "nan", row[cop["l"]] != "nan"))
with open(os.path.join(work, "walk_description.yaml")) as f:
    desc = "".join(l for l in f if not re.match(r"\s+insole:", l))
with open(os.path.join(work, "bare_description.yaml"), "w") as f:
    f.write(desc)

config = os.path.join(source, "configs", "lower_body_7.yaml")
imu = ["--set", "switching.policy=imu_stance"]
p = run(["run", "--config", config, "--recording", os.path.join(work, "bare.csv"),
         "--out", os.path.join(work, "est")] + imu)
notes = [l for l in (p.stdout + p.stderr).splitlines() if "contacts from" in l]
if len(notes) != 1 or "from the foot IMUs of r_foot, l_foot" not in notes[0]:
    failures.append("expected one note on contacts from the foot IMUs, got %r" % notes)
p = run(["run", "--config", config, "--recording", os.path.join(work, "walk.csv"),
         "--out", os.path.join(work, "ins")] + imu)
if "contacts from the insoles of r_foot, l_foot" not in p.stdout + p.stderr:
    failures.append("with insoles: no note on contacts from the insoles")
p = run(["run", "--config", config, "--recording", os.path.join(work, "bare.csv"),
         "--out", os.path.join(work, "never")], ok=False)
if p.returncode == 0 or "insole source 'r_insole'" not in p.stderr:
    failures.append("toe_off without insoles was not refused naming r_insole: %r" % p.stderr)

# Events against the truth: the contact begins (ends) between the last sample without (with)
# a COP and the next; events after the start-up (3 s standing, 2 s ramp) are judged.
events = list(csv.DictReader(open(os.path.join(work, "est_events.csv"))))
if not events or any(e["insole"] != "imu" for e in events):
    failures.append("events CSV empty or not marked imu")
dt = truth_rows[1][0] - truth_rows[0][0]
t_end = truth_rows[-1][0]
for side, k in (("right", 1), ("left", 2)):
    for kind, begin in (("heel_strike", True), ("toe_off", False)):
        truth = [truth_rows[i][0] - dt / 2 for i in range(1, len(truth_rows))
                 if truth_rows[i][k] == begin and truth_rows[i - 1][k] != begin]
        truth = [t for t in truth if 5.5 < t < t_end - 0.5]
        found = [float(e["t_s"]) for e in events if e["side"] == side and e["event"] == kind]
        if len(truth) < 8:
            failures.append("%s %s: only %d true events" % (side, kind, len(truth)))
        for t in truth:
            err = min((abs(f - t) for f in found), default=1e9)
            if err > 0.030:
                failures.append("%s %s at %.3f s: nearest found %.0f ms away" %
                                (side, kind, t, 1000 * err))
        extra = [f for f in found if 5.5 < f < t_end - 0.5
                 and min(abs(f - t) for t in truth) > 0.030]
        if extra:
            failures.append("%s %s: events without a true one: %s" % (side, kind, extra))

for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
