"""The kernels compiled ahead of time (sims_core/_aot.py): every kernel SIMS calls, for
every signature it calls it with, gives the JIT's results bit for bit, with numba never
imported and no kernel falling back to Python (which would cost 100× unnoticed); a build
whose source changed since is not used."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT, SAMPLE

pytestmark = pytest.mark.skipif(os.environ.get("SIMS_NO_JIT") == "1",
                                reason="numba disabled")

#: a workload that reaches every kernel: decoding a damaged log from bytes and a file and
#: as a stream, steps by every sensor and detector, every heading method, live processing,
#: a threshold sweep and a composite; prints what it got (a digest) and what ran
WORKLOAD = r"""
import hashlib, json, os, sys
block_numba = sys.argv[1] == "no-numba"
if block_numba:
    sys.modules["numba"] = None            # the bundle: no numba to import
from sims_core import _jit
if block_numba:
    _jit.HAVE_JIT = False
import numpy as np
from sims_core.formats.records import encode_records
from sims_core.formats.walklog_scan import decode_bytes
from sims_core.formats.walklog_stream import StreamDecoder
from sims_core.processing.walk import Walk
from sims_core.processing.pipeline import process
from sims_core.processing.pipeline import LiveProcessor
from sims_core.analysis.sweep import threshold_counts
from sims_core.photos.composite import CompositeOptions, layout, render
from sims_core.photos import photowalk
from sims_core.settings import Settings, METHODS
from sims_core.sim.synthetic import random_records
h = hashlib.sha256()
stages = []
def eat(a):
    b = np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes()
    h.update(b)
    stages.append(hashlib.sha256(b).hexdigest()[:10])
data = bytearray(encode_records(random_records(3000)))
data[1000:1003] = b"\xab\xab\x00"
data[40_000:40_020] = b"\x00" * 20
d = decode_bytes(bytes(data))                       # read-only bytes
eat(d.records["timestamp"]); eat([d.skipped_bytes])
d2 = decode_bytes(bytearray(data))                  # a writable buffer
eat(d2.records["timestamp"])
s = StreamDecoder()
for i in range(0, len(data), 7000):
    s.feed(bytes(data[i:i + 7000]))
s.finish()
walk = Walk.load(os.path.join(sys.argv[2], "walk.dat"))
for sensor in ("legs", "accnorm", "accz"):
    for method in ("threshold", "zero_crossing"):
        for m in METHODS:
            p = process(walk, Settings().replace(method=m, step_sensor=sensor,
                                                 step_method=method))
            eat(p.heading); eat(p.route.x); eat(p.route.y)
live = LiveProcessor(Settings(), source="t")
live.feed(walk.records[:2000]); live.feed(walk.records[2000:])
r = live.result(); eat(r.heading)
eat(threshold_counts(walk, [Settings().replace(leg_threshold=float(v))
                            for v in (90, 110, 130)]))
match = photowalk.match_folder(walk, os.path.join(sys.argv[2], "photos"), Settings())
p = process(walk, Settings())
opts = CompositeOptions(canvas_width=400)
img = render(layout(photowalk.viewpoint_items(p, match, 1), opts), opts)
eat(np.asarray(img, dtype=np.float64).ravel()[::97])
out = {"digest": h.hexdigest(), "stages": stages, "numba": "numba" in sys.modules and sys.modules["numba"] is not None,
       "fallbacks": _jit.fallbacks, "active": _jit.active()}
if not block_numba and _jit.active():
    import numba
    sigs = {}
    for name, mod in list(sys.modules.items()):
        if mod is None or not name.startswith("sims_core"):
            continue
        for attr, v in list(vars(mod).items()):
            if isinstance(v, numba.core.registry.CPUDispatcher) and v.__module__ == name:
                sigs[f"{name}:{attr}"] = [str(v.overloads[g].signature) for g in v.signatures]
    out["signatures"] = sigs
