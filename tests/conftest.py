"""Shared fixtures: small synthetic logs built record by record (no simulator needed)."""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SAMPLE = os.path.join(ROOT, "resources", "sample_walk")
SIMS = os.path.join(os.path.dirname(sys.executable), "sims")

pytest_plugins = ["tests.strict_skips"]     # an unexpected skip fails `make test`

from sims_core.formats.walklog import encode_records  # noqa: E402,F401
from sims_core.sim.synthetic import T0, random_records  # noqa: E402,F401


def make_records(n, seed=0, t0=T0, period_s=1 / 30):
    """n plausible records ~30 Hz apart with varied sensor values (`sim.synthetic`)."""
    return random_records(n, seed, t0=t0, period_s=period_s)


@pytest.fixture(scope="session", autouse=True)
def _compiled_kernels():
    """Every test runs the compiled kernels, as a long walk does. `_jit.activate` is one-way
    and process-wide (a large input, a sweep or the window's warm-up calls it), so without
    this, which code a test ran, compiled or plain Python, would depend on the tests before
    it. Plain Python is compared with the compiled form through `.py_func`, and the tests of
    the switch itself run in processes of their own (SIMS_NO_JIT, SIMS_JIT_MIN_ITEMS)."""
    from sims_core import _jit
    from sims_core.processing.pipeline import warm_up
    _jit.activate()
    warm_up()       # compiled now (an empty cache: once), not inside some test's wait


@pytest.fixture(autouse=True)
def _private_library(tmp_path, monkeypatch):
    """Never import into the user's own library."""
    monkeypatch.setenv("SIMS_LIBRARY", str(tmp_path / "library"))


@pytest.fixture
def records():
    return make_records(300, seed=7)


@pytest.fixture
def log_bytes(records):
    return encode_records(records)


def simulate_walks(tmp_path_factory, name, seeds, laps=3):
    """Simulated walks without photos (walk.dat, reference.txt, truth.json), one per seed."""
    from sims_core import sim
    root = tmp_path_factory.mktemp(name)
    out = []
    for seed in seeds:
        d = root / f"w{seed}"
        sim.simulate(d, sim.SimOptions(seed=seed, laps=laps, photos=False))
        out.append(d)
    return out
