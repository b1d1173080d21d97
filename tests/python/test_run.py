"""kinfuse.run against `kinfuse run` on the same recording, and the in-memory inputs."""

import math

import numpy as np
import pandas as pd
import pytest

import kinfuse
from conftest import LOWER_BODY, cli


def _cli_estimates(tmp_path, recording, *sets):
    prefix = tmp_path / "cli"
    args = ["run", "--config", LOWER_BODY, "--recording", recording, "--out", prefix, "--quiet"]
    for s in sets:
        args += ["--set", s]
    cli(*args)
    return pd.read_csv(f"{prefix}_estimates.csv", dtype=str, keep_default_na=False)


def _as_written(column, values):
    """A column formatted as the estimate CSV writes it (t: %.6f; numbers: %.9g; nan)."""
    if column == "t_s":
        return [f"{v:.6f}" for v in values]
    if column == "root":
        return [str(v) for v in values]
    if column == "no_load":
        return [str(int(v)) for v in values]
    return ["nan" if math.isnan(v) else f"{v:.9g}" for v in values]


def test_run_file_gives_the_cli_estimates_csv_column_for_column(walk, tmp_path):
    ref = _cli_estimates(tmp_path, walk)
    est = kinfuse.run(LOWER_BODY, walk)
    assert list(est.columns) == list(ref.columns)
    assert len(est) == len(ref) == est.attrs["summary"]["samples"]
    for c in ref.columns:
        assert _as_written(c, est[c]) == list(ref[c]), c
    # And as numbers: within the 9 significant digits the file keeps.
    numeric = [c for c in ref.columns if c not in ("root", "no_load")]
    np.testing.assert_allclose(est[numeric].to_numpy(), ref[numeric].astype(float).to_numpy(),
                               rtol=5e-9, atol=1e-12)


def test_run_with_overrides_matches_cli_set(walk, tmp_path):
    ref = _cli_estimates(tmp_path, walk, "*.filter=mekf", "startup.still_seconds=0.8")
    est = kinfuse.run(LOWER_BODY, walk, {"*.filter": "mekf", "startup.still_seconds": 0.8})
    for c in ("r_knee_est_angle_flex_deg", "hat_est_qw", "root"):
        if c in ref.columns:
            assert _as_written(c, est[c]) == list(ref[c]), c
    default = kinfuse.run(LOWER_BODY, walk)
    assert not np.allclose(default["r_knee_est_angle_flex_deg"], est["r_knee_est_angle_flex_deg"])


def test_run_from_dataframe_equals_run_from_file_to_1e9(walk, sim_dir):
    from_file = kinfuse.run(LOWER_BODY, walk)
    frame = pd.read_csv(walk, float_precision="round_trip")
    description = sim_dir / "treadmill_4kmh_seed1_description.yaml"
    from_frame = kinfuse.run(LOWER_BODY, frame, description=description)
    assert list(from_frame.columns) == list(from_file.columns)
    numeric = [c for c in from_file.columns if c != "root"]
    diff = np.abs(from_frame[numeric].to_numpy() - from_file[numeric].to_numpy())
    assert np.nanmax(diff) <= 1e-9
    assert (from_frame["root"] == from_file["root"]).all()
    # The description as YAML text and as a dict (JSON is YAML) give the same run.
    text = description.read_text()
    from_text = kinfuse.run(LOWER_BODY, frame, description=text)
    np.testing.assert_array_equal(from_text[numeric].to_numpy(), from_frame[numeric].to_numpy())


def test_run_from_dict_of_numpy_arrays_and_recording_object(walk, sim_dir):
    frame = pd.read_csv(walk, float_precision="round_trip")
    text = (sim_dir / "treadmill_4kmh_seed1_description.yaml").read_text()
    arrays = {c: frame[c].to_numpy() for c in frame.columns}
    a = kinfuse.run(LOWER_BODY, arrays, description=text)
    b = kinfuse.run(LOWER_BODY, kinfuse.Recording(frame, text, "walk"))
    np.testing.assert_array_equal(a["l_hip_est_angle_flex_deg"], b["l_hip_est_angle_flex_deg"])
    assert a.attrs["summary"]["samples"] == len(frame)


def test_simulate_in_memory_equals_the_files_the_command_writes(tmp_path):
    csv, desc = kinfuse.simulate(minutes=0.1, seed=3, out=tmp_path)
    cli("simulate", "--minutes", "0.1", "--seed", "3", "--out", tmp_path / "cli", "--quiet")
    name = "treadmill_4kmh_seed3"
    assert open(csv).read() == (tmp_path / "cli" / f"{name}.csv").read_text()
    assert open(desc).read() == (tmp_path / "cli" / f"{name}_description.yaml").read_text()
    rec = kinfuse.simulate(minutes=0.1, seed=3)
    assert rec.name == name
    written = pd.read_csv(csv, float_precision="round_trip")
    assert list(rec.data.columns) == list(written.columns)
    np.testing.assert_allclose(rec.data.to_numpy(), written.to_numpy(), rtol=1e-8, atol=1e-12)
    est = kinfuse.run(LOWER_BODY, rec)
    assert len(est) == len(written)
    assert est["r_knee_est_angle_flex_deg"].abs().max() > 20.0  # it walked


def test_plugins_and_parameters_mirror_the_plugins_command():
    table = kinfuse.plugins()
    listed = cli("plugins").stdout.split("\n")[1:]
    names = sorted(line.split()[0] for line in listed if line.strip())
    assert sorted(table["name"]) == names
    kinds = dict(zip(table["name"], table["kind"]))
    assert kinds["model_ekf"] == "filter" and kinds["csv"] == "sensor_driver"
    params = kinfuse.plugin_parameters("simulated_walk")
    shown = cli("plugins", "show", "simulated_walk").stdout
    for name in params["name"]:
        assert f"\n{name} " in shown
    minutes = params.set_index("name").loc["minutes"]
    assert minutes["type"] == "double" and minutes["default"] == pytest.approx(15.0)


def test_conformance_by_name_passes_and_an_unknown_name_raises():
    result = kinfuse.conformance("toe_off")
    assert result.ok and result.passed > 0 and result.failed == 0
    assert len(result.checks) == result.passed
    assert all(status == "PASS" for status, _, _ in result.checks)
    failing = kinfuse.conformance("fixed")  # its required parameter root is not given
    assert not failing and failing.failed > 0
    with pytest.raises(kinfuse.PluginNotFoundError, match="no_such_plugin"):
        kinfuse.conformance("no_such_plugin")


def test_the_gil_is_released_while_the_engine_runs(walk):
    import threading

    result = {}
    worker = threading.Thread(target=lambda: result.update(est=kinfuse.run(LOWER_BODY, walk)))
    spins = 0
    worker.start()
    while worker.is_alive():  # runs only if the run does not hold the GIL
        spins += 1
    worker.join()
    assert len(result["est"]) > 3000
    assert spins > 10000
