"""Correcting a dead-reckoned route with what the inspector knows (docs/route-correction.md).

The inspector's constraints: a viewpoint *pinned* where it really is (metres), the walk
*closed* (it ends where it began), two viewpoints at the *same place*. The route is solved
again from its steps and those constraints as a linear least squares over the positions
(a pose graph whose headings are those measured: each step an odometry edge):

- unknowns: the position before the first step p_0 and after each step p_1..p_N (x east,
  y north) and, with two pins or more, the similarity M = [[a, -b], [b, a]] that takes the
  route's units and north onto the pins' metres (scale sqrt(a² + b²), rotation atan2(b, a));
  otherwise M is the identity;
- each step k: p_k − p_{k−1} = M d_k, with d_k its measured stride along its heading; the
  misfit is split along the step (the stride's error, σ = STRIDE_SIGMA × stride) and across
  it (the heading's, σ = HEADING_SIGMA_RAD × stride), so the correction bends the route
  where headings were uncertain and stretches it only as much as strides allow;
- a pin: p at the viewpoint = (x, y); closed: p_N = p_0; same place: p_i = p_j, each with
  σ = CONSTRAINT_SIGMA_M, far stiffer than a step, so that it holds unless constraints
  contradict each other;
- with no pin the start stays at the origin (and the route in its own units); one pin moves
  the route (M = identity) so that it holds.

The normal equations are sparse (a band of the steps plus a few entries for the constraints
and M) and solved directly: a 3,000-step walk in a few milliseconds
(`benchmarks/correction.py`). What it cannot fix: a viewpoint placed at the wrong step (a
photo matched to the wrong snapshot), or errors between two constraints that the headings
and strides explain equally well either way; it spreads the misfit where the step model
says the uncertainty is, which is a model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SimsError

#: each step's own misfit (a stride and heading wrong by themselves), as a fraction of it:
#: what moves a lap walk's viewpoints from lap to lap
STEP_SIGMA = 0.10
#: a step never counts as better known than this (m or units)
MIN_STEP_SIGMA = 0.005
#: how far the heading's error drifts from one step to the next (radians)
DRIFT_RAD = math.radians(0.03)
#: how far the strides' scale error drifts from one step to the next (a fraction)
SCALE_DRIFT = 2e-5
#: the heading and scale errors at the first step: with fewer than two pins the compass's
#: north and the strides stand (radians, a fraction) ...
START_ROT = math.radians(0.2)
START_SCALE = 0.005
#: ... with two or more the pins set them, near the route's own: a route in metres
#: (swing strides) within a few percent, one in steps (unit strides) to what the pins say
START_ROT_FREE = math.radians(5.0)
START_SCALE_FREE = 0.03
START_SCALE_STEPS = 0.15
#: how closely a pin, the closed walk or a same-place pair is held (m or units)
CONSTRAINT_SIGMA_M = 0.02
#: pins closer together than this fraction of the path (as walked) fix no scale or rotation:
#: the route is only moved onto them
MIN_PIN_SPREAD = 0.05
#: Gauss-Newton rounds (the heading corrections enter through their sine and cosine)
SOLVE_ROUNDS = 8
#: a constraint left further than this from holding (m or units) means they contradict
CONTRADICTION = 0.5


@dataclass(frozen=True)
class Constraints:
    """What the inspector knows about the route. Viewpoint indices are 0-based."""

    pins: tuple = ()          # ((viewpoint, x_m, y_m), ...) in the order given
    closed: bool = False
    same: tuple = ()          # ((i, j), ...) with i < j
    points: tuple = ()        # ((route node, x_m, y_m), ...): any point of the route pinned
    #                           (node 0: the start, k: the position after step k)

    def __bool__(self) -> bool:
        return bool(self.pins or self.closed or self.same or self.points)

    def _with(self, **kw) -> "Constraints":
        from dataclasses import replace
        return replace(self, **kw)

    def pin(self, i: int, x: float, y: float) -> "Constraints":
        if not (math.isfinite(x) and math.isfinite(y)):
            raise SimsError(f"a pin needs finite coordinates in metres (got {x}, {y})")
        pins = tuple(p for p in self.pins if p[0] != i) + ((int(i), float(x), float(y)),)
        return self._with(pins=pins)

    def unpin(self, i: int) -> "Constraints":
        return self._with(pins=tuple(p for p in self.pins if p[0] != i))

    def pin_point(self, node: int, x: float, y: float) -> "Constraints":
        """The route's point `node` (0: the start, k: after step k) is at (x, y) metres."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise SimsError(f"a pin needs finite coordinates in metres (got {x}, {y})")
        pts = tuple(p for p in self.points if p[0] != node) + ((int(node), float(x),
                                                                float(y)),)
        return self._with(points=pts)

    def unpin_point(self, node: int) -> "Constraints":
        return self._with(points=tuple(p for p in self.points if p[0] != node))

    def with_closed(self, on: bool) -> "Constraints":
        return self._with(closed=bool(on))

    def same_place(self, i: int, j: int) -> "Constraints":
        i, j = sorted((int(i), int(j)))
        if i == j:
            raise SimsError(f"viewpoint {i} is the same place as itself; choose two")
        if (i, j) in self.same:
            return self
        return self._with(same=self.same + ((i, j),))

    def not_same_place(self, i: int, j: int) -> "Constraints":
        pair = tuple(sorted((int(i), int(j))))
        return self._with(same=tuple(p for p in self.same if p != pair))

    def pinned(self, i: int):
        """(x, y) where viewpoint i is pinned, or None."""
        for k, x, y in self.pins:
            if k == i:
                return (x, y)
        return None

    def to_json(self) -> dict:
        return {"pins": [{"viewpoint": i, "x": x, "y": y} for i, x, y in self.pins],
                "closed": self.closed, "same": [[i, j] for i, j in self.same],
                "points": [{"node": k, "x": x, "y": y} for k, x, y in self.points]}

    @classmethod
    def from_json(cls, d, where: str = "constraints") -> "Constraints":
        """From `to_json`'s dict; a message naming `where` for anything malformed."""
        if d is None:
            return cls()
        if not isinstance(d, dict):
            raise SimsError(f"{where}: must be an object with pins, closed and same")
        c = cls()
        try:
            for p in d.get("pins", []) or []:
                c = c.pin(_index(p["viewpoint"]), _number(p["x"]), _number(p["y"]))
            c = c.with_closed(_flag(d.get("closed", False)))
            for pair in d.get("same", []) or []:
                i, j = pair
                c = c.same_place(_index(i), _index(j))
            for p in d.get("points", []) or []:
                c = c.pin_point(_index(p["node"]), _number(p["x"]), _number(p["y"]))
        except SimsError as e:
            raise SimsError(f"{where}: {e}") from None
        except (KeyError, TypeError, ValueError):
            raise SimsError(f"{where}: pins must be {{viewpoint, x, y}} and same pairs "
                            f"[i, j] of viewpoint numbers") from None
        return c


