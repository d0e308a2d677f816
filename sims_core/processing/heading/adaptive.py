"""The eighth heading method, `adaptive` (SPEC §2.2; beyond the thesis).

The thesis's fusions lean on the compass sample by sample, so they inherit its walking tilt
errors, its lag in turns and every magnetic disturbance, which the compensating filter
(Eq. 6.34-6.37) only down-weights. `adaptive` turns that round: the heading is the
integrated gyro (trapezoid rule, Eq. 6.8) and the compass is a slow correction, in the
manner of a complementary filter with an integral term (Mahony-style; the anchors in
FIELD-NOTES are Fusion/imufusion and VQF):

- heading: gamma += dt (r_k + r_{k-1}) / 2 with r = omega + b (omega already carries the
  gyro_bias offset). Across a logging gap of the rig (an interval over `adaptive_gap_s`,
  such as its garbage-collection pauses, when a turn's peak can fall between two records)
  the turn is instead the change of the gyro's own integrated angle (`gyro_angle_raw`,
  whole degrees, which the chip keeps integrating through the gap) where the two differ by
  more than `adaptive_angle_tol_deg`; the angle is used only once it has followed the rate
  through a net turn of CHIP_CHECK_DEG (within 2° + 20 %), so a stuck or missing angle is
  never taken;
- the compass correction, while the field is trusted: gamma += dt / T · e with
  e = wrap180(compass − gamma), the innovation wrapped to ±180° so a walk facing north
  never jumps (the state stays unwrapped). T is `adaptive_rest_corr_tau_s` at rest, where
  the compass is at its best, and `adaptive_tau_s` while moving, where its walking tilt
  error and its lag through the turns (on a walk that turns one way, an error of one sign)
  reach +7 to +13° on average on the simulated walks against about ±3° at rest; until the
  correction has run for `adaptive_tau_s`, T is no more than that running time, so at
  first the correction is the running mean of compass − gamma and the first reading's
  error does not linger;
- bias b, online, two ways:
  * at rest, quickly: a rest is a run of records where |a| stays within
    `adaptive_rest_acc_g` of 1 g, the rate within `adaptive_rest_dps` of the run's mean rate,
    and the compass within adaptive_rest_dps × adaptive_rest_s of where the run began
    (steadiness, as VQF's rest detector, so a wrong bias does not hide a rest). Once a run has
    lasted `adaptive_rest_s` the rate there is all bias: b moves toward minus the run's mean
    rate with time constant `adaptive_rest_tau_s` for as long as the rest lasts (the mean
    over the whole run, so the slow start of a turn, which the run holds until the rate
    departs by adaptive_rest_dps, weighs by its share of the run; the heading keeps
    integrating the corrected rate, so a slow turn the detector missed is not thrown away);
  * while walking, slowly: b += dt · e / (tau · adaptive_bias_tau_s), the integral term of
    the compass correction (while the field is trusted);
- gate: |m| and the dip of the field (the angle between m and the accelerometer's "down",
  both low-passed over `adaptive_field_lp_s` so the walking tilt averages out) are compared
  with the local field, learnt at the first record and then, while trusted, following |m|
  and the dip with time constant `adaptive_field_ref_tau_s` (VQF's magRefTau), so the rig's
  own iron, which moves |m| with the heading, does not gate the correction (a whole walk
  filtered both ways that has faced every way takes that iron out first: `gate_field`,
  from the circle the horizontal field traces, so that a walk begun where the iron weakens
  |m| does not take that for the local field). While |m|
  departs by more than `adaptive_mag_tol` (a fraction) or the dip by more than
  `adaptive_dip_tol_deg`, the compass correction is off (VQF flags a disturbance at 10 % and
  10°); it resumes as soon as both are back. A departure lasting `adaptive_recover_s` is
  taken as the new local field (VQF's "new field" time; Fusion forces recovery after a
  timeout likewise), so a walk that starts in a disturbed spot or moves to another
  building recovers; that time counts only while the walker turns (`adaptive_turn_dps`),
  as VQF counts it, so standing in a disturbance does not make it the field;
- rejection at rest: the compass's usual disagreement with the heading (e, followed with
  time constant `adaptive_reject_s` while the walker moves, held at rest) is where a
  standing walker's compass should stay; one that departs from it by more than
  `adaptive_reject_deg` at rest (steel at a photo spot that turns the field but leaves |m|
  and the dip alone, which the gate cannot see; Fusion rejects a compass that disagrees
  with its prediction likewise) is not followed, and the gyro holds the heading.

The compass's lag (`compass_for`): the HMC6343 averages before each output, so through a
turn it trails the heading by its averaging time L, and on laps that turn one way the
correction then pulls the heading back by L × the turn rate every corner. The compass is
compared with the heading L ago, which is the same as moving the compass forward by
L × rate (rate: the gyro's); L is `adaptive_compass_lag_s`, or found from the walk
(`compass_lag`): the compass's disagreement with the integrated gyro and the rate, both
with their 20-second means taken out (the bias's drift and the iron's slow errors), the one
regressed on the other. On the accuracy set (a lag of 0.15-0.3 s simulated) this took the
heading error from 3.1° to 2.2° rms (docs/accuracy.md); on the real gait trials, whose
compass is no averaging chip's, it finds 0-0.16 s.

Both ways (`smooth`, after the walk): a causal filter settles at the walk's start, where
it has nothing learnt yet (the compass's usual disagreement, the bias, the field), and there
it follows whatever the compass says: steel at the first photo spot turned the start of
every such walk by up to 20°. A walk reviewed afterwards has its end too, so the same
kernel runs again backwards in time (rates negated, each record's interval the one after
it), starting from the state the forward pass ended in, and the two are averaged, each
equally once the forward pass has run for `adaptive_smooth_s` (before that the forward pass
weighs in linearly from nothing, as it settles; the backward pass starts settled). A causal
filter's lag behind a slow error (a bias learnt late, a gyro scale error on laps that turn
one way) has one sign forward and the other backward, so the average also halves it: a
two-filter smoother of the simplest kind. On the simulator's stress kinds this took the heading error at the
steps from 4.7° to 1.8° with steel at a photo spot and from 5.4° to 2.0° for a rest in a
steel zone (docs/accuracy.md). A live filter cannot see the end: it is the forward pass
(`adaptive_smooth_s` = 0 gives that in the batch too).

Every constant is a setting (`settings.Settings.adaptive_*`). The kernel follows the
conventions of `filters` (start at the first usable record, skipped non-finite records,
no integration across a rig pause) and carries all of its state in `state`, so the live
filter over any chunking equals the batch forward pass.
"""
from __future__ import annotations

