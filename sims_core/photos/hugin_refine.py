"""Refining a Hugin project's sensor placement with Hugin's own tools (thesis §5.6).

`refine` runs `cpfind --prealigned` on a project written by `hugin.write_pto`, keeps the
control points that agree with the sensors, optimises the photos linked by them with
`autooptimiser -n` (the others keep their sensor placement) and reports each photo's
correction. See the `hugin` module docstring for the conventions.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SimsError
from .pto import (PtoImage, _num, _read_lines, read_control_points, read_pto, read_variables,
                  read_yaw_offset, wrap180)

CPFIND_TIMEOUT_S = 600.0
OPTIMISER_TIMEOUT_S = 300.0


@dataclass
class RefineResult:
    """What `refine` found and changed.

    images: the optimised photos (compass yaw in [0, 360)); corrections: per photo, the
    (yaw, pitch, roll) change in degrees, optimised minus sensor; control_points: how many
    refine kept; pairs: {(i, j): count} of control points per image pair; groups: the sets
    of photos linked by control points (each optimised against its own anchor, the others
    left at their sensor placement); anchors: the photo each group was held on.
    """

    images: list
    corrections: list
    control_points: int
    pairs: dict
    groups: list
    anchors: list
    optimised: bool
    pto: str                                   # the project with the final orientations
    control_point_pto: str                     # cpfind's output
    rejected: int = 0                          # control points dropped by the sensor gate
    error_before_deg: tuple = (0.0, 0.0)       # mean, max control point error, sensor placement
    error_after_deg: tuple = (0.0, 0.0)        # the same after optimising
    log: list = field(default_factory=list)    # the commands run


# --- refinement ---------------------------------------------------------------------------

def _run(tool: str, args: list, timeout: float, log: list) -> subprocess.CompletedProcess:
    exe = shutil.which(tool)
    if exe is None:
        raise SimsError(f"{tool} not found on PATH: install Hugin's command-line tools "
                        f"(Debian/Ubuntu: hugin-tools)")
    log.append(" ".join([tool] + [os.fspath(a) for a in args]))
    try:
        p = subprocess.run([exe] + [os.fspath(a) for a in args], capture_output=True,
                           text=True, errors="replace", timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SimsError(f"{tool} timed out after {timeout:g} s") from None
    except OSError as e:
        raise SimsError(f"{tool} could not be started: {e.strerror}") from None
    if p.returncode != 0:
        last = next((s.strip() for s in reversed(p.stderr.splitlines()) if s.strip()),
                    next((s.strip() for s in reversed(p.stdout.splitlines()) if s.strip()),
                         "no message"))
        raise SimsError(f"{tool} failed (exit {p.returncode}): {last}")
    return p


def _axes(yaw: float, pitch: float, roll: float) -> tuple:
    """Forward, left and up unit vectors (x east, y north, z up) of a camera orientation.

    Yaw about the vertical (clockwise from north), then pitch (nose up), then roll about
    the forward axis (right side down): the simulator's camera frame.
    """
    ps, th, ph = (math.radians(a) for a in (yaw, pitch, roll))
    f0, l0 = (math.sin(ps), math.cos(ps), 0.0), (-math.cos(ps), math.sin(ps), 0.0)
    ct, st = math.cos(th), math.sin(th)
    f1 = (f0[0] * ct, f0[1] * ct, st)
    u1 = (-f0[0] * st, -f0[1] * st, ct)
    cr, sr = math.cos(ph), math.sin(ph)
    l2 = tuple(a * cr + b * sr for a, b in zip(l0, u1))
    u2 = tuple(b * cr - a * sr for a, b in zip(l0, u1))
    return f1, l2, u2


def pixel_direction(im: PtoImage, x: float, y: float) -> tuple:
    """World unit direction of pixel (x right, y down, from the top-left corner) of `im`."""
    f, l, u = _axes(im.yaw, im.pitch, im.roll)
    fpx = (im.width / 2) / math.tan(math.radians(im.hfov) / 2)
    a, b = (im.width / 2 - x) / fpx, (im.height / 2 - y) / fpx
    d = tuple(fi + a * li + b * ui for fi, li, ui in zip(f, l, u))
    n = math.sqrt(sum(c * c for c in d))
    return tuple(c / n for c in d)


def angle_between(d1, d2) -> float:
    """Angle in degrees between two unit vectors."""
    dot = max(-1.0, min(1.0, sum(a * b for a, b in zip(d1, d2))))
    return math.degrees(math.acos(dot))


def control_point_error(images, cp) -> float:
    """Angle (degrees) between the two rays of a control point with `images` placed as given."""
    n, m, x, y, xx, yy = cp
    return angle_between(pixel_direction(images[n], x, y), pixel_direction(images[m], xx, yy))


def rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """3 x 3 matrix whose columns are the camera's forward, left and up axes (world)."""
    return np.array(_axes(yaw, pitch, roll)).T