def _index(v) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 10 ** 6:
        raise SimsError(f"a viewpoint number must be a whole number from 0 (got {v!r})")
    return v


def _number(v) -> float:
    try:
        ok = not isinstance(v, bool) and isinstance(v, (int, float)) and abs(v) <= 1e7 \
            and math.isfinite(v)
    except OverflowError:           # an integer of hundreds of digits
        ok = False
    if not ok:
        text = repr(v) if len(repr(v)) <= 40 else repr(v)[:40] + "…"
        raise SimsError(f"a pin's coordinate must be a finite number of metres (got {text})")
    return float(v)


def _flag(v) -> bool:
    if not isinstance(v, bool):
        raise SimsError(f"closed must be true or false (got {v!r})")
    return v


def parse_pin(text: str) -> tuple:
    """`I=X,Y` (the command line's --pin) as (i, x, y)."""
    try:
        i, xy = text.split("=", 1)
        x, y = xy.split(",")
        return _index(int(i)), _number(float(x)), _number(float(y))
    except SimsError as e:
        raise SimsError(f"--pin {text}: {e}") from None
    except ValueError:
        raise SimsError(f"--pin {text}: give VIEWPOINT=X,Y (metres), e.g. --pin 3=12.5,4") \
            from None


def parse_same(text: str) -> tuple:
    """`I=J` (the command line's --same) as (i, j)."""
    try:
        i, j = text.split("=")
        return _index(int(i)), _index(int(j))
    except SimsError as e:
        raise SimsError(f"--same {text}: {e}") from None
    except ValueError:
        raise SimsError(f"--same {text}: give two viewpoint numbers, e.g. --same 3=15") \
            from None