print(json.dumps(out))
"""


def _run(mode, env_extra=None, cwd=ROOT):
    env = {**os.environ, **(env_extra or {})}
    env.pop("SIMS_NO_JIT", None)
    r = subprocess.run([sys.executable, "-c", WORKLOAD, mode, SAMPLE], cwd=cwd,
                       capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def built():
    from sims_core import _aot
    mod, kernels = _aot.load()
    if mod is None and not (shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler: the kernels cannot be compiled ahead of time here")
    if mod is None or set(kernels) != set(_aot.KERNELS):
        pytest.fail("the kernels compiled ahead of time are missing or stale: make setup "
                    "builds them (python -m sims_core._aot_build)")
    return kernels


@pytest.fixture(scope="module")
def jit_run():
    """The workload on the JIT alone, compiling from the first call."""
    return _run("jit", {"SIMS_NO_AOT": "1", "SIMS_JIT_MIN_ITEMS": "0"})


def test_without_numba_every_kernel_runs_compiled_and_gives_the_jits_results(built, jit_run):
    got = _run("no-numba")
    assert got["numba"] is False and got["active"] is False
    assert got["fallbacks"] == {}          # no kernel fell back to Python
    assert got["digest"] == jit_run["digest"]


def test_the_build_covers_every_signature_the_jit_compiles(built, jit_run):
    """What the JIT compiled for the workload is what the build compiled: a signature
    missing from `_aot.signatures` would run 100× slower in a bundle without numba."""
    import re
    from sims_core import _aot
    want = {q: {str(s) for s in sigs} for q, sigs in _aot.signatures().items()}
    for qual, sigs in jit_run["signatures"].items():
        for s in sigs:
            # a literal a kernel passes to a helper is the helper's type in the build
            s = re.sub(r"Literal\[bool\]\((True|False)\)", "bool", s)
            s = re.sub(r"Literal\[int\]\(-?\d+\)", "int64", s)
            assert s in want.get(qual, set()), (qual, s)
    assert set(_aot.KERNELS) == set(want)


def test_with_numba_the_compiled_module_is_used_and_numba_is_not_imported(built, jit_run):
    got = _run("default")
    assert got["numba"] is False and got["fallbacks"] == {}
    assert got["digest"] == jit_run["digest"]


def test_a_kernel_whose_source_changed_since_the_build_is_not_taken_from_it(tmp_path):
    """A copy of the package whose steps.py differs from what was built: its kernels fall
    back (to the JIT), the other modules' are still taken from the build."""
    from sims_core import _aot
    pkg = tmp_path / "sims_core"
    shutil.copytree(os.path.join(ROOT, "sims_core"), pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    with open(pkg / "processing" / "steps.py", "a") as fh:
        fh.write("\n# changed since the build\n")
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); from sims_core import _aot; "
            "mod, k = _aot.load(); print(json.dumps(sorted(k)))")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                       text=True, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr
    fresh = set(json.loads(r.stdout))
    steps = {q for q in _aot.KERNELS if q.startswith("sims_core.processing.steps:")}
    assert steps and not fresh & steps
    assert fresh == set(_aot.KERNELS) - steps


