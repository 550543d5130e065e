"""Fixtures of the Python module's tests: the command line they compare against."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def binary():
    """The `kirchhoff` binary (KIRCHHOFF_BIN, default target/release/kirchhoff)."""
    # absolute: the tests run it from other working directories
    path = pathlib.Path(os.environ.get("KIRCHHOFF_BIN", ROOT / "target/release/kirchhoff")).resolve()
    if not path.is_file():
        pytest.fail(f"{path} not found: build it first (make build) or set KIRCHHOFF_BIN")
    return path


@pytest.fixture(scope="session")
def cli(binary):
    """Runs the `kirchhoff` binary; its standard output (it must succeed)."""

    def run(*args, cwd=None):
        done = subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True, cwd=cwd
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


@pytest.fixture(scope="session")
def cli_error(binary):
    """Runs the `kirchhoff` binary on bad input: it must exit with code 2 and print one
    `error: ` line; that line's message."""

    def run(*args):
        done = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
        return lines[0].removeprefix("error: ")

    return run