@dataclass
class Residual:
    kind: str                 # pin | closed | same | point
    what: tuple               # (viewpoint,) | () | (i, j) | (node,)
    residual: float           # how far it is left from holding, route units
    target: tuple = ()        # a pin's (x, y)

    def to_json(self) -> dict:
        d = {"kind": self.kind, "residual": round(float(self.residual), 4)}
        if self.kind == "pin":
            d.update(viewpoint=self.what[0], x=self.target[0], y=self.target[1])
        elif self.kind == "point":
            d.update(node=self.what[0], x=self.target[0], y=self.target[1])
        elif self.kind == "same":
            d.update(viewpoints=list(self.what))
        return d

    def describe(self) -> str:
        if self.kind == "pin":
            return f"viewpoint {self.what[0]} pinned at ({self.target[0]:.2f}, {self.target[1]:.2f})"
        if self.kind == "point":
            return (f"the route after step {self.what[0]} pinned at ({self.target[0]:.2f}, "
                    f"{self.target[1]:.2f})" if self.what[0] else
                    f"the start pinned at ({self.target[0]:.2f}, {self.target[1]:.2f})")
        if self.kind == "closed":
            return "the walk ends where it began"
        return f"viewpoints {self.what[0]} and {self.what[1]} are the same place"


@dataclass
class Corrected:
    """The route solved again with the constraints."""

    x: np.ndarray             # position after each step, as Route.x
    y: np.ndarray
    viewpoints: np.ndarray    # (n, 2) each viewpoint's position
    start: tuple              # the position before the first step
    units: str                # "m" with two pins or more, else the route's own
    scale: float              # route unit → units
    rotation_deg: float       # counter-clockwise, the route's frame onto the pins'
    residuals: list = field(default_factory=list)
    problems: list = field(default_factory=list)
    step_misfit: float = 0.0  # the most the solution moved one step from its measurement


def _vp_node(vp) -> int:
    """The node (0: the start, k: after step k) a viewpoint stands at."""
    return int(vp.after_step) + 1


def _anchors(route, constraints: Constraints) -> list:
    """Every pinned position as (node, x, y): the viewpoints' pins, then the points'."""
    return _anchor_nodes(route.viewpoints, constraints)


def _anchor_nodes(vps, constraints: Constraints) -> list:
    return ([(_vp_node(vps[i]), x, y) for i, x, y in constraints.pins]
            + [(k, x, y) for k, x, y in constraints.points])


def _dr_nodes(route) -> np.ndarray:
    """The route's positions as walked by node: the start, then after each step."""
    return np.column_stack((np.concatenate(([route.start[0]], route.x)),
                            np.concatenate(([route.start[1]], route.y))))


def similarity_from_pins(route, constraints: Constraints):
    """The 2×2 similarity (scale and rotation) that best takes the pinned viewpoints'
    dead-reckoned positions onto their pins, least squares about their centroids; None
    with fewer than two pins or pins at one dead-reckoned place (then only moved)."""
    anchors = _anchors(route, constraints)
    if len(anchors) < 2:
        return None
    nodes = _dr_nodes(route)
    p = np.array([nodes[k] for k, _x, _y in anchors])
    q = np.array([(x, y) for _k, x, y in anchors])
    pc, qc = p - p.mean(axis=0), q - q.mean(axis=0)
    zp, zq = pc[:, 0] + 1j * pc[:, 1], qc[:, 0] + 1j * qc[:, 1]
    den = float(np.sum(np.abs(zp) ** 2))
    spread = float(np.sqrt(den / len(zp)))
    if spread < MIN_PIN_SPREAD * max(route.path_length, 1e-9) or \
            float(np.sum(np.abs(zq) ** 2)) == 0.0:
        return None
    m = complex(np.sum(np.conj(zp) * zq) / den)
    return np.array([[m.real, -m.imag], [m.imag, m.real]])


