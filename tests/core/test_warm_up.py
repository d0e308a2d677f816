"""`pipeline.warm_up` compiles everything a window or a live stream will call: afterwards,
opening a file, streaming it and processing it with every method compiles nothing new (on a
fresh install a kernel compiled late stalls a live stream for seconds)."""
import os
import subprocess
import sys

import pytest

from tests.conftest import SAMPLE

SCRIPT = r"""
import sys
from sims_core import _jit
from sims_core.processing import pipeline
if not pipeline.warm_up():
    print("NOJIT"); sys.exit(0)
def signatures():
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith("sims_core"):
            for attr, v in vars(mod).items():
                if hasattr(v, "signatures") and hasattr(v, "py_func"):
                    out[f"{name}.{attr}"] = len(v.signatures)
    return out
before = signatures()
from sims_core.formats.walklog import decode_file
from sims_core.formats.walklog_stream import StreamDecoder
from sims_core.processing.pipeline import LiveProcessor, process
from sims_core.processing.walk import Walk
from sims_core.settings import METHODS, Settings
log = sys.argv[1]
walk = Walk(decode_file(log).records)
data = open(log, "rb").read()
dec, live = StreamDecoder(), LiveProcessor(None, source=log)
for i in range(0, len(data), 5000):
    recs = dec.feed(data[i:i + 5000])
    if len(recs):
        live.feed(recs)
    live.result()
live.result(final=True)
for m in METHODS:
    process(walk, Settings(method=m))
after = signatures()
new = {k: (before.get(k, 0), v) for k, v in after.items() if before.get(k, 0) != v}
print(new or "OK")
"""


def test_after_warm_up_a_file_a_stream_and_every_method_compile_nothing_new():
    out = subprocess.run([sys.executable, "-c", SCRIPT, os.path.join(SAMPLE, "walk.dat")],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    if out.stdout.strip() == "NOJIT":
        pytest.skip("numba is not available")
    assert out.stdout.strip() == "OK", out.stdout