import math

import numpy as np

from ..._jit import kernel
from .compass import nearest_branch, wrap180_scalar
from .state import CARRY, EST, INIT, NAN, PREV_RATE, _begin, _interval, _ok, _skip

# state layout (INIT, CARRY, EST, PREV_RATE as in `state`)
A_BIAS = 4        # online bias correction added to the rate, °/s
A_RUN_T = 5       # length of the current steady run, s
A_RUN_INT = 6     # integral of the rate over the run (deg) — its mean rate × its length
A_RUN_G0 = 7      # the heading where the run began (for inspection)
A_RUN_C0 = 8      # the (unwrapped) compass where the run began
A_CUNW = 9        # the compass, unwrapped
A_MLP = 10        # low-passed |m|
A_SLP = 11        # low-passed sin(dip)
A_REF_M = 12      # the local field: |m| ...
A_REF_DIP = 13    # ... and its dip, degrees
A_DIST_T = 14     # how long the field has departed from it, s
A_REST = 15       # 1 while at rest (the run has lasted adaptive_rest_s)
A_GATE = 16       # 1 while the compass correction is gated off (for inspection)
A_PREV_G = 17     # the gyro's own angle at the previous used record (NaN: none)
A_CORR_T = 18     # time the compass correction has run so far, s (up to tau)
A_TRAP_SUM = 19   # the net turn by the trapezoid since the last check of the chip's angle
A_CHIP_SUM = 20   # ... and by the chip's own angle over the same intervals
A_CHIP_OK = 21    # 1 once the chip's angle has agreed with the rate through a turn
A_DIFF = 22       # the compass's usual disagreement with the heading, followed while moving
A_STATE_LEN = 23