def orientation(r: np.ndarray) -> tuple:
    """(yaw in [0, 360), pitch, roll) of a `rotation` matrix (the inverse of `rotation`)."""
    f, left = r[:, 0], r[:, 1]
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, float(f[2])))))
    yaw = math.degrees(math.atan2(float(f[0]), float(f[1]))) % 360.0
    ps, th = math.radians(yaw), math.radians(pitch)
    l0 = np.array([-math.cos(ps), math.sin(ps), 0.0])
    u1 = np.array([-math.sin(ps) * math.sin(th), -math.cos(ps) * math.sin(th), math.cos(th)])
    roll = math.degrees(math.atan2(float(left @ u1), float(left @ l0)))
    return yaw, pitch, roll


def fit_to_sensors(optimised: list, sensed: list) -> np.ndarray:
    """The world rotation that turns a group of optimised photos as a whole to fit their
    sensor orientations best (least squares over rotations: the orthogonal Procrustes
    solution of sum ||Q R_opt - R_sensor||^2)."""
    m = sum(rotation(s.yaw, s.pitch, s.roll) @ rotation(o.yaw, o.pitch, o.roll).T
            for o, s in zip(optimised, sensed))
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


def _set_orientations(lines: list, images: list, yaw_offset: float) -> list:
    """Project lines with each i line's y, p, r set to `images` (yaw relative to the offset)."""
    out, k = [], 0
    for s in lines:
        if s.startswith("i "):
            im = images[k]
            k += 1
            new = {"y": wrap180(im.yaw - yaw_offset), "p": im.pitch, "r": im.roll}
            cut = s.find(' n"')                  # leave the file name alone
            head, tail = (s, "") if cut < 0 else (s[:cut], s[cut:])
            s = re.sub(r'(?<=\s)([ypr])(-?[\d.eE+-]+)(?=\s|$)',
                       lambda m: m.group(1) + _num(new[m.group(1)]), head) + tail
        out.append(s)
    return out


def _groups(n: int, cps: list) -> list:
    """Images linked by control points (connected components), each sorted, by first index."""
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for c in cps:
        a, b = find(c[0]), find(c[1])
        if a != b:
            parent[max(a, b)] = min(a, b)
    comp = {}
    for k in range(n):
        comp.setdefault(find(k), []).append(k)
    return sorted(comp.values())


def _optimiser_input(lines: list, variables: dict, keep: list) -> list:
    """cpfind's project with its `v` lines replaced by `variables` (after the i lines) and
    only the control points flagged in `keep` (in file order)."""
    body, k = [], 0
    for s in lines:
        if re.fullmatch(r"v(\s.*)?", s):
            continue
        if s.startswith("c "):
            k += 1
            if not keep[k - 1]:
                continue
        body.append(s)
    last_i = max(j for j, s in enumerate(body) if s.startswith("i "))
    vl = [f"v {name}{k}" for k in sorted(variables) for name in sorted(variables[k])] + ["v"]
    return body[:last_i + 1] + ["", "# specify variables that should be optimized"] + vl \
        + body[last_i + 1:]


#: cpfind's RANSAC fits a rotation of cameras with the project's known angles of view (the
#: photos of one composite are taken from one spot), not a free homography: far fewer false
#: matches on repetitive texture (shelves of books, floor tiles)
CPFIND_ARGS = ("--ransacmode=rpy",)
#: control points whose two rays, placed by the sensors, are further apart than this are
#: false matches (the rig's camera compass is off by a few degrees, not tens)
SENSOR_GATE_DEG = 15.0


