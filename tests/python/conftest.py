"""Fixtures of the Python package's tests: the CLI of the same build, short simulated walks."""

import os
import pathlib
import subprocess

import pytest

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = pathlib.Path(os.environ.get("KINFUSE_SOURCE_DIR", HERE.parent.parent))
CLI = pathlib.Path(os.environ.get("KINFUSE_CLI", SOURCE / "build/release/bin/kinfuse"))
LOWER_BODY = SOURCE / "configs" / "lower_body_7.yaml"


def cli(*args, check=True):
    """Runs the kinfuse command line of this build; returns the CompletedProcess."""
    proc = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"kinfuse {' '.join(map(str, args))} failed:\n{proc.stderr}")
    return proc


@pytest.fixture(scope="session")
def sim_dir(tmp_path_factory):
    """Two 40-second treadmill walks (seeds 1 and 2, gait-lab field), written by the CLI."""
    out = tmp_path_factory.mktemp("sim")
    for seed in (1, 2):
        cli("simulate", "--condition", "treadmill", "--minutes", "0.67", "--seed", seed,
            "--field", "gait_lab", "--out", out, "--quiet")
    return out


@pytest.fixture(scope="session")
def walk(sim_dir):
    return sim_dir / "treadmill_4kmh_seed1.csv"


@pytest.fixture(scope="session")
def walk2(sim_dir):
    return sim_dir / "treadmill_4kmh_seed2.csv"
