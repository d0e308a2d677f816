"""Hugin export and refinement against the real Hugin tools (cpfind, autooptimiser, nona).

Photos are rendered by the simulator from one spot at known TRUE orientations; the project
gets those orientations plus a few degrees of sensor error, and Hugin must pull them back.
"""
from __future__ import annotations

import glob
import hashlib
import os
import shutil
import stat
import subprocess

import numpy as np
import pytest
from PIL import Image

from sims_core.photos import hugin as H
from sims_core.photos import hugin_refine as R
from sims_core.photos import pto as P
from sims_core.errors import SimsError
from sims_core.sim import SimOptions
from sims_core.sim.common import angle_of_view, body_axes, rng_for
from sims_core.sim.route import CAMERA_HEIGHT, make_route
from sims_core.sim.scene import build_scene, panorama, render_view

pytestmark = pytest.mark.e2e

HUGIN = all(shutil.which(t) for t in ("cpfind", "autooptimiser", "nona"))
needs_hugin = pytest.mark.skipif(not HUGIN, reason="Hugin's command-line tools not installed")

W, HT = 640, 480
HFOV = angle_of_view(6.3)[0]                       # ES15 at no zoom: 51.89°
SEED = 3
#: true (yaw, pitch, roll) of the photos: a row across north and one above it
TRUTH = [(325.0, 2.0, 1.5), (355.0, -1.0, -2.0), (25.0, 3.0, 3.0), (355.0, 30.0, 0.5)]
#: the sensors' error on each (the anchor's too: corrections are relative to it)
SENSOR_ERROR = [(1.5, -1.0, 0.8), (3.0, -2.0, 2.5), (-4.0, 1.5, -2.0), (2.5, 2.0, -3.0)]


@pytest.fixture(scope="module")
def room():
    route = make_route(SimOptions(seed=SEED), rng_for(SEED, "route"))
    scene = build_scene(route, rng_for(SEED, "scene"))
    sub = route.subjects[1]                        # the bookcase spot, facing 355°
    return scene, (sub.anchor[0], sub.anchor[1], CAMERA_HEIGHT)


def _render(scene, origin, folder, orientations, hfov=HFOV, seed=0):
    rng = np.random.default_rng(seed)
    paths = []
    for k, (y, p, r) in enumerate(orientations):
        img = render_view(scene, origin, y, p, r, hfov, W, HT, rng)
        path = os.path.join(folder, f"IMG_{k:02d}.jpg")
        Image.fromarray(img).save(path, "JPEG", quality=92)
        paths.append(path)
    return paths


@pytest.fixture(scope="module")
def photo_set(room, tmp_path_factory):
    scene, origin = room
    d = tmp_path_factory.mktemp("set")
    paths = _render(scene, origin, str(d), TRUTH)
    sensed = [H.PtoImage(p, W, HT, (t[0] + e[0]) % 360, t[1] + e[1], t[2] + e[2], HFOV)
              for p, t, e in zip(paths, TRUTH, SENSOR_ERROR)]
    return d, paths, sensed


def _rotation(yaw, pitch, roll):
    """Columns: forward, left, up (world), from the simulator's own camera frame."""
    f, l, u = body_axes(np.array([yaw]), np.array([pitch]), np.array([roll]))
    return np.stack([f[0], l[0], u[0]], axis=1)


def _angle(ra, rb):
    c = (np.trace(ra.T @ rb) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))))


def _relative_errors(orientations, anchor=0):
    """Angle between each photo's orientation relative to the anchor and the true one."""
    rt0 = _rotation(*TRUTH[anchor])
    r0 = _rotation(*orientations[anchor])
    out = []
    for k, o in enumerate(orientations):
        if k == anchor:
            continue
        true_rel = rt0.T @ _rotation(*TRUTH[k])
        est_rel = r0.T @ _rotation(*o)
        out.append(_angle(true_rel, est_rel))
    return np.array(out)


def _sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


# --- the file -----------------------------------------------------------------------------

def test_written_project_parses_back(photo_set, tmp_path):
    _, paths, sensed = photo_set
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    back = H.read_pto(pto)
    assert len(back) == len(sensed)
    for a, b in zip(back, sensed):
        assert a.path == os.path.abspath(b.path)
        assert (a.width, a.height) == (W, HT)
        assert abs(H.wrap180(a.yaw - b.yaw)) < 1e-5 and 0 <= a.yaw < 360
        assert abs(a.pitch - b.pitch) < 1e-5 and abs(a.roll - b.roll) < 1e-5
        assert abs(a.hfov - HFOV) < 1e-5


