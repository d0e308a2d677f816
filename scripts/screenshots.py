"""Real screenshots of the window for the README: `make screenshots`.

Opens the window on the bundled sample walk (offscreen unless a platform is set), does what
a user does — picks a viewpoint, moves the mouse over its composite, filters a category,
turns on borders, opens a photo, lays the route over a plan, switches to the dark palette —
and grabs the window after each step into resources/screenshots/.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

from PySide6.QtCore import Qt

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen:configfile=" + os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tests", "data",
    "offscreen-1920x1080.json"))                  # a desktop's screen (Qt's is 800 x 800)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def plan_image(path: str) -> None:
    """A simple floor plan of the sample's room: walls, a door, the table in the middle."""
    from PIL import Image, ImageDraw
    im = Image.new("RGB", (900, 700), (250, 250, 246))
    d = ImageDraw.Draw(im)
    for x in range(0, 900, 50):
        d.line([(x, 0), (x, 700)], fill=(236, 236, 230))
    for y in range(0, 700, 50):
        d.line([(0, y), (900, y)], fill=(236, 236, 230))
    d.rectangle([60, 60, 840, 640], outline=(60, 60, 60), width=10)
    d.rectangle([380, 600, 520, 650], fill=(250, 250, 246))            # the door
    d.arc([380, 530, 520, 670], 180, 270, fill=(120, 120, 120), width=3)
    d.rectangle([330, 270, 570, 430], fill=(222, 208, 184), outline=(120, 100, 80), width=4)
    d.text((410, 340), "table", fill=(90, 70, 50))
    d.rectangle([70, 200, 110, 500], fill=(200, 200, 215))              # bookcase
    d.text((120, 340), "bookcase", fill=(80, 80, 100))
    d.rectangle([790, 250, 830, 450], fill=(215, 200, 200))             # whiteboard
    d.text((700, 340), "whiteboard", fill=(100, 80, 80))
    im.save(path)


