"""A sweep over walk folders: the call behind `sims calibrate` and the window's sweeps panel.

Each folder is loaded (with its reference when the metric needs one); a folder that cannot
be used is left out with its reason, as long as one remains.
"""
from __future__ import annotations

import math
import time

from ..errors import SimsError
from ..settings import Settings

#: the most values one sweep may take
MAX_VALUES = 10_000


def parse_range(text: str):
    """START:STOP:STEP as values; SimsError for a malformed or unreasonable range."""
    parts = str(text).split(":")
    if len(parts) != 3:
        raise SimsError(f"--range {text!r}: expected START:STOP:STEP, e.g. 50:200:5")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise SimsError(f"--range {text!r}: START, STOP and STEP must be numbers") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise SimsError(f"--range {text!r}: START, STOP and STEP must be finite")
    if step <= 0:
        raise SimsError(f"--range {text!r}: STEP must be positive")
    if start > stop:
        raise SimsError(f"--range {text!r}: START must not exceed STOP")
    span = (stop - start) / step
    if not math.isfinite(span) or span + 1 > MAX_VALUES:
        if not math.isfinite(span):
            raise SimsError(f"--range {text!r}: too many values; at most {MAX_VALUES} "
                            f"(use a larger STEP)")
        raise SimsError(f"--range {text!r}: {math.floor(span + 1e-9) + 1} values; at most "
                        f"{MAX_VALUES} (use a larger STEP)")
    import numpy as np
    n = int(math.floor(span + 1e-9)) + 1
    values = start + step * np.arange(n)
    # print-friendly values: 1.05 rather than 1.0500000000000003
    return np.array([float(f"{v:.12g}") for v in values])


def sweep_walks(walks, setting: str, values, metric: str | None = None,
                settings: Settings | None = None, method: str | None = None,
                say=None, progress=None) -> dict:
    """The dict `sims calibrate --json` writes: the sweep of `setting` over `values` on the
    walk folders `walks`, with the walks left out (`skipped`) and the time it took. `say`
    gets one-line notes (a walk skipped); `progress(i, n, name)` follows each walk and may
    raise to stop the sweep (the window's cancel). SimsError when nothing could be scored."""
    import numpy as np
    from . import evaluation as ev
    from . import sweep as sw
    say = say or (lambda msg: None)
    settings = settings or Settings()
    values = np.asarray(values, dtype=np.float64)
    plan = sw.plan_sweep(setting, values, metric, settings, method)
    need_ref = plan.metric in ev.REFERENCE_METRICS
    cases, skipped = [], []
    names = ev.unique_names(walks)
    for path, name in zip(walks, names):
        try:
            cases.append(sw.load_case(path, name, need_reference=need_ref))
        except SimsError as e:
            skipped.append({"walk": name, "reason": str(e)})
            say(f"skipping {name}: {e}")
    if not cases:
        raise SimsError(f"no walk could be used ({len(skipped)} skipped; the first: "
                        f"{skipped[0]['reason']})" if skipped else "no walks given")
    for note in plan.notes:
        say(note)

    t0 = time.perf_counter()
    last = [t0]

    def step(i, n, name):
        now = time.perf_counter()
        say(f"[{i}/{n}] {name} ({now - last[0]:.2f} s)")
        last[0] = now
        if progress is not None:
            progress(i, n, name)

    def failed(name, err):
        skipped.append({"walk": name, "reason": str(err)})
        say(f"skipping {name}: {err}")

    result = sw.sweep(cases, setting, values, plan.metric, settings, method,
                      progress=step, on_error=failed)
    for note in result.notes[len(plan.notes):]:
        say(note)
    out = result.to_dict()
    out["skipped"] = skipped
    out["elapsed_s"] = round(time.perf_counter() - t0, 3)
    if out["best"] is None or out["best"].get("value") is None:
        raise SimsError(f"no walk could be scored: {plan.metric} is undefined for every walk "
                        f"and value" + (f" ({result.notes[-1]})" if result.notes else "")
                        + "; nothing was written")
    return out