def check(route, constraints: Constraints) -> None:
    """SimsError if the constraints cannot apply to this route."""
    n_vp = len(route.viewpoints)
    if constraints and len(route.steps) == 0:
        raise SimsError("the walk has no steps (a snapshot CSV or no step detected): there "
                        "is no route to correct; pins, closed and same place need steps")
    for i, _x, _y in constraints.pins:
        if not 0 <= i < n_vp:
            raise SimsError(f"viewpoint {i} does not exist: the walk has {n_vp} viewpoints "
                            f"(0 to {n_vp - 1})" if n_vp else
                            f"viewpoint {i} does not exist: the walk has no viewpoints")
    for i, j in constraints.same:
        for k in (i, j):
            if not 0 <= k < n_vp:
                raise SimsError(f"viewpoint {k} does not exist: the walk has {n_vp} "
                                f"viewpoints")
    n = len(route.steps)
    for k, _x, _y in constraints.points:
        if not 0 <= k <= n:
            raise SimsError(f"point {k} of the route does not exist: it has {n + 1} (the "
                            f"start and one after each step)")


def _solve(d, vps, constraints, free, th0, ds0, scale_sigma=None):
    """One Gauss-Newton step of the pose graph about the heading corrections `th0` and
    stride corrections `ds0` (per step): returns (positions (n + 1, 2), th, ds)."""
    from scipy.sparse import coo_matrix

    n = len(d)
    s = np.hypot(d[:, 0], d[:, 1])
    # unknowns by node, so the normal equations are a narrow band: the position before
    # the first step at 0, 1; then for step j its th at 4j + 2, ds at 4j + 3 and the
    # position after it at 4j + 4, 4j + 5
    n_var = 4 * n + 2
    c0, s0 = np.cos(th0), np.sin(th0)
    rd = np.column_stack((c0 * d[:, 0] - s0 * d[:, 1], s0 * d[:, 0] + c0 * d[:, 1]))
    f0 = (1.0 + ds0)[:, None] * rd                          # the step as now corrected
    jt = (1.0 + ds0)[:, None] * np.column_stack((-rd[:, 1], rd[:, 0]))   # d f / d th
    js = rd                                                  # d f / d ds
    k = np.arange(n)
    sw = np.maximum(STEP_SIGMA * s, MIN_STEP_SIGMA)
    R, C, V, B = [], [], [], []
    # odometry: p_k - p_(k-1) - jt th_k - js ds_k = f0 - jt th0_k - js ds0_k
    for ax in (0, 1):
        r = 2 * k + ax
        R += [r, r, r, r]
        C += [4 * k + 4 + ax, 4 * k + ax, 4 * k + 2, 4 * k + 3]
        V += [1 / sw, -1 / sw, -jt[:, ax] / sw, -js[:, ax] / sw]
        B.append((f0[:, ax] - jt[:, ax] * th0 - js[:, ax] * ds0) / sw)
    rhs = [np.concatenate(B) if n else np.zeros(0)]
    rhs_i = [np.concatenate([2 * k, 2 * k + 1]) if n else np.zeros(0, dtype=np.int64)]
    base = 2 * n
    # the corrections drift slowly from step to step
    for col, sig in ((2, DRIFT_RAD), (3, SCALE_DRIFT)):
        if n > 1:
            r = base + np.arange(n - 1)
            R += [r, r]
            C += [col + 4 * np.arange(1, n), col + 4 * np.arange(n - 1)]
            V += [np.full(n - 1, 1 / sig), np.full(n - 1, -1 / sig)]
            base += n - 1
    rows, cols, vals, extra = [], [], [], []
    far = []                        # rows coupling nodes far apart: closed, same place

    def row(entries, b, long=False):
        if long:
            far.append((entries, b))
            return
        rows.extend(base + len(extra) for _ in entries)
        cols.extend(e[0] for e in entries)
        vals.extend(e[1] for e in entries)
        extra.append(b)

    if n:       # where they start: free with pins to fix them, else near the walk's own
        row([(2, 1 / (START_ROT_FREE if free else START_ROT))], 0.0)
        row([(3, 1 / (scale_sigma or (START_SCALE_FREE if free else START_SCALE)))], 0.0)
    c = 1.0 / CONSTRAINT_SIGMA_M
    anchors = _anchor_nodes(vps, constraints)
    if not anchors:                 # the start stays where it is
        row([(0, c)], 0.0)
        row([(1, c)], 0.0)
    for q, x, y in anchors:
        row([(4 * q, c)], x * c)
        row([(4 * q + 1, c)], y * c)
    if constraints.closed:
        for ax in (0, 1):
            row([(4 * n + ax, c), (ax, -c)], 0.0, long=True)
    for i, j in constraints.same:
        qi, qj = _vp_node(vps[i]), _vp_node(vps[j])
        if qi != qj:
            for ax in (0, 1):
                row([(4 * qi + ax, c), (4 * qj + ax, -c)], 0.0, long=True)
    n_rows = base + len(extra)
    b = np.zeros(n_rows)
    if n:
        b[rhs_i[0]] = rhs[0]
    b[base:] = extra
    ints = [np.asarray(x, dtype=np.int64) for x in R] + [np.asarray(rows, dtype=np.int64)]
    A = coo_matrix((np.concatenate([np.asarray(x, dtype=float) for x in V]
                                   + [np.asarray(vals, dtype=float)]),
                    (np.concatenate(ints),
                     np.concatenate([np.asarray(x, dtype=np.int64) for x in C]
                                    + [np.asarray(cols, dtype=np.int64)]))),
                   shape=(n_rows, n_var)).tocsr()
    z = _band_solve(A, b, far, n_var)
    if not np.all(np.isfinite(z)):
        raise SimsError("the constraints leave the route undetermined; unpin one")
    q = 4 * np.arange(n + 1)
    return np.column_stack((z[q], z[q + 1])), z[4 * k + 2], z[4 * k + 3]