def test_the_check_says_what_the_build_covers(built):
    r = subprocess.run([sys.executable, "-m", "sims_core._aot_build", "--check"], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("25 of 25 kernels"), r.stdout


def test_a_bundle_takes_the_build_whole(monkeypatch, built):
    """In a PyInstaller bundle the modules are in its archive, not source files: the build,
    made with the bundle, is taken whole instead of being found stale."""
    from sims_core import _aot
    unreadable = lambda *_a: (_ for _ in ()).throw(OSError())  # noqa: E731
    monkeypatch.setattr(_aot, "source_hashes", unreadable)
    monkeypatch.setattr(_aot, "source_stats", unreadable)
    assert _aot.load() == (None, {})                    # a checkout: unreadable is stale
    monkeypatch.setattr(sys, "frozen", True, raising=False)
    mod, kernels = _aot.load()
    assert mod is not None and set(kernels) == set(_aot.KERNELS)


REQUIRE = r"""
import sys
import numpy as np
from sims_core import _jit
from sims_core.formats.records import encode_records
from sims_core.formats.walklog_scan import scan_bytes
from sims_core.sim.synthetic import random_records
try:
    buf = np.frombuffer(bytes(encode_records(random_records(50))), dtype=np.uint8)
    print(len(scan_bytes(buf).records))
except _jit.NotCompiled as e:
    print("NotCompiled:", e)
"""


@pytest.mark.parametrize("aot", [True, False])
def test_a_kernel_that_would_run_as_python_fails_where_compiled_is_required(aot, built):
    """SIMS_REQUIRE_COMPILED=1 (the bundle's check) turns a silent 100× slowdown into an
    error naming the kernel; with the compiled module every kernel simply runs."""
    env = {**os.environ, "SIMS_REQUIRE_COMPILED": "1"}
    env.pop("SIMS_NO_JIT", None)
    if not aot:
        env["SIMS_NO_AOT"] = "1"
    r = subprocess.run([sys.executable, "-c", REQUIRE], cwd=ROOT, capture_output=True,
                       text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    if aot:
        assert r.stdout.strip() == "50"
    else:
        assert r.stdout.startswith("NotCompiled: kernel sims_core.formats.walklog_scan:_scan "
                                   "would run as plain Python (not compiled ahead of time)")


GIL = r"""
import sys, threading
import numpy as np
from sims_core import _jit
from sims_core.formats.records import encode_records
from sims_core.formats import walklog_scan as ws
from sims_core.sim.synthetic import random_records
assert _jit.aot_ready() and not _jit.active()
one = np.frombuffer(encode_records(random_records(20_000, np.random.default_rng(3),
                                                  jitter=0.0, snapshot_rate=0.0)), np.uint8)
buf = np.tile(one, 30)    # 40 MB: a scan of tens of milliseconds, longer than a wake-up
runs, exc = ws._outputs(len(buf))
started, done = threading.Event(), threading.Event()
def scan():
    started.set()
    ws._scan(buf, len(buf), 0, True, True, runs, exc, ws._new_state())
    done.set()
# no thread gives up the GIL on a timer within the test: only a call that lets go of it
# lets the other thread run
sys.setswitchinterval(1.0)
t = threading.Thread(target=scan)
t.start()
started.wait()
n = 0
while not done.is_set():
    n += 1
t.join()
print(n)
"""


def test_the_compiled_kernels_let_go_of_the_gil_while_they_run(built):
    """As the JIT's kernels (nogil): the decoder's two threads scan a big log's halves at
    once only if the scan releases the GIL. Holding it, the loop beside it cannot run until
    the scan has returned and its thread finished (the count stays 0)."""
    env = {**os.environ}
    env.pop("SIMS_NO_JIT", None)
    r = subprocess.run([sys.executable, "-c", GIL], cwd=ROOT, capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout) > 1000, r.stdout


def test_sources_as_built_are_not_read_and_a_touched_one_is_hashed(monkeypatch, tmp_path, built):
    """Each kernel module whose size and time are as at the build is fresh without being
    read (hashing loads OpenSSL: 20 ms of every big decode); one touched since is read, and
    is fresh when its content is what was built."""
    from sims_core import _aot
    hashed = []
    real = _aot.source_hashes
    monkeypatch.setattr(_aot, "source_hashes", lambda mods: hashed.append(mods) or real(mods))
    mod, kernels = _aot.load()
    assert mod is not None and set(kernels) == set(_aot.KERNELS) and hashed == []
    stats = _aot.source_stats()
    touched = "sims_core.processing.steps"
    size, mtime = stats[touched]
    monkeypatch.setattr(_aot, "source_stats", lambda mods: {
        m: ([size, mtime + 1] if m == touched else stats[m]) for m in mods})
    mod, kernels = _aot.load()
    assert hashed == [(touched,)] and set(kernels) == set(_aot.KERNELS)
