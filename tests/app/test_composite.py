"""The composite viewer: the direction arrow under the mouse, borders, highlight, photos."""
import math
import os

import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtWidgets import QApplication


def _drawn_bearing(w):
    """The bearing of the arrow as drawn on the route (device pixels, y down)."""
    route = w.window.route
    x0, y0, x1, y1 = route.arrow.device_segment(route.vb.childGroup.sceneTransform())
    return math.degrees(math.atan2(x1 - x0, -(y1 - y0))) % 360


def _canvas_x_for(canvas, yaw):
    """Canvas x of a yaw (any turn), from the placements' canvas alone."""
    ppd = canvas["width"] / (canvas["yaw_max"] - canvas["yaw_min"])
    mid = (canvas["yaw_min"] + canvas["yaw_max"]) / 2
    y = mid + ((yaw - mid + 180) % 360 - 180)
    return (y - canvas["yaw_min"]) * ppd


def test_the_arrow_follows_the_mouse_over_the_composite_across_north(win, qtbot):
    win.select_viewpoint(0)
    canvas = win.composite_placements()["canvas"]
    assert canvas["yaw_min"] < 360 < canvas["yaw_max"] or canvas["yaw_min"] < 0 < canvas["yaw_max"]
    view = win.window.composite.view
    ppd = canvas["width"] / (canvas["yaw_max"] - canvas["yaw_min"])
    seen = []
    for yaw in (330, 355, 5, 20):
        x = _canvas_x_for(canvas, yaw)
        pos = view.mapFromScene(QPointF(x, canvas["height"] / 2))
        qtbot.mouseMove(view.viewport(), pos)
        win.wait()
        under = view.mapToScene(pos).x()            # the canvas x the event landed on
        expect = (canvas["yaw_min"] + under / ppd) % 360
        assert win.arrow_bearing() == pytest.approx(expect, abs=1e-6)
        assert win.arrow_bearing() == pytest.approx(yaw, abs=1.5 / (ppd * view.transform().m11()) + 0.5)
        assert _drawn_bearing(win) == pytest.approx(expect, abs=1e-6)
        seen.append(win.arrow_bearing())
    assert all(0 <= b < 360 for b in seen)
    assert seen[2] < 10 and seen[1] > 350          # wrapped at north, not 365°
    # the yaw is shown on the composite too
    assert view.cursor_line.isVisible() and "°" in view.cursor_text.text()
    # leaving the composite puts the arrow back on its horizontal middle
    QApplication.sendEvent(view, QEvent(QEvent.Type.Leave))
    win.wait()
    mid = ((canvas["yaw_min"] + canvas["yaw_max"]) / 2) % 360
    assert win.arrow_bearing() == pytest.approx(mid, abs=1e-6)
    assert _drawn_bearing(win) == pytest.approx(mid, abs=1e-6)


def test_hover_composite_call_matches_the_mouse(win):
    win.select_viewpoint(3)
    c = win.composite_placements()["canvas"]
    ppd = c["width"] / (c["yaw_max"] - c["yaw_min"])
    win.hover_composite(c["width"] * 0.25, c["height"] / 2)
    b = win.arrow_bearing()
    assert b == pytest.approx((c["yaw_min"] + c["width"] * 0.25 / ppd) % 360, abs=2 / ppd)


def test_borders_and_highlight_change_the_composite(win, qtbot):
    i = [m["viewpoint"] for m in win.markers() if m["categories"] == [2, 3]][0]
    win.select_viewpoint(i)
    plain = win.window.composite.view.pixmap.pixmap().toImage()
    order = [im["category"] for im in win.composite_placements()["images"]]
    qtbot.mouseClick(win.window.composite.border, Qt.MouseButton.LeftButton)
    win.wait()
    bordered = win.window.composite.view.pixmap.pixmap().toImage()
    assert bordered.size() == plain.size() and bordered != plain
    combo = win.window.composite.highlight
    combo.setCurrentIndex(combo.findData(3))
    win.wait()
    images = win.composite_placements()["images"]
    assert images[-1]["category"] == 3                    # drawn last, on top
    combo.setCurrentIndex(combo.findData(2))
    win.wait()
    assert win.composite_placements()["images"][-1]["category"] == 2
    assert sorted(order) == [2, 3]


def test_the_photo_strip_and_the_full_size_photo(win, qtbot):
    win.select_viewpoint(0)
    strip = win.window.composite.strip
    assert strip.count() == 2
    assert not strip.item(0).icon().isNull()          # the thumbnail arrived
    rect = strip.visualItemRect(strip.item(1))
    qtbot.mouseClick(strip.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    qtbot.mouseDClick(strip.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    win.wait()
    dialog = win.window.composite.dialogs[-1]
    record = int(strip.item(1).data(Qt.ItemDataRole.UserRole))
    rd = win.doc.reading(record)
    assert dialog.readings["Yaw (heading)"].startswith(f"{rd['yaw']:.1f}°")
    assert dialog.readings["Record"] == str(record)
    assert dialog.readings["File"].endswith(strip.item(1).text())
    assert "mm" in dialog.readings["Focal length"]
    pm = dialog.view.pixmap()
    assert pm is not None and not pm.isNull() and pm.width() > 100
    dialog.close()


def test_double_clicking_the_composite_opens_the_photo_on_top(win, qtbot):
    win.select_viewpoint(0)
    view = win.window.composite.view
    top = view.drawn[-1]
    pos = view.mapFromScene(QPointF(top.cx, top.cy))
    qtbot.mouseDClick(view.viewport(), Qt.MouseButton.LeftButton, pos=pos)
    win.wait()
    dialog = win.window.composite.dialogs[-1]
    assert dialog.readings["Record"] == str(top.item.record)
    dialog.close()



def _vp_with_photos(doc, n=2):
    return [i for i in range(len(doc.processed.route.viewpoints))
            if sum(ph is not None for _, ph in doc.viewpoint_photos(i)) >= n][0]


def test_the_strip_takes_its_thumbnails_from_the_composites_own_decode(win, monkeypatch):
    from app.document.model import Document
    jobs = []
    real = Document.thumbnails
    monkeypatch.setattr(Document, "thumbnails",
                        lambda self, *a: jobs.append(a) or real(self, *a))
    i = _vp_with_photos(win.doc)
    win.select_viewpoint(i)
    strip = win.window.composite.strip
    assert strip.count() == len(win.doc.viewpoint_photos(i))
    for k, (_, ph) in enumerate(win.doc.viewpoint_photos(i)):
        size = strip.item(k).icon().availableSizes()[0]
        fit = min(120 / ph.width, 90 / ph.height)              # the photo's own shape
        assert (size.width(), size.height()) == (round(ph.width * fit), round(ph.height * fit))
    assert jobs == []                                            # no second decode


def test_a_photo_the_composite_cannot_read_leaves_its_strip_slot_empty(tmp_path, qtbot):
    import shutil
    from app.automation import open_window
    from tests.conftest import SAMPLE
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"), show=True)
    try:
        i = _vp_with_photos(w.doc)
        photos = w.doc.viewpoint_photos(i)
        broken = photos[0][1].path
        data = open(broken, "rb").read()
        with open(broken, "wb") as f:
            f.write(data[: len(data) // 3])                      # cut short after opening
        w.select_viewpoint(i)
        strip = w.window.composite.strip
        icons = [not strip.item(k).icon().isNull() for k in range(strip.count())]
        assert icons == [False] + [ph is not None for _, ph in photos[1:]]
        notes = w.composite_placements()["notes"]
        assert any(os.path.basename(broken) in n and "cannot read" in n for n in notes)
    finally:
        w.close()


def _qimage_rgb(q):
    import numpy as np
    from PySide6.QtGui import QImage
    q = q.convertToFormat(QImage.Format.Format_RGB888)
    b = np.frombuffer(q.constBits(), np.uint8, q.sizeInBytes())
    return b.reshape(q.height(), q.bytesPerLine())[:, :3 * q.width()].reshape(
        q.height(), q.width(), 3).astype(float)


def test_a_turned_photos_thumbnail_is_upright_in_its_own_shape_by_either_route(tmp_path, qtbot):
    """A camera held upright writes landscape pixels with EXIF Orientation 6: its strip
    thumbnail is the photo as shown (portrait), whether it came from the composite's
    decode or from the strip's own."""
    import shutil
    import numpy as np
    import piexif
    from PIL import Image, ImageOps
    from app.automation import open_window
    from app.document import images
    from tests.conftest import SAMPLE
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"), show=True)
    i = _vp_with_photos(w.doc)
    path = w.doc.viewpoint_photos(i)[0][1].path
    w.close()
    exif = piexif.load(path)
    exif["0th"][piexif.ImageIFD.Orientation] = 6
    piexif.insert(piexif.dump(exif), path)
    with Image.open(path) as im:
        want = ImageOps.exif_transpose(im).convert("RGB")
    assert want.height > want.width
    w = open_window(str(walk), photos=str(walk / "photos"), show=True)
    try:
        w.select_viewpoint(i)
        icon = w.window.composite.strip.item(0).icon()
        size = icon.availableSizes()[0]
        fit = min(120 / want.width, 90 / want.height)
        assert (size.width(), size.height()) == (round(want.width * fit),
                                                 round(want.height * fit))
        got = _qimage_rgb(icon.pixmap(size).toImage())
        ref = np.asarray(want.resize((size.width(), size.height())), float)
        assert np.abs(got - ref).mean() < 12             # the same picture, upright

        class Job:
            def check(self):
                pass
        own = images.thumbnails_job(Job(), [path], (120, 90))[0]
        assert (own.width(), own.height()) == (size.width(), size.height())
        assert np.abs(_qimage_rgb(own) - ref).mean() < 12
    finally:
        w.close()


def test_a_viewpoint_of_a_walk_opened_without_photos_lists_its_snapshots(tmp_path, qtbot):
    """With no photo folder there is no match: selecting a viewpoint lists its snapshots
    as photo-less entries, with nothing raised in the panels' slots."""
    import shutil
    from app.automation import open_window
    from tests.conftest import SAMPLE
    log = tmp_path / "walk.dat"
    shutil.copy(os.path.join(SAMPLE, "walk.dat"), log)
    w = open_window(str(log), show=True)
    try:
        assert w.doc.match is None
        w.select_viewpoint(1)
        photos = w.doc.viewpoint_photos(1)
        assert photos and all(ph is None for _, ph in photos)
        assert w.window.composite.strip.count() == len(photos)
    finally:
        w.close()


@pytest.fixture
def big_photo_walk(tmp_path):
    """The sample walk with one photo of a viewpoint made 2560 × 1920 (its EXIF kept): (the
    walk folder, that viewpoint)."""
    import shutil
    import piexif
    from PIL import Image
    from app.automation import open_window
    from tests.conftest import SAMPLE
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"))
    i = _vp_with_photos(w.doc, 1)
    path = [ph for _, ph in w.doc.viewpoint_photos(i) if ph is not None][0].path
    w.close()
    exif = piexif.load(path)
    with Image.open(path) as im:
        big = im.convert("RGB").resize((2560, 1920), Image.Resampling.BICUBIC)
    exif["Exif"][piexif.ExifIFD.PixelXDimension] = 2560
    exif["Exif"][piexif.ExifIFD.PixelYDimension] = 1920
    exif.pop("thumbnail", None)
    exif["1st"] = {}
    big.save(path, quality=90, exif=piexif.dump(exif))
    return walk, i


def _photo_dialog(w, qtbot, i=None):
    i = _vp_with_photos(w.doc, 1) if i is None else i
    rec, ph = [x for x in w.doc.viewpoint_photos(i) if x[1] is not None][0]
    d = w.window.composite.open_photo(rec)
    qtbot.waitUntil(lambda: d.full_size is not None, timeout=10000)
    w.wait()
    return d, ph


def _visible_scene_rect(view):
    return view.mapToScene(view.viewport().rect()).boundingRect()


def test_the_photo_opens_fitted_and_zooms_to_one_to_one_at_full_resolution(big_photo_walk,
                                                                            qtbot):
    """An inspector checks a detail at the photo's own pixels: fitted first (all of it in
    view), 1:1 on a key, which decodes the photo again at full resolution."""
    from app.automation import open_window
    walk, i = big_photo_walk
    win = open_window(str(walk), photos=str(walk / "photos"), show=True)
    d, ph = _photo_dialog(win, qtbot, i)
    try:
        view = d.view
        assert d.full_size == (ph.width, ph.height)
        assert view.fitting and view.zoom() < 1
        shown = _visible_scene_rect(view)
        assert shown.width() >= ph.width - 1 and shown.height() >= ph.height - 1
        assert "(fitted)" in d.status.text()
        view.setFocus()
        qtbot.keyClick(view, Qt.Key.Key_1)
        assert view.zoom() == pytest.approx(1.0) and not view.fitting
        qtbot.waitUntil(view.has_full_resolution, timeout=10000)
        assert view.pixmap().width() == ph.width
        assert view.item.sceneBoundingRect().width() == pytest.approx(ph.width)
        vp = view.viewport().rect()                      # one photo pixel per screen pixel
        assert _visible_scene_rect(view).width() == pytest.approx(vp.width(), abs=2)
        assert "(1:1)" in d.status.text() and "loading" not in d.status.text()
        qtbot.keyClick(view, Qt.Key.Key_F)
        assert view.fitting
    finally:
        d.close()
        win.close()


def test_the_wheel_zooms_about_the_point_under_the_mouse(big_photo_walk, qtbot):
    from PySide6.QtCore import QPoint
    from PySide6.QtGui import QWheelEvent
    from app.automation import open_window
    walk, i = big_photo_walk
    win = open_window(str(walk), photos=str(walk / "photos"), show=True)
    d, ph = _photo_dialog(win, qtbot, i)
    try:
        view = d.view
        at = QPoint(view.viewport().width() // 3, view.viewport().height() // 3)
        before = view.mapToScene(at)
        z0 = view.zoom()
        for _ in range(3):
            ev = QWheelEvent(QPointF(at), QPointF(view.viewport().mapToGlobal(at)), QPoint(0, 0),
                             QPoint(0, 120), Qt.MouseButton.NoButton,
                             Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
            QApplication.sendEvent(view.viewport(), ev)
        assert view.zoom() == pytest.approx(z0 * 1.25 ** 3, rel=1e-6)
        after = view.mapToScene(at)
        assert abs(after.x() - before.x()) < 2 / view.zoom() + 1
        assert abs(after.y() - before.y()) < 2 / view.zoom() + 1
        # zoomed out as far as it goes, it stops at half the fitted size
        for _ in range(30):
            view.zoom_by(-1)
        assert view.zoom() == pytest.approx(min(view.fit_zoom(), 1) / 2)
        # a double-click when fitted goes to 1:1 at the point clicked, and back
        view.fit()
        centre = view.viewport().rect().center()
        target = view.mapToScene(centre)
        qtbot.mouseDClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
        assert view.zoom() == pytest.approx(1.0)
        got = view.mapToScene(centre)
        assert abs(got.x() - target.x()) < 3 and abs(got.y() - target.y()) < 3
        qtbot.mouseDClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
        assert view.fitting
    finally:
        d.close()
        win.close()


def test_a_photo_smaller_than_the_window_is_shown_at_one_to_one(win, qtbot):
    d, ph = _photo_dialog(win, qtbot)
    try:
        assert ph.width < d.view.viewport().width()
        assert d.view.fitting and d.view.zoom() == pytest.approx(1.0)
        assert d.view.has_full_resolution()
    finally:
        d.close()


def test_a_turned_photo_is_shown_upright_in_the_photo_dialog(tmp_path, qtbot):
    """Orientation 6 (camera held upright, landscape pixels stored): the dialog shows the
    photo as the camera meant it, at either decode."""
    import shutil
    import numpy as np
    import piexif
    from PIL import Image, ImageOps
    from app.automation import open_window
    from tests.conftest import SAMPLE
    walk = tmp_path / "walk"
    shutil.copytree(SAMPLE, walk)
    w = open_window(str(walk), photos=str(walk / "photos"), show=True)
    i = _vp_with_photos(w.doc, 1)
    rec, ph = [x for x in w.doc.viewpoint_photos(i) if x[1] is not None][0]
    w.close()
    exif = piexif.load(ph.path)
    exif["0th"][piexif.ImageIFD.Orientation] = 6
    piexif.insert(piexif.dump(exif), ph.path)
    with Image.open(ph.path) as im:
        want = ImageOps.exif_transpose(im).convert("RGB")
    w = open_window(str(walk), photos=str(walk / "photos"), show=True)
    try:
        d, ph = _photo_dialog(w, qtbot, i)
        assert d.full_size == want.size and want.height > want.width
        for full in (False, True):
            if full:
                d.view.actual_pixels()
                qtbot.waitUntil(d.view.has_full_resolution, timeout=10000)
            q = d.view.pixmap().toImage()
            assert q.height() > q.width()
            got = _qimage_rgb(q)
            ref = np.asarray(want.resize((q.width(), q.height()))).astype(float)
            assert np.abs(got - ref).mean() < 12
        d.close()
    finally:
        w.close()


def test_a_full_resolution_decode_that_fails_says_so_in_the_dialog(big_photo_walk, qtbot,
                                                                   monkeypatch):
    from app.automation import open_window
    from app.document import images
    from sims_core.errors import SimsError
    walk, i = big_photo_walk
    win = open_window(str(walk), photos=str(walk / "photos"), show=True)
    real = images.photo_job

    def job(j, path, max_side):
        if max_side <= 0:
            raise SimsError(f"{path}: cannot show it (not enough memory)")
        return real(j, path, max_side)
    monkeypatch.setattr(images, "photo_job", job)
    d, ph = _photo_dialog(win, qtbot, i)
    try:
        before = list(win.window.messages)
        d.view.actual_pixels()
        qtbot.waitUntil(lambda: "no full resolution" in d.status.text(), timeout=30000)
        assert "not enough memory" in d.status.text()
        assert win.window.messages == before            # the dialog's, not a message box
        assert not d.view.pixmap().isNull()             # the screen-size decode stays
        d.view.zoom_by(2)                               # not asked again and again
        win.wait()
        assert "no full resolution" in d.status.text()
    finally:
        d.close()
        win.close()


def test_closing_the_photo_dialog_cancels_its_decode(win, qtbot, monkeypatch):
    import threading
    from app.document import images
    started, release = threading.Event(), threading.Event()
    seen = []

    def job(j, path, max_side):
        started.set()
        release.wait(5)
        seen.append(j.cancelled())
        j.check()
        raise AssertionError("not cancelled")
    monkeypatch.setattr(images, "photo_job", job)
    i = _vp_with_photos(win.doc, 1)
    rec = [r for r, ph in win.doc.viewpoint_photos(i) if ph is not None][0]
    d = win.window.composite.open_photo(rec)
    assert started.wait(5)
    d.close()
    release.set()
    qtbot.waitUntil(lambda: not win.doc.busy, timeout=30000)
    assert seen == [True] and win.doc.last_error is None


def test_a_photo_already_at_full_size_is_not_decoded_again_when_zoomed(win, qtbot,
                                                                       monkeypatch):
    d, ph = _photo_dialog(win, qtbot)
    try:
        asked = []
        real = win.doc.photo_image
        monkeypatch.setattr(win.doc, "photo_image", lambda *a, **k: (asked.append(a),
                                                                     real(*a, **k))[1])
        d.view.zoom_by(4)
        win.wait()
        assert d.view.zoom() > 2 and asked == []
    finally:
        d.close()
