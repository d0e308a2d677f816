"""Random but plausible records, for tests and benchmarks that need a log of any size fast.

Unlike `simulate`, nothing here walks: values are drawn independently per record within the
ranges the decoder accepts, so a log of millions of records takes a fraction of a second.
"""
from __future__ import annotations

import numpy as np

from ..formats.records import TICKS_PER_SECOND, empty_records

#: the first timestamp of thesis Appendix D (year 0377: the rig's clock was never set)
T0 = 118_654_020_909_560_684


def random_records(n: int, seed=0, t0: int = T0, period_s: float = 1 / 30,
                   jitter: float = 0.2, snapshot_rate: float = 0.02) -> np.ndarray:
    """n plausible records about `period_s` apart (each interval varied by `jitter`, a
    fraction), with varied sensor values and a snapshot on about `snapshot_rate` of them.

    seed: an int or a numpy Generator. The same arguments give the same records.
    """
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    r = empty_records(n)
    dt = (period_s * (1 + jitter * rng.standard_normal(n))).clip(0.01, 0.2)
    elapsed = np.concatenate(([0], np.cumsum(dt[1:])))
    r["timestamp"] = t0 + (elapsed * TICKS_PER_SECOND).astype(np.int64)
    r["camera_yaw"] = rng.uniform(0, 360, n)
    r["camera_pitch"] = rng.uniform(-40, 40, n)
    r["camera_roll"] = rng.uniform(-20, 20, n)
    r["sonar_range"] = rng.integers(6, 255, n)
    r["compass_heading"] = rng.uniform(0, 360, n)
    r["gyro_angle_raw"] = rng.integers(0, 360, n)
    r["left_leg_gyro"] = rng.integers(700, 1000, n)
    r["right_leg_gyro"] = rng.integers(700, 1000, n)
    r["category"] = rng.integers(1, 5, n)
    r["snapshot"][:, 0] = rng.random(n) < snapshot_rate
    r["gyro_rate"] = rng.normal(0, 30, n)
    for k in ("mag_x", "mag_y", "mag_z"):
        r[k] = rng.normal(0, 0.3, n)
    r["acc_x"] = rng.normal(0, 0.1, n)
    r["acc_y"] = rng.normal(0, 0.1, n)
    r["acc_z"] = rng.normal(-1, 0.1, n)
    return r
