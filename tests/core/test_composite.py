"""Composites (SPEC §2.5, §4; thesis §5.2.3, §6.4.1, §6.4.2): placement, roll direction,
north wrap, z-order, highlight, borders, decoding scale, damaged photos, integrity.

Ground truth comes from the simulator's ray-cast room: from one camera position the scene
seen along (yaw, pitch) is known for every direction, so a composite can be compared with
the scene itself, pixel by pixel, on the same yaw/pitch grid.
"""
import dataclasses
import hashlib
import json
import math
import os

import numpy as np
import pytest
from PIL import Image, ImageFilter
from scipy.ndimage import binary_erosion

from sims_core.photos import composite as cp
from sims_core.photos.composite import CompositeItem, CompositeOptions
from sims_core.errors import SimsError
from sims_core.sim import route as sim_route, scene as sim_scene
from sims_core.sim.common import rng_for
from sims_core.sim.options import SimOptions

ORIGIN = (0.0, 0.0, 1.45)


def save(path, arr, **kw):
    Image.fromarray(np.asarray(arr, dtype=np.uint8)).save(path, **kw)
    return str(path)


def item(path="x.jpg", record=0, yaw=0.0, pitch=0.0, roll=0.0, hfov=40.0, vfov=30.0,
         range_in=100, focal_mm=6.3, category=1):
    return CompositeItem(str(path), record, yaw, pitch, roll, hfov, vfov, range_in, focal_mm,
                         category)


