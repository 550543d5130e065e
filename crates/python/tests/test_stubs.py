"""The type stubs (python/kirchhoff/_kirchhoff.pyi) against the built module: mypy's
stubtest checks every name, signature and default, both ways (a function or class
missing from the stubs, or a stub that does not exist at runtime, fails)."""

import subprocess
import sys


def test_stubs_match_the_module():
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "kirchhoff"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout
