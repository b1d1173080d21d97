"""Errors arrive as kinfuse.errors classes with the command line's messages."""

import pandas as pd
import pytest

import kinfuse
from conftest import LOWER_BODY, cli


def _cli_error(*args):
    proc = cli(*args, check=False)
    assert proc.returncode == 1, proc.stderr
    return proc.stderr.strip().split(": error: ", 1)[1]


def test_missing_topology_is_a_config_error_with_the_cli_message(walk, tmp_path):
    missing = tmp_path / "nope.yaml"
    message = _cli_error("run", "--config", missing, "--recording", walk, "--out", tmp_path / "o")
    with pytest.raises(kinfuse.ConfigError) as info:
        kinfuse.run(missing, walk)
    assert str(info.value) == message
    assert isinstance(info.value, kinfuse.DataError)


def test_unknown_override_key_is_a_config_error_naming_it(walk, tmp_path):
    message = _cli_error("run", "--config", LOWER_BODY, "--recording", walk, "--out",
                         tmp_path / "o", "--set", "r_knee_typo.filter=mekf")
    with pytest.raises(kinfuse.ConfigError, match="r_knee_typo") as info:
        kinfuse.run(LOWER_BODY, walk, ["r_knee_typo.filter=mekf"])
    assert str(info.value) == message


def test_bad_filter_parameter_is_a_parameter_error_with_its_key(walk, tmp_path):
    sets = "r_shank.filter_params.acc_gate=-1"
    message = _cli_error("run", "--config", LOWER_BODY, "--recording", walk, "--out",
                         tmp_path / "o", "--set", sets)
    with pytest.raises(kinfuse.ParameterError) as info:
        kinfuse.run(LOWER_BODY, walk, [sets])
    assert str(info.value) == message
    assert info.value.key


def test_unknown_filter_is_a_config_error_naming_segment_and_kind(walk):
    # The run assembly checks plugin names before any data is read: a configuration error that
    # names the segment, where the value was given and the filters there are.
    with pytest.raises(kinfuse.ConfigError,
                       match=r"segment 'r_foot'.*--set \*\.filter=kalman9000: no filter named "
                             r"'kalman9000' \(known filters: .*model_ekf"):
        kinfuse.run(LOWER_BODY, walk, {"*.filter": "kalman9000"})
    with pytest.raises(kinfuse.PluginNotFoundError, match="no plugin named 'kalman9000'"):
        kinfuse.plugin_parameters("kalman9000")


def test_dataframe_errors_name_the_column_or_row(walk, sim_dir):
    frame = pd.read_csv(walk, float_precision="round_trip").iloc[:400].copy()
    text = (sim_dir / "treadmill_4kmh_seed1_description.yaml").read_text()
    broken = frame.copy()
    broken.loc[200, "t_s"] = broken.loc[199, "t_s"]
    with pytest.raises(kinfuse.DataError, match="row 200: time .* is not after") as info:
        kinfuse.run(LOWER_BODY, broken, description=text)
    assert not isinstance(info.value, kinfuse.ConfigError)  # a data error, not the config's
    with pytest.raises(kinfuse.DataError, match="no time column 't_s'"):
        kinfuse.run(LOWER_BODY, frame.drop(columns=["t_s"]), description=text)
    with pytest.raises(kinfuse.DataError, match="column 'r_shank_gyr_x_rad_s' is not numeric"):
        kinfuse.run(LOWER_BODY, frame.assign(r_shank_gyr_x_rad_s="fast"), description=text)
    with pytest.raises(kinfuse.DataError, match="incomplete axis set for gyr"):
        kinfuse.run(LOWER_BODY, frame.drop(columns=["r_shank_gyr_z_rad_s"]), description=text)
    # A recording without the IMU a segment names is caught before any sample: ConfigError.
    with pytest.raises(kinfuse.ConfigError, match="r_shank"):
        kinfuse.run(LOWER_BODY, frame[[c for c in frame.columns if not c.startswith("r_shank_")]],
                    description=text)