#: the normal equations' half bandwidth with the unknowns ordered by node (`_solve`)
BAND = 5


def _band_solve(A, b, far, n_var):
    """Least squares of A z = b plus the `far` rows [(entries, rhs)]: the normal equations
    of A are a band (BAND), solved by banded Cholesky; the few far rows join by the
    Woodbury identity, so a closed walk or a revisit costs a few more back-substitutions
    instead of fill across the whole band."""
    from scipy.linalg import cho_solve_banded, cholesky_banded

    N = (A.T @ A).tocoo()
    N.sum_duplicates()
    up = N.row <= N.col
    r, c, v = N.row[up], N.col[up], N.data[up]
    if np.any(c - r > BAND):
        raise AssertionError("the pose graph's unknowns left their band")
    ab = np.zeros((BAND + 1, n_var))
    ab[BAND + r - c, c] = v          # a product's entries are each there once
    try:
        cb = cholesky_banded(ab, check_finite=False)
    except np.linalg.LinAlgError:
        raise SimsError("the constraints leave the route undetermined; unpin one") from None
    y = A.T @ b
    if not far:
        return cho_solve_banded((cb, False), y, check_finite=False)
    L = np.zeros((len(far), n_var))
    lb = np.zeros(len(far))
    for i, (entries, rhs) in enumerate(far):
        for col, val in entries:
            L[i, col] += val
        lb[i] = rhs
    y = y + L.T @ lb
    sol = cho_solve_banded((cb, False), np.column_stack((y, L.T)), check_finite=False)
    by, bl = sol[:, 0], sol[:, 1:]
    small = np.eye(len(far)) + L @ bl
    return by - bl @ np.linalg.solve(small, L @ by)


def _cost(d, vps, constraints, free, pos, th, ds, scale_sigma=None) -> float:
    """The pose graph's sum of squared, weighted misfits at (pos, th, ds): what `_solve`
    minimises about its linearisation."""
    n = len(d)
    total = 0.0
    if n:
        s = np.hypot(d[:, 0], d[:, 1])
        c0, s0 = np.cos(th), np.sin(th)
        f = (1.0 + ds)[:, None] * np.column_stack((c0 * d[:, 0] - s0 * d[:, 1],
                                                    s0 * d[:, 0] + c0 * d[:, 1]))
        sw = np.maximum(STEP_SIGMA * s, MIN_STEP_SIGMA)
        total += float(np.sum(((np.diff(pos, axis=0) - f) / sw[:, None]) ** 2))
        total += float(np.sum((np.diff(th) / DRIFT_RAD) ** 2))
        total += float(np.sum((np.diff(ds) / SCALE_DRIFT) ** 2))
        total += (th[0] / (START_ROT_FREE if free else START_ROT)) ** 2
        total += (ds[0] / (scale_sigma or (START_SCALE_FREE if free else START_SCALE))) ** 2
    c2 = 1.0 / CONSTRAINT_SIGMA_M ** 2
    anchors = _anchor_nodes(vps, constraints)
    if not anchors:
        total += c2 * float(pos[0] @ pos[0])
    for k, x, y in anchors:
        q = pos[k] - (x, y)
        total += c2 * float(q @ q)
    if constraints.closed:
        q = pos[n] - pos[0]
        total += c2 * float(q @ q)
    for i, j in constraints.same:
        q = pos[_vp_node(vps[i])] - pos[_vp_node(vps[j])]
        total += c2 * float(q @ q)
    return total


