"""Live capture at a high record rate over a pseudo-terminal: loss and latency.

    .venv/bin/python benchmarks/live.py [--rate 2000] [--seconds 60] [--window [--lab]]
                                        [--walk] [--preset default|thesis]

The emulator runs in another process (`multiprocessing`), streaming a synthetic log of
`--rate` records a second for `--seconds` (random sensor values with a walker's rhythm, or
with `--walk` a simulated walk) at its recorded pace and noting when it wrote
each piece; the reader (`sims_core.live.reader.LiveReader`) runs here. Latency is, per
record, the time from the emulator's write of its last byte to the record being fed to the
incremental processor; the route itself is rebuilt 20 times a second as the window does,
and its cost is reported too. CLOCK_MONOTONIC is shared by the two processes.
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from sims_core.formats.walklog import (LOOKAHEAD, TIME_WINDOW, decode_file,  # noqa: E402
                                       encode_records)
from sims_core.live import rig  # noqa: E402
from sims_core.live.reader import LiveReader  # noqa: E402
from sims_core.sim.synthetic import T0, random_records  # noqa: E402


#: the decoder decides a record once the records its time check looks at have arrived; the
#: last ones of a stream wait for its end, so they are left out of the latency
HELD = 2 * TIME_WINDOW + LOOKAHEAD // 66


def emulator(log_path, q):
    data = open(log_path, "rb").read()
    stream = rig.Stream(data)
    master, path = rig.open_pty()
    q.put(path)
    rig.wait_for_reader(master)
    writes = []

    def write(b):
        rig._write_all(master, b)
        writes.append((time.monotonic(), stream.sent_to))

    rig.run(write, stream, 1.0)
    q.put(writes)
    t0 = time.monotonic()
    while rig._reader_present(master) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    os.close(master)


#: the window is left to paint and settle for this long before the stream starts
SETTLE_MS = 1000


def window(log, n, seconds, lab=False):
    """The same stream into the window (offscreen): the largest event-loop stall."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtCore import QTimer
    from app.automation import open_window
    q = mp.Queue()
    p = mp.Process(target=emulator, args=(log, q))
    p.start()
    port = q.get(timeout=30)
    os.environ["SIMS_PREFS"] = os.path.join(os.path.dirname(log), "prefs.ini")  # default layout
    w = open_window(None, show=True)
    if lab:      # the lab's plots in view as well: the step signal beside the heading plots
        from PySide6.QtCore import Qt
        mw = w.window
        mw.splitDockWidget(mw.docks["signals"], mw.docks["headings"], Qt.Orientation.Horizontal)
        for key in ("signals", "headings"):
            mw.docks[key].show()
            mw.docks[key].raise_()
    w.doc.warm_up()
    # the window on screen and idle before the stream starts, as when a user presses
    # Connect: its first paint (the whole window, 100-150 ms) is not the stream's
    from PySide6.QtCore import QEventLoop
    settle = QEventLoop()
    QTimer.singleShot(SETTLE_MS, settle.quit)
    settle.exec()
    cap = os.path.join(os.path.dirname(log), "win-cap.dat")
    gaps, last = [], [time.perf_counter()]
    # per gap, the CPU time of the window's thread and of the whole process: the window's
    # thread at work, waiting while another thread ran (the interpreter lock), or the
    # process hardly running at all (descheduled on a shared 2-core VM, or blocked)
    cpu, last_cpu = [], [time.thread_time(), time.process_time()]

    def tick():
        now, c = time.perf_counter(), (time.thread_time(), time.process_time())
        gaps.append(now - last[0])
        cpu.append((c[0] - last_cpu[0], c[1] - last_cpu[1]))
        last[0], last_cpu[:] = now, c
    timer = QTimer()
    timer.setInterval(10)
    timer.timeout.connect(tick)
    w.start_live(port, capture=cap)
    timer.start()
    last[0], last_cpu[:] = time.perf_counter(), (time.thread_time(), time.process_time())
    t_end = time.monotonic() + seconds + 5
    # Qt's own event loop, as the app runs it (a Python loop of processEvents and sleeps
    # takes the interpreter lock back after every sleep, which the app never does)
    loop = QEventLoop()

    def check():
        if time.monotonic() >= t_end or w.live_stats()["records"] >= n - HELD:
            loop.quit()
    done = QTimer()
    done.setInterval(100)
    done.timeout.connect(check)
    done.start()
    loop.exec()
    done.stop()
    timer.stop()
    st = w.live_stats()
    steps = len(w.doc.processed.route.steps) if w.doc.processed else 0
    w.stop_live()
    q.get(timeout=60)
    p.join(30)
    w.close()
    g = np.array(gaps) * 1e3
    c = np.array(cpu) * 1e3
    at = np.cumsum(g) / 1e3                     # s into the stream, at each gap's end
    long = g > 50
    busy = long & (c[:, 0] >= 0.5 * g)          # the window's thread at work most of it
    idle = long & (c[:, 1] < 0.25 * g)          # the process used under a quarter of it
    other = long & ~busy & ~idle                # another thread ran while the window waited
    print(f"window{' with the step signal and heading plots' if lab else ''} while streaming: "
          f"{st['records']} records shown live, {steps} steps; "
          f"event-loop gaps median {np.median(g):.1f} ms, p99 {np.percentile(g, 99):.1f} ms, "
          f"largest {g.max():.1f} ms ({int(long.sum())} over 50 ms of {len(g)}: "
          f"{int(busy.sum())} with the window's thread busy, {int(other.sum())} with it "
          f"waiting while another thread ran, {int(idle.sum())} with the process using under "
          f"a quarter of the CPU: descheduled or blocked)")
    print("  gaps over 50 ms (wall / window's thread CPU / process CPU, ms, at s into the "
          "stream): " + ", ".join(f"{a:.0f}/{b:.0f}/{d:.0f} at {t:.1f}"
                                  for a, (b, d), t in zip(g[long], c[long], at[long])))