CHIP_CHECK_DEG = 45.0   # the net turn over which the chip's angle is checked against the rate

# parameter vector layout
P_TAU, P_BIAS_TAU, P_REST_TAU, P_REST_DPS, P_REST_ACC, P_REST_S, P_MAG_TOL, P_DIP_TOL, \
    P_LP_S, P_RECOVER_S, P_REF_TAU, P_GAP_S, P_ANGLE_TOL, P_REST_CORR_TAU, P_REJECT_DEG, \
    P_REJECT_S, P_TURN_DPS = range(17)


def adaptive_params(settings) -> np.ndarray:
    """The kernel's constants, from the settings, as one float64 vector."""
    s = settings
    return np.array([s.adaptive_tau_s, s.adaptive_bias_tau_s, s.adaptive_rest_tau_s,
                     s.adaptive_rest_dps, s.adaptive_rest_acc_g, s.adaptive_rest_s,
                     s.adaptive_mag_tol, s.adaptive_dip_tol_deg, s.adaptive_field_lp_s,
                     s.adaptive_recover_s, s.adaptive_field_ref_tau_s, s.adaptive_gap_s,
                     s.adaptive_angle_tol_deg, s.adaptive_rest_corr_tau_s,
                     s.adaptive_reject_deg, s.adaptive_reject_s, s.adaptive_turn_dps],
                    dtype=np.float64)


@kernel(inline=True)
def _dip_deg(sdip):
    if sdip > 1.0:
        sdip = 1.0
    elif sdip < -1.0:
        sdip = -1.0
    return math.degrees(math.asin(sdip))