def test_file_layout_and_variables(photo_set, tmp_path):
    _, _, sensed = photo_set
    lines = open(H.write_pto(sensed, tmp_path / "set.pto", anchor=1)).read().splitlines()
    kinds = [s.split()[0] for s in lines if s and not s.startswith("#")]
    assert kinds[0] == "p" and kinds[1] == "m"
    i_at = [k for k, s in enumerate(lines) if s.startswith("i ")]
    v_at = [k for k, s in enumerate(lines) if s.startswith("v")]
    assert len(i_at) == 4 and min(v_at) > max(i_at)            # v lines after the i lines
    assert H.read_variables(tmp_path / "set.pto") == {k: {"y", "p", "r"} for k in (0, 2, 3)}
    for s in (lines[k] for k in i_at):
        assert " f0 " in s and f" v{H._num(HFOV)} " in s and ' n"/' in s   # absolute names
    assert "p f2 " in next(s for s in lines if s.startswith("p "))
    fov = H.write_pto(sensed, tmp_path / "fov.pto", optimise_fov=True)
    assert H.read_variables(fov)[2] == {"y", "p", "r", "v"}


def test_set_straddling_north_stays_contiguous(tmp_path):
    ims = [H.PtoImage(f"/photos/{k}.jpg", W, HT, y, 0.0, 0.0, HFOV)
           for k, y in enumerate((340.0, 350.0, 0.0, 10.0, 20.0))]
    pto = H.write_pto(ims, tmp_path / "north.pto")
    text = open(pto).read()
    ys = [float(t[1:]) for s in text.splitlines() if s.startswith("i ")
          for t in s.split() if t.startswith("y")]
    assert ys == pytest.approx([-20, -10, 0, 10, 20], abs=1e-6)   # one run, in order
    p = P._tokens(next(s for s in text.splitlines() if s.startswith("p ")))
    assert float(p["v"]) < 2 * (20 + HFOV / 2) * 1.1             # not a 360° canvas
    assert [round(b.yaw, 6) for b in H.read_pto(pto)] == [340, 350, 0, 10, 20]


def test_rectilinear_and_bad_requests(tmp_path):
    ims = [H.PtoImage("/photos/a.jpg", W, HT, 90.0, 0.0, 0.0, HFOV),
           H.PtoImage("/photos/b.jpg", W, HT, 120.0, 5.0, 0.0, HFOV)]
    pto = H.write_pto(ims, tmp_path / "rect.pto", projection="rectilinear")
    assert open(pto).read().count("p f0 ") == 1
    wide = ims + [H.PtoImage("/photos/c.jpg", W, HT, 250.0, 0.0, 0.0, HFOV)]
    with pytest.raises(SimsError, match="rectilinear"):
        H.write_pto(wide, tmp_path / "wide.pto", projection="rectilinear")
    with pytest.raises(SimsError, match="projection"):
        H.write_pto(ims, tmp_path / "x.pto", projection="fisheye")
    with pytest.raises(SimsError, match="anchor"):
        H.write_pto(ims, tmp_path / "x.pto", anchor=5)
    with pytest.raises(SimsError, match="no images"):
        H.write_pto([], tmp_path / "x.pto")


def test_pixel_directions_follow_the_simulator_camera():
    im = H.PtoImage("x.jpg", W, HT, 355.0, 12.0, 7.0, HFOV)
    r = _rotation(355.0, 12.0, 7.0)
    assert np.allclose(R.pixel_direction(im, W / 2, HT / 2), r[:, 0], atol=1e-9)
    f = (W / 2) / np.tan(np.radians(HFOV) / 2)
    d = r[:, 0] + (W / 2 - 10.5) / f * r[:, 1] + (HT / 2 - 400.5) / f * r[:, 2]
    assert np.allclose(R.pixel_direction(im, 10.5, 400.5), d / np.linalg.norm(d), atol=1e-9)


# --- signs, through Hugin's own remapper --------------------------------------------------

#: nona's canvas for the sign tests: the whole sphere at 4 px/deg, every layer uncropped
FULL_SPHERE = 'p f2 w1440 h720 v360 E0 R0 n"TIFF_m c:NONE r:UNCROPPED"'


def _nona_layers(pto_text, folder, p_line):
    """Remap with nona onto `p_line`'s canvas, uncropped: one RGBA array per image."""
    lines = [p_line if s.startswith("p ") else s for s in pto_text.splitlines()]
    path = os.path.join(folder, "remap.pto")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    subprocess.run(["nona", "-o", os.path.join(folder, "layer"), path], check=True,
                   capture_output=True, timeout=120)
    layers = sorted(glob.glob(os.path.join(folder, "layer*.tif")))
    return [np.asarray(Image.open(p)) for p in layers]


