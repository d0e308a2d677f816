"""Magnetometer hard/soft-iron calibration from a rotation recording (thesis §6.2.1.3, Figs 51-52).

Turned through many orientations in a uniform field, an ideal magnetometer traces a sphere
centred on zero; hard iron moves the centre (Figure 51's offset ellipses) and soft iron
stretches the sphere into an ellipsoid (its non-circular ones). `MagCalibration.fit` finds
that ellipsoid by least squares (Q. Li and J. G. Griffiths, "Least squares ellipsoid specific
fitting", 2004: the general quadric

    a x² + b y² + c z² + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z + d = 0

with the ellipsoid constraint 4J − I² = 1; for axis ratios beyond about 2, which that
constraint excludes, the unconstrained quadric of least algebraic error), and turns it into
MATLAB `magcal`'s form:

    corrected = (m − hard_iron) @ soft_iron

where hard_iron is the ellipsoid's centre and soft_iron the symmetric matrix square root that
maps the ellipsoid onto a sphere whose radius, `field_g`, is the geometric mean of its
semi-axes (so det(soft_iron) = 1, as `magcal` does). `residual` is the spread (standard
deviation ÷ mean) of |corrected| over the recording: the quality of the fit.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from ...errors import SimsError

FORMAT = "sims-mag-calibration"
#: fewer readings than this cannot pin down the nine ellipsoid parameters reliably
MIN_SAMPLES = 50
#: the corrected readings' directions must spread this much along every axis (the second
#: moment of unit vectors is 1/3 on every axis for full coverage, 0 along the axis of a
#: recording that only turned in one plane)
#: a loaded calibration's hard iron beyond this (gauss) is refused as damaged
MAX_HARD_IRON_G = 16.0
#: ... and a soft-iron matrix that stretches one axis more than this much over another
MAX_SOFT_IRON_CONDITION = 100.0
MIN_COVERAGE = 0.03
#: the raw readings' smallest variance must be at least this fraction of the largest
#: (a recording turned about one axis only lies nearly in a plane: ~0.003 for a level walk;
#: the simulator's spin gives 0.14)
MIN_FLATNESS = 0.03
#: refuse a fit whose corrected |m| still spreads more than this (not an ellipsoid)
MAX_RESIDUAL = 0.05


@dataclass(frozen=True)
class MagCalibration:
    hard_iron: np.ndarray           # (3,) gauss: the ellipsoid's centre
    soft_iron: np.ndarray           # (3, 3) symmetric correction matrix, det 1
    field_g: float = float("nan")   # radius of the corrected sphere, gauss
    residual: float = float("nan")  # std/mean of |corrected| over the fitted readings
    samples: int = 0
    source: str = ""

    def __post_init__(self):
        h = np.array(self.hard_iron, dtype=np.float64).reshape(-1)
        s = np.array(self.soft_iron, dtype=np.float64)
        if h.shape != (3,) or s.shape != (3, 3):
            raise SimsError("magnetometer calibration: hard_iron must be 3 values and "
                            "soft_iron 3 × 3")
        if not (np.all(np.isfinite(h)) and np.all(np.isfinite(s))):
            raise SimsError("magnetometer calibration: values must be finite numbers")
        if abs(np.linalg.det(s)) < 1e-9:
            raise SimsError("magnetometer calibration: soft_iron matrix is singular")
        object.__setattr__(self, "hard_iron", h)
        object.__setattr__(self, "soft_iron", s)

    # --- use ------------------------------------------------------------------------------
    def apply(self, mag) -> np.ndarray:
        """Corrected readings, (n, 3) or (3,) like `mag`: (m − hard_iron) @ soft_iron.

        Summed term by term in a fixed order rather than by the matrix product: BLAS takes
        another kernel for one row than for many, whose last bits differ, and a live filter
        fed one record at a time must give exactly the batch series."""
        d = np.asarray(mag, dtype=np.float64) - self.hard_iron
        s = self.soft_iron
        return (d[..., 0:1] * s[0] + d[..., 1:2] * s[1]) + d[..., 2:3] * s[2]

    def apply_xyz(self, mx, my, mz):
        """`apply` on separate component arrays; returns three arrays."""
        c = self.apply(np.stack([np.asarray(mx, np.float64), np.asarray(my, np.float64),
                                 np.asarray(mz, np.float64)], axis=-1))
        return c[..., 0], c[..., 1], c[..., 2]

    # --- fitting --------------------------------------------------------------------------
    @classmethod
    def fit(cls, mag_xyz, source: str = "") -> "MagCalibration":
        """Least-squares ellipsoid fit of readings (n, 3) in gauss (non-finite rows dropped).

        Raises SimsError when the readings are too few, do not cover enough orientations, or
        do not lie on an ellipsoid."""
        where = f"{source}: " if source else ""
        m = np.asarray(mag_xyz, dtype=np.float64)
        if m.ndim != 2 or m.shape[1] != 3:
            raise SimsError(f"{where}magnetometer readings must be an (n, 3) array")
        m = m[np.all(np.isfinite(m), axis=1)]
        n = len(m)
        if n < MIN_SAMPLES:
            raise SimsError(f"{where}{n} magnetometer readings; a calibration needs at least "
                            f"{MIN_SAMPLES} taken while turning the rig through many "
                            "orientations")
        mu = m.mean(axis=0)
        x = m - mu
        scale = math.sqrt(float(np.mean(np.sum(x * x, axis=1))))
        ev = np.linalg.eigvalsh(np.cov(x.T)) if scale > 0 else np.zeros(3)
        if scale <= 0 or ev[0] < MIN_FLATNESS * ev[2]:
            raise SimsError(f"{where}the readings cover too few orientations (they lie "
                            "nearly in a plane): turn the rig about more than one axis")
        centre_n, a_n = _li_fit(x / scale)
        if centre_n is None:          # Li's constraint excludes axis ratios above ~2
            centre_n, a_n = _quadric_fit(x / scale)
        if centre_n is None:
            raise SimsError(f"{where}the magnetometer readings do not fit an ellipsoid "
                            "(degenerate fit): record a slow turn through many orientations")
        centre = mu + scale * centre_n
        a = a_n / scale ** 2
        lam, vec = np.linalg.eigh(a)
        radius = float(np.prod(lam) ** (-1.0 / 6.0))
        soft = (vec * np.sqrt(lam)) @ vec.T * radius
        soft = 0.5 * (soft + soft.T)
        corrected = (m - centre) @ soft
        r = np.linalg.norm(corrected, axis=1)
        residual = float(np.std(r) / np.mean(r))
        u = corrected / r[:, None]
        coverage = float(np.linalg.eigvalsh(u.T @ u / n)[0])
        if coverage < MIN_COVERAGE:
            raise SimsError(f"{where}the recording does not cover enough orientations "
                            f"(coverage {coverage:.3f}, need {MIN_COVERAGE}): turn the rig "
                            "about every axis")
        if not residual <= MAX_RESIDUAL:
            raise SimsError(f"{where}the readings do not lie on an ellipsoid (|m| spreads "
                            f"{100 * residual:.1f} % after the fit, at most "
                            f"{100 * MAX_RESIDUAL:.0f} %): is there interference nearby?")
        return cls(centre, soft, radius, residual, n, source)

    @classmethod
    def fit_file(cls, dat_path) -> "MagCalibration":
        """Fit the magnetometer readings of a rotation recording (any walk input)."""
        from ..walk import Walk
        walk = Walk.load(dat_path)
        mag = np.stack([walk.field("mag_x"), walk.field("mag_y"), walk.field("mag_z")], axis=1)
        return cls.fit(mag, source=os.fspath(dat_path))

    def check(self) -> None:
        """SimsError for values no real calibration has (so a damaged file is refused)."""
        h, s = self.hard_iron, self.soft_iron
        if h.shape != (3,) or not np.isfinite(h).all() or np.abs(h).max() > MAX_HARD_IRON_G:
            raise SimsError(f"hard_iron_g must be three finite values within "
                            f"±{MAX_HARD_IRON_G:g} gauss")
        if s.shape != (3, 3) or not np.isfinite(s).all():
            raise SimsError("soft_iron must be a 3 × 3 matrix of finite values")
        sv = np.linalg.svd(s, compute_uv=False)
        if np.linalg.det(s) <= 0 or sv[-1] <= 0 or sv[0] / sv[-1] > MAX_SOFT_IRON_CONDITION \
                or sv[0] > 1e3 or sv[-1] < 1e-3:
            raise SimsError("soft_iron is not a plausible correction (singular, mirrored or "
                            "stretching one axis more than "
                            f"{MAX_SOFT_IRON_CONDITION:g} times another)")
        if np.isfinite(self.field_g) and not 0 < self.field_g <= 16:
            raise SimsError(f"field_g {self.field_g:g} is outside (0, 16] gauss")

    # --- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"format": FORMAT, "version": 1,
                "hard_iron_g": [float(v) for v in self.hard_iron],
                "soft_iron": [[float(v) for v in row] for row in self.soft_iron],
                "field_g": _num(self.field_g), "residual": _num(self.residual),
                "samples": int(self.samples), "source": self.source,
                "apply": "corrected = (m - hard_iron_g) @ soft_iron"}

    @classmethod
    def from_dict(cls, d: dict) -> "MagCalibration":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise SimsError(f"not a {FORMAT} file")
        version = d.get("version")
        if version != 1 or isinstance(version, bool):
            raise SimsError(f"version {version!r} is not one this SIMS reads (1); it was "
                            f"written by another version")
        try:
            cal = cls(np.array(d["hard_iron_g"], dtype=np.float64),
                      np.array(d["soft_iron"], dtype=np.float64),
                      float(d.get("field_g") if d.get("field_g") is not None else "nan"),
                      float(d.get("residual") if d.get("residual") is not None else "nan"),
                      int(d.get("samples", 0)), str(d.get("source", "")))
            cal.check()
            return cal
        except KeyError as e:
            raise SimsError(f"missing {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise SimsError(f"bad value: {e}") from None

    def to_json(self, path, outputs=None) -> None:
        """Write the calibration through `outputs` (`output.Outputs`; never over an input)."""
        from ...output import Outputs
        (outputs or Outputs()).write_text(path, json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def from_json(cls, path) -> "MagCalibration":
        """Read a calibration file; a missing, unreadable or corrupt one is a SimsError
        naming it."""
        from ...errors import load_json
        d = load_json(path, "magnetometer calibration file")
        try:
            return cls.from_dict(d)
        except SimsError as e:
            msg = str(e).removeprefix("magnetometer calibration: ")
            raise SimsError(f"{path}: not a usable magnetometer calibration: {msg}") from None


def _design(x):
    px, py, pz = x[:, 0], x[:, 1], x[:, 2]
    return np.stack([px * px, py * py, pz * pz, 2 * py * pz, 2 * px * pz, 2 * px * py,
                     2 * px, 2 * py, 2 * pz, np.ones_like(px)])


def _li_fit(x: np.ndarray):
    """Centre (3,) and matrix A (3, 3, positive definite) of the ellipsoid
    (p − centre)ᵀ A (p − centre) = 1 fitted to points x (n, 3) with Li and Griffiths'
    constraint 4J − I² = 1; (None, None) if that gives no ellipsoid."""
    d = _design(x)
    s = d @ d.T
    s11, s12, s22 = s[:6, :6], s[:6, 6:], s[6:, 6:]
    k = 4.0
    c = np.zeros((6, 6))
    c[:3, :3] = k / 2 - 1
    np.fill_diagonal(c[:3, :3], -1.0)
    c[3:, 3:] = np.diag([-k, -k, -k])
    try:
        s22_s21 = np.linalg.solve(s22, s12.T)
        e, v = np.linalg.eig(np.linalg.solve(c, s11 - s12 @ s22_s21))
    except np.linalg.LinAlgError:
        return None, None
    e = np.real(e)
    if not np.all(np.isfinite(e)) or e.max() <= 0:
        return None, None
    v1 = np.real(v[:, int(np.argmax(e))])
    return _ellipsoid(np.concatenate([v1, -s22_s21 @ v1]))


def _quadric_fit(x: np.ndarray):
    """As `_li_fit`, with the general quadric of least algebraic error (|v| = 1)."""
    try:
        v = np.linalg.svd(_design(x).T, full_matrices=False)[2][-1]
    except np.linalg.LinAlgError:
        return None, None
    return _ellipsoid(v)


def _ellipsoid(v):
    """Centre and matrix of the quadric with coefficients v (10,), if it is an ellipsoid."""
    if not np.all(np.isfinite(v)):
        return None, None
    a_, b_, c_, f_, g_, h_ = v[:6]
    u = v[6:9]
    m = np.array([[a_, h_, g_], [h_, b_, f_], [g_, f_, c_]])
    try:
        centre = -np.linalg.solve(m, u)
    except np.linalg.LinAlgError:
        return None, None
    kk = float(centre @ m @ centre - v[9])
    if not math.isfinite(kk) or kk == 0:
        return None, None
    a = m / kk
    lam = np.linalg.eigvalsh(0.5 * (a + a.T))
    if not np.all(lam > 0):
        return None, None
    return centre, 0.5 * (a + a.T)


def _num(v):
    return float(v) if math.isfinite(v) else None