@kernel
def adaptive_kernel(c, w, dt, anorm, mnorm, sdip, g, prm, state, out):
    """The adaptive heading (module docstring) of one chunk, continuing from `state`."""
    tau = prm[P_TAU]
    k_bias = 1.0 / (prm[P_TAU] * prm[P_BIAS_TAU])
    rest_tau = prm[P_REST_TAU]
    rest_dps = prm[P_REST_DPS]
    rest_acc = prm[P_REST_ACC]
    rest_s = prm[P_REST_S]
    rest_deg = rest_dps * rest_s
    mag_tol = prm[P_MAG_TOL]
    dip_tol = prm[P_DIP_TOL]
    lp_s = prm[P_LP_S]
    recover_s = prm[P_RECOVER_S]
    ref_tau = prm[P_REF_TAU]
    gap_s = prm[P_GAP_S]
    angle_tol = prm[P_ANGLE_TOL]
    rest_corr_tau = prm[P_REST_CORR_TAU]
    reject_deg = prm[P_REJECT_DEG]
    reject_s = prm[P_REJECT_S]
    turn_dps = prm[P_TURN_DPS]
    for k in range(len(c)):
        usable = (_ok(c[k]) and _ok(w[k]) and _ok(dt[k]) and _ok(anorm[k]) and _ok(mnorm[k])
                  and _ok(sdip[k]))
        if state[INIT] == 0.0:
            if _begin(state, usable, c[k], w[k], out, k):
                state[A_BIAS] = 0.0
                state[A_RUN_T] = 0.0
                state[A_RUN_INT] = 0.0
                state[A_RUN_G0] = c[k]
                state[A_RUN_C0] = c[k]
                state[A_CUNW] = c[k]
                state[A_MLP] = mnorm[k]
                state[A_SLP] = sdip[k]
                state[A_REF_M] = mnorm[k]
                state[A_REF_DIP] = _dip_deg(sdip[k])
                state[A_DIST_T] = 0.0
                state[A_REST] = 0.0
                state[A_GATE] = 0.0
                state[A_PREV_G] = g[k]
                state[A_DIFF] = 0.0
            continue
        if not usable:
            _skip(state, dt[k])
            out[k] = state[EST]
            continue
        h = _interval(state, dt[k])
        cu = nearest_branch(c[k], state[A_CUNW])
        state[A_CUNW] = cu
        # --- the gate: the field against the local field ---------------------------------
        a = h / (lp_s + h) if lp_s + h > 0.0 else 1.0
        state[A_MLP] += a * (mnorm[k] - state[A_MLP])
        state[A_SLP] += a * (sdip[k] - state[A_SLP])
        dip = _dip_deg(state[A_SLP])
        ref_m = state[A_REF_M]
        gated = (abs(state[A_MLP] - ref_m) > mag_tol * abs(ref_m)
                 or abs(dip - state[A_REF_DIP]) > dip_tol)
        turning = abs(w[k] + state[A_BIAS]) > turn_dps
        if gated:
            if turning:                            # standing in a disturbance counts nothing
                state[A_DIST_T] += h
            if state[A_DIST_T] >= recover_s:      # a lasting departure: the new local field
                state[A_REF_M] = state[A_MLP]
                state[A_REF_DIP] = dip
                state[A_DIST_T] = 0.0
                gated = False
        else:
            state[A_DIST_T] = 0.0
            if ref_tau > 0.0:                      # the trusted field, followed slowly
                b = h / (ref_tau + h)
                state[A_REF_M] += b * (state[A_MLP] - ref_m)
                state[A_REF_DIP] += b * (dip - state[A_REF_DIP])
        state[A_GATE] = 1.0 if gated else 0.0
        # --- rest: a steady run of records -----------------------------------------------
        run_t = state[A_RUN_T]
        steady = abs(anorm[k] - 1.0) <= rest_acc and abs(cu - state[A_RUN_C0]) <= rest_deg
        if steady and run_t > 0.0:
            steady = abs(w[k] - state[A_RUN_INT] / run_t) <= rest_dps
        if steady and h > 0.0:
            state[A_RUN_T] = run_t + h
            state[A_RUN_INT] += h * w[k]
        elif not steady:
            state[A_RUN_T] = 0.0
            state[A_RUN_INT] = 0.0
            state[A_RUN_G0] = state[EST]
            state[A_RUN_C0] = cu
        if state[A_RUN_T] >= rest_s:
            # at rest: the rate is all bias; its mean over the whole run, so that the start
            # of a slow turn, which the run holds until it departs by adaptive_rest_dps,
            # weighs by its share of the run, not by the last half second
            state[A_REST] = 1.0
            state[A_BIAS] += h / (rest_tau + h) * (-state[A_RUN_INT] / state[A_RUN_T]
                                                   - state[A_BIAS])
        else:
            state[A_REST] = 0.0
        r = w[k] + state[A_BIAS]
        turn = h * (r + state[PREV_RATE]) * 0.5
        if h > 0.0 and _ok(g[k]) and _ok(state[A_PREV_G]):
            chip = wrap180_scalar(g[k] - state[A_PREV_G])
            if h > gap_s:
                # a logging gap: the gyro's own angle kept integrating through it (once it
                # has shown that it follows the rate: a stuck or missing angle never does)
                if state[A_CHIP_OK] == 1.0 and abs(chip - turn) > angle_tol:
                    turn = chip
            else:
                state[A_TRAP_SUM] += turn
                state[A_CHIP_SUM] += chip
                net = abs(state[A_TRAP_SUM])
                if net >= CHIP_CHECK_DEG:
                    agree = abs(state[A_CHIP_SUM] - state[A_TRAP_SUM]) <= 2.0 + 0.2 * net
                    state[A_CHIP_OK] = 1.0 if agree else 0.0
                    state[A_TRAP_SUM] = 0.0
                    state[A_CHIP_SUM] = 0.0
        state[A_PREV_G] = g[k] if h > 0.0 else NAN
        state[EST] += turn
        state[PREV_RATE] = r
        # --- the compass correction ------------------------------------------------------
        if not gated and h > 0.0:
            # the running mean of compass − heading until the correction has run for tau,
            # then the time constant tau: the start's compass error does not linger
            state[A_CORR_T] = min(tau, state[A_CORR_T] + h)
            t_c = rest_corr_tau if state[A_REST] == 1.0 else tau
            e = wrap180_scalar(c[k] - state[EST])
            dev = wrap180_scalar(e - state[A_DIFF])
            moving = state[A_REST] == 0.0
            # the compass's usual disagreement follows it while the walker moves (a bias
            # makes it grow slowly), never while standing still
            if moving:
                state[A_DIFF] += h / (reject_s + h) * dev
            # at rest, where the correction is strong, a compass that departs from that
            # (steel at a photo spot turning the field, which |m| and the dip do not show)
            # is not followed: standing still, the gyro holds the heading
            if reject_deg <= 0.0 or moving or abs(dev) <= reject_deg:
                state[EST] += h / min(state[A_CORR_T], t_c) * e
                if moving:
                    state[A_BIAS] += h * k_bias * e
        out[k] = state[EST]


