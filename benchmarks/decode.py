"""Decoder throughput against np.fromfile and a per-record struct.unpack loop, same run.

    .venv/bin/python benchmarks/decode.py [--size-mb 500] [--repeat 5]

Writes (once) a clean log of the given size and a copy with 0.1 % of its bytes damaged
(flips, plus insertions and deletions that force resynchronisation) under bench-data/, then
reports MB/s for each reader, the ratio of np.fromfile's best time to the decoder's, and the
decoder's peak memory (measured in a child process) as a multiple of the file size.

It also times `sims decode --json` as a whole process (median of --repeat fresh processes,
interleaved) on the clean log and on a tiny one (its first 100 records), and reports
np.fromfile's median (in this process) over the difference: what decoding a big log costs
beyond starting the command, against reading it (the goal is at least 0.5). Beside it, like
for like: a fresh process that only reads each file with np.fromfile, the same difference
(a fresh process's first touch of 333 MB of memory and its exit cost more than this warm
process's reads, and they are in both).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import struct
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.formats.walklog import (RECORD_SIZE, TICKS_PER_SECOND, decode_file,  # noqa: E402
                                       encode_records)
from sims_core.sim.synthetic import random_records  # noqa: E402

DATA = os.path.join(ROOT, "bench-data")


def make_logs(size_mb):
    os.makedirs(DATA, exist_ok=True)
    clean = os.path.join(DATA, f"clean-{size_mb}MB.dat")
    damaged = os.path.join(DATA, f"damaged-{size_mb}MB.dat")
    n_total = size_mb * 1_000_000 // RECORD_SIZE
    if not os.path.exists(clean) or os.path.getsize(clean) != n_total * RECORD_SIZE:
        rng = np.random.default_rng(1)
        block = random_records(100_000, rng, jitter=0.0, snapshot_rate=0.0)
        t = 118_654_020_909_560_684
        with open(clean, "wb") as f:
            done = 0
            while done < n_total:
                m = min(len(block), n_total - done)
                b = block[:m].copy()
                b["timestamp"] = t + (np.arange(done, done + m) * TICKS_PER_SECOND) // 30
                f.write(encode_records(b))
                done += m
    if not os.path.exists(damaged):
        rng = np.random.default_rng(2)
        buf = np.fromfile(clean, dtype=np.uint8)
        n = len(buf)
        k = n // 1000  # 0.1 % of the bytes
        flips = rng.integers(0, n, k - 2000)
        buf[flips] ^= rng.integers(1, 256, len(flips), dtype=np.uint8)
        cuts = np.sort(rng.choice(n, 2000, replace=False))
        parts, prev = [], 0
        for i, c in enumerate(cuts):
            parts.append(buf[prev:c])
            if i % 2:
                prev = c + 1                                 # delete one byte
            else:
                parts.append(rng.integers(0, 256, 1, dtype=np.uint8))  # insert one
                prev = c
        parts.append(buf[prev:])
        np.concatenate(parts).tofile(damaged)
    return clean, damaged


def best_and_median(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def struct_loop(path, limit_bytes):
    """The naive reader: one struct.unpack per record, no resynchronisation."""
    fmt = struct.Struct("<q3fhfhHHB3sf3f3f2s")
    with open(path, "rb") as f:
        data = f.read(limit_bytes)
    out = []
    for off in range(0, len(data) - RECORD_SIZE + 1, RECORD_SIZE):
        rec = fmt.unpack_from(data, off)
        if rec[-1] == b"\xab\xab":
            out.append(rec)
    return len(out)


PEAK_CHILD = """
import sys
sys.path.insert(0, %r)
from sims_core.formats.walklog import decode_bytes, decode_file

def hwm():  # this process's own peak RSS (ru_maxrss would carry the parent's over exec)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024

