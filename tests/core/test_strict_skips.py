"""`make test` fails on a skip that is not the machine's (tests/strict_skips.py)."""
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT


@pytest.mark.parametrize("reason, strict, code", [
    ("exiftool is not installed", "1", 1),          # a tool make test should install
    ("exiftool is not installed", "0", 0),          # not asked to be strict
    ("needs pseudo-terminals", "1", 0),             # the machine's: listed, and passes
])
def test_an_unexpected_skip_fails_the_strict_run(tmp_path, reason, strict, code):
    t = tmp_path / "test_one.py"
    t.write_text("import pytest\n\ndef test_ok():\n    pass\n\n"
                 f"def test_skipped():\n    pytest.skip({reason!r})\n")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:randomly",
                        "-p", "no:cacheprovider", "-p", "tests.strict_skips", str(t)],
                       cwd=ROOT, capture_output=True, text=True,
                       env={**os.environ, "SIMS_STRICT_SKIPS": strict})
    assert r.returncode == code, r.stdout + r.stderr
    assert "skipped tests, and why" in r.stdout and reason in r.stdout
    assert ("the run fails" in r.stdout) == (code == 1)
