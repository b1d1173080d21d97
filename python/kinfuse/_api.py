"""kinfuse.run, simulate, plugins, plugin_parameters and conformance."""

import json
import math
import os
import re
import shutil
import subprocess
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import _kinfuse
from .errors import (DataError, KinfuseError, KinfuseNote, KinfuseWarning, ParameterError,
                     PluginError, PluginNotFoundError, UsageError)

_DESCRIPTION_NONE, _DESCRIPTION_FILE, _DESCRIPTION_TEXT = 0, 1, 2


@dataclass
class Recording:
    """A recording held in memory: ``data`` in the recording format (``t_s`` and
    ``<source>_<quantity>_<axis>_<unit>`` columns) and its recording ``description`` (YAML)."""

    data: pd.DataFrame
    description: str = ""
    name: str = "recording"
    summary: dict = field(default_factory=dict)


def _paths(plugin_paths):
    if plugin_paths is None:
        return []
    if isinstance(plugin_paths, (str, os.PathLike)):
        plugin_paths = [plugin_paths]
    return [os.fspath(p) for p in plugin_paths]


def _value_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _overrides(overrides):
    """``None``, ``["k=v", ...]`` or ``{"k": v}`` as ``--set`` texts."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, dict):
        return [f"{k}={_value_text(v)}" for k, v in overrides.items()]
    out = []
    for o in overrides:
        if not isinstance(o, str) or "=" not in o:
            raise ValueError(f"override {o!r} is not a 'key=value' text")
        out.append(o)
    return out


def _description(description):
    """(kind, value): none, a file (path), or YAML text (a dict or a YAML string)."""
    if description is None:
        return _DESCRIPTION_NONE, ""
    if isinstance(description, dict):
        return _DESCRIPTION_TEXT, json.dumps(description)  # JSON is YAML
    if isinstance(description, os.PathLike):
        return _DESCRIPTION_FILE, os.fspath(description)
    if isinstance(description, str):
        if os.path.isfile(description) or ("\n" not in description and ":" not in description):
            return _DESCRIPTION_FILE, description
        return _DESCRIPTION_TEXT, description
    raise TypeError("description: a path, a dict or a YAML string, not "
                    f"{type(description).__name__}")


def _seconds(values, column, name, notes):
    """A datetime64 / timedelta64 column as float seconds since its first value, with a note."""
    if isinstance(values, pd.Series):
        values = values.to_numpy()
    values = np.asarray(values)
    if np.issubdtype(values.dtype, np.datetime64):
        kind = "datetime64"
    else:
        kind = "timedelta64"
    ns = values.astype("datetime64[ns]" if kind == "datetime64" else "timedelta64[ns]")
    ints = ns.astype(np.int64)
    missing = np.isnat(ns)
    if missing.all():
        raise DataError(f"{name}: column '{column}' ({kind}) has no value")
    first = ints[~missing][0]
    seconds = (ints - first).astype(np.float64) * 1e-9
    seconds[missing] = np.nan
    notes.append(f"{name}: column '{column}' is {kind}; converted to seconds since its first "
                 f"value ({np.datetime_as_string(ns[~missing][0]) if kind == 'datetime64' else '0'}"
                 f" = 0 s; {seconds[~missing][-1]:.3f} s at the end), as the recording format's "
                 f"t_s is")
    return seconds


def _is_imu_new(column):
    return column.endswith("_imu_new")


def _column_array(values, column, name, notes):
    """One column as a float64 array, refusing what is not a number and saying what it
    converted (datetimes, timedeltas; bools only where the format has 1/0 flags)."""
    dtype = getattr(values, "dtype", None)
    if dtype is None:
        values = np.asarray(values)
        dtype = values.dtype
    if isinstance(dtype, pd.DatetimeTZDtype):
        values = pd.Series(values).dt.tz_convert("UTC").dt.tz_localize(None)
        dtype = values.dtype
    if isinstance(dtype, np.dtype) and dtype.kind in "mM":
        if column != "t_s":
            raise DataError(f"{name}: column '{column}' is {dtype}: only the time column t_s may "
                            "hold times (every other column is a measurement in SI units)")
        return _seconds(values, column, name, notes)
    if pd.api.types.is_bool_dtype(dtype):
        if not _is_imu_new(column):
            raise DataError(f"{name}: column '{column}' is bool (True/False): a measurement "
                            "must be a number; only '<source>_imu_new' columns are 1/0 flags "
                            "(convert it with .astype(float) if 1/0 is what you mean)")
    elif isinstance(dtype, pd.CategoricalDtype) or pd.api.types.is_object_dtype(dtype) or \
            pd.api.types.is_string_dtype(dtype):
        sample = next((v for v in values if not (isinstance(v, float) and np.isnan(v))), None)
        raise DataError(f"{name}: column '{column}' is not numeric: it holds {dtype} values "
                        f"(e.g. {sample!r}); convert it first (pd.to_numeric(df[col]) for "
                        "numbers written as text)")
    elif pd.api.types.is_complex_dtype(dtype):
        raise DataError(f"{name}: column '{column}' is complex ({dtype}), not a real number")
    try:
        if isinstance(values, pd.Series) and values.dtype == np.float64:
            return values.to_numpy()  # a view of the frame's block: no copy
        if isinstance(values, pd.Series):  # ints, bools, nullable types (pd.NA)
            return values.to_numpy(dtype=np.float64, na_value=np.nan)
        return np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise DataError(f"{name}: column '{column}' is not numeric ({e})") from None


def _column_arrays(data, name, notes=None):
    """Column names and contiguous float64 arrays of a DataFrame or a dict of arrays; what was
    converted is appended to ``notes``."""
    notes = [] if notes is None else notes
    if isinstance(data, pd.DataFrame):
        items = [(str(c), data[c]) for c in data.columns]
        if "t_s" not in data.columns and data.index.name == "t_s":
            items.insert(0, ("t_s", data.index.to_series()))
    elif isinstance(data, dict):
        items = [(str(k), v) for k, v in data.items()]
    else:
        raise TypeError("recording: a path, a pandas DataFrame, a dict of arrays or a "
                        f"kinfuse.Recording, not {type(data).__name__}")
    names, arrays = [], []
    for column, values in items:
        array = _column_array(values, column, name, notes)
        if array.ndim != 1:
            raise DataError(f"{name}: column '{column}' is not one-dimensional")
        names.append(column)
        arrays.append(np.ascontiguousarray(array))
    return names, arrays


_EVENT_COLUMNS = ("t_s", "foot", "insole", "side", "event")


def _events_columns(events):
    """PREFIX_events.csv's table as plain lists (attrs must stay comparable: pandas compares
    the attrs of frames it concatenates)."""
    return {k: [float(x) for x in events[k]] if k == "t_s" else list(events[k])
            for k in _EVENT_COLUMNS}


def _estimates_frame(table, notes=(), stacklevel=3):
    values = table["values"]
    root = pd.Categorical.from_codes(table["root_codes"], categories=table["segments"])
    data = {c: (root if c == "root" else values[c]) for c in table["columns"]}
    frame = pd.DataFrame(data, copy=False)
    frame.attrs["summary"] = table["summary"]
    all_notes = list(notes) + list(table["notes"])
    frame.attrs["notes"] = all_notes
    frame.attrs["warnings"] = list(table["warnings"])
    frame.attrs["events"] = _events_columns(table["events"])
    # What the command line prints as "note: ..." and "warning: ...", through `warnings`.
    for n in all_notes:
        warnings.warn(n, KinfuseNote, stacklevel=stacklevel)
    for w in table["warnings"]:
        warnings.warn(w, KinfuseWarning, stacklevel=stacklevel)
    return frame


def events(estimates):
    """The gait events of a run (``PREFIX_events.csv`` of ``kinfuse run``: t_s, foot, insole,
    side, event) as a DataFrame, from the estimates kinfuse.run() returned (their
    ``.attrs["events"]`` holds the same columns as lists)."""
    return pd.DataFrame(estimates.attrs["events"], columns=list(_EVENT_COLUMNS))


def _estimation_overrides(offline, lag_s):
    """``offline=True`` / ``lag_s=L`` as the overrides ``--offline`` / ``--lag L`` stand for."""
    if lag_s is None:
        return ["mode=offline"] if offline else []
    if offline:
        raise UsageError("offline=True and lag_s= exclude each other: lag_s asks for fixed-lag "
                         "estimation, offline for the whole recording")
    try:
        lag = float(lag_s)
    except (TypeError, ValueError):
        lag = math.nan
    if not (0.0 < lag <= 60.0):
        err = ParameterError(f"lag_s must be a window of more than 0 and at most 60 seconds, "
                             f"got {lag_s!r}")
        err.key = "lag_s"
        raise err
    return ["mode=fixed_lag", f"lag_s={lag!r}"]


def run(config, recording, overrides=None, description=None, *, plugin_paths=None,
        driver="csv", name=None, offline=False, lag_s=None):
    """Runs a recording through the chain of a topology file, as ``kinfuse run``.

    ``recording`` is a file path (read by the ``driver`` plugin, ``csv`` by default), a pandas
    DataFrame or a dict of arrays in the recording format, or a :class:`Recording`; data in
    memory is served to the engine by an in-memory driver, without touching the disk.
    ``overrides`` are ``--set`` values: ``["*.filter=mekf"]`` or ``{"*.filter": "mekf"}``.
    ``description`` is a recording-description file, a dict or a YAML string (default: the
    ``<trial>_description.yaml`` next to a recording file, or the Recording's own).
    ``offline=True`` estimates every sample from the whole recording, forward and backward
    (``kinfuse run --offline``); ``lag_s=L`` from the recording up to L seconds later
    (fixed-lag, ``--lag L``); the default is the causal estimate, as live use gets it, or the
    topology's ``mode:`` (docs/offline.md).

    Returns a DataFrame with exactly the columns of ``PREFIX_estimates.csv`` (``root`` as a
    categorical of segment names); ``.attrs["summary"]`` has the run's counts and timings,
    ``.attrs["events"]`` the gait events (``PREFIX_events.csv``'s columns t_s, foot, insole,
    side, event as lists; kinfuse.events(result) gives them as a DataFrame),
    ``.attrs["warnings"]`` and ``.attrs["notes"]`` what ``kinfuse run`` prints as
    "warning: ..." and "note: ...", each also issued through Python's ``warnings`` module
    (KinfuseWarning, KinfuseNote). A datetime64 or timedelta64 ``t_s`` is converted to seconds
    since its first value (with a note); bool columns other than ``*_imu_new``, text, object
    and categorical columns are refused (DataError naming the column).
    Raises ConfigError, DataError, ParameterError, PluginError (kinfuse.errors).
    """
    config = os.fspath(config)
    texts = _overrides(overrides) + _estimation_overrides(offline, lag_s)
    paths = _paths(plugin_paths)
    if isinstance(recording, (str, os.PathLike)):
        kind, value = _description(description)
        table = _kinfuse.run_file(config, os.fspath(recording), texts, kind, value, paths, driver)
        return _estimates_frame(table)
    if isinstance(recording, Recording):
        if description is None and recording.description:
            description = recording.description
        name = name or recording.name
        recording = recording.data
    name = name or "<DataFrame>"
    kind, value = _description(description)
    notes = []
    names, arrays = _column_arrays(recording, name, notes)
    table = _kinfuse.run_arrays(config, names, arrays, texts, kind, value, paths, name)
    return _estimates_frame(table, notes)


def _short_number(v):
    return f"{v:g}"


def simulate(condition="treadmill", *, speed_kmh=None, minutes=15.0, seed=1,
             field="homogeneous", noise=True, height_m=1.78, mass_kg=74.0, rate_hz=100.0,
             out=None, trial=None, plugin_paths=None, **params):
    """A synthetic walk with exact ground truth, as ``kinfuse simulate``.

    Without ``out``: returns a :class:`Recording` (DataFrame + description) in memory. With
    ``out=DIR``: writes ``DIR/<trial>.csv`` and ``DIR/<trial>_description.yaml`` exactly as
    the command does and returns their paths. Any other ``simulated_walk`` parameter goes as a
    keyword (``gyr_noise_deg_s=0.5``; see ``kinfuse.plugin_parameters("simulated_walk")``).
    """
    raw = {
        "condition": condition,
        "speed_kmh": _short_number(speed_kmh if speed_kmh is not None else 0.0),
        "minutes": _short_number(minutes),
        "seed": str(int(seed)),
        "field": field,
        "noise": "true" if noise else "false",
        "height_m": _short_number(height_m),
        "mass_kg": _short_number(mass_kg),
        "rate_hz": _short_number(rate_hz),
    }
    for k, v in params.items():
        raw[k] = _value_text(v)
    if trial is None:
        v = speed_kmh if speed_kmh else (2.6 if condition == "stairs_loop" else 4.0)
        trial = f"{condition}_{_short_number(v)}kmh_seed{int(seed)}"
    items = list(raw.items())
    paths = _paths(plugin_paths)
    if out is not None:
        csv, desc = _kinfuse.simulate_files(items, os.fspath(out), trial, paths)
        return csv, desc
    columns, arrays, description = _kinfuse.simulate(items, paths)
    data = pd.DataFrame(dict(zip(columns, arrays)), copy=False)
    return Recording(data=data, description=description, name=trial)


def plugins(plugin_paths=None):
    """Every discovered plugin, as ``kinfuse plugins``: name, kind, version, library,
    description (and sdk_version, manifest)."""
    rows = _kinfuse.plugins(_paths(plugin_paths))
    return pd.DataFrame(rows, columns=["name", "kind", "version", "library", "description",
                                       "sdk_version", "manifest"])


def plugin_parameters(name, plugin_paths=None):
    """The parameters of one plugin, as ``kinfuse plugins show NAME``: name, type, default
    (Python value; None if required), default_text, required, unit, min, max, choices,
    description."""
    rows = _kinfuse.plugin_parameters(name, _paths(plugin_paths))
    return pd.DataFrame(rows, columns=["name", "type", "default", "default_text", "required",
                                       "unit", "min", "max", "choices", "description"])


@dataclass
class ConformanceResult:
    """What ``kinfuse conformance`` reported: one (status, check, detail) per check."""

    ok: bool
    passed: int
    failed: int
    checks: list
    output: str

    def __bool__(self):
        return self.ok


def _executable():
    exe = _kinfuse.bundled_executable()
    if os.access(exe, os.X_OK):
        return exe
    found = shutil.which("kinfuse")
    if found is None:
        raise PluginError(f"the kinfuse executable is neither at {exe} nor on PATH")
    return found


_CHECK = re.compile(r"^\[(PASS|FAIL|SKIP)\]\s+(\S+?):?\s(.*)$")
_SUMMARY = re.compile(r"(\d+) passed, (\d+) failed")


def conformance(path_or_name, *, plugin_paths=None, good=None, malformed=None, sets=None,
                filter="*"):
    """Runs the plugin conformance suite on a library file or a discovered plugin name, as
    ``kinfuse conformance`` (in a child process: the suite counts heap allocations with its
    own operator new). Returns a ConformanceResult (true when every check passed); raises
    PluginError (PluginNotFoundError for an unknown name) when the plugin cannot be checked."""
    cmd = [_executable(), "conformance", os.fspath(path_or_name), "--filter", filter]
    for p in _paths(plugin_paths):
        cmd += ["--plugin-path", p]
    if good is not None:
        cmd += ["--good", os.fspath(good)]
    if malformed is not None:
        cmd += ["--malformed", os.fspath(malformed)]
    for s in _overrides(sets):
        cmd += ["--set", s]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    errors = [line for line in proc.stderr.splitlines() if ": error: " in line]
    if proc.returncode != 0 and errors:
        message = errors[-1].split(": error: ", 1)[1]
        cls = PluginNotFoundError if message.startswith("no plugin named") else PluginError
        raise cls(message)
    if proc.returncode == 2:
        raise KinfuseError(proc.stderr.strip())
    checks = []
    for line in proc.stdout.splitlines():
        m = _CHECK.match(line)
        if m:
            checks.append((m.group(1), m.group(2), m.group(3)))
    m = _SUMMARY.search(proc.stdout)
    passed, failed = (int(m.group(1)), int(m.group(2))) if m else (0, 0)
    return ConformanceResult(ok=proc.returncode == 0, passed=passed, failed=failed,
                             checks=checks, output=proc.stdout)
