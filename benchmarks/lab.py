"""The lab's panels (issue 10): tuning a 1-hour walk, dragging the threshold, a sweep.

    .venv/bin/python benchmarks/lab.py [--records 119800] [--changes 12] [--walks 20]

1. A setting change to the route and plots redrawn on a 1-hour walk (~110,000 records: the
   sample's records repeated), the step signal and heading plots shown: from the call to
   the last repaint, alternating a heading constant (kalman_q_yaw) and a step constant
   (leg_threshold). Goal: median under 100 ms. The baseline in the same process is the
   core's own `process` of the walk at that setting (what a change cost before the
   recompute-only-what-changes path).
2. Dragging the threshold line on that walk with the mouse for three seconds (a move every
   10 ms): route updates a second (goal above 20).
3. A sweep of 50 values over 20 walks in the sweeps panel while a 10 ms QTimer records the
   gaps between its ticks: the largest gap is the longest the window stopped responding
   (goal: none over 50 ms), beside the sweep's own time.

Prints medians and the ratio to each goal.
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def long_log(folder: str, repeats: int) -> str:
    from sims_core.formats.walklog import encode_records
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from window import repeated_sample
    path = os.path.join(folder, "walk.dat")
    with open(path, "wb") as f:
        f.write(encode_records(repeated_sample(repeats)))
    return path


def _show_lab(w, qapp):
    win = w.window
    for key in ("signals", "headings"):
        win.docks[key].show()
    # both plots visible at once: the heading plots beside the signal, not tabbed
    from PySide6.QtCore import Qt
    win.splitDockWidget(win.docks["signals"], win.docks["headings"], Qt.Orientation.Horizontal)
    win.docks["headings"].show()
    w.wait()


class Stalls:
    """The gaps between the ticks of a 10 ms timer: how long the event loop was away."""

    def __init__(self):
        from PySide6.QtCore import QTimer
        self.gaps = []
        self.timer = QTimer()
        self.timer.setInterval(10)
        self.timer.timeout.connect(self._tick)

    def _tick(self):
        now = time.perf_counter()
        self.gaps.append(now - self.last)
        self.last = now

    def start(self):
        self.last = time.perf_counter()
        self.timer.start()

    def stop(self):
        self.timer.stop()
        return max(self.gaps) if self.gaps else float("nan")


def settle(doc) -> None:
    """Run the event loop until no background work is left and what it caused is painted."""
    from PySide6.QtWidgets import QApplication
    idle = 0
    while idle < 3:
        QApplication.processEvents()
        if doc.busy:
            idle = 0
            time.sleep(0.0005)
        else:
            idle += 1


def setting_changes(w, changes: int) -> dict:
    from sims_core.processing.pipeline import process
    doc = w.doc
    got, base = {"heading": [], "steps": []}, {"heading": [], "steps": []}
    for k in range(changes):
        kind = "heading" if k % 2 == 0 else "steps"
        name, value = (("kalman_q_yaw", 100.0 + 10 * k) if kind == "heading"
                       else ("leg_threshold", 100.0 + 2 * k))
        t0 = time.perf_counter()
        # as a widget would: the change, then the event loop until the background work is
        # done and the paints it caused are made
        doc.set_setting(name, value)
        settle(doc)
        got[kind].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        process(doc.walk, doc.settings)
        base[kind].append(time.perf_counter() - t0)
    return {"got": got, "base": base}


def drag(w, seconds: float) -> dict:
    import numpy as np
    from PySide6.QtCore import QEvent, QPointF, Qt
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication
    view = w.window.signals
    doc = w.doc
    vb = view.plot.getPlotItem().vb
    t = float(np.mean(vb.viewRange()[0]))

    def pt(value):
        return QPointF(view.plot.mapFromScene(vb.mapViewToScene(QPointF(t, value))))
    vp = view.plot.viewport()

    def send(kind, p, buttons):
        types = {"press": QEvent.Type.MouseButtonPress, "move": QEvent.Type.MouseMove,
                 "release": QEvent.Type.MouseButtonRelease}
        button = Qt.MouseButton.NoButton if kind == "move" else Qt.MouseButton.LeftButton
        QApplication.sendEvent(vp, QMouseEvent(types[kind], p, vp.mapToGlobal(p), button,
                                               buttons, Qt.KeyboardModifier.NoModifier))
    routes = [0]
    doc.routeChanged.connect(lambda: routes.__setitem__(0, routes[0] + 1))
    start, held = view.line.value(), Qt.MouseButton.LeftButton
    send("move", pt(start), Qt.MouseButton.NoButton)
    send("press", pt(start), held)
    stalls = Stalls()
    stalls.start()
    t0 = time.perf_counter()
    k = 0
    while time.perf_counter() - t0 < seconds:
        k += 1
        value = start + 60 * np.sin(k / 40.0)
        send("move", pt(value), held)
        end = time.perf_counter() + 0.01
        while time.perf_counter() < end:
            QApplication.processEvents()
    took = time.perf_counter() - t0
    send("release", pt(view.line.value()), Qt.MouseButton.NoButton)
    w.wait()
    return {"updates_per_s": routes[0] / took, "moves": k, "sent": view.sent,
            "max_stall_s": stalls.stop()}


def sweep_stall(w, walks: int, values: int, tmp: str) -> dict:
    from PySide6.QtWidgets import QApplication
    from sims_core.resources import resource
    folders = []
    for k in range(walks):
        d = os.path.join(tmp, f"walk{k:02d}")
        shutil.copytree(resource("sample_walk"), d, ignore=shutil.ignore_patterns("photos"))
        folders.append(d)
    panel = w.window.sweeps
    w.doc.set_lab_walks(folders)
    out = {}
    for setting, lo, hi, method in (("leg_threshold", 50.0, 198.0, None),
                                    ("comp_z", 0.0, 0.98, "complementary")):
        step = (hi - lo) / (values - 1)
        panel.set_form(setting, lo, hi, step, None, method)
        w.window.docks["sweeps"].raise_()
        w.wait()
        stalls = Stalls()
        stalls.start()
        t0 = time.perf_counter()
        panel.run()
        while panel.task is not None:
            QApplication.processEvents()
            time.sleep(0.001)
        took = time.perf_counter() - t0
        out[setting] = {"max_stall_s": stalls.stop(), "sweep_s": took,
                        "values": len(panel.result["values"]) if panel.result else 0,
                        "over_50ms": sum(1 for g in stalls.gaps if g > 0.05)}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--records", type=int, default=119_800,
                    help="the long walk's size: the sample's records repeated to about this "
                         "many (119,800, about an hour: the figures of docs/performance.md)")
    ap.add_argument("--changes", type=int, default=12)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--walks", type=int, default=20)
    ap.add_argument("--values", type=int, default=50)
    args = ap.parse_args(argv)
    print(f"machine: {platform.node()} {platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, Qt platform {os.environ['QT_QPA_PLATFORM']}")
    from PySide6.QtWidgets import QApplication
    from app.automation import open_window
    from sims_core.processing.pipeline import warm_up
    warm_up()
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SIMS_PREFS"] = os.path.join(tmp, "p.ini")
        folder = os.path.join(tmp, "hour")
        os.makedirs(folder)
        from window import sample_repeats
        log = long_log(folder, sample_repeats(args.records))
        w = open_window(log, show=True)
        try:
            w.wait()
            _show_lab(w, QApplication.instance())
            n, hours = len(w.doc.walk), w.doc.walk.duration_s / 3600
            r = setting_changes(w, args.changes)
            for kind in ("heading", "steps"):
                g, b = statistics.median(r["got"][kind]), statistics.median(r["base"][kind])
                print(f"{kind} setting change to redrawn route and plots, {hours:.2f}-hour walk "
                      f"({n:,} records): median {g * 1000:.0f} ms over {len(r['got'][kind])} "
                      f"changes (max {max(r['got'][kind]) * 1000:.0f}); the core's whole "
                      f"process {b * 1000:.0f} ms, ratio {g / b:.2f}; goal 100 ms, ratio "
                      f"{g / 0.1:.2f}")
            d = drag(w, args.seconds)
            print(f"dragging the threshold for {args.seconds:.0f} s ({d['moves']} mouse moves):"
                  f" {d['updates_per_s']:.1f} route updates a second ({d['sent']} thresholds "
                  f"sent); goal above 20, ratio {d['updates_per_s'] / 20:.2f}; largest stall "
                  f"{d['max_stall_s'] * 1000:.0f} ms")
            s = sweep_stall(w, args.walks, args.values, tmp)
            for setting, x in s.items():
                print(f"sweep of {setting}, {x['values']} values over {args.walks} walks: "
                      f"{x['sweep_s']:.2f} s; largest event-loop stall "
                      f"{x['max_stall_s'] * 1000:.0f} ms ({x['over_50ms']} over 50 ms); goal "
                      f"50 ms, ratio {x['max_stall_s'] / 0.05:.2f}")
        finally:
            w.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
