"""Window benchmarks (issue 9): start-up, marker click to composite, an 8-hour walk.

    .venv/bin/python benchmarks/window.py [--runs N]

1. `sims demo` to the first painted window with the walk drawn (goal < 2 s warm): a fresh
   process per run; the child notes when the route view first paints after the walk is in.
2. Marker click to composite shown for 9 × 10 MP photos (goal < 300 ms): the sample's log
   with nine snapshots at its first stop and nine 3872 × 2592 JPEGs with matching EXIF.
3. Opening a long walk (~1,000,000 records: the sample's records repeated) while a 10 ms
   QTimer records the gaps between its ticks: the largest gap is the longest the window
   stopped responding (goal: none over 50 ms). A fresh process per run; twice: given at
   start-up (`sims gui LOG`: the window shown, then `app.main.start`, its first paint
   included), and opened from the menu 3 s after the window appeared.

4. Repaints of that walk once open: the route (whole, and zoomed in) and its step signal
   plot on screen.

Prints medians and the ratio to each goal.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

CHILD = r"""
import os, sys, time
from PySide6.QtCore import QObject, QEvent, QTimer
import app.main as m
from app.window import MainWindow
orig_show = MainWindow.show
def show(self):
    orig_show(self)
    vp = self.route.plot.viewport()
    class F(QObject):
        def eventFilter(s, obj, ev):
            if ev.type() == QEvent.Type.Paint and self.doc.processed is not None:
                with open(os.environ["SIMS_FIRST_PAINT"], "w") as f:
                    f.write(repr(time.time()))
                QTimer.singleShot(0, self.close)
                vp.removeEventFilter(s)
            return False
    self._bench_filter = F()
    vp.installEventFilter(self._bench_filter)
