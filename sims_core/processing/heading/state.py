"""The state layout and the inline steps every fused heading kernel shares (`filters`' seven
methods and `adaptive`): where a kernel keeps its running estimate, how a skipped record's
interval carries into the next used one, and how a method starts at its first usable record.
"""
from __future__ import annotations

import math

import numpy as np

from ..._jit import kernel

# state vector layout shared by the fused kernels (compass kernels use compass.U_*)
INIT, CARRY, EST, PREV_RATE, S4, S5, S6, S7 = range(8)
STATE_LEN = 8

NAN = np.nan


# --- shared inline steps -------------------------------------------------------------------

@kernel(inline=True)
def _ok(x):
    return math.isfinite(x)


@kernel(inline=True)
def _skip(state, d):
    """A skipped record: carry its interval into the next used one (a pause breaks it)."""
    if d > 0.0 and math.isfinite(d):
        state[CARRY] += d
    else:
        state[CARRY] = NAN


@kernel(inline=True)
def _interval(state, d):
    """The interval since the previous used record (0 at a pause); clears the carry."""
    carry = state[CARRY]
    state[CARRY] = 0.0
    if d > 0.0 and carry == carry:
        return d + carry
    return 0.0


@kernel(inline=True)
def _start(state, c, w):
    state[INIT] = 1.0
    state[CARRY] = 0.0
    state[EST] = c
    state[PREV_RATE] = w


@kernel(inline=True)
def _begin(state, usable, c, w, out, k):
    """Before a method's first usable record: start there (the output is that compass
    reading) or output NaN. Returns whether it started."""
    if usable:
        _start(state, c, w)
        out[k] = c
    else:
        out[k] = NAN
    return usable
