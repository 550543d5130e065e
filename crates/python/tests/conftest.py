"""Fixtures of the Python module's tests: the command line they compare against."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli():
    """Runs the `kirchhoff` binary (KIRCHHOFF_BIN, default target/release/kirchhoff)."""
    # absolute: the tests run it from other working directories
    binary = pathlib.Path(
        os.environ.get("KIRCHHOFF_BIN", ROOT / "target/release/kirchhoff")
    ).resolve()
    if not binary.is_file():
        pytest.fail(f"{binary} not found: build it first (make build) or set KIRCHHOFF_BIN")

    def run(*args, cwd=None):
        done = subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True, cwd=cwd
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run