MainWindow.show = show
from sims_core.cli import main as cli
sys.exit(cli.main(["demo"]))
"""


def startup(runs: int) -> list:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs + 1):
            mark = os.path.join(tmp, "painted")
            env = dict(os.environ, SIMS_FIRST_PAINT=mark, SIMS_PREFS=os.path.join(tmp, "p.ini"))
            t0 = time.time()
            subprocess.run([sys.executable, "-c", CHILD], cwd=ROOT, env=env, check=True,
                           capture_output=True, timeout=120)
            with open(mark) as f:
                t1 = float(f.read())
            if k:                                   # the first run warms the caches
                out.append(t1 - t0)
    return out


def nine_photo_walk(folder: str, size=(3872, 2592)) -> tuple:
    """The sample's log with nine snapshots at its first stop, and nine 10 MP photos."""
    import numpy as np
    from PIL import Image
    from sims_core.formats.walklog import decode_file, encode_records
    from sims_core.resources import resource
    from sims_core.sim.photos import exif_bytes
    rec = decode_file(resource("sample_walk", "walk.dat")).records.copy()
    snaps = np.flatnonzero(rec["snapshot"].any(axis=1))
    a, b = int(snaps[0]), int(snaps[1])            # the first stop's two photos
    rec["snapshot"][:] = 0
    pick = np.linspace(a, b, 9).round().astype(int)
    offset_ticks = 51_583_556_546 * 10_000_000
    photos = os.path.join(folder, "photos")
    os.makedirs(photos)
    rng = np.random.default_rng(9)
    base = (rng.random((size[1] // 16, size[0] // 16, 3)) * 255).astype(np.uint8)
    img = Image.fromarray(base).resize(size, Image.Resampling.BILINEAR)
    for k, r in enumerate(pick):
        rec["snapshot"][r, 0] = 1
        rec["camera_yaw"][r] = (k * 40.0) % 360
        rec["camera_pitch"][r] = (k % 3 - 1) * 20.0
        rec["camera_roll"][r] = 0.0
        cam = int(rec["timestamp"][r]) + offset_ticks
        img.save(os.path.join(photos, f"SAM_{k + 1:04d}.JPG"), "JPEG", quality=88,
                 exif=exif_bytes(cam, 6.3, size, subsec=True, exif_35mm=False))
    log = os.path.join(folder, "walk.dat")
    with open(log, "wb") as f:
        f.write(encode_records(rec))
    return log, photos


def click_to_composite(runs: int) -> tuple:
    from PySide6.QtCore import QEventLoop, Qt
    from PySide6.QtTest import QTest
    from PySide6.QtWidgets import QApplication
    from app.automation import open_window
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SIMS_PREFS"] = os.path.join(tmp, "p.ini")
        log, photos = nine_photo_walk(tmp)
        w = open_window(log, photos, show=True)
        try:
            m = w.markers()
            assert len(m) >= 1, "no viewpoint"
            target = [x for x in m if len(w.doc.viewpoint_photos(x["viewpoint"])) == 9][0]
            pos = w.window.route.data_to_widget(target["x"], target["y"]).toPoint()
            vp = w.window.route.plot.viewport()
            times, strip = [], []
            for k in range(runs + 1):
                w.select_viewpoint(-1)
                t0 = time.perf_counter()
                QTest.mouseClick(vp, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                                 pos)
                app = QApplication.instance()
                while w.doc.shown is None:     # until the composite is in the panel…
                    app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 5)
                    if time.perf_counter() - t0 > 30:
                        raise TimeoutError("no composite after 30 s")
                w.window.composite.view.viewport().repaint()   # …and drawn
                dt = time.perf_counter() - t0
                w.wait()                       # the photo strip's thumbnails follow it
                assert w.doc.shown is not None and len(w.doc.shown.drawn) == 9
                if k:
                    times.append(dt)
                    strip.append(time.perf_counter() - t0)
            canvas = w.composite_placements()["canvas"]
        finally:
            w.close()
    return times, strip, canvas


def sample_repeats(records: int) -> int:
    """How many copies of the sample walk make about `records` records (the sample itself
    changes when the simulator does; the benchmarks keep their walks' size)."""
    from sims_core.formats.walklog import decode_file
    from sims_core.resources import resource
    n = len(decode_file(resource("sample_walk", "walk.dat")).records)
    return max(1, round(records / n))


def repeated_sample(repeats: int):
    """The sample walk's records `repeats` times over, one copy after another in time (a
    long walk with the sample's rhythm; `benchmarks/lab.py` uses it too)."""
    import numpy as np
    from sims_core.formats.walklog import decode_file
    from sims_core.resources import resource
    rec = decode_file(resource("sample_walk", "walk.dat")).records
    span = int(rec["timestamp"][-1] - rec["timestamp"][0]) + 333_333
    parts = []
    for k in range(repeats):
        r = rec.copy()
        r["timestamp"] += k * span
        parts.append(r)
    return np.concatenate(parts)


def long_walk(repeats: int, settle_s: float = 0.0) -> dict:
    from PySide6.QtCore import QTimer
    from app.automation import open_window
    from sims_core.formats.walklog import encode_records
    big = repeated_sample(repeats)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SIMS_PREFS"] = os.path.join(tmp, "p.ini")
        log = os.path.join(tmp, "eight-hours.dat")
        with open(log, "wb") as f:
            f.write(encode_records(big))
        from PySide6.QtWidgets import QApplication
        from app.main import start
        w = open_window(None, show=settle_s > 0)
        if settle_s > 0:
            w.doc.warm_up()      # as `sims gui` does once its window is up (app.main.start)
        t_settle = time.perf_counter()
        while time.perf_counter() - t_settle < settle_s:   # the window idle, as a user reads
            QApplication.processEvents()
            time.sleep(0.01)
        try:
            gaps, last = [], [time.perf_counter()]

            where = []

            def tick():
                now = time.perf_counter()
                gaps.append(now - last[0])
                where.append(now - t0)
                last[0] = now
            timer = QTimer()
            timer.setInterval(10)
            timer.timeout.connect(tick)
            timer.start()
            t0 = time.perf_counter()
            last[0] = t0
            if settle_s > 0:
                # opened as from the menu, with the event loop left to paint as it would:
                # the automation calls force extra synchronous repaints, which a user never has
                w.window.open_path(log, None)
            else:       # as `sims gui LOG` opens it: the window shown, then app.main.start
                w.window.show()
                start(w.window, log)
                while w.doc.processed is None and not w.doc.busy:   # it waits for a paint
                    QApplication.processEvents()
                    time.sleep(0.001)
            while w.doc.busy or w.doc.processed is None:
                QApplication.processEvents()
                time.sleep(0.001)
            opened = time.perf_counter() - t0
            t_paint = time.perf_counter()
            while time.perf_counter() - t_paint < 0.5:   # the paints that follow
                QApplication.processEvents()
                time.sleep(0.001)
            timer.stop()   # the stall is of the opening; the interactions are timed whole
            # and a few interactions on the big walk: zoom, a marker, the method
            t1 = time.perf_counter()
            w.select_viewpoint(len(w.markers()) // 2)
            w.window.route.zoom(2)
            w.window.route.plot.viewport().repaint()
            interact = time.perf_counter() - t1
            repaints = _repaints(w)
            stall = max(gaps) if gaps else float("nan")
            if os.environ.get("SIMS_BENCH_VERBOSE"):
                print("gaps over 50 ms (ms, at s):", [(round(g * 1e3), round(t, 2))
                                                      for g, t in zip(gaps, where) if g > 0.05])
            return {"records": len(big), "hours": float((big["timestamp"][-1] -
                                                         big["timestamp"][0]) / 1e7 / 3600),
                    "open_s": opened, "interact_s": interact, "max_stall_s": stall,
                    "ticks": len(gaps), "steps": len(w.doc.processed.route.steps),
                    "viewpoints": len(w.markers()),
                    "over_50ms": sum(1 for g in gaps if g > 0.05), **repaints}
        finally:
            w.close()


def _repaints(w, n: int = 9) -> dict:
    """Median repaint of the long walk's route (whole, then zoomed in) and of its step
    signal plot on screen (a floating 900 x 400 dock), in ms."""
    from PySide6.QtWidgets import QApplication

    def med(widget):
        ts = []
        for _ in range(n):
            t = time.perf_counter()
            widget.repaint()
            ts.append(time.perf_counter() - t)
        return statistics.median(ts) * 1000
    route = w.window.route
    w.window.route.fit()
    out = {"route_ms": med(route.plot.viewport())}
    route.zoom(2)
    out["route_zoomed_ms"] = med(route.plot.viewport())
    dock = w.window.docks["signals"]
    dock.setFloating(True)
    dock.resize(900, 400)
    dock.show()
    for _ in range(20):             # shown, laid out, caught up with the walk
        QApplication.processEvents()
        time.sleep(0.01)
    w.wait()
    out["signals_ms"] = med(w.window.signals.plot.viewport())
    return out


def long_walk_fresh(repeats: int, settle_s: float) -> dict:
    """`long_walk` in a process of its own, as a user opens a walk in the app they started
    (windows closed earlier in this process stay in memory, which the app never has)."""
    import json
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--long-walk-child",
                          str(repeats), str(settle_s)], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    if argv is None and len(sys.argv) == 4 and sys.argv[1] == "--long-walk-child":
        import json
        print(json.dumps(long_walk(int(sys.argv[2]), float(sys.argv[3]))))
        return 0
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--records", type=int, default=994_340,
                    help="the long walk's size: the sample's records repeated to about this "
                         "many (994,340: the figures of docs/performance.md)")
    args = ap.parse_args(argv)
    args.repeats = sample_repeats(args.records)
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, Qt platform {os.environ['QT_QPA_PLATFORM']}")
    s = startup(args.runs)
    med = statistics.median(s)
    print(f"sims demo to first painted window: median {med:.3f} s over {len(s)} warm runs "
          f"(min {min(s):.3f}, max {max(s):.3f}); goal 2 s, ratio {med / 2:.2f}")
    t, strip, canvas = click_to_composite(args.runs)
    med = statistics.median(t)
    print(f"marker click to composite, 9 × 10 MP photos ({canvas['width']} × "
          f"{canvas['height']} px canvas): median {med * 1000:.0f} ms over {len(t)} runs "
          f"(min {min(t) * 1000:.0f}, max {max(t) * 1000:.0f}); goal 300 ms, ratio "
          f"{med / 0.3:.2f}; the photo strip filled after {statistics.median(strip) * 1000:.0f} ms")
    for settle, when in ((0.0, "at start-up (sims gui LOG)"),
                         (3.0, "3 s after the window appeared")):
        rs = [long_walk_fresh(args.repeats, settle) for _ in range(max(1, args.runs))]
        r = rs[-1]
        stalls = [x["max_stall_s"] for x in rs]
        print(f"opening an {r['hours']:.1f}-hour walk ({r['records']:,} records, "
              f"{r['steps']:,} steps, {r['viewpoints']:,} viewpoints) {when}: "
              f"{statistics.median(x['open_s'] for x in rs):.2f} s; largest event-loop stall "
              f"median {statistics.median(stalls) * 1000:.0f} ms (max {max(stalls) * 1000:.0f}) "
              f"over {len(rs)} runs; goal 50 ms, ratio {statistics.median(stalls) / 0.05:.2f}; "
              f"selecting a marker and zooming then took {r['interact_s']:.2f} s")
    r = rs[-1]
    print(f"repaints of that walk (median of 9, last run): route {r['route_ms']:.1f} ms, "
          f"zoomed in {r['route_zoomed_ms']:.1f} ms; its step signal plot on screen at "
          f"900 x 400 px {r['signals_ms']:.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