def textured(w, h, seed=0):
    """A photo-like image: smooth structure plus noise (not flat colour)."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.stack([128 + 60 * np.sin(x / 37 + y / 91), 128 + 50 * np.cos(y / 23),
                    128 + 40 * np.sin((x + y) / 53)], -1) + rng.normal(0, 6, (h, w, 3))
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def room():
    o = SimOptions(seed=5, laps=1)
    route = sim_route.make_route(o, rng_for(5, "route"))
    return sim_scene.build_scene(route, rng_for(5, "scene"))


def view(scn, yaw, pitch, roll, hfov, w, h):
    """The pinhole photo from ORIGIN (no vignette or noise, so overlaps compare cleanly)."""
    d = sim_scene.view_directions(yaw, pitch, roll, hfov, w, h)
    t, surf, u, z = sim_scene.cast(scn, ORIGIN, d)
    col = sim_scene.shade(scn, t, surf, u, z, d).reshape(h, w, 3)
    return np.clip(np.rint(col * 255), 0, 255).astype(np.uint8)


def truth_canvas(scn, lay):
    """The scene on the layout's own grid: pixel (x, y) is the view along
    (yaw_at(x), pitch_at(y)), as `scene.panorama` renders it."""
    az = np.radians(lay.yaw_at(np.arange(lay.width) + 0.5))
    el = np.radians(lay.pitch_at(np.arange(lay.height) + 0.5))
    shape = (lay.height, lay.width)
    ce = np.cos(el)[:, None]
    d = np.stack([np.broadcast_to(np.sin(az)[None, :] * ce, shape),
                  np.broadcast_to(np.cos(az)[None, :] * ce, shape),
                  np.broadcast_to(np.sin(el)[:, None], shape)], axis=-1).reshape(-1, 3)
    t, surf, u, z = sim_scene.cast(scn, ORIGIN, d)
    col = sim_scene.shade(scn, t, surf, u, z, d).reshape(lay.height, lay.width, 3)
    return np.clip(np.rint(col * 255), 0, 255).astype(np.uint8)


def footprint(lay, opts, tmp_path, erode=6):
    """Pixels every photo of the layout covers (eroded away from the edges)."""
    white = save(tmp_path / "white.png", np.full((8, 8, 3), 255))
    masks = []
    for p in lay.placements:
        one = dataclasses.replace(lay, placements=[
            dataclasses.replace(p, item=dataclasses.replace(p.item, path=white))], notes=[])
        masks.append(np.asarray(cp.render(one, opts))[..., 0] > 128)
    return binary_erosion(np.logical_and.reduce(masks), iterations=erode)


def blurred(img):
    return np.asarray(img.filter(ImageFilter.GaussianBlur(2)), dtype=float)


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


# --- layout -------------------------------------------------------------------------------

def test_placements_centre_on_their_angles_at_their_angular_size():
    items = [item(yaw=10, pitch=0, hfov=50, vfov=38), item(record=1, yaw=40, pitch=5),
             item(record=2, yaw=70, pitch=-5, hfov=27.3, vfov=20.7)]
    o = CompositeOptions(canvas_width=2000, margin_deg=2)
    lay = cp.layout(items, o)
    assert lay.yaw_min == pytest.approx(10 - 25 - 2)
    assert lay.yaw_max == pytest.approx(70 + 27.3 / 2 + 2)
    assert lay.pitch_max == pytest.approx(5 + 15 + 2)
    assert lay.width == 2000
    ppd = lay.px_per_deg
    assert ppd == pytest.approx(2000 / (lay.yaw_max - lay.yaw_min))
    assert lay.height == pytest.approx((lay.pitch_max - lay.pitch_min) * ppd)
    assert lay.pitch_min == pytest.approx(-19 - 2, abs=1 / ppd)
    for p in lay.placements:
        it = p.item
        assert p.x + p.width / 2 == pytest.approx(lay.x_at(it.yaw), abs=0.5)
        assert p.y + p.height / 2 == pytest.approx(lay.y_at(it.pitch), abs=0.5)
        assert p.width == round(it.hfov * ppd) and p.height == round(it.vfov * ppd)
    by_yaw = sorted(lay.placements, key=lambda p: p.item.yaw)
    assert [p.x for p in by_yaw] == sorted(p.x for p in by_yaw)          # yaw grows right
    up = next(p for p in lay.placements if p.item.pitch == 5)
    down = next(p for p in lay.placements if p.item.pitch == -5)
    assert lay.y_at(5) < lay.y_at(-5) and up.y < down.y                   # pitch up is up


def test_a_rolled_photo_is_placed_by_its_turned_bounding_box():
    lay = cp.layout([item(yaw=100, hfov=40, vfov=30, roll=30)],
                    CompositeOptions(canvas_width=1000, margin_deg=0))
    p = lay.placements[0]
    r = math.radians(30)
    half_w = 20 * math.cos(r) + 15 * math.sin(r)
    half_h = 20 * math.sin(r) + 15 * math.cos(r)
    assert lay.yaw_max - lay.yaw_min == pytest.approx(2 * half_w)
    assert lay.pitch_max - lay.pitch_min == pytest.approx(2 * half_h, abs=1 / lay.px_per_deg)
    assert p.width == pytest.approx(2 * half_w * lay.px_per_deg, abs=3)
    assert p.height == pytest.approx(2 * half_h * lay.px_per_deg, abs=3)
    assert (p.image_width, p.image_height) == (round(40 * lay.px_per_deg),
                                               round(30 * lay.px_per_deg))


def test_a_positive_roll_turns_the_photo_clockwise_on_the_canvas(tmp_path):
    # a red dot at the photo's top-right corner; roll +30°: turning the photo clockwise
    # (SPEC §2.5) carries the corner from 36.9° above the horizontal to 6.9° above it
    w, h = 400, 300
    a = np.full((h, w, 3), 255, np.uint8)
    a[:20, -20:] = (255, 0, 0)
    path = save(tmp_path / "dot.png", a)
    o = CompositeOptions(canvas_width=1000, background=(0, 0, 0))
    lay = cp.layout([item(path, yaw=100, hfov=40, vfov=30, roll=30)], o)
    img = np.asarray(cp.render(lay, o)).astype(int)
    ys, xs = np.nonzero((img[..., 0] > 200) & (img[..., 1] < 80) & (img[..., 2] < 80))
    p = lay.placements[0]
    dx, dy = xs.mean() + 0.5 - p.cx, ys.mean() + 0.5 - p.cy             # y down
    u = (390 / 400 - 0.5) * p.image_width                                # dot, unturned
    v = (10 / 300 - 0.5) * p.image_height
    r = math.radians(30)
    clockwise = (math.cos(r) * u - math.sin(r) * v, math.sin(r) * u + math.cos(r) * v)
    anticlockwise = (math.cos(r) * u + math.sin(r) * v, -math.sin(r) * u + math.cos(r) * v)
    assert (dx, dy) == pytest.approx(clockwise, abs=2.0)
    assert math.hypot(dx - anticlockwise[0], dy - anticlockwise[1]) > 100
    assert math.degrees(math.atan2(-dy, dx)) == pytest.approx(6.87, abs=0.5)


def test_sets_that_straddle_north_stay_together():
    o = CompositeOptions(canvas_width=1000, margin_deg=1)
    lay = cp.layout([item(yaw=350, hfov=40), item(record=1, yaw=10, hfov=40)], o)
    assert lay.yaw_max - lay.yaw_min == pytest.approx(20 + 40 + 2)    # not 340 + 40
    assert (lay.yaw_min, lay.yaw_max) == pytest.approx((-31, 31))
    a, b = sorted(lay.placements, key=lambda p: p.cx)
    assert (a.item.yaw, b.item.yaw) == (350, 10)                       # 350° left of 10°
    assert b.cx - a.cx == pytest.approx(20 * lay.px_per_deg)
    assert cp.centre_yaw(lay) == pytest.approx(0.0)
    assert lay.x_at(350) == pytest.approx(a.cx) and lay.x_at(-10) == pytest.approx(a.cx)
    assert lay.x_at(370) == pytest.approx(b.cx)
    assert lay.yaw_at(a.cx) == pytest.approx(350) and lay.yaw_at(b.cx) == pytest.approx(10)
    # the same rule keeps a set spanning 300°..40° together and leaves 100°..140° alone
    assert cp.unwrap_yaws([300, 340, 20, 40]).tolist() == [300, 340, 380, 400]
    assert cp.unwrap_yaws([359.5, 0.5]).tolist() == [-0.5, 0.5]
    assert cp.unwrap_yaws([100, 140]).tolist() == [100, 140]


def test_z_order_is_farther_first_by_range_over_magnification():
    items = [item(record=0, range_in=100, focal_mm=6.3),       # 100
             item(record=1, range_in=150, focal_mm=12.6),      # 2× zoom: 75
             item(record=2, range_in=80, focal_mm=None),       # unknown focal: 80
             item(record=3, range_in=200, focal_mm=6.3),       # 200
             item(record=4, range_in=None, focal_mm=6.3)]      # unknown range: farthest
    np.testing.assert_allclose(cp.effective_distances(items), [100, 75, 80, 200, np.inf])
    lay = cp.layout(items, CompositeOptions())
    assert [p.item.record for p in lay.placements] == [4, 3, 0, 2, 1]
    assert [p.z for p in lay.placements] == [0, 1, 2, 3, 4]
    # the thesis's example (§6.4.1): 10 m at 2× counts as 5 m, nearer than 6 m unzoomed
    m = 39.37
    zoomed, near = item(record=7, range_in=10 * m, focal_mm=12.6), item(record=8,
                                                                       range_in=6 * m)
    assert [p.item.record for p in cp.layout([zoomed, near]).placements] == [8, 7]
    # equal distances keep the given order
    assert cp.drawing_order([item(record=0), item(record=1), item(record=2)]) == [0, 1, 2]


def test_the_highlighted_category_is_drawn_last(tmp_path):
    red = save(tmp_path / "red.png", np.full((30, 40, 3), (250, 0, 0)))
    blue = save(tmp_path / "blue.png", np.full((30, 40, 3), (0, 0, 250)))
    items = [item(red, record=0, yaw=0, range_in=50, category=2),     # near: on top...
             item(blue, record=1, yaw=10, range_in=200, category=3)]  # ...unless 3 leads
    plain = CompositeOptions(canvas_width=600)
    lit = CompositeOptions(canvas_width=600, highlight_category=3)
    assert [p.item.record for p in cp.layout(items, plain).placements] == [1, 0]
    lay = cp.layout(items, lit)
    assert [p.item.record for p in lay.placements] == [0, 1]
    mid = int(lay.x_at(5)), int(lay.y_at(0))                           # in the overlap
    assert tuple(cp.render(cp.layout(items, plain), plain).getpixel(mid)) == (250, 0, 0)
    assert tuple(cp.render(lay, lit).getpixel(mid)) == (0, 0, 250)
    more = items + [item(red, record=2, yaw=20, range_in=300, category=3)]
    assert [p.item.record for p in cp.layout(more, lit).placements] == [0, 2, 1]


def test_category_borders_lie_beneath_every_photo(tmp_path):
    grey = save(tmp_path / "grey.png", np.full((30, 40, 3), 120))
    white = save(tmp_path / "white.png", np.full((30, 40, 3), 240))
    far = item(grey, record=0, yaw=0, range_in=200, category=1)       # drawn first
    near = item(white, record=1, yaw=30, range_in=50, category=2)     # its border over far?
    o = CompositeOptions(canvas_width=800, border_px=8, margin_deg=5, background=(0, 0, 0))
    lay = cp.layout([far, near], o)
    img = cp.render(lay, o)
    pf, pn = lay.placements
    assert pn.item is near
    c1, c2 = o.colour(1), o.colour(2)
    # beside each photo: its border, in its category's colour
    assert img.getpixel((pf.x + pf.width // 2, pf.y - 4)) == c1
    assert img.getpixel((pn.x + pn.width // 2, pn.y + pn.height + 3)) == c2
    # the near photo's border band inside the far photo: the far photo shows, not the border
    band = (pn.x - 4, pn.y + pn.height // 2)
    assert pf.x < band[0] < pf.x + pf.width
    assert img.getpixel(band) == (120, 120, 120)
    # without borders the band is the photo too, and off the border it is background
    assert cp.render(lay, CompositeOptions(canvas_width=800, margin_deg=5)).getpixel(
        (pf.x + pf.width // 2, pf.y - 4)) == (0, 0, 0)
    only = CompositeOptions(canvas_width=800, border_px=8, margin_deg=5, highlight_category=2,
                            border_highlight_only=True)
    img2 = cp.render(cp.layout([far, near], only), only)
    assert img2.getpixel((pf.x + pf.width // 2, pf.y - 4)) == (0, 0, 0)
    assert img2.getpixel((pn.x + pn.width // 2, pn.y + pn.height + 3)) == c2


# --- against the scene --------------------------------------------------------------------

@pytest.fixture(scope="module")
def two_views(room, tmp_path_factory):
    """Two overlapping photos from one spot, yaws 12° apart, with rolls of +6° and -4°."""
    d = tmp_path_factory.mktemp("views")
    w, h, hfov = 480, 360, 24.0
    vfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov / 2)) * h / w))
    shots = [(40.0, 2.0, 6.0), (52.0, -1.0, -4.0)]
    items = []
    for k, (yaw, pitch, roll) in enumerate(shots):
        path = save(d / f"v{k}.jpg", view(room, yaw, pitch, roll, hfov, w, h), quality=95)
        items.append(item(path, record=k, yaw=yaw, pitch=pitch, roll=roll, hfov=hfov,
                          vfov=vfov, range_in=100 + k))
    return items


def test_overlapping_photos_agree_where_they_overlap(two_views, tmp_path):
    o = CompositeOptions(canvas_width=1200)

    def overlap_mad(items):
        lay = cp.layout(items, o)
        alone = [blurred(cp.render(dataclasses.replace(lay, placements=[p], notes=[]), o))
                 for p in lay.placements]
        both = footprint(lay, o, tmp_path)
        assert both.sum() > 50_000
        return float(np.abs(alone[0] - alone[1])[both].mean())

    good = overlap_mad(two_views)
    a, b = two_views
    controls = {"yaw +2°": [a, dataclasses.replace(b, yaw=b.yaw + 2)],
                "pitch +2°": [a, dataclasses.replace(b, pitch=b.pitch + 2)],
                "rolls turned the other way": [dataclasses.replace(a, roll=-a.roll),
                                               dataclasses.replace(b, roll=-b.roll)]}
    assert good < 9
    for name, bad in controls.items():
        assert overlap_mad(bad) > 2 * good, name


@pytest.mark.parametrize("canvas_width", [1200, 700])
def test_the_composite_matches_the_scene_on_its_own_grid(room, two_views, tmp_path,
                                                         canvas_width):
    # 1200 px: the 480-px photos are enlarged; 700 px: they are turned straight from the
    # decode (within 4/3 of their 420-px size on the canvas, no resize first)
    o = CompositeOptions(canvas_width=canvas_width)

    def mad(items):
        lay = cp.layout(items, o)
        truth = blurred(Image.fromarray(truth_canvas(room, lay)))
        covered = np.zeros((lay.height, lay.width), bool)
        for p in lay.placements:
            covered |= footprint(dataclasses.replace(lay, placements=[p]), o, tmp_path)
        return float(np.abs(blurred(cp.render(lay, o)) - truth)[covered].mean())

    if canvas_width == 700:
        assert all(p.image_width < 480 <= cp._SLACK * p.image_width
                   for p in cp.layout(two_views, o).placements)
    good = mad(two_views)
    assert good < 8
    flip = lambda **kw: [dataclasses.replace(it, **{k: f(it) for k, f in kw.items()})  # noqa
                         for it in two_views]
    assert mad(flip(roll=lambda it: -it.roll)) > 3 * good      # roll turns the other way
    assert mad(flip(roll=lambda it: 0.0)) > 3 * good           # roll ignored
    assert mad(flip(pitch=lambda it: -it.pitch)) > 3 * good    # pitch sign
    assert mad(flip(yaw=lambda it: it.yaw + 2)) > 3 * good     # yaw off by 2°


def test_a_simulated_walk_composites_its_spot_across_north(tmp_path):
    from sims_core import sim
    sim.simulate(tmp_path / "walk", sim.SimOptions(seed=3, laps=1))
    truth = json.load(open(tmp_path / "walk" / "truth.json"))
    spot2 = [p for p in truth["photos"] if p.get("spot") == 2]
    assert len(spot2) == 2
    items = [item(tmp_path / "walk" / "photos" / p["file"], record=p["record"],
                  yaw=p["true"]["yaw"], pitch=p["true"]["pitch"], roll=p["true"]["roll"],
                  hfov=p["hfov"], vfov=p["vfov"], range_in=p["range_in"],
                  focal_mm=p["focal_mm"], category=p["category"]) for p in spot2]
    yaws = sorted(it.yaw for it in items)
    assert yaws[0] < 10 and yaws[1] > 340                                # across north
    before = [sha(it.path) for it in items]
    out = tmp_path / "c.png"
    res = cp.composite(items, str(out), CompositeOptions(canvas_width=800))
    assert [sha(it.path) for it in items] == before
    span = res["canvas"]["yaw_max"] - res["canvas"]["yaw_min"]
    assert span < 100
    gap = (360 - yaws[1] + yaws[0]) * res["canvas"]["px_per_deg"]
    cxs = sorted(im["centre"][0] for im in res["images"])
    assert cxs[1] - cxs[0] == pytest.approx(gap, abs=1)
    # the zoomed photo (2×, same range) counts as half as far: it comes last, on top
    assert res["images"][-1]["focal_mm"] == pytest.approx(12.6)
    assert Image.open(out).size == (res["canvas"]["width"], res["canvas"]["height"])


# --- decoding -----------------------------------------------------------------------------

def test_draft_mode_decodes_near_the_target_size(tmp_path, monkeypatch):
    path = save(tmp_path / "big.jpg", textured(4000, 3000), quality=90)
    img, decoded = cp.decode_scaled(path, (480, 360))
    assert img.size == (480, 360) and img.mode == "RGB"
    assert decoded == (500, 375)                           # 1/8 DCT scale, not 4000 × 3000
    _, decoded = cp.decode_scaled(path, (1100, 800))
    assert decoded == (2000, 1500)                          # 1/2: the smallest ≥ target
    _, decoded = cp.decode_scaled(path, (480, 360), full_resolution=True)
    assert decoded == (4000, 3000)
    # the renderer decodes through it, at the placement's size
    seen = []
    real = cp.decode_scaled

    def spy(p, size, full=False, slack=1.0):
        out = real(p, size, full, slack)
        seen.append((tuple(size), out[1]))
        return out

    monkeypatch.setattr(cp, "decode_scaled", spy)
    o = CompositeOptions(canvas_width=600, margin_deg=0)
    cp.render(cp.layout([item(path, hfov=52, vfov=39)], o), o)
    (target, decoded), = seen
    assert target == (600, 450)
    assert decoded == (1000, 750)                           # 1/4: 2000 × 1500 not needed
    assert decoded[0] < 2 * target[0]


def test_full_resolution_pastes_the_sharpest_photo_pixel_for_pixel(tmp_path):
    sharp = save(tmp_path / "sharp.jpg", textured(640, 480), quality=95)
    wide = save(tmp_path / "wide.jpg", textured(640, 480, 1), quality=95)
    items = [item(wide, yaw=0, hfov=52, vfov=39, range_in=200),
             item(sharp, record=1, yaw=20, hfov=26, vfov=19.5, range_in=100)]
    o = CompositeOptions(full_resolution=True, canvas_width=100)
    lay = cp.layout(items, o)
    assert lay.px_per_deg == pytest.approx(640 / 26)
    p = lay.placements[1]
    assert (p.image_width, p.image_height) == (640, 480)
    assert lay.width == pytest.approx((lay.yaw_max - lay.yaw_min) * lay.px_per_deg)
    img = np.asarray(cp.render(lay, o)).astype(int)
    src = np.asarray(Image.open(sharp)).astype(int)
    np.testing.assert_array_equal(img[p.y:p.y + p.height, p.x:p.x + p.width], src)


def test_the_compiled_warp_matches_pillow_and_its_python_form(tmp_path, monkeypatch):
    src = textured(120, 90, 3)
    path = save(tmp_path / "t.png", src)
    o = CompositeOptions(canvas_width=400)
    lay = cp.layout([item(path, yaw=0, roll=7.5, hfov=40, vfov=30)], o)
    p = lay.placements[0]
    img, _ = cp.decode_scaled(path, (p.image_width, p.image_height))
    bg = np.zeros((lay.height, lay.width, 3), np.uint8)
    pil = bg.copy()
    with monkeypatch.context() as m:
        m.setattr(cp._jit, "compiled_available", lambda k: False)    # Pillow's path
        cp._paste(pil, img, p, bicubic=False)
    jit = bg.copy()
    cp._paste(jit, img, p, bicubic=False)
    inside = binary_erosion(pil.any(axis=2), iterations=2)
    assert inside.sum() > 0.8 * p.image_width * p.image_height
    assert np.abs(pil.astype(int) - jit.astype(int))[inside].max() <= 1
    if cp._jit.HAVE_JIT:
        from sims_core import _jit
        assert _jit.activate() and not isinstance(cp._warp_bilinear, _jit.Kernel)
        py = bg.copy()
        a, b, c, d, e, f = cp._photo_coeffs(p)
        small = np.asarray(img)[:40, :50].copy()
        cp._warp_bilinear.py_func(py, small, a, b, c, d, e, f, p.x, p.y, p.x + 60, p.y + 50)
        nb = bg.copy()
        cp._warp_bilinear(nb, small, a, b, c, d, e, f, p.x, p.y, p.x + 60, p.y + 50)
        np.testing.assert_array_equal(py, nb)


# --- damage, integrity, output ------------------------------------------------------------

def test_unreadable_photos_are_skipped_with_a_note_naming_them(tmp_path):
    good = save(tmp_path / "SAM_0001.JPG", textured(320, 240), quality=90)
    whole = open(good, "rb").read()
    (tmp_path / "SAM_0002.JPG").write_bytes(whole[:len(whole) * 2 // 5])     # truncated
    (tmp_path / "SAM_0003.JPG").write_text("not a photo\n")
    items = [item(good, record=1, yaw=0, range_in=100, category=1),
             item(tmp_path / "SAM_0002.JPG", record=2, yaw=30, range_in=90, category=2),
             item(tmp_path / "SAM_0003.JPG", record=3, yaw=60, range_in=80, category=3),
             item(tmp_path / "SAM_0004.JPG", record=4, yaw=90, range_in=70, category=4),
             item(tmp_path / "SAM_0005.JPG", record=5, yaw=120, hfov=None)]
    o = CompositeOptions(canvas_width=900, border_px=6)
    res = cp.composite(items, str(tmp_path / "out.png"), o)
    notes = " | ".join(res["notes"])
    for name in ("SAM_0002.JPG", "SAM_0003.JPG", "SAM_0004.JPG", "SAM_0005.JPG"):
        assert name in notes
    assert "truncated" in notes and "hfov" in notes
    assert [im["file"] for im in res["images"]] == ["SAM_0001.JPG"]
    assert res["images"][0]["z"] == 0
    img = Image.open(tmp_path / "out.png").convert("RGB")
    lay = cp.layout(items, o)
    bad = next(p for p in lay.placements if p.item.record == 2)
    assert img.getpixel((int(bad.cx), int(bad.cy))) == (0, 0, 0)        # nor its border
    assert img.getpixel((int(bad.cx), bad.y - 3)) == (0, 0, 0)
    okp = next(p for p in lay.placements if p.item.record == 1)
    assert np.asarray(img)[okp.y + 5:okp.y + okp.height - 5,
                           okp.x + 5:okp.x + okp.width - 5].std() > 10
    with pytest.raises(SimsError, match="none of the photos"):
        cp.composite(items[1:4], str(tmp_path / "none.png"), o)


def test_the_composite_file_and_its_placements_json(two_views, tmp_path):
    before = {it.path: (sha(it.path), os.stat(it.path).st_mtime_ns) for it in two_views}
    out = tmp_path / "vp0.png"
    res = cp.composite(two_views, str(out), CompositeOptions(canvas_width=900))
    after = {it.path: (sha(it.path), os.stat(it.path).st_mtime_ns) for it in two_views}
    assert after == before                                      # originals untouched
    saved = json.load(open(tmp_path / "vp0.json"))
    assert saved == json.loads(json.dumps(res))
    assert set(saved["canvas"]) >= {"width", "height", "yaw_min", "yaw_max", "pitch_min",
                                    "pitch_max"}
    keys = {"file", "record", "yaw", "pitch", "roll", "hfov", "vfov", "x", "y", "width",
            "height", "z"}
    assert all(keys <= set(im) for im in saved["images"])
    assert [im["z"] for im in saved["images"]] == [0, 1]
    assert [im["record"] for im in saved["images"]] == [1, 0]    # farther (101 in) first
    assert [im["file"] for im in saved["images"]] == ["v1.jpg", "v0.jpg"]
    png = Image.open(out)
    assert png.mode == "RGB" and saved["canvas"]["width"] == 900
    assert png.size == (saved["canvas"]["width"], saved["canvas"]["height"])
    with pytest.raises(SimsError, match="is the input itself"):
        cp.composite(two_views, two_views[0].path, CompositeOptions())
    assert after == {it.path: (sha(it.path), os.stat(it.path).st_mtime_ns)
                     for it in two_views}


def test_empty_and_unplaceable_sets_are_refused(tmp_path):
    with pytest.raises(SimsError, match="empty"):
        cp.composite([], str(tmp_path / "x.png"))
    with pytest.raises(SimsError, match="no photo can be placed"):
        cp.layout([item(hfov=None), item(vfov=None)])
    lay = cp.layout([item(hfov=None, path="a.jpg"), item(record=3, path="b.jpg")])
    assert len(lay.placements) == 1 and "a.jpg" in lay.notes[0]
    for bad in (dict(highlight_category=5), dict(border_px=-1), dict(canvas_width=0),
                dict(background=(0, 0, 300)), dict(category_colours={1: "red"})):
        with pytest.raises(SimsError):
            cp.layout([item()], CompositeOptions(**bad))


# --- direction ----------------------------------------------------------------------------

def test_x_and_yaw_round_trip_and_the_direction_arrow():
    lay = cp.layout([item(yaw=350, hfov=40), item(yaw=30, hfov=40)],
                    CompositeOptions(canvas_width=1500))
    xs = np.linspace(0, lay.width, 37)
    np.testing.assert_allclose(lay.x_at(lay.yaw_at(xs)), xs, atol=1e-9)
    yaws = lay.yaw_at(xs)
    assert ((yaws >= 0) & (yaws < 360)).all()
    for yaw in (335.0, 350.0, 0.0, 10.0, 45.0):
        assert lay.yaw_at(lay.x_at(yaw)) == pytest.approx(yaw)
        assert cp.direction_at(lay, lay.x_at(yaw)) == pytest.approx(yaw)
    ys = np.linspace(0, lay.height, 11)
    np.testing.assert_allclose(lay.y_at(lay.pitch_at(ys)), ys, atol=1e-9)
    # the thesis's example (§6.4.2.4): a composite over -10..+20° points the arrow at +5°
    lay = cp.layout([item(yaw=5, hfov=30)], CompositeOptions(margin_deg=0))
    assert (lay.yaw_min, lay.yaw_max) == pytest.approx((-10, 20))
    assert cp.centre_yaw(lay) == pytest.approx(5)
    assert cp.direction_at(lay, 0) == pytest.approx(350)
    assert cp.direction_at(lay, lay.width) == pytest.approx(20)
    assert cp.direction_at(lay, lay.width / 2) == pytest.approx(cp.centre_yaw(lay))


def test_progress_and_cancel(two_views):
    calls = []
    o = CompositeOptions(canvas_width=400)
    lay = cp.layout(two_views, o)
    cp.render(lay, o, progress=lambda i, n, name: calls.append((i, n, name)))
    assert calls == [(1, 2, "v1.jpg"), (2, 2, "v0.jpg")]
    with pytest.raises(cp.CompositeCancelled):
        cp.render(lay, o, cancel=lambda: True)