@needs_hugin
def test_yaw_right_pitch_up_on_hugins_canvas(room, tmp_path):
    scene, origin = room
    paths = _render(scene, origin, str(tmp_path), [(0.0, 0.0, 0.0), (20.0, 0.0, 0.0),
                                                   (0.0, 15.0, 0.0)])
    ims = [H.PtoImage(p, W, HT, y, pi, 0.0, HFOV)
           for p, (y, pi) in zip(paths, ((0.0, 0.0), (20.0, 0.0), (0.0, 15.0)))]
    text = open(H.write_pto(ims, tmp_path / "s.pto")).read()
    layers = _nona_layers(text, str(tmp_path), FULL_SPHERE)
    assert len(layers) == 3
    cx, cy = [], []
    for a in layers:
        ys, xs = np.nonzero(a[..., 3] > 0)
        cx.append(xs.mean())
        cy.append(ys.mean())
    assert cx[1] - cx[0] == pytest.approx(20 * 4, abs=3)        # 4 px/deg: 20° to the right
    assert cy[0] - cy[2] == pytest.approx(15 * 4, abs=4)        # 15° up is higher on the canvas
    assert abs(cx[2] - cx[0]) < 2


@needs_hugin
def test_roll_sign_levels_the_photo(room, tmp_path):
    """A photo taken with the camera turned clockwise (roll +12) lands on the scene only when
    the project's r is +12: the same remap with r = -12 (or 0) does not match."""
    scene, origin = room
    yaw, pitch, roll = 350.0, 5.0, 12.0
    (path,) = _render(scene, origin, str(tmp_path), [(yaw, pitch, roll)])
    # the scene's equirectangular view (azimuth 0..360), turned to -180..180 like nona's
    reference = np.roll(panorama(scene, origin, 1440).astype(float), 720, axis=1)
    errors = {}
    for r in (roll, 0.0, -roll):
        sub = tmp_path / f"r{r:+.0f}"
        sub.mkdir()
        text = open(H.write_pto([H.PtoImage(path, W, HT, yaw, pitch, r, HFOV)],
                                sub / "one.pto")).read()
        offset = H.read_yaw_offset(sub / "one.pto")
        assert offset == pytest.approx(yaw)
        (layer,) = _nona_layers(text, str(sub), FULL_SPHERE)
        # the canvas is centred on the offset: turn the reference to match
        ref = np.roll(reference, -int(round(offset * 4)), axis=1)
        mask = layer[..., 3] > 0
        errors[r] = float(np.abs(layer[..., :3].astype(float) - ref)[mask].mean())
    assert errors[roll] < 12                                    # vignette, noise, resampling
    assert errors[-roll] > 2 * errors[roll] and errors[0.0] > 1.5 * errors[roll]


# --- refinement ---------------------------------------------------------------------------

def _absolute_errors(orientations):
    return np.array([_angle(_rotation(*t), _rotation(*o)) for t, o in zip(TRUTH, orientations)])


@needs_hugin
def test_refine_pulls_sensor_placements_towards_the_truth(photo_set, tmp_path):
    d, paths, sensed = photo_set
    hashes = [_sha(p) for p in paths]
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    pto_before = _sha(pto)
    res = R.refine(pto, tmp_path / "work", align="anchor")
    # Hugin accepted the project: control points between every overlapping neighbour pair
    for pair in ((0, 1), (1, 2), (1, 3)):
        assert res.pairs.get(pair, 0) >= 6, res.pairs
    assert res.control_points == sum(res.pairs.values())
    assert res.groups == [[0, 1, 2, 3]] and res.anchors == [0] and res.optimised
    assert any(s.startswith("autooptimiser -n") for s in res.log)
    assert os.path.exists(res.pto)
    # closer to the truth, relative to the anchor
    sensor_err = _relative_errors([(i.yaw, i.pitch, i.roll) for i in sensed])
    refined_err = _relative_errors([(i.yaw, i.pitch, i.roll) for i in res.images])
    assert np.all(refined_err < sensor_err), (sensor_err, refined_err)
    assert refined_err.max() < 0.5 and sensor_err.min() > 2
    assert res.error_after_deg[0] < 0.2 < 2 < res.error_before_deg[0]
    # the anchor held, corrections are the differences
    assert res.corrections[0] == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    for c, a, b in zip(res.corrections, res.images, sensed):
        assert c[0] == pytest.approx(H.wrap180(a.yaw - b.yaw), abs=1e-9)
        assert c[1] == pytest.approx(a.pitch - b.pitch, abs=1e-9)
    # read_pto on the optimised file, with the input's offset, gives the same
    back = H.read_pto(res.pto, yaw_offset=H.read_yaw_offset(pto))
    assert [round(b.yaw, 6) for b in back] == [round(a.yaw, 6) for a in res.images]
    # nothing written to the photos, or to the input project
    assert [_sha(p) for p in paths] == hashes and _sha(pto) == pto_before
    assert sorted(os.listdir(d)) == sorted(os.path.basename(p) for p in paths)


