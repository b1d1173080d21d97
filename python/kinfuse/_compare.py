"""kinfuse.compare: variants x recordings, on threads or as tasks on a Dask cluster."""

import os
import uuid
import warnings

import pandas as pd

from . import _kinfuse
from ._api import _overrides, _paths
from .errors import CompareError, KinfuseWarning


def _variant_specs(variants):
    """(label, absolute topology path, overrides) per variant."""
    if not isinstance(variants, dict) or not variants:
        raise ValueError("variants: a non-empty dict {label: config path or (path, overrides)}")
    out = []
    for label, spec in variants.items():
        if isinstance(spec, (tuple, list)):
            if len(spec) != 2:
                raise ValueError(f"variant {label!r}: expected (config path, overrides)")
            path, overrides = spec
        else:
            path, overrides = spec, None
        texts = [t[9:] if t.startswith("segments.") else t for t in _overrides(overrides)]
        out.append((str(label), os.path.abspath(os.fspath(path)), texts))
    return out


def _driver_overrides(driver, driver_params):
    """``--driver`` / ``--driver-param`` as the overrides every recording starts with."""
    out = [] if driver is None else [f"driver.name={driver}"]
    if driver_params is None:
        return out
    items = driver_params.items() if isinstance(driver_params, dict) else \
        [p.split("=", 1) if isinstance(p, str) and "=" in p else (p, None) for p in driver_params]
    for k, v in items:
        if v is None:
            raise ValueError(f"driver_params: {k!r} is not a 'key=value' text")
        out.append(f"driver.params.{k}={v}")
    return out


def _recording_specs(recordings, first=()):
    """(name = file stem, absolute path, overrides) per recording; ``first`` overrides come
    before each recording's own (which may replace them)."""
    if isinstance(recordings, (str, os.PathLike)):
        recordings = [recordings]
    out = []
    for spec in recordings:
        if isinstance(spec, (tuple, list)):
            path, overrides = spec
        else:
            path, overrides = spec, None
        path = os.path.abspath(os.fspath(path))
        name = os.path.splitext(os.path.basename(path))[0]
        for other in out:
            if other[0] == name:
                raise ValueError(f"two recordings are named '{name}' ({other[1]}, {path})")
        texts = list(first) + [t[9:] if t.startswith("segments.") else t
                               for t in _overrides(overrides)]
        # description=FILE (the recording's one description): absolute, for the workers.
        texts = [f"description={os.path.abspath(t[12:])}" if t.startswith("description=")
                 else t for t in texts]
        out.append((name, path, texts))
    if not out:
        raise ValueError("recordings: at least one recording file")
    return out


def _job(variant, recording, alignment_skip, plugin_paths=(), score_skip=0.0, window=60.0):
    """One recording x variant, run and scored where it is called (a Dask worker)."""
    return _kinfuse.compare_job(variant, recording, alignment_skip, list(plugin_paths),
                                score_skip, window)


def run_trials(variants, recordings, client=None, jobs=0, alignment_skip=2.0, progress=False,
               plugin_paths=None, score_skip=0.0, window=60.0):
    """The Trial results, recording-major and variant-minor (as ``kinfuse compare``).
    ``plugin_paths``: extra plugin directories (made absolute, for the workers)."""
    paths = [os.path.abspath(p) for p in _paths(plugin_paths)]
    if int(jobs) < 0 or int(jobs) > 4096:
        raise ValueError("jobs must be 0..4096")
    if client is None:
        return _kinfuse.compare_threads(variants, recordings, int(jobs), float(alignment_skip),
                                        paths, bool(progress), float(score_skip), float(window))
    from dask.distributed import as_completed  # only needed with a cluster

    tag = uuid.uuid4().hex[:8]
    futures = []
    for r in recordings:
        for v in variants:
            key = f"kinfuse-compare-{r[0]}-{v[0]}-{tag}"
            futures.append(client.submit(_job, v, r, float(alignment_skip), paths,
                                         float(score_skip), float(window), key=key,
                                         pure=False))
    if progress:
        total = len(futures)
        for done, future in enumerate(as_completed(futures), start=1):
            _kinfuse.print_done(future.result(), done, total)
    return client.gather(futures)