def _backward_state(end: np.ndarray, g_last: float, tau: float) -> np.ndarray:
    """The state a backward pass starts in: the forward pass's `end`, in reversed time
    (the rate and its bias change sign), with the rest run and the chip-angle sums begun
    again and the correction taken as settled."""
    s = end.copy()
    s[A_BIAS] = -end[A_BIAS]
    s[PREV_RATE] = -end[PREV_RATE]
    s[CARRY] = 0.0
    s[A_RUN_T] = 0.0
    s[A_RUN_INT] = 0.0
    s[A_RUN_G0] = end[EST]
    s[A_RUN_C0] = end[A_CUNW]
    s[A_REST] = 0.0
    s[A_DIST_T] = 0.0
    s[A_TRAP_SUM] = 0.0
    s[A_CHIP_SUM] = 0.0
    s[A_PREV_G] = g_last
    s[A_CORR_T] = tau
    return s


def smooth(c, w, dt, anorm, mnorm, sdip, g, prm, end, forward, smooth_s, t_s=None,
           used=None) -> np.ndarray:
    """The forward pass `forward` (whose kernel ended in state `end`) averaged with a
    backward pass over the same records (module docstring): a new array, NaN where the
    forward pass had not started, and a record the kernel skipped holding the value before
    it, as the forward pass holds it. t_s: the records' times (default: the intervals
    summed); used: the records the kernel uses (`_usable`, when already known). `smooth_s`
    <= 0 or a walk too short: `forward` as it is."""
    n = len(forward)
    ok = np.flatnonzero(np.isfinite(forward))
    if smooth_s <= 0.0 or n < 3 or len(ok) == 0 or end[INIT] == 0.0:
        return forward
    k0 = int(ok[0])
    idx = np.arange(n - 2, k0 - 1, -1)          # the records before the last, backwards

    def rev(a):
        return np.ascontiguousarray(a[idx], dtype=np.float64)
    back = np.empty(len(idx))
    adaptive_kernel(rev(c), -rev(w), np.ascontiguousarray(dt[idx + 1], dtype=np.float64),
                    rev(anorm), rev(mnorm), rev(sdip), rev(g), prm,
                    _backward_state(end, float(g[n - 1]), float(prm[P_TAU])), back)
    if t_s is None:
        t = np.cumsum(np.where(np.isfinite(dt) & (dt > 0.0), dt, 0.0))
    else:
        t = np.asarray(t_s, dtype=np.float64)
    t = t - t[k0]
    # the forward pass weighs in over smooth_s from the walk's start, where it settles; the
    # backward pass starts settled (from the forward pass's end) and weighs fully throughout
    w_f = np.clip(t / smooth_s, 0.0, 1.0)
    out = forward.copy()
    b = np.empty(n)
    b[idx] = back
    b[n - 1] = forward[n - 1]
    seg = slice(k0, n)
    d = np.mod(b[seg] - forward[seg] + 180.0, 360.0) - 180.0
    d = np.where(np.isfinite(d), d, 0.0)        # a record the backward pass skipped
    out[seg] = forward[seg] + d / (1.0 + w_f[seg])
    if used is None:
        used = _usable(c, w, dt, anorm, mnorm, sdip)
    skipped = np.flatnonzero(~used[k0 + 1:]) + k0 + 1
    for k in skipped.tolist():              # held, as the forward pass holds it
        out[k] = out[k - 1]
    return out