@needs_hugin
def test_refine_aligned_to_all_sensors(photo_set, tmp_path):
    """align="sensors": the group turned as a whole to fit every photo's sensor reading keeps
    Hugin's relative placement and averages the compass errors in its absolute direction."""
    _, _, sensed = photo_set
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    held = R.refine(pto, tmp_path / "held", align="anchor")
    fit = R.refine(pto, tmp_path / "fit")
    rel_held = _relative_errors([(i.yaw, i.pitch, i.roll) for i in held.images])
    rel_fit = _relative_errors([(i.yaw, i.pitch, i.roll) for i in fit.images])
    assert np.allclose(rel_fit, rel_held, atol=0.02)
    assert fit.error_after_deg[0] == pytest.approx(held.error_after_deg[0], abs=0.01)
    sensor_abs = _absolute_errors([(i.yaw, i.pitch, i.roll) for i in sensed])
    fit_abs = _absolute_errors([(i.yaw, i.pitch, i.roll) for i in fit.images])
    held_abs = _absolute_errors([(i.yaw, i.pitch, i.roll) for i in held.images])
    assert fit_abs.mean() < 0.6 * sensor_abs.mean() and fit_abs.mean() < held_abs.mean()
    assert abs(fit.corrections[0][0]) > 0.1                    # the anchor moved too
    back = H.read_pto(fit.pto, yaw_offset=H.read_yaw_offset(pto))
    for a, b in zip(back, fit.images):
        assert (a.yaw, a.pitch, a.roll) == pytest.approx((b.yaw, b.pitch, b.roll), abs=1e-5)
    with pytest.raises(SimsError, match="align"):
        R.refine(pto, tmp_path / "x", align="mean")


def test_rotation_round_trip_and_fit():
    rng = np.random.default_rng(4)
    for _ in range(20):
        y, p, r = rng.uniform(0, 360), rng.uniform(-80, 80), rng.uniform(-60, 60)
        assert np.allclose(R.rotation(y, p, r), _rotation(y, p, r), atol=1e-12)
        back = R.orientation(R.rotation(y, p, r))
        assert (H.wrap180(back[0] - y), back[1], back[2]) == pytest.approx((0, p, r), abs=1e-9)
    truth = [H.PtoImage("a", W, HT, y, p, r, HFOV) for y, p, r in TRUTH]
    q = R.rotation(4.0, 0.0, 0.0) @ R.rotation(0.0, 2.0, 1.0)      # a rigid turn of the group
    turned = [H.PtoImage("a", W, HT, *R.orientation(q @ R.rotation(t.yaw, t.pitch, t.roll)),
                         HFOV) for t in truth]
    assert np.allclose(R.fit_to_sensors(turned, truth) @ q, np.eye(3), atol=1e-9)


@needs_hugin
def test_unlinked_photo_keeps_its_sensor_placement(room, photo_set, tmp_path):
    scene, origin = room
    _, paths, sensed = photo_set
    (far,) = _render(scene, origin, str(tmp_path), [(175.0, 0.0, 0.0)], seed=5)
    ims = sensed[:2] + [H.PtoImage(far, W, HT, 177.0, 1.0, -1.0, HFOV)]
    res = R.refine(H.write_pto(ims, tmp_path / "gap.pto"), tmp_path / "work")
    assert res.groups == [[0, 1], [2]] and res.anchors == [0, 2]
    assert res.corrections[2] == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert (res.images[2].yaw, res.images[2].pitch) == pytest.approx((177.0, 1.0))
    assert all((2 not in pair) for pair in res.pairs)
    assert _relative_errors([(i.yaw, i.pitch, i.roll) for i in res.images[:2]]
                            + [TRUTH[2], TRUTH[3]])[0] < 0.5