def rhythm_records(n, rate):
    """Random sensor values (a heading that jumps anywhere from one record to the next: the
    plots' hardest paint) with a walker's rhythm: the legs at rest but for a swing every
    half second (alternating legs), a photo every 3 s."""
    recs = random_records(n, seed=1, jitter=0.0)
    recs["timestamp"] = T0 + (np.arange(n) * (1e7 / rate)).astype(np.int64)  # exact rate
    k = np.arange(n)
    swing = (k % int(rate / 2)) < max(int(rate / 20), 1)
    left = swing & ((k // int(rate / 2)) % 2 == 0)
    recs["left_leg_gyro"] = np.where(left, 950, 765)
    recs["right_leg_gyro"] = np.where(swing & ~left, 950, 765)
    recs["snapshot"][:, 0] = (k % int(rate * 3)) == int(rate)
    return recs


#: the simulator's highest sampling rate (Hz); a faster stream sends each record again
SIM_RATE = 200.0


def walk_records(n, rate, tmp):
    """A simulated walk (laps around the table) as the rig would log it at `SIM_RATE`,
    each record sent rate / SIM_RATE times at the exact rate (a snapshot only once): the
    sensors, steps and photo stands of a walk, at the record rate of the benchmark."""
    from sims_core.formats.walklog import decode_file
    from sims_core.sim import SimOptions, simulate
    rep = max(1, int(round(rate / SIM_RATE)))
    laps = int(np.ceil(n / rep / SIM_RATE / 25.0)) + 1         # a lap takes about 30 s
    out = os.path.join(tmp, "sim")
    simulate(out, SimOptions(seed=1, laps=laps, rate=SIM_RATE, photos=False))
    src = decode_file(os.path.join(out, "walk.dat")).records
    recs = np.repeat(src, rep)[:n].copy()
    if len(recs) < n:
        raise SystemExit(f"the simulated walk has {len(recs)} records, {n} wanted")
    again = np.ones(len(recs), bool)
    again[::rep] = False
    recs["snapshot"][again] = 0
    recs["timestamp"] = T0 + (np.arange(n) * (1e7 / rate)).astype(np.int64)
    return recs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=2000)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--window", action="store_true",
                    help="stream into the window instead and measure its event loop")
    ap.add_argument("--lab", action="store_true",
                    help="with --window: the step signal and heading plots shown too")
    ap.add_argument("--walk", action="store_true",
                    help="stream a simulated walk (its sensors as a rig gives them) instead "
                         "of random sensor values with a walker's rhythm")
    ap.add_argument("--preset", choices=("default", "thesis"), default="default",
                    help="headless: the settings the reader processes with")
    a = ap.parse_args()
    n = int(a.rate * a.seconds)
    with tempfile.TemporaryDirectory() as d:
        recs = walk_records(n, a.rate, d) if a.walk else rhythm_records(n, a.rate)
        log = os.path.join(d, "fast.dat")
        with open(log, "wb") as f:
            f.write(encode_records(recs))
        if a.window:
            return window(log, n, a.seconds, a.lab)
        q = mp.Queue()
        p = mp.Process(target=emulator, args=(log, q))
        p.start()
        port = q.get(timeout=30)
        cap = os.path.join(d, "cap.dat")
        from sims_core.settings import preset
        reader = LiveReader(port, cap, settings=preset(a.preset))
        fed = []   # (time, records so far)
        orig = reader.processor.feed

        def timed_feed(r):
            orig(r)
            fed.append((time.monotonic(), len(r)))

        reader.processor.feed = timed_feed
        reader.start()
        rebuilds = []
        t_end = time.monotonic() + a.seconds + 5
        while time.monotonic() < t_end:
            time.sleep(0.05)
            t = time.monotonic()
            reader.processed()
            rebuilds.append(time.monotonic() - t)
            if reader.stats()["records"] >= n - HELD:
                break
        writes = q.get(timeout=60)
        reader.stop()
        p.join(30)
        got = decode_file(cap)
        # latency: record k was complete when the write covering its end happened
        w_t = np.array([t for t, _ in writes])
        w_end = np.array([e for _, e in writes])
        ends = (np.arange(n) + 1) * 66
        written_at = w_t[np.searchsorted(w_end, ends)]
        counts = np.cumsum([c for _, c in fed])
        fed_t = np.array([t for t, _ in fed])
        idx = np.searchsorted(counts, np.arange(n) + 1)
        ok = (idx < len(fed_t)) & (np.arange(n) < n - HELD)
        lat = (fed_t[idx[ok]] - written_at[ok]) * 1e3
        lost = n - len(got.records)
        print(f"{n} records at {a.rate:g}/s for {a.seconds:g} s over a pseudo-terminal")
        print(f"records lost: {lost}; capture identical to the log: "
              f"{open(cap, 'rb').read() == open(log, 'rb').read()}")
        print(f"latency write -> processor: median {np.median(lat):.1f} ms, "
              f"p99 {np.percentile(lat, 99):.1f} ms, max {lat.max():.1f} ms")
        print(f"route rebuild (20/s, as the window): median "
              f"{statistics.median(rebuilds) * 1e3:.1f} ms, max {max(rebuilds) * 1e3:.1f} ms "
              f"at the end of {len(got.records)} records")


if __name__ == "__main__":
    main()