def whole_walk(c, w, dt, anorm, mnorm, sdip, g, settings, t_s=None) -> np.ndarray:
    """The adaptive heading of a whole walk (the batch series): the compass's lag taken
    out (found once), the kernel's forward pass, and that averaged with the backward pass
    (`smooth`). NaN where the forward pass had not started, as the kernel leaves it."""
    ok = _usable(c, w, dt, anorm, mnorm, sdip)
    ca = compass_for(c, w, dt, settings, ok)
    prm = adaptive_params(settings)
    end = np.zeros(A_STATE_LEN)
    forward = np.empty(len(c))
    adaptive_kernel(ca, w, dt, anorm, mnorm, sdip, g, prm, end, forward)
    return smooth(ca, w, dt, anorm, mnorm, sdip, g, prm, end, forward,
                  float(settings.adaptive_smooth_s), t_s, ok)


#: `rig_iron_xy`: the walk has faced every way once the gyro's integrated heading spans
#: this much (degrees)
IRON_TURN_DEG = 360.0
#: ... and the fit is made again without the readings farthest from the first circle (the
#: disturbances'): this share of them is kept
IRON_KEEP = 0.9


def rig_iron_xy(mx, my, turned):
    """The centre (gauss) of the circle the magnetometer's horizontal components trace as
    the walk turns, or None when the walk has not faced every way (then the circle is not
    determined: an out-and-back walk traces two short arcs). `turned`: the gyro method's
    heading, degrees, unwrapped, NaN before it starts (not the compass's: a disturbed
    compass sweeps through headings the walker never faced).

    The rig's own iron (hard iron, and the Earth's vertical field the torso's lean puts on
    the x axis) shifts that circle off zero, so that the raw |m| rises and falls with the
    heading by ±10 % and more, as much as the disturbances the gate looks for: taking the
    centre out makes |m| steady around a lap (the gate's field need not be the Earth's,
    only steady). Least squares on x² + y² = 2ax + 2by + c, fitted again on the
    IRON_KEEP of readings nearest the first circle. (Medians per 10° of the turned heading,
    which would weigh a long rest as one sector, did worse where the gyro's bias is wrong:
    its integral then misplaces the sectors.)"""
    ok = np.isfinite(mx) & np.isfinite(my) & np.isfinite(turned)
    n = int(ok.sum())
    if n < 16:
        return None
    if float(np.ptp(turned[ok])) < IRON_TURN_DEG:
        return None
    x, y = mx[ok], my[ok]
    keep = np.ones(n, dtype=bool)
    for _ in range(2):
        a = np.column_stack((2.0 * x[keep], 2.0 * y[keep], np.ones(int(keep.sum()))))
        cx, cy, c = np.linalg.lstsq(a, x[keep] ** 2 + y[keep] ** 2, rcond=None)[0]
        r = math.sqrt(max(c + cx * cx + cy * cy, 0.0))
        off = np.abs(np.hypot(x - cx, y - cy) - r)
        keep = off <= np.quantile(off, IRON_KEEP)
    return float(cx), float(cy)