def correct(route, constraints: Constraints, unit: str, stride_m: float = 0.65) -> Corrected:
    """The route of `route` solved again with `constraints` (module docstring). `unit` is
    the route's ("m" or "steps"); with two pins or more, a route in steps is scaled to
    metres (first from the pins, near `stride_m` a step when they cannot tell)."""
    check(route, constraints)
    h = np.deg2rad(route.step_heading)
    s = route.steps.stride.astype(np.float64)
    d = np.column_stack((s * np.sin(h), s * np.cos(h)))          # east, north
    vps = route.viewpoints
    free = len(constraints.pins) + len(constraints.points) >= 2
    m0 = similarity_from_pins(route, constraints) if free else None
    own = 1.0 if unit == "m" else float(stride_m)      # the route's scale as walked
    if free and m0 is None:
        m0 = np.eye(2) * own
    elif m0 is not None and unit == "m":
        # strides in metres already: the pins turn the route; its scale moves only as far
        # as START_SCALE_FREE lets it, so pins that disagree with the walk show as residuals
        m0 = m0 / math.hypot(m0[0, 0], m0[1, 0])
    if m0 is not None:
        d = d @ m0.T
    n = len(d)
    th, ds = np.zeros(n), np.zeros(n)
    pos = np.vstack(([0.0, 0.0], np.cumsum(d, axis=0)))
    ss = START_SCALE_STEPS if free and unit != "m" else None
    cost = _cost(d, vps, constraints, free, pos, th, ds, ss)
    for _ in range(SOLVE_ROUNDS):
        # Gauss-Newton with a step halved until the cost falls (contradicting constraints
        # would otherwise swing the heading corrections round and round)
        p1, t1, s1 = _solve(d, vps, constraints, free, th, ds, ss)
        for _half in range(12):
            c1 = _cost(d, vps, constraints, free, p1, t1, s1, ss)
            if c1 <= cost:
                break
            p1, t1, s1 = (pos + p1) / 2, (th + t1) / 2, (ds + s1) / 2
        else:
            break
        done = (cost - c1 <= 1e-6 * max(cost, 1.0)
                or (np.max(np.abs(t1 - th), initial=0.0) < 1e-5
                    and np.max(np.abs(s1 - ds), initial=0.0) < 1e-6))
        pos, th, ds, cost = p1, t1, s1, c1
        if done:
            break
    if m0 is not None:
        scale0 = math.hypot(m0[0, 0], m0[1, 0])
        rot0 = math.atan2(m0[1, 0], m0[0, 0])
        scale = scale0 * (1.0 + float(np.median(ds))) if n else scale0
        rot = math.degrees(rot0 + (float(np.median(th)) if n else 0.0))
    else:
        scale, rot = 1.0, 0.0
    vp_xy = np.array([pos[_vp_node(vp)] for vp in vps]).reshape(-1, 2)
    out = Corrected(pos[1:, 0].copy(), pos[1:, 1].copy(), vp_xy, (float(pos[0, 0]),
                    float(pos[0, 1])), "m" if free else unit, scale, rot)
    for i, x, y in constraints.pins:
        out.residuals.append(Residual("pin", (i,), float(np.hypot(*(vp_xy[i] - (x, y)))),
                                      (x, y)))
    if constraints.closed:
        out.residuals.append(Residual("closed", (), float(np.hypot(*(pos[n] - pos[0])))))
    for i, j in constraints.same:
        out.residuals.append(Residual("same", (i, j),
                                      float(np.hypot(*(vp_xy[i] - vp_xy[j])))))
    for k, x, y in constraints.points:
        out.residuals.append(Residual("point", (k,), float(np.hypot(*(pos[k] - (x, y)))),
                                      (x, y)))
    if n:       # how far the solution had to move a step from what was measured
        c0, s0 = np.cos(th), np.sin(th)
        f = (1.0 + ds)[:, None] * np.column_stack((c0 * d[:, 0] - s0 * d[:, 1],
                                                    s0 * d[:, 0] + c0 * d[:, 1]))
        moved = np.hypot(*(np.diff(pos, axis=0) - f).T)
        k = int(np.argmax(moved))
        out.step_misfit = float(moved[k])
        if moved[k] > CONTRADICTION:
            nodes = [_vp_node(vp) for vp in vps]
            before = [i for i, q in enumerate(nodes) if q <= k]
            after = [i for i, q in enumerate(nodes) if q > k]
            where = (f"between viewpoints {before[-1]} and {after[0]}" if before and after
                     else f"before viewpoint {after[0]}" if after else
                     f"after viewpoint {before[-1]}" if before else "")
            out.problems.append(
                f"the constraints contradict the walk: to meet them, step {k + 1} "
                f"(at {route.steps.t_s[k]:.1f} s{', ' + where if where else ''}) is moved "
                f"{moved[k]:.2f} {out.units} from what was measured; check the pins (one "
                f"at the wrong viewpoint or place?)")
    bad = [r for r in out.residuals if r.residual > CONTRADICTION]
    if bad:
        worst = max(bad, key=lambda r: r.residual)
        out.problems.append(
            f"the constraints contradict the walk: {worst.describe()} is left "
            f"{worst.residual:.2f} {out.units} from holding"
            + (f" ({len(bad)} constraints more than {CONTRADICTION:g} {out.units} off)"
               if len(bad) > 1 else "")
            + "; check the pins (one at the wrong viewpoint or place?)")
    return out


