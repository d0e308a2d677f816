"""Ground-truth motion of the walker: steps, torso trajectory and orientation, photo times.

Timeline. The walk alternates stands (at the route's stops) and bouts of walking between
them. A stand with photos runs: arrive, press the category button (0.5-0.9 s), raise the
camera (0.8 s), shoot, re-aim and shoot again, lower the camera, leave (3-5 s in all); the
torso turns part of the way (30-60 %) toward the subject and back. The first stand (the start
tone at t = 0) and the last last about 3 s.

The walker. Each seed draws one walker, so walks of different seeds differ in rhythm as
the thesis's eight participants did (§7.6 found the gyro's error to differ by participant):
a cadence of `cadence` × 0.88-1.12 (each bout at its own pace, × 0.95-1.05), a pace at the
photo spots (every stand's timings × 0.8-1.5), a habit of lingering there (up to 0-2.5 s more
per photo stand, drawn per stand), a look at the subject before the first shot (gamma
distributed, shape 2, about the walker's own mean of 1-5 s), the leg that starts a bout, the
leg-gyro swing and the shuffles below. The look is what makes photo times differ between
walks: without it, walks of the same route took their photos at so nearly the same moments
that one walk's photos paired with another walk's snapshots in 33 of the 56 ordered pairs of
eight walks (seeds 100-107), covering 50-93 % of the snapshots; with it, in 13 of 56,
covering 50-67 % (the bout's own pace alone changes nothing measurable: 11 of 56 without it).

Steps. A bout of length D takes n steps of `stride` metres at full pace: the first two and
last two are shorter (55 %, 85 %, ..., 85 %, 50 %), steps touching a corner arc 20 % shorter,
each varies by 4 %, and n is the count that needs the least stretching to add up to D. A
step lasts 1/cadence s ± 3 % (first and last 10 % longer, on an arc 5 % longer). Legs
alternate, the walker's preferred leg first 70 % of the time.

Leg-gyro swing (Eq. 6.38, after Tong & Granat 1999 as the thesis cites them: stride ≈ the
shank's inclination range over the swing × a length of the leg). Each step's range is
stride / l_w ± 3 %, with l_w the walker's own length, so the lobe's integral follows the
stride. The lobe is a half-sine before heel strike lasting 80 % of the step × (stride/L)^0.7
(short steps swing quicker as well as through less), so its peak grows as (stride/L)^0.3 over
the step's duration; at full stride the peak is A = 235-265 counts for the walker (≈ 560-640
°/s at the thesis's 2.4 °/s per count), which puts the shortest steps (the first and last of
a bout, ≈ 75 % of A) at about 175-200 counts, clear of the thesis's 110-count threshold, as
the thesis's participants' steps were. 1.5 % of steps are weak (peak 75-90 %, the range
likewise). Negative lobes at toe-off (20 % of the peak) and heel strike (30 %).

Shuffles. The feet follow a turn of the torso at a photo spot: a turn past 10° moves the
leading foot, past 35° both, once turning toward the subject and once back, each a 0.25-0.35 s
half-cosine lobe on that leg's gyro that is not a step. Its peak is the walker's own
75-108 counts × 0.8-1.0, so a threshold below a walker's shuffles counts them as steps
and one above the shortest steps misses those: the step-error curve of the leg threshold is
a trough, and 110 counts, just above every walker's shuffles, is the lowest threshold that
suits all of them, which is how §4.8.1.1 chose it ("the lowest common threshold for all
participants").

Torso. Along the path the torso advances by a cubic Hermite per step, 10 % faster than the
step's mean at heel strike and slower mid-stance, which gives the forward braking and
propulsion. It bobs (lowest at heel strike, 3.6 cm peak to peak at full stride: ±0.23 g),
sways 2 cm toward the stance leg, rolls ±2.5° and yaws ±1.5° with the stride, nods 1.5° at
heel strike and leans 5° forward; each heel strike adds a 20 ms impact of 0.08-0.25 g.
Headings are unwrapped degrees.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .common import G, bump_windows, smoothstep, smoothstep_slope
from .route import Route, torso_turn_at_stop

HERMITE_SPEEDUP = 0.1        # heel-strike speed relative to the step's mean
LEAN_DEG = 5.0               # torso unit pitched forward (Appendix D: acc_x ≈ +0.1 g at rest)
VERT_AMP = 0.036             # m, peak-to-peak bob at full stride
LAT_AMP = 0.02               # m
ROLL_AMP = 2.5               # deg
YAW_SWAY = 1.5               # deg
NOD_AMP = 1.5                # deg
SWING_FRACTION = 0.8         # swing phase / step duration (at full stride)
LEG_DPS_PER_COUNT = 2.4      # the leg gyroscopes' °/s per ADC count (thesis §4.8.1.1)


@dataclass
class Steps:
    hs: np.ndarray            # heel-strike times, s
    T: np.ndarray             # step durations (heel strike to heel strike), s
    s0: np.ndarray            # arc length at the step's start and at its heel strike
    s1: np.ndarray
    m0: np.ndarray            # Hermite tangents (m per step) at start and heel strike
    m1: np.ndarray
    leg: np.ndarray           # 0 = left, 1 = right
    stride: np.ndarray        # m
    swing: np.ndarray         # leg-gyro peak, ADC counts above rest
    swing_s: np.ndarray       # duration of the swing lobe, s
    vert: np.ndarray          # bob amplitude (m, peak to peak)
    lat: np.ndarray           # lateral sway (m)
    impact: np.ndarray        # heel-strike impact (m/s²)
    bout: np.ndarray

    @property
    def start(self):
        return self.hs - self.T


@dataclass
class Stand:
    t0: float
    t1: float
    s: float
    stop: int
    turn: float = 0.0                     # torso turn toward the subject, deg
    turn_in: tuple = (0.0, 0.0)
    turn_out: tuple = (0.0, 0.0)
    raise_: tuple | None = None           # camera raised over (t0, t1)
    lower: tuple | None = None
    shots: list = field(default_factory=list)   # indices into Motion.shots
    shuffles: list = field(default_factory=list)  # (time of the peak, leg, peak counts, s)


@dataclass
class Shot:
    t: float                              # shutter time (s since the first record)
    stop: int
    index: int                            # within the stop
    plan: object                          # route.ShotPlan
    aim_from: float                       # aim reached (camera steady) from this time
    aim_until: float                      # and held until


@dataclass
class Motion:
    route: Route
    steps: Steps
    stands: list
    shots: list
    presses: list                         # (t, category), in time order, from category 1
    duration: float
    bouts: list                           # (t_start, t_end, stop_from, stop_to)
    _starts: np.ndarray = None
    _kind: np.ndarray = None
    _index: np.ndarray = None

    def __post_init__(self):
        st = np.array([s.t0 for s in self.stands] + list(self.steps.start))
        kind = np.array([0] * len(self.stands) + [1] * len(self.steps.hs))
        idx = np.concatenate([np.arange(len(self.stands)), np.arange(len(self.steps.hs))])
        order = np.argsort(st, kind="stable")
        self._starts, self._kind, self._index = st[order], kind[order], idx[order]

    # --- arc length -------------------------------------------------------------------
    def arc(self, t):
        """Arc length S, dS/dt, d²S/dt² and the step index (-1 standing) at times t."""
        t = np.asarray(t, dtype=float)
        p = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self._starts) - 1)
        kind, idx = self._kind[p], self._index[p]
        S = np.empty(len(t)); Sd = np.zeros(len(t)); Sdd = np.zeros(len(t))
        stand_s = np.array([s.s for s in self.stands])
        is_stand = kind == 0
        S[is_stand] = stand_s[idx[is_stand]]
        k = np.where(is_stand, -1, idx)
        w = ~is_stand
        if w.any():
            st = self.steps
            j = idx[w]
            T = st.T[j]
            tau = np.clip((t[w] - st.start[j]) / T, 0.0, 1.0)
            s0, s1, m0, m1 = st.s0[j], st.s1[j], st.m0[j], st.m1[j]
            t2, t3 = tau * tau, tau * tau * tau
            S[w] = (s0 * (2 * t3 - 3 * t2 + 1) + m0 * (t3 - 2 * t2 + tau)
                    + s1 * (-2 * t3 + 3 * t2) + m1 * (t3 - t2))
            Sd[w] = (s0 * (6 * t2 - 6 * tau) + m0 * (3 * t2 - 4 * tau + 1)
                     + s1 * (-6 * t2 + 6 * tau) + m1 * (3 * t2 - 2 * tau)) / T
            Sdd[w] = (s0 * (12 * tau - 6) + m0 * (6 * tau - 4) + s1 * (-12 * tau + 6)
                      + m1 * (6 * tau - 2)) / (T * T)
        return S, Sd, Sdd, k

    # --- full torso state --------------------------------------------------------------
    def state(self, t) -> dict:
        """Torso position, orientation, yaw rate and linear acceleration at times t."""
        t = np.asarray(t, dtype=float)
        n = len(t)
        st = self.steps
        S, Sd, Sdd, k = self.arc(t)
        x, y, h, kdeg = self.route.path.at(S)
        hr = np.radians(h)
        fwd = np.stack([np.sin(hr), np.cos(hr), np.zeros(n)], axis=-1)
        left = np.stack([-np.cos(hr), np.sin(hr), np.zeros(n)], axis=-1)
        walking = k >= 0
        kk = np.maximum(k, 0)
        tau = np.where(walking, np.clip((t - st.start[kk]) / st.T[kk], 0, 1), 0.0)
        Tk = st.T[kk]
        side = np.where(walking, np.where(st.leg[kk] == 1, 1.0, -1.0), 0.0)
        sin_t, cos_t = np.sin(np.pi * tau), np.cos(np.pi * tau)
        lat = side * st.lat[kk] * sin_t
        lat_dd = -side * st.lat[kk] * (np.pi / Tk) ** 2 * sin_t
        # bob around heel strikes
        nxt = np.append(st.T[1:], st.T[-1:]) if len(st.T) else st.T
        last_of_bout = np.append(st.bout[1:] != st.bout[:-1], True) if len(st.T) else st.bout
        right_half = np.where(last_of_bout, st.T / 2, nxt / 2)
        bi, bu = bump_windows(t, st.hs, st.T / 2, right_half)
        has = bi >= 0
        bj = np.maximum(bi, 0)
        width = np.where(bu < 0, st.T[bj], 2 * right_half[bj])
        A = np.where(has, st.vert[bj], 0.0)
        cos2 = np.cos(np.pi * bu) ** 2
        z = -A * cos2
        z_dd = A * 2 * np.pi ** 2 / np.where(has, width, 1.0) ** 2 * np.cos(2 * np.pi * bu)
        # impacts
        dt_hs = t - st.hs[bj] if len(st.hs) else np.zeros(n)
        imp = np.where(has, st.impact[bj] * np.exp(-0.5 * (dt_hs / 0.02) ** 2), 0.0)
        # orientation
        turn, turn_rate = self._stand_turn(t)
        yaw = h + side * YAW_SWAY * sin_t + turn
        yaw_rate = (kdeg * Sd + side * YAW_SWAY * (np.pi / Tk) * cos_t * walking + turn_rate)
        nod = np.where(has, NOD_AMP * (st.vert[bj] / VERT_AMP) * cos2, 0.0)
        pitch = -LEAN_DEG - nod
        roll = -side * ROLL_AMP * sin_t
        # acceleration (world, m/s²)
        kap = np.radians(kdeg)
        acc = (fwd * (Sdd - 0.4 * imp)[:, None]
               + left * (-kap * Sd * Sd + lat_dd)[:, None])
        acc[:, 2] = z_dd + imp
        pos = np.stack([x, y], axis=-1) + left[:, :2] * lat[:, None]
        return {"t": t, "x": pos[:, 0], "y": pos[:, 1], "z": z, "S": S, "speed": Sd,
                "yaw": yaw, "pitch": pitch, "roll": roll, "yaw_rate": yaw_rate,
                "acc": acc, "walking": walking, "travel": h}

    def _stand_turn(self, t):
        off = np.zeros(len(t)); rate = np.zeros(len(t))
        for s in self.stands:
            if s.turn == 0.0:
                continue
            m = (t >= s.t0) & (t <= s.t1)
            if not m.any():
                continue
            tt = t[m]
            a0, a1 = s.turn_in
            b0, b1 = s.turn_out
            ua, ub = (tt - a0) / (a1 - a0), (tt - b0) / (b1 - b0)
            off[m] = s.turn * (smoothstep(ua) - smoothstep(ub))
            rate[m] = s.turn * (smoothstep_slope(ua) / (a1 - a0) - smoothstep_slope(ub) / (b1 - b0))
        return off, rate

    # --- leg gyroscopes ---------------------------------------------------------------
    def leg_signal(self, t, leg: int) -> np.ndarray:
        """Shank angular rate of one leg in ADC counts above rest at times t."""
        t = np.asarray(t, dtype=float)
        st = self.steps
        sel = np.flatnonzero(st.leg == leg)
        out = np.zeros(len(t))
        if len(sel) == 0:
            return out
        hs, A, tsw = st.hs[sel], st.swing[sel], st.swing_s[sel]
        lo = hs - tsw - 0.2
        j = np.searchsorted(lo, t, side="right") - 1
        for cand in (j, j - 1):
            ok = cand >= 0
            c = np.maximum(cand, 0)
            d = t - hs[c]                                  # time since this heel strike
            inside = ok & (d >= -tsw[c] - 0.2) & (d <= 0.25)
            w = (d + tsw[c]) / tsw[c]
            lobe = np.where((w > 0) & (w < 1), np.sin(np.pi * np.clip(w, 0, 1)), 0.0)
            heel = -0.3 * np.exp(-0.5 * ((d - 0.03) / 0.035) ** 2)
            toe = -0.2 * np.exp(-0.5 * ((d + tsw[c] + 0.02) / 0.05) ** 2)
            out += np.where(inside, A[c] * (lobe + heel + toe), 0.0)
        for stand in self.stands:                       # (t is in time order)
            for mid, foot, peak, dur in stand.shuffles:
                if foot != leg:
                    continue
                a = np.searchsorted(t, mid - 0.5 * dur, "right")
                b = np.searchsorted(t, mid + 0.5 * dur, "left")
                out[a:b] += peak * np.cos(np.pi * (t[a:b] - mid) / dur)
        return out

    def category_at(self, t) -> np.ndarray:
        times = np.array([p[0] for p in self.presses])
        cats = np.array([1] + [p[1] for p in self.presses])
        return cats[np.searchsorted(times, np.asarray(t, dtype=float), side="right")]


def _plan_bout(path, s_a, s_b, t0, bout, o, rng, walker):
    """Steps from arc length s_a (standing) to s_b (standing), starting at time t0."""
    D = s_b - s_a
    L = o.stride

    def profile(n):
        f = np.ones(n)
        if n >= 4:
            f[[0, 1, -2, -1]] = [0.55, 0.85, 0.85, 0.5]
        elif n == 3:
            f[:] = [0.55, 0.8, 0.5]
        else:
            f[:] = 0.55
        return f

    arc = path.corner >= 0
    a0, a1 = path.s0[arc], path.s0[arc] + path.length[arc]

    def shaped(f):
        """Shorten the steps that touch an arc, then stretch all to add up to D."""
        g = f * D / (L * f.sum())
        ends = s_a + np.cumsum(g * L)
        hit = ((ends[:, None] - g[:, None] * L < a1[None, :])
               & (ends[:, None] > a0[None, :])).any(axis=1)
        h = np.where(hit, f * 0.8, f)
        stretch = D / (L * h.sum())
        return h * stretch, hit, stretch

    # the step count whose shaped strides need the least stretching
    n = min(range(2, max(4, int(D / (0.5 * L)) + 3)),
            key=lambda m: abs(np.log(shaped(profile(m))[2])))
    f, on_arc, _ = shaped(profile(n) * rng.normal(1.0, 0.04, n))
    stride = f * L
    # the bout's own pace (± 5 %), then each step's (± 3 %)
    T = (1.0 / (walker["cadence"] * rng.uniform(0.95, 1.05))) * rng.normal(1.0, 0.03, n) * np.where(on_arc, 1.05, 1.0)
    T[0] *= 1.12
    T[-1] *= 1.1
    hs = t0 + np.cumsum(T)
    s1 = s_a + np.cumsum(stride)
    s1[-1] = s_b
    s0 = np.concatenate(([s_a], s1[:-1]))
    vbar = stride / T
    v_hs = np.zeros(n)
    if n > 1:
        v_hs[:-1] = (1 + HERMITE_SPEEDUP) * 0.5 * (vbar[:-1] + vbar[1:])
    v_start = np.concatenate(([0.0], v_hs[:-1]))
    m0 = np.minimum(v_start * T, 1.8 * stride)
    m1 = np.minimum(v_hs * T, 1.8 * stride)
    first = walker["first_leg"] if rng.random() < 0.7 else 1 - walker["first_leg"]
    leg = (first + np.arange(n)) % 2
    rel = stride / L
    # Eq. 6.38: the inclination range over the swing (deg) is stride / l_w, ± 3 %
    weak = np.where(rng.random(n) < 0.015, rng.uniform(0.75, 0.90, n), 1.0)
    range_deg = np.degrees(stride / walker["leg_m"]) * rng.normal(1.0, 0.03, n) * weak
    swing_s = SWING_FRACTION * T * rel ** 0.7
    # a half-sine of duration d and peak P (counts) integrates to P · LEG_DPS · 2d/π degrees
    swing = range_deg * np.pi / (2.0 * swing_s * LEG_DPS_PER_COUNT)
    vert = VERT_AMP * (0.5 + 0.5 * rel) * rng.normal(1.0, 0.08, n)
    lat = LAT_AMP * (0.6 + 0.4 * rel) * rng.normal(1.0, 0.1, n)
    impact = G * rng.uniform(0.08, 0.25, n) * (0.6 + 0.4 * rel)
    return dict(hs=hs, T=T, s0=s0, s1=s1, m0=m0, m1=m1, leg=leg, stride=stride, swing=swing,
                swing_s=swing_s, vert=vert, lat=lat, impact=impact, bout=np.full(n, bout))


def _schedule_stand(stop, idx, t_arrive, travel_heading, rng, shots_out, presses, category,
                    walker, rest=0.0):
    """Times of one stand (`rest` s more than its own hold); appends its shots and button
    presses. Returns (Stand, category)."""
    stand = Stand(t_arrive, t_arrive, stop.s, idx)
    t = t_arrive
    pace = walker["pace"]
    if stop.shots:
        t += rng.uniform(0.5, 0.9) * pace + rng.uniform(0.0, walker["linger"])
        if stop.shots[0].category != category:
            category = stop.shots[0].category
            presses.append((t, category))
        r0 = t + 0.2
        stand.raise_ = (r0, r0 + 0.8)
        t = r0 + 0.8
        aim_from = t
        # the look before the first shot: gamma-distributed about the walker's own mean
        shot_t = t + rng.uniform(0.3, 0.7) * pace + rng.gamma(2.0, walker["look"] / 2.0)
        for j, plan in enumerate(stop.shots):
            if j > 0:
                move_start = shots_out[-1].t + 0.15
                if plan.category != category:
                    category = plan.category
                    presses.append((shots_out[-1].t + 0.3, category))
                aim_from = move_start + rng.uniform(0.6, 0.9) * pace
                shot_t = aim_from + rng.uniform(0.3, 0.6) * pace
            stand.shots.append(len(shots_out))
            shots_out.append(Shot(float(shot_t), idx, j, plan, float(aim_from),
                                  float(shot_t + 0.15)))
        l0 = shots_out[-1].t + rng.uniform(0.2, 0.4) * pace
        stand.lower = (l0, l0 + 0.6)
        t = l0 + 0.6 + rng.uniform(0.3, 0.7) * pace
    t += stop.hold + rest
    if t - t_arrive < 2.0:
        t = t_arrive + 2.0
    stand.t1 = float(t)
    turn = torso_turn_at_stop(stop, travel_heading, rng.uniform(0.3, 0.6))
    if turn:
        stand.turn = turn
        stand.turn_in = (t_arrive + 0.1, t_arrive + 0.9)
        stand.turn_out = (stand.t1 - 0.9, stand.t1 - 0.1)
        # the feet follow a turn of the torso: a shuffle of each foot for a turn past 35°,
        # of one foot from 10° (the leading foot first), at the middle of the turn
        n_feet = 2 if abs(turn) > 35.0 else 1 if abs(turn) > 10.0 else 0
        for a, b in (stand.turn_in, stand.turn_out):
            leg = walker["first_leg"]
            for k in range(n_feet):
                dur = rng.uniform(0.25, 0.35)
                mid = 0.5 * (a + b) + (k - 0.5 * (n_feet - 1)) * 0.45
                stand.shuffles.append((float(mid), (leg + k) % 2,
                                       float(walker["shuffle"] * rng.uniform(0.8, 1.0)), dur))
    return stand, category


def walker_traits(o, rng: np.random.Generator) -> dict:
    """The walker of one seed (module docstring): cadence, pace and lingering at the photo
    spots, starting leg, swing peak A and the length l_w of Eq. 6.38."""
    first_leg = int(rng.integers(0, 2))
    base_cadence = o.cadence
    swing_peak = o.swing_peak
    if o.population:        # its own stream: the draws below stay those of the seed
        pop = np.random.default_rng([int(o.seed) & 0xFFFFFFFF, 0x504F50])
        swing_peak = float(pop.uniform(90.0, 250.0))
        base_cadence = float(pop.uniform(1.4, 2.2))
    cadence = float(base_cadence * rng.uniform(0.88, 1.12))
    pace = float(rng.uniform(0.8, 1.5))
    linger = float(rng.uniform(0.0, 2.5))
    peak = float(rng.uniform(235, 265))
    look = float(rng.uniform(1.0, 5.0))
    shuffle = float(rng.uniform(75.0, 108.0))
    if swing_peak is not None:      # another walker's swing; the shuffles in proportion
        k = float(swing_peak) / 250.0
        peak, shuffle = peak * k, shuffle * k
    if o.population:
        cadence = float(np.clip(cadence, 1.4, 2.2))
    # l_w such that a full stride's half-sine lobe of duration SWING_FRACTION / cadence
    # peaks at `peak` counts
    range_rad = np.radians(peak * LEG_DPS_PER_COUNT * 2.0 * SWING_FRACTION / cadence / np.pi)
    return {"first_leg": first_leg, "cadence": cadence, "pace": pace, "linger": linger,
            "look": look, "shuffle": shuffle, "swing": peak, "leg_m": float(o.stride / range_rad)}


def build_motion(route: Route, o, rng: np.random.Generator) -> Motion:
    """Schedule the whole walk along `route`."""
    walker = walker_traits(o, rng)
    stands, shots, presses, bouts, parts = [], [], [], [], []
    category = 1
    t = 0.0
    stops = route.stops
    for i, stop in enumerate(stops):
        _, _, head, _ = route.path.at(np.array([stop.s]))
        stand, category = _schedule_stand(stop, i, t, float(head[0]), rng, shots, presses,
                                          category, walker,
                                          o.steel_rest if i == o.steel_stop else 0.0)
        stands.append(stand)
        t = stand.t1
        if i + 1 < len(stops):
            b = _plan_bout(route.path, stop.s, stops[i + 1].s, t, len(bouts), o, rng, walker)
            parts.append(b)
            t_end = float(b["hs"][-1])
            bouts.append((t, t_end, i, i + 1))
            t = t_end
    steps = Steps(**{k: np.concatenate([p[k] for p in parts]) for k in parts[0]})
    return Motion(route, steps, stands, shots, presses, float(t), bouts)
