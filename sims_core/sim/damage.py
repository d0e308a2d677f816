"""Damage to a walk log, for testing decoders (SPEC §1.1 "Damage the decoder must survive").

- garbage: N bursts of 1-200 random bytes inserted at random byte positions;
- drop: 1-10 bytes deleted at N places;
- flip: N bytes XORed with a random non-zero value (the record may stay plausible);
- partial end: the last block cut after 1-65 of its 66 bytes (the rig switched off).

Every place lies in its own record, at least three records from any other and from the
first two and last two records, so the damaged regions stay apart. Each operation is reported
with its `offset` in the damaged file, its `length`, the original record indices it breaks
and `region`: [offset, length] of the damaged file that holds no intact record because of it
(a decoder reports its gap inside this region).
"""
from __future__ import annotations

import numpy as np

from ..errors import SimsError
from ..formats.records import RECORD_SIZE


def damage_log(data: bytes, o, rng: np.random.Generator):
    """Apply the damage options of `o` to the log bytes; returns (bytes, [operation dict])."""
    n = len(data) // RECORD_SIZE
    kinds = ["garbage"] * o.damage_garbage + ["drop"] * o.damage_drop + ["flip"] * o.damage_flip
    if not kinds and not o.damage_partial_end:
        return data, []
    candidates = np.arange(2, n - 2, 3)
    if len(kinds) > len(candidates):
        raise SimsError(f"too much damage for {n} records: at most {len(candidates)} places "
                        f"(asked for {len(kinds)})")
    recs = np.sort(rng.choice(candidates, size=len(kinds), replace=False))
    order = rng.permutation(len(kinds))
    ops = []
    for r, k in zip(recs, (kinds[i] for i in order)):
        q = int(rng.integers(0, RECORD_SIZE))
        if k == "garbage":
            ops.append({"kind": k, "record": int(r), "at": q,
                        "bytes": rng.integers(0, 256, int(rng.integers(1, 201))).astype(np.uint8)})
        elif k == "drop":
            ops.append({"kind": k, "record": int(r), "at": q, "length": int(rng.integers(1, 11))})
        else:
            ops.append({"kind": k, "record": int(r), "at": q, "xor": int(rng.integers(1, 256))})
    out = bytearray()
    pos = 0
    report = []
    for op in ops:
        r, q = op["record"], op["at"]
        p = r * RECORD_SIZE + q
        out += data[pos:p]
        start = len(out) - q                      # where record r begins in the output
        entry = {"kind": op["kind"], "offset": len(out)}
        if op["kind"] == "garbage":
            g = op["bytes"].tobytes()
            out += g
            pos = p
            entry.update(length=len(g), records=[] if q == 0 else [r],
                         region=[len(out) - len(g), len(g)] if q == 0
                         else [start, RECORD_SIZE + len(g)])
        elif op["kind"] == "drop":
            length = op["length"]
            pos = p + length
            hit = [r] if q + length <= RECORD_SIZE else [r, r + 1]
            entry.update(length=length, records=hit,
                         region=[start, len(hit) * RECORD_SIZE - length])
        else:
            out.append(data[p] ^ op["xor"])
            pos = p + 1
            entry.update(length=1, records=[r], region=[start, RECORD_SIZE], may_survive=True)
        report.append(entry)
    out += data[pos:]
    if o.damage_partial_end:
        keep = int(rng.integers(1, RECORD_SIZE))
        cut = RECORD_SIZE - keep
        del out[len(out) - cut:]
        report.append({"kind": "partial_end", "offset": len(out) - keep, "length": cut,
                       "records": [n - 1], "region": [len(out) - keep, keep], "kept": keep})
    return bytes(out), report