def metrics_frame(trials):
    """metrics.csv as a DataFrame (numbers at full precision)."""
    return pd.DataFrame(_kinfuse.metrics(list(trials)))


def cost_frame(trials):
    """cost.csv as a DataFrame."""
    return pd.DataFrame(_kinfuse.cost(list(trials)))


def compare(variants, recordings, client=None, *, jobs=0, alignment_skip=2.0, score_skip=0.0,
            window=60.0, driver=None, driver_params=None, out=None, markdown=None, report=False,
            title="kinfuse compare", errors="raise", cost=False, progress=False,
            plugin_paths=None):
    """Runs every variant on every recording and scores it, as ``kinfuse compare``.

    ``variants`` maps a label to a topology file or ``(file, overrides)`` (overrides as for
    run(): ``{"*.filter": "mekf"}``; ``{"mode": "offline"}`` or ``{"mode": "fixed_lag",
    "lag_s": 0.2}`` for a smoothed variant, docs/offline.md); ``recordings`` lists recording files (or
    ``(file, overrides)``; the overrides apply to every variant on that recording). Without
    ``client``, the jobs run on ``jobs`` threads (0 = all cores). With ``client`` (a
    ``dask.distributed.Client``), each recording x variant is one task, run and scored on a
    worker (which needs the kinfuse package and the files at the same absolute paths); only the
    scores travel back. The command's options, by the same names: ``alignment_skip``
    (``--alignment-skip``), ``score_skip`` (``--score-skip``), ``window`` (``--window``),
    ``driver`` and ``driver_params`` (``--driver``, ``--driver-param``: ``{"key": value}`` or
    ``["key=value"]``), ``plugin_paths`` (``--plugin-path``), ``markdown``, ``title``,
    ``report`` (``--no-report`` is ``report=False``, the default here), ``jobs``.

    Returns metrics.csv's table as a DataFrame (``(metrics, cost)`` with ``cost=True``);
    ``.attrs["warnings"]`` lists the plausibility and input-check warnings as
    ``(recording, variant, message)``, each also issued as a KinfuseWarning ("warning:
    RECORDING x VARIANT: ..." as the command prints it). With ``out=DIR`` also writes
    DIR/metrics.csv, DIR/cost.csv, the events CSVs (and report.html with ``report=True``,
    Markdown with ``markdown=FILE``) exactly as the command does; an output that would land on
    an input (a recording, its description, a variant's topology: by path, hard link or
    symlink) raises UsageError before any job runs. A failed job raises
    CompareError (``errors="raise"``) or is left out of the metrics (``errors="ignore"``; its
    message stays in the cost table's ``error`` column).
    """
    if errors not in ("raise", "ignore"):
        raise ValueError("errors: 'raise' or 'ignore'")
    vs = _variant_specs(variants)
    rs = _recording_specs(recordings, _driver_overrides(driver, driver_params))
    if out is not None:  # outputs never land on inputs: checked before any job runs
        _kinfuse.check_compare_outputs(os.fspath(out), os.fspath(markdown or ""), bool(report),
                                       vs, rs)
    trials = run_trials(vs, rs, client=client, jobs=jobs, alignment_skip=alignment_skip,
                        progress=progress, plugin_paths=plugin_paths, score_skip=score_skip,
                        window=window)
    if out is not None:
        _kinfuse.write_compare_outputs(trials, os.fspath(out), os.fspath(markdown or ""),
                                       bool(report), title, "kinfuse.compare(...)")
    metrics = metrics_frame(trials)
    found = [(t.recording, t.variant, w) for t in trials for w in t.warnings]
    metrics.attrs["warnings"] = found
    for r, v, w in found:
        warnings.warn(f"{r} x {v}: {w}", KinfuseWarning, stacklevel=2)
    failures = [(t.recording, t.variant, t.error) for t in trials if t.error]
    if failures and errors == "raise":
        lines = "; ".join(f"{r} x {v}: {e}" for r, v, e in failures)
        raise CompareError(f"{len(failures)} of {len(trials)} runs failed: {lines}",
                           failures, metrics)
    if cost:
        return metrics, cost_frame(trials)
    return metrics