def first_run_shots(out: str) -> list:
    """The window as `sims gui` opens it with no walk (the welcome page); its third choice,
    the Live panel brought forward, with the port help; and the window streaming the sample
    walk from the rig emulator over a pseudo-terminal."""
    import subprocess
    import time
    from PySide6.QtWidgets import QApplication
    from app.automation import open_window
    from app.exports import _save_qimage
    from sims_core.output import Outputs
    from sims_core.resources import resource
    win = open_window(None, show=True)
    mw = win.window
    mw.resize(1500, 900)
    win.wait()
    paths = []

    def shot(name, widget=None):
        paths.append(os.path.join(out, name))
        if widget is None:
            win.grab(paths[-1])
        else:
            _save_qimage(widget.grab().toImage(), Outputs(), paths[-1])

    shot("first-run.png")
    mw.welcome.buttons["live"].click()
    win.wait()
    shot("live-connect.png")
    mw.live_panel.port_help_link.linkActivated.emit("#port-help")
    win.wait()
    shot("port-help.png", mw.live_panel.port_help)
    mw.live_panel.port_help.close()
    rig = subprocess.Popen([sys.executable, "-m", "sims_core.cli.main", "rig", "--pty",
                            os.path.join(resource("sample_walk"), "walk.dat"), "--speed", "10"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        port = rig.stdout.readline().strip()
        with tempfile.TemporaryDirectory() as tmp:
            win.start_live(port, capture=os.path.join(tmp, "live.dat"))
            end = time.monotonic() + 8       # a few laps of the sample walk, then a spot
            while time.monotonic() < end + 10 and (   # with photos for the coverage guide
                    time.monotonic() < end or mw.coverage.coverage is None
                    or len(mw.coverage.coverage.shots) < 2):
                QApplication.processEvents()
                time.sleep(0.02)
            mw.route.fit()
            win.wait()
            shot("live.png")
            win.stop_live()
    finally:
        rig.terminate()
        rig.wait(10)
    win.close()
    return paths


def lab_shots(win, shot) -> None:
    """The lab's part: tuning with the step signal, the heading plots with the reference,
    a sweep over simulated walks, and the replay."""
    import subprocess
    mw = win.window
    win.select_viewpoint(-1)
    # 7: the step detection panel and the step signal with its threshold line
    mw.docks["steps"].raise_()
    mw.docks["signals"].raise_()
    mw.resizeDocks([mw.docks["signals"]], [300], Qt.Orientation.Vertical)
    # (the levels found from the walk: the lines stand at them, the panel says what they are)
    mw.route.fit()
    win.wait()
    shot("tune.png")
    # 8: the heading plots, the hover cursor on the route, and the reference's errors
    mw.docks["headings"].raise_()
    mw.docks["reference"].raise_()
    mw.headings.set_method_shown("toggle", True)
    win.wait()
    win.doc.set_cursor(120.0)
    win.wait()
    shot("headings.png")
    win.doc.set_cursor(None)
    # 9: a sweep of the leg threshold over four simulated walks
    with tempfile.TemporaryDirectory() as tmp:
        walks = []
        for seed in range(1, 5):
            d = os.path.join(tmp, f"walk{seed}")
            subprocess.run([sys.executable, "-m", "sims_core.cli.main", "simulate", d,
                            "--seed", str(seed), "--laps", "2"], check=True,
                           capture_output=True)
            walks.append(d)
        mw.docks["sweeps"].raise_()
        win.run_sweep(walks, "leg_threshold", 40, 240, 10, metric="step_error")
        shot("sweep.png")
    # 10: the replay, half way through the walk
    mw.docks["problems"].raise_()
    mw.resizeDocks([mw.docks["problems"]], [190], Qt.Orientation.Vertical)
    t = win.doc.walk.t_s
    win.replay_to(float(t[0] + (t[-1] - t[0]) * 0.55))
    shot("replay.png")
    mw.replay.stop()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("-o", "--out", default=os.path.join(ROOT, "resources", "screenshots"))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    prefs = tempfile.NamedTemporaryFile(suffix=".ini", delete=False)
    prefs.close()
    os.environ["SIMS_PREFS"] = prefs.name          # the user's own preferences stay untouched
    from app.automation import open_window
    from app.main import quiet_platform_noise
    from sims_core.output import Outputs
    from sims_core.resources import resource
    quiet_platform_noise()
    sample = resource("sample_walk")
    win = open_window(sample, os.path.join(sample, "photos"), show=True)
    mw = win.window
    mw.resize(1500, 900)
    win.wait()
    mw.route.fit()
    shots = []

    def shot(name):
        path = os.path.join(args.out, name)
        win.grab(path)
        shots.append(path)

    # 1: a viewpoint picked, the mouse over its composite: the arrow turns to the spot
    win.select_viewpoint(4)
    c = win.composite_placements()["canvas"]
    win.hover_composite(c["width"] * 0.3, c["height"] * 0.5)
    shot("window.png")
    # 2: only category 2 shown (thesis Figure 61)
    win.leave_composite()
    win.set_category_visible(1, False)
    shot("filtered.png")
    win.set_category_visible(1, True)
    # 3: the two-category viewpoint with borders, category 3 brought forward
    two = [m["viewpoint"] for m in win.markers() if len(m["categories"]) > 1][0]
    mw.composite.border.setChecked(True)
    combo = mw.composite.highlight
    combo.setCurrentIndex(combo.findData(3))
    win.select_viewpoint(two)
    shot("borders.png")
    mw.composite.border.setChecked(False)
    combo.setCurrentIndex(0)
    # 4: a photo at full size with its readings
    win.select_viewpoint(0)
    record = int(mw.composite.strip.item(0).data(0x0100))
    dialog = mw.composite.open_photo(record)
    dialog.resize(1200, 760)
    win.wait()
    path = os.path.join(args.out, "photo.png")
    from app.exports import _save_qimage
    _save_qimage(dialog.grab().toImage(), win.doc.outputs(), path)
    shots.append(path)
    dialog.close()
    # 5: the route on a floor plan (start at the door, the room's long side east-west)
    with tempfile.TemporaryDirectory() as tmp:
        plan = os.path.join(tmp, "plan.png")
        plan_image(plan)
        win.load_plan(plan)
        win.doc.set_plan_alignment((450, 610), (0.0, 0.0), (450, 110), (5.0, 24.0))
        win.doc.set_plan_opacity(0.8)
        win.wait()
        mw.route.vb.autoRange(items=[mw.route.plan_item, mw.route.path], padding=0.02)
        win.select_viewpoint(12)
        shot("floor-plan.png")
        win.doc.remove_plan()
    # 7: the route corrected with three pins where the viewpoints really were (the
    # simulator's truth) and the walk closed; the route as walked faint beneath
    import json
    stops = json.load(open(os.path.join(sample, "truth.json")))["stops"]
    vps = win.doc.processed.route.viewpoints
    for i in (0, len(vps) // 2, len(vps) - 1):
        st = min(stops, key=lambda s: abs((s["begin_s"] + s["end_s"]) / 2 - vps[i].t_s))
        win.pin_viewpoint(i, st["x"], st["y"])
    win.set_closed(True)
    win.suggest_revisits()
    mw.docks["constraints"].raise_()
    win.select_viewpoint(len(vps) // 2)
    mw.route.fit()
    shot("correction.png")
    for _ in range(4):
        win.undo()
    mw.docks["categories"].raise_()
    # 6: the dark palette
    mw.set_dark(True)
    win.select_viewpoint(10)
    shot("dark.png")
    # 6b: the dark palette over the heading plots
    mw.docks["headings"].raise_()
    mw.resizeDocks([mw.docks["headings"]], [420], Qt.Orientation.Vertical)
    win.wait()
    shot("dark-headings.png")
    mw.docks["problems"].raise_()
    mw.set_dark(False)
    # 8: on a 1366 x 768 screen, the inspection record in front
    mw.resize(1366, 740)
    win.wait()
    mw._share_with_route()
    mw._toolbar_rows()
    win.set_record("site", "Block C, 2nd floor")
    win.set_record("inspector", "A. Inspector")
    win.set_record("notes", "Water damage near the stairwell.")
    win.select_viewpoint(6)
    win.set_viewpoint_note(6, "Ceiling stain above the door")
    mw.docks["record"].raise_()
    mw.route.fit()
    shot("small-screen.png")
    mw.docks["categories"].raise_()
    mw.resize(1500, 900)
    win.wait()
    # 9: the library, after importing the sample as the rig's drive (a library of its own)
    import shutil
    with tempfile.TemporaryDirectory() as tmp:
        drive = os.path.join(tmp, "RIGDRIVE")
        os.makedirs(os.path.join(drive, "DCIM"))
        shutil.copy(os.path.join(sample, "walk.dat"), drive)
        shutil.copytree(os.path.join(sample, "photos"), os.path.join(drive, "DCIM", "100SAMSG"))
        os.environ["SIMS_LIBRARY"] = os.path.join(tmp, "library")
        (walk,) = win.import_drive(drive)
        from sims_core import library
        library.set_site(walk, "Block C, 2nd floor")
        dlg = mw.show_library()
        dlg.resize(900, 360)
        win.wait()
        path = os.path.join(args.out, "library.png")
        from app.exports import _save_qimage
        _save_qimage(dlg.grab().toImage(), Outputs(), path)
        shots.append(path)
        dlg.close()
        os.environ.pop("SIMS_LIBRARY")
    lab_shots(win, shot)
    win.close()
    shots += first_run_shots(args.out)
    os.unlink(prefs.name)
    for p in shots:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