decode_bytes(bytes(200))  # load the compiled kernels
base = hwm()
r = decode_file(sys.argv[1])
print(hwm() - base)
"""


def peak_memory(path):
    """Peak RSS a fresh process adds while decoding the file (its imports excluded)."""
    out = subprocess.run([sys.executable, "-c", PEAK_CHILD % ROOT, path], capture_output=True,
                         text=True, check=True).stdout
    return int(out)


READ_CHILD = "import sys, numpy as np; np.fromfile(sys.argv[1], dtype=np.uint8)"


def whole_process(path, tiny, repeat):
    """Medians of `sims decode --json` of `path` and of `tiny`, and of a process that only
    reads each with np.fromfile (the same start, fresh memory and exit), fresh processes
    interleaved: (decode big, decode tiny, read big, read tiny)."""
    sims = os.path.join(os.path.dirname(sys.executable), "sims")
    cmd = [sims] if os.path.exists(sims) else [sys.executable, "-m", "sims_core.cli.main"]
    runs = {k: [] for k in ("decode big", "decode tiny", "read big", "read tiny")}
    for _ in range(repeat):
        for key, argv in (("decode big", cmd + ["decode", "--json", path]),
                          ("decode tiny", cmd + ["decode", "--json", tiny]),
                          ("read big", [sys.executable, "-c", READ_CHILD, path]),
                          ("read tiny", [sys.executable, "-c", READ_CHILD, tiny])):
            t0 = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            runs[key].append(time.perf_counter() - t0)
    return tuple(statistics.median(v) for v in runs.values())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size-mb", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--struct-mb", type=int, default=50, help="bytes for the struct loop")
    ap.add_argument("--json", help="also write the figures here")
    a = ap.parse_args()
    clean, damaged = make_logs(a.size_mb)
    decode_file(clean)  # load the compiled kernel before timing
    fig = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
                      f"{platform.python_version()}, numpy {np.__version__}"}
    for name, path in (("clean", clean), ("damaged", damaged)):
        mb = os.path.getsize(path) / 1e6
        ff_best, ff_med = best_and_median(lambda: np.fromfile(path, dtype=np.uint8), a.repeat)
        de_best, de_med = best_and_median(lambda: decode_file(path), a.repeat)
        r = decode_file(path)
        peak = peak_memory(path)
        fig[name] = {
            "file_mb": round(mb, 1), "records": len(r.records), "gaps": len(r.gaps),
            "skipped_bytes": r.skipped_bytes,
            "fromfile_mb_s_best": round(mb / ff_best), "decoder_mb_s_best": round(mb / de_best),
            "decoder_mb_s_median": round(mb / de_med),
            "ratio_fromfile_over_decoder": round(ff_best / de_best, 3),
            "ratio_median": round(ff_med / de_med, 3),
            "peak_memory_x_file": round(peak / (mb * 1e6), 2),
        }
        print(f"{name:8s} {mb:7.1f} MB  np.fromfile {mb / ff_best:7.0f} MB/s  decoder "
              f"{mb / de_best:7.0f} MB/s (median {mb / de_med:.0f})  ratio {ff_best / de_best:.3f} "
              f"(median {ff_med / de_med:.3f})  peak {peak / (mb * 1e6):.2f}x file  "
              f"{len(r.records)} records, {len(r.gaps)} gaps", flush=True)
    tiny = os.path.join(DATA, "tiny-100.dat")
    with open(clean, "rb") as f, open(tiny, "wb") as g:
        g.write(f.read(100 * RECORD_SIZE))
    big_s, tiny_s, read_big, read_tiny = whole_process(clean, tiny, a.repeat)
    _, ff_med = best_and_median(lambda: np.fromfile(clean, dtype=np.uint8), a.repeat)
    net = big_s - tiny_s
    read_net = read_big - read_tiny
    fig["whole_process"] = {"decode_s_median": round(big_s, 3),
                            "tiny_s_median": round(tiny_s, 3),
                            "fromfile_s_median": round(ff_med, 3),
                            "ratio_fromfile_over_net": round(ff_med / net, 3),
                            "read_process_net_s": round(read_net, 3),
                            "ratio_read_process_over_net": round(read_net / net, 3)}
    print(f"whole process: sims decode of {os.path.getsize(clean) / 1e6:.0f} MB {big_s:.3f} s, "
          f"of 100 records {tiny_s:.3f} s (medians); np.fromfile {ff_med:.3f} s; ratio "
          f"{ff_med / net:.3f} (goal at least 0.5)", flush=True)
    print(f"  like for like: a process that only reads the 333 MB with np.fromfile takes "
          f"{read_net:.3f} s more than one reading the tiny log ({read_big:.3f} s against "
          f"{read_tiny:.3f} s); decoding's {net:.3f} s is {read_net / net:.2f}x that",
          flush=True)
    lim = a.struct_mb * 1_000_000
    st_best, _ = best_and_median(lambda: struct_loop(clean, lim), 1)
    ff_best, _ = best_and_median(lambda: np.fromfile(clean, dtype=np.uint8, count=lim), a.repeat)
    fig["struct_loop"] = {"mb": a.struct_mb, "mb_s": round(a.struct_mb / st_best, 1),
                          "ratio_fromfile_over_struct": round(ff_best / st_best, 4)}
    print(f"struct.unpack loop on {a.struct_mb} MB: {a.struct_mb / st_best:.1f} MB/s, ratio "
          f"{ff_best / st_best:.4f} of np.fromfile; decoder is "
          f"{fig['clean']['decoder_mb_s_best'] / (a.struct_mb / st_best):.0f}x faster")
    print(fig["machine"])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(fig, f, indent=1)


if __name__ == "__main__":
    main()