@needs_hugin
def test_no_control_points_means_no_optimisation(room, tmp_path):
    scene, origin = room
    paths = _render(scene, origin, str(tmp_path), [(0.0, 0.0, 0.0), (120.0, 0.0, 0.0)])
    ims = [H.PtoImage(p, W, HT, y, 0.0, 0.0, HFOV) for p, y in zip(paths, (0.0, 120.0))]
    res = R.refine(H.write_pto(ims, tmp_path / "apart.pto"), tmp_path / "work")
    assert res.control_points == 0 and not res.optimised
    assert res.groups == [[0], [1]] and res.corrections == [(0.0, 0.0, 0.0)] * 2
    assert not any(s.startswith("autooptimiser") for s in res.log)


# --- failures -----------------------------------------------------------------------------

def _fake_tool(folder, name, body):
    path = os.path.join(folder, name)
    with open(path, "w") as f:
        f.write("#!/bin/sh\n" + body + "\n")
    os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR)
    return path


def test_missing_tools_are_named(photo_set, tmp_path, monkeypatch):
    _, _, sensed = photo_set
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    with pytest.raises(SimsError, match=r"^cpfind not found") as e:
        R.refine(pto, tmp_path / "work")
    assert "\n" not in str(e.value)
    if shutil.which("cpfind", path=os.defpath + ":/usr/bin"):
        only = tmp_path / "only_cpfind"
        only.mkdir()
        os.symlink(shutil.which("cpfind", path=os.defpath + ":/usr/bin"), only / "cpfind")
        monkeypatch.setenv("PATH", str(only))
        with pytest.raises(SimsError, match=r"^autooptimiser not found"):
            R.refine(pto, tmp_path / "work")
    assert not (tmp_path / "work").exists()                  # failed before touching anything


def test_failing_tool_reports_its_last_error_line(photo_set, tmp_path, monkeypatch):
    _, _, sensed = photo_set
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    fake = tmp_path / "bin"
    fake.mkdir()
    _fake_tool(str(fake), "cpfind", 'echo "reading project" >&2\n'
                                    'echo "ERROR: could not load image IMG_00.jpg" >&2\nexit 3')
    _fake_tool(str(fake), "autooptimiser", "exit 0")
    monkeypatch.setenv("PATH", str(fake) + os.pathsep + os.environ.get("PATH", ""))
    with pytest.raises(SimsError) as e:
        R.refine(pto, tmp_path / "work")
    assert str(e.value) == "cpfind failed (exit 3): ERROR: could not load image IMG_00.jpg"


def test_hanging_tool_times_out(photo_set, tmp_path, monkeypatch):
    _, _, sensed = photo_set
    pto = H.write_pto(sensed, tmp_path / "set.pto")
    fake = tmp_path / "bin"
    fake.mkdir()
    _fake_tool(str(fake), "cpfind", "exec sleep 30")
    _fake_tool(str(fake), "autooptimiser", "exit 0")
    monkeypatch.setenv("PATH", str(fake) + os.pathsep + os.environ.get("PATH", ""))
    with pytest.raises(SimsError, match=r"^cpfind timed out after 0.5 s$"):
        R.refine(pto, tmp_path / "work", timeout_cpfind=0.5)


def test_unreadable_project_is_one_line(tmp_path):
    with pytest.raises(SimsError, match="cannot read"):
        H.read_pto(tmp_path / "nope.pto")
    (tmp_path / "junk.pto").write_text("hello\n")
    with pytest.raises(SimsError, match="no image lines"):
        H.read_pto(tmp_path / "junk.pto")


def test_read_pto_resolves_links_and_relative_names(tmp_path):
    (tmp_path / "p.pto").write_text(
        "# hugin project file\n"
        'p f2 w1000 h500 v120 E0 R0 n"TIFF_m c:LZW r:CROP"\nm i0\n'
        'i w640 h480 f0 v51.89 r1.5 p-2 y-10 n"photos/a b.jpg"\n'
        'i w640 h480 f0 v=0 r0 p3 y=0 n"/abs/b.jpg"\n'
        "v y1\nv\n")
    a, b = H.read_pto(tmp_path / "p.pto")
    assert a.path == str(tmp_path / "photos" / "a b.jpg") and b.path == "/abs/b.jpg"
    assert (a.yaw, a.pitch, a.roll, a.hfov) == pytest.approx((350.0, -2.0, 1.5, 51.89))
    assert (b.yaw, b.hfov) == pytest.approx((350.0, 51.89))        # linked to image 0
    assert H.read_pto(tmp_path / "p.pto", yaw_offset=20.0)[0].yaw == pytest.approx(10.0)
    assert H.read_variables(tmp_path / "p.pto") == {1: {"y"}}
