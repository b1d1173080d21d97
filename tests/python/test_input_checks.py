"""The plausibility and provenance check from Python: each mistake of a user's list that applies
to the package (a description or calibration from elsewhere, units, the time column, mounting and
wiring, outputs that would land on inputs) gives the warning the command line gives, through
Python's warnings module and in DataFrame.attrs["warnings"], or an error naming the path. The
clean walk gives none."""

import re
import warnings

import numpy as np
import pandas as pd
import pytest

import kinfuse
from conftest import LOWER_BODY, cli


def _warnings(*args, **kwargs):
    """The KinfuseWarnings (not notes) of one kinfuse.run(); they equal attrs["warnings"]."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        est = kinfuse.run(*args, **kwargs)
    found = [str(w.message) for w in caught if issubclass(w.category, kinfuse.KinfuseWarning)
             and not issubclass(w.category, kinfuse.KinfuseNote)]
    assert found == est.attrs["warnings"]
    return found


def _one(found, pattern):
    """The warning matching `pattern` (a regular expression); fails naming them all."""
    hits = [w for w in found if re.search(pattern, w)]
    assert hits, f"no warning matches {pattern!r}: {found}"
    return hits[0]


@pytest.fixture(scope="module")
def frame(walk):
    return pd.read_csv(walk)


@pytest.fixture(scope="module")
def desc(walk):
    return str(walk).replace(".csv", "_description.yaml")


def _renamed(data, mapping):
    """The columns whose name starts with a key, renamed to start with its value (at once)."""
    out = {}
    for c in data.columns:
        new = c
        for a, b in mapping.items():
            if c.startswith(a):
                new = b + c[len(a):]
        out[c] = new
    return data.rename(columns=out)


def test_clean_walk_gives_no_warning(frame, desc):
    assert _warnings(LOWER_BODY, frame, description=desc) == []


# 1. A calibration or description from another subject or session.

def test_mounting_of_another_session_is_named(frame, desc):
    found = _warnings(LOWER_BODY, frame, {"r_thigh.model_params.q_si": [0.866025, 0, 0, 0.5]},
                      desc)
    w = _one(found, r"^segment 'r_thigh'.*from the segment's vertical \(Y\) under its q_si")
    assert "another subject or session" in w


def test_body_mass_of_another_subject_is_named(frame, desc):
    text = re.sub(r"mass_kg: [0-9.]+", "mass_kg: 110", open(desc).read())
    found = _warnings(LOWER_BODY, frame, description=text)
    _one(found, r"^body: mass 110\.0 kg in the description, but the insoles weigh \d")


def test_calibration_of_another_recording_is_named_and_its_own_is_not(walk, walk2, frame,
                                                                       tmp_path, desc):
    cal = tmp_path / "cal.yaml"
    cli("calibrate", "--quiet", "--config", LOWER_BODY, "--recording", walk, "--description",
        desc, "--out", cal)
    assert "# recorded_from: samples=" in cal.read_text()
    # Its own recording, from the file and from memory (the same fingerprint).
    assert not any("calibrated on another" in w for w in _warnings(LOWER_BODY, walk,
                                                                  description=cal))
    assert not any("calibrated on another" in w for w in _warnings(LOWER_BODY, frame,
                                                                  description=cal))
    w = _one(_warnings(LOWER_BODY, walk2, description=cal), r"calibrated on another recording")
    assert str(cal) in w and str(walk2) in w
    shorter = frame.iloc[:-500]
    w = _one(_warnings(LOWER_BODY, shorter, description=cal, name="shorter"),
             r"calibrated on another recording than shorter")
    assert f"{len(frame)} samples there, {len(shorter)} here" in w


# 2. Units.

def test_gyroscope_in_rad_s_under_a_deg_s_header_is_named(frame, desc):
    data = _renamed(frame, {f"r_thigh_gyr_{a}_rad_s": f"r_thigh_gyr_{a}_deg_s" for a in "xyz"})
    w = _one(_warnings(LOWER_BODY, data, description=desc), r"^IMU 'r_thigh' \(r_thigh_gyr_\*\)")
    assert "rad/s read as deg/s" in w


def test_gyroscope_in_deg_s_under_a_rad_s_header_is_named(frame, desc):
    data = frame.copy()
    for a in "xyz":
        data[f"l_shank_gyr_{a}_rad_s"] *= 180.0 / np.pi
    w = _one(_warnings(LOWER_BODY, data, description=desc), r"^IMU 'l_shank' \(l_shank_gyr_\*\)")
    assert "deg/s read as rad/s" in w


def test_units_without_a_magnetometer_are_named(frame, desc):
    data = frame[[c for c in frame.columns if "_mag_" not in c]]
    data = _renamed(data, {f"r_thigh_gyr_{a}_rad_s": f"r_thigh_gyr_{a}_deg_s" for a in "xyz"})
    w = _one(_warnings(LOWER_BODY, data, description=desc),
             r"^IMU 'r_thigh' \(r_thigh_gyr_\*\): where its accelerometer's direction turns")
    assert "rad/s read as deg/s" in w


# 3. Time.

def test_time_column_at_another_rate_is_named(frame, desc):
    data = frame.copy()
    data["t_s"] *= 1.2
    w = _one(_warnings(LOWER_BODY, data, description=desc, name="stretched"),
             r"^stretched: every IMU's gyroscope turns")
    assert "the time column runs at another rate than the data" in w


def test_time_column_of_a_walk_without_magnetometer_at_another_rate_is_named(frame, desc):
    data = frame[[c for c in frame.columns if "_mag_" not in c]].copy()
    data["t_s"] *= 0.8
    w = _one(_warnings(LOWER_BODY, data, description=desc, name="fast"),
             r"^fast: the accelerometers' tangential acceleration at the joint centres")
    assert "the time column runs at another rate than the data" in w


def test_gap_of_an_hour_is_named(frame, desc):
    data = frame.copy()
    data.loc[len(data) // 2:, "t_s"] += 3600.0
    _one(_warnings(LOWER_BODY, data, description=desc),
         r"the time column jumps by 3600\.0 s \(1\.0 h\)")


# 4. Mounting and wiring.

def test_flipped_vertical_accelerometer_axis_is_named(frame, desc):
    data = frame.copy()
    data["r_shank_acc_y_m_s2"] *= -1.0
    w = _one(_warnings(LOWER_BODY, data, description=desc), r"^segment 'r_shank'")
    assert "its accelerometer's sign is flipped (r_shank_acc_y" in w


def test_flipped_horizontal_thigh_or_foot_accelerometer_axis_is_named(frame, desc):
    for column in ("r_thigh_acc_x_m_s2", "l_foot_acc_z_m_s2"):
        data = frame[[c for c in frame.columns if "_mag_" not in c]].copy()
        data[column] *= -1.0
        name = column[:-len("_m_s2")]
        segment = name[:-len("_acc_x")]
        w = _one(_warnings(LOWER_BODY, data, description=desc),
                 rf"IMU '{segment}' \({name}_\*\): the sign of {name} is flipped")
        assert "has one norm from both sides" in w


def test_flipped_gyroscope_axis_is_named(frame, desc):
    data = frame.copy()
    data["l_thigh_gyr_z_rad_s"] *= -1.0
    found = _warnings(LOWER_BODY, data, description=desc)
    w = _one(found, r"IMU 'l_thigh' \(l_thigh_gyr_z_\*\): the sign of l_thigh_gyr_z is flipped")
    assert "per axis x " in w
    assert not any("point against each other" in x for x in found)


def test_upside_down_shank_is_named(frame, desc):
    data = frame.copy()
    for q in ("gyr", "acc", "mag"):
        for a in "yz":
            c = next(c for c in data.columns if c.startswith(f"l_shank_{q}_{a}_"))
            data[c] *= -1.0
    found = _warnings(LOWER_BODY, data, description=desc)
    _one(found, r"^segment 'l_shank'.*the IMU is mounted upside down against its q_si")
    assert not any("proximal and distal swapped" in w for w in found)


def test_thighs_swapped_between_sides_are_named(frame, desc):
    data = _renamed(frame, {"r_thigh_": "l_thigh_", "l_thigh_": "r_thigh_"})
    _one(_warnings(LOWER_BODY, data, description=desc),
         r"the thighs' IMUs look swapped between left and right")


def test_insoles_swapped_between_feet_are_named(frame, desc):
    data = _renamed(frame, {"r_insole_": "l_insole_", "l_insole_": "r_insole_"})
    _one(_warnings(LOWER_BODY, data, description=desc), r"look swapped between the feet")


def test_same_imu_on_two_segments_is_named(frame, desc):
    w = _one(_warnings(LOWER_BODY, frame, {"l_thigh.imu": "r_thigh"}, desc),
             r"both read IMU 'r_thigh'")
    assert "segments 'r_thigh'" in w and "'l_thigh'" in w


def test_toe_off_without_insole_data_is_named(frame, desc):
    data = frame.copy()
    data["r_insole_force_n"] = np.nan
    data["l_insole_force_n"] = np.nan
    w = _one(_warnings(LOWER_BODY, data, description=desc),
             r"switching policy 'toe_off' follows the insoles' load")
    assert "r_insole (r_foot), l_insole (l_foot) carry no force" in w


# 6. Outputs never land on inputs.

def test_compare_refuses_outputs_over_its_recordings(walk, tmp_path):
    # --out D where a recording is D/metrics.csv.
    d = tmp_path / "d"
    d.mkdir()
    rec = d / "metrics.csv"
    rec.write_bytes(walk.read_bytes())
    (d / "metrics_description.yaml").write_text(
        open(str(walk).replace(".csv", "_description.yaml")).read())
    before = rec.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kinfuse.KinfuseWarning)
        with pytest.raises(kinfuse.KinfuseError, match="metrics.csv"):
            kinfuse.compare({"ekf": LOWER_BODY}, [rec], out=d)
        assert rec.read_bytes() == before
        # markdown= naming a recording.
        md_before = walk.read_bytes()
        with pytest.raises(kinfuse.KinfuseError, match=re.escape(walk.name)):
            kinfuse.compare({"ekf": LOWER_BODY}, [walk], out=tmp_path / "o", markdown=walk)
        assert walk.read_bytes() == md_before


# compare names the recording every warning concerns.

def test_compare_warnings_name_the_recording(walk, tmp_path, desc):
    data = pd.read_csv(walk)
    data.loc[len(data) // 2:, "t_s"] += 3600.0
    bad = tmp_path / "gap.csv"
    data.to_csv(bad, index=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = kinfuse.compare({"ekf": LOWER_BODY}, [(bad, {"description": desc})])
    texts = [str(w.message) for w in caught if issubclass(w.category, kinfuse.KinfuseWarning)]
    w = next(t for t in texts if "time column jumps" in t)
    assert w.startswith(f"gap x ekf: {bad}: the time column jumps by 3600.0 s"), w
    assert not any("the recording:" in t or "than the recording " in t for t in texts), texts
    assert any(r == "gap" and str(bad) in msg for r, _, msg in m.attrs["warnings"])
