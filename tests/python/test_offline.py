"""kinfuse.run(offline=True / lag_s=L) against `kinfuse run --offline / --lag L`, their errors,
and a compare variant with the override mode=offline."""

import math

import numpy as np
import pandas as pd
import pytest

import kinfuse
from conftest import LOWER_BODY, cli


def _cli_estimates(tmp_path, recording, *flags):
    prefix = tmp_path / "cli"
    cli("run", "--config", LOWER_BODY, "--recording", recording, "--out", prefix, "--quiet",
        *flags)
    return pd.read_csv(f"{prefix}_estimates.csv", float_precision="round_trip")


def _numeric(frame):
    return frame[[c for c in frame.columns if c not in ("root", "no_load")]].to_numpy(float)


@pytest.mark.parametrize("kwargs,flags", [({"offline": True}, ["--offline"]),
                                          ({"lag_s": 0.2}, ["--lag", "0.2"])])
def test_smoothed_run_gives_the_cli_estimates(walk, tmp_path, kwargs, flags):
    ref = _cli_estimates(tmp_path, walk, *flags)
    est = kinfuse.run(LOWER_BODY, walk, **kwargs)
    assert list(est.columns) == list(ref.columns)
    assert len(est) == len(ref) == est.attrs["summary"]["samples"]
    # Within the 9 significant digits the file keeps.
    np.testing.assert_allclose(_numeric(est), _numeric(ref), rtol=5e-9, atol=1e-12)


@pytest.mark.parametrize("kwargs", [{"offline": True}, {"lag_s": 0.2}])
def test_smoothed_run_has_the_causal_columns_and_times_in_order(walk, kwargs):
    causal = kinfuse.run(LOWER_BODY, walk)
    smoothed = kinfuse.run(LOWER_BODY, walk, **kwargs)
    assert list(smoothed.columns) == list(causal.columns)
    np.testing.assert_array_equal(smoothed["t_s"].to_numpy(), causal["t_s"].to_numpy())
    assert np.all(np.diff(smoothed["t_s"].to_numpy()) > 0)
    finite = np.isfinite(_numeric(causal))
    assert finite.any()
    assert np.isfinite(_numeric(smoothed)[finite]).all()


def test_overrides_mode_offline_is_the_same_as_offline_true(walk):
    by_flag = kinfuse.run(LOWER_BODY, walk, offline=True)
    by_override = kinfuse.run(LOWER_BODY, walk, {"mode": "offline"})
    np.testing.assert_array_equal(_numeric(by_flag), _numeric(by_override))


@pytest.mark.parametrize("lag", [0, -0.5, math.nan, 61, "soon"])
def test_lag_s_not_above_zero_is_a_parameter_error_naming_lag_s(walk, lag):
    with pytest.raises(kinfuse.errors.ParameterError, match="lag_s must be a window") as err:
        kinfuse.run(LOWER_BODY, walk, lag_s=lag)
    assert err.value.key == "lag_s"


def test_offline_with_lag_s_is_a_usage_error(walk):
    with pytest.raises(kinfuse.errors.UsageError, match="exclude each other"):
        kinfuse.run(LOWER_BODY, walk, offline=True, lag_s=0.2)


def test_bad_mode_override_is_a_config_error_naming_the_override(walk):
    with pytest.raises(kinfuse.errors.ConfigError, match=r"did you mean 'offline'\? "
                                                        r"\(--set mode=ofline\)"):
        kinfuse.run(LOWER_BODY, walk, {"mode": "ofline"})


def test_compare_variant_with_mode_offline_is_its_own_variant(walk):
    metrics = kinfuse.compare({"causal": LOWER_BODY, "smooth": (LOWER_BODY, {"mode": "offline"}),
                               "lag": (LOWER_BODY, ["mode=fixed_lag", "lag_s=0.2"])}, [walk],
                              jobs=1)
    counts = metrics["variant"].value_counts()
    assert set(counts.index) == {"causal", "smooth", "lag"}
    assert counts["smooth"] == counts["causal"] == counts["lag"]