def refine(pto_in, workdir, cpfind_args: tuple = CPFIND_ARGS,
           gate_deg: float | None = SENSOR_GATE_DEG, align: str = "sensors",
           timeout_cpfind: float = CPFIND_TIMEOUT_S,
           timeout_optimiser: float = OPTIMISER_TIMEOUT_S) -> RefineResult:
    """Control points between overlapping photos, then optimise their orientations.

    Runs `cpfind --prealigned` on `pto_in` (written by `write_pto`) with `cpfind_args`;
    drops control points that disagree with the sensor placement by more than `gate_deg`
    (None: keep all); splits the photos into groups linked by the remaining points; holds one
    photo of each group (the project's anchor where it is in the group, else the group's first
    photo) and the photos with no control points (they keep their sensor placement); then runs
    `autooptimiser -n` on the variables the project lists for the others.

    align: "anchor" keeps Hugin's result, each group held on its anchor's sensor reading;
    "sensors" (default) then turns each group as a whole to fit the sensor readings of all its
    photos (`fit_to_sensors`), so the group's absolute direction averages their compass errors
    instead of inheriting one photo's; the photos' placement relative to each other is Hugin's
    either way. `RefineResult.pto` holds the final orientations. Every file goes into
    `workdir`; `pto_in` and the photos are left untouched. Raises SimsError (one line, naming
    the tool and the last line of its error output) when a tool is missing, fails or times out.
    """
    if align not in ("sensors", "anchor"):
        raise SimsError(f"refine: align must be 'sensors' or 'anchor' (got {align!r})")
    pto_in = os.fspath(pto_in)
    workdir = os.fspath(workdir)
    for tool in ("cpfind", "autooptimiser"):
        if shutil.which(tool) is None:
            raise SimsError(f"{tool} not found on PATH: install Hugin's command-line tools "
                            f"(Debian/Ubuntu: hugin-tools)")
    before = read_pto(pto_in)
    offset = read_yaw_offset(pto_in)
    requested = read_variables(pto_in)
    try:
        os.makedirs(workdir, exist_ok=True)
    except OSError as e:
        raise SimsError(f"{workdir}: cannot create the work folder ({e.strerror})") from None
    log: list = []
    cp_pto = os.path.join(workdir, "control_points.pto")
    _run("cpfind", ["--prealigned", *cpfind_args, "-o", cp_pto, pto_in], timeout_cpfind, log)
    if not os.path.exists(cp_pto):
        raise SimsError(f"cpfind wrote no project ({cp_pto})")
    n = len(before)
    found = read_control_points(cp_pto)
    if any(not (0 <= c[0] < n and 0 <= c[1] < n) for c in found):
        raise SimsError(f"{cp_pto}: a control point names an image that does not exist")
    keep = [gate_deg is None or control_point_error(before, c) <= gate_deg for c in found]
    cps = [c for c, k in zip(found, keep) if k]
    pairs: dict = {}
    for c in cps:
        key = (min(c[0], c[1]), max(c[0], c[1]))
        pairs[key] = pairs.get(key, 0) + 1
    groups = _groups(n, cps)
    position = {"y", "p", "r"}
    variables, anchors = {}, []
    for g in groups:
        if len(g) < 2:
            anchors.append(g[0])
            continue
        held = [k for k in g if not requested.get(k, set()) & position]
        anchor = held[0] if held else g[0]
        anchors.append(anchor)
        for k in g:
            names = set(requested.get(k, set()))
            if k == anchor:
                names -= position
            if names:
                variables[k] = names
    out_pto = os.path.join(workdir, "optimised.pto")
    opt_in = os.path.join(workdir, "optimise.pto")
    with open(opt_in, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(_optimiser_input(_read_lines(cp_pto), variables, keep)) + "\n")
    if not variables:
        shutil.copyfile(opt_in, out_pto)
        after, optimised = before, False
    else:
        _run("autooptimiser", ["-n", "-o", out_pto, opt_in], timeout_optimiser, log)
        if not os.path.exists(out_pto):
            raise SimsError(f"autooptimiser wrote no project ({out_pto})")
        after = read_pto(out_pto, yaw_offset=offset)
        if len(after) != n:
            raise SimsError(f"autooptimiser returned {len(after)} images for {n}")
        optimised = True
        if align == "sensors":
            for g in groups:
                if len(g) < 2:
                    continue
                q = fit_to_sensors([after[k] for k in g], [before[k] for k in g])
                for k in g:
                    a = after[k]
                    y, p_, r = orientation(q @ rotation(a.yaw, a.pitch, a.roll))
                    after[k] = replace(a, yaw=y, pitch=p_, roll=r)
            final = os.path.join(workdir, "aligned.pto")
            with open(final, "w", encoding="utf-8", newline="\n") as f:
                f.write("\n".join(_set_orientations(_read_lines(out_pto), after, offset)) + "\n")
            out_pto = final
    after = [replace(a, path=b.path) for a, b in zip(after, before)]
    corrections = [(wrap180(a.yaw - b.yaw), a.pitch - b.pitch, wrap180(a.roll - b.roll))
                   for a, b in zip(after, before)]
    res_before = [control_point_error(before, c) for c in cps]
    res_after = [control_point_error(after, c) for c in cps]
    return RefineResult(after, corrections, len(cps), pairs, groups, anchors, optimised,
                        out_pto, cp_pto, len(found) - len(cps),
                        _stats(res_before), _stats(res_after), log)


def _stats(values: list) -> tuple:
    return (sum(values) / len(values), max(values)) if values else (0.0, 0.0)