def corrected_json(route, corr: Corrected, constraints: Constraints) -> dict:
    """The keys `sims process --json` adds for a corrected route (SPEC §3.1, §4)."""
    return {
        "units": corr.units,
        "constraints": [r.to_json() for r in corr.residuals],
        "correction": {"closed": constraints.closed, "scale": round(corr.scale, 6),
                       "rotation_deg": round(corr.rotation_deg, 4),
                       "start": [round(corr.start[0], 4), round(corr.start[1], 4)],
                       "largest_step_change": round(corr.step_misfit, 4),
                       "problems": list(corr.problems)},
        "uncorrected": {
            "steps": [{"x": round(float(x), 4), "y": round(float(y), 4)}
                      for x, y in zip(route.x, route.y)],
            "viewpoints": [{"x": round(vp.x, 4), "y": round(vp.y, 4)}
                           for vp in route.viewpoints]},
    }


def apply(processed, constraints: Constraints):
    """`processed` with its route corrected by `constraints` (none: the route as walked).
    The result's `route` is the corrected route (positions, viewpoints, step lengths and
    headings as solved; the same steps), `uncorrected` the route as walked, `correction`
    the solution and `constraints` these; what the constraints could not meet is a note."""
    from dataclasses import replace
    from .route import Route, Viewpoint
    from .steps import Steps, route_unit

    walked = processed.walked
    if not constraints:
        return without_correction(processed)
    s = processed.settings
    corr = correct(walked, constraints, route_unit(s), s.stride_m)
    xs = np.concatenate(([corr.start[0]], corr.x))
    ys = np.concatenate(([corr.start[1]], corr.y))
    dx, dy = np.diff(xs), np.diff(ys)
    st = walked.steps
    steps = Steps(st.idx, st.t_s, st.leg, np.hypot(dx, dy), st.calibration)
    heading = np.mod(np.degrees(np.arctan2(dx, dy)), 360.0) if len(dx) else np.zeros(0)
    vps = [Viewpoint(float(x), float(y), vp.t_s, vp.records, vp.after_step)
           for vp, (x, y) in zip(walked.viewpoints, corr.viewpoints)]
    route = Route(steps, corr.x, corr.y, heading, vps, corr.start)
    notes = [n for n in processed.notes if n not in _problems_of(processed)] + corr.problems
    return replace(processed, route=route, uncorrected=walked, correction=corr,
                   constraints=constraints, notes=notes)


def without_correction(processed):
    """`processed` with the route as walked and no correction."""
    from dataclasses import replace
    return replace(processed, route=processed.walked, uncorrected=None, correction=None,
                   constraints=None, notes=[n for n in processed.notes
                                            if n not in _problems_of(processed)])


def _problems_of(processed) -> list:
    c = getattr(processed, "correction", None)
    return list(c.problems) if c is not None else []