def gate_field(p, settings):
    """(|m|, sin dip) for the gate of a whole walk (`Prepared` p) filtered both ways: with
    the rig's iron taken out (`rig_iron_xy`, through p's `iron_free`) where the walk
    determines it and no magnetometer calibration is given. The forward pass alone
    (adaptive_smooth_s = 0) is what a live filter gives, which cannot fit the walk's circle
    before the walk is over: it keeps p's own, as the live filter does."""
    if settings.adaptive_smooth_s <= 0.0:
        return p.mnorm, p.sdip
    return p.iron_free


#: `compass_lag`: the means taken out over this long (s) before the regression
LAG_WINDOW_S = 20.0
#: ... and the lag found is kept within these bounds (s)
LAG_RANGE_S = (0.0, 1.0)
#: a live filter, which cannot look at the whole walk, takes this for adaptive_compass_lag_s
#: = auto (about what the accuracy set's walks give)
DEFAULT_COMPASS_LAG_S = 0.2


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    """The centred mean of x over n samples (fewer at the ends)."""
    c = np.concatenate(([0.0], np.cumsum(x)))
    k = np.arange(len(x))
    lo, hi = np.maximum(k - n // 2, 0), np.minimum(k + n // 2 + 1, len(x))
    return (c[hi] - c[lo]) / (hi - lo)


def compass_lag(compass, rate, dt, usable=None) -> float:
    """How far the compass trails the gyro in turns (s), from the walk (module docstring);
    0 where the walk does not turn enough to tell. usable: the records the kernel uses
    (default: those with a compass, a rate and an interval)."""
    compass, rate, dt = (np.asarray(a, dtype=np.float64) for a in (compass, rate, dt))
    ok = np.isfinite(compass) & np.isfinite(rate) & np.isfinite(dt)
    if usable is not None:
        ok &= usable
    valid = np.isfinite(dt) & (dt > 0.0)
    step = np.where(valid, dt, 0.0)
    if ok.sum() < 16 or not np.any(step > 0):
        return 0.0
    c, w = compass[ok], rate[ok]
    # each used record's interval since the one used before it, as the kernel takes it: a
    # skipped record's carried over, none across a pause
    t = np.cumsum(step)[ok]
    pauses = np.cumsum(~valid)[ok]
    h = np.diff(t, prepend=t[0])
    h[np.diff(pauses, prepend=pauses[0]) > 0] = 0.0
    g = np.cumsum(w * h)                              # the gyro's own heading change
    d = np.degrees(np.unwrap(np.radians(c - g)))      # compass − gyro, continuous
    if not np.any(h > 0.0):
        return 0.0
    n = max(3, int(round(LAG_WINDOW_S / float(np.median(h[h > 0.0])))))
    dh, wh = d - _moving_mean(d, n), w - _moving_mean(w, n)
    den = float(np.sum(wh * wh))
    if den <= 0.0:
        return 0.0
    return float(np.clip(-float(np.sum(dh * wh)) / den, *LAG_RANGE_S))


def _usable(c, w, dt, anorm, mnorm, sdip) -> np.ndarray:
    """The records the kernel uses (every input finite)."""
    return (np.isfinite(c) & np.isfinite(w) & np.isfinite(dt) & np.isfinite(anorm)
            & np.isfinite(mnorm) & np.isfinite(sdip))


def usable(p) -> np.ndarray:
    """`_usable` of a prepared walk (`filters.Prepared`)."""
    return _usable(p.compass, p.rate, p.dt, p.anorm, p.mnorm, p.sdip)


def compass_for(compass, rate, dt, settings, usable=None) -> np.ndarray:
    """The compass the adaptive kernel compares with: moved forward by its lag × the rate
    (`adaptive_compass_lag_s`, or found from these records for 'auto')."""
    lag = settings.adaptive_compass_lag_s
    lag = compass_lag(compass, rate, dt, usable) if lag == "auto" else float(lag)
    if lag == 0.0:
        return compass
    return np.ascontiguousarray(np.mod(compass + lag * rate, 360.0))
