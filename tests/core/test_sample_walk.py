"""The bundled sample walk is what the simulator makes today (so it never goes stale)."""
import hashlib
import os

import pytest

from sims_core import sim
from sims_core.processing.walk import Walk
from tests.conftest import SAMPLE


def digest(folder):
    out = {}
    for root, _, files in os.walk(folder):
        for f in files:
            p = os.path.join(root, f)
            out[os.path.relpath(p, folder)] = hashlib.sha256(open(p, "rb").read()).hexdigest()
    return out


@pytest.mark.slow
def test_sample_walk_is_reproducible(tmp_path):
    sim.simulate(tmp_path / "s", sim.SimOptions(seed=1, laps=10))
    assert digest(tmp_path / "s") == digest(SAMPLE), "run `make sample` and commit the result"


def test_sample_walk_decodes_cleanly():
    w = Walk.load(SAMPLE)
    assert len(w) > 5000 and w.decode.gaps == [] and w.decode.partial_bytes == 0
    assert len(w.snapshot_idx) == 30 and 150 < w.duration_s < 300
