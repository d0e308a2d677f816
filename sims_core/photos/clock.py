"""The walk's real date and times. The rig's clock is often never set (it then reads the
year 0377); the camera's is set by hand. When the rig's is not set and photos matched, the
walk's times come from the camera's clock through the estimated offset; the offset itself
is described as what it is, its raw value kept for the details."""
from __future__ import annotations

from ..formats.records import TICKS_PER_SECOND
from ..words import plural
from .photowalk import rig_datetime

#: a rig clock reading a year before this was never set
SET_FROM_YEAR = 1990
#: a rig clock set but further than this from the camera's (s) is not believed: a day is
#: more than any time zone's difference, so it is a clock set wrong (or reset), and the
#: camera's, which the inspector sets, gives the times
FAR_S = 86400.0


def rig_clock_set(walk) -> bool:
    """Whether the rig's clock was set (its first record reads a plausible year)."""
    if not len(walk):
        return False
    try:
        return rig_datetime(int(walk.records["timestamp"][0])).year >= SET_FROM_YEAR
    except Exception:
        return False


def rig_clock_trusted(walk, match) -> bool:
    """Whether the walk's times are the rig's own: its clock was set, and the photos (when
    they settle an offset) put the camera's within FAR_S of it."""
    if not rig_clock_set(walk):
        return False
    return match is None or match.offset_s is None or abs(match.offset_s) <= FAR_S


def wall_time(walk, match, record: int) -> tuple:
    """(datetime or None, which clock: "rig" | "camera" | None) of one record: the rig's
    time when its clock is trusted (`rig_clock_trusted`), else the camera's through the
    offset, else None."""
    ticks = int(walk.records["timestamp"][int(record)])
    if rig_clock_trusted(walk, match):
        return rig_datetime(ticks), "rig"
    if match is not None and match.offset_s is not None:
        try:
            return rig_datetime(ticks + int(round(match.offset_s * TICKS_PER_SECOND))), \
                "camera"
        except Exception:
            return None, None
    return None, None


def walk_span(walk, match) -> tuple:
    """(start, end, which clock) of the walk in wall-clock time, or (None, None, None)."""
    if not len(walk):
        return None, None, None
    a, clock = wall_time(walk, match, 0)
    b, _ = wall_time(walk, match, len(walk) - 1)
    return a, b, clock


ORIGINS = {"estimated": "", "given": "; the offset was set by hand (Photos ▸ Clock offset)",
           "session": "; the offset is the one the session was saved with"}


def describe(walk, match, origin: str | None = None) -> str:
    """The clock in words: where the walk's times come from and how well they agree (the
    raw offset is for the details, `offset_details`). `origin`: how the offset came about,
    one of ORIGINS ("given" when the match was given an offset, "estimated" otherwise)."""
    set_ = rig_clock_set(walk)
    if match is None or match.offset_s is None:
        return ("rig clock" if set_ else
                "rig clock not set and no photo matched: times are time into the walk")
    agree = ""
    if match.residuals:
        worst = max(abs(e) for e in match.residuals)
        agree = f", {plural(match.matched, 'photo')} agree within {max(worst, 0.05):.1f} s"
    if origin is None:
        origin = "given" if match.method == "manual" else "estimated"
    how = ORIGINS.get(origin, "")
    off = match.offset_s
    if not set_:
        return f"rig clock not set; times from the camera{agree}{how}"
    if abs(off) > FAR_S:
        return (f"rig clock set wrong (the camera's is {_span(abs(off))} "
                f"{'ahead' if off > 0 else 'behind'}); times from the camera{agree}{how}")
    if abs(off) < 0.5:
        return f"rig and camera clocks agree{agree}{how}"
    return f"camera {'ahead of' if off > 0 else 'behind'} the rig by {_span(abs(off))}" \
        f"{agree}{how}"


def offset_details(match) -> str:
    """The raw offset, for the details: 'camera − rig = 51583556546.156 s, median residual
    0.179 s'."""
    if match is None or match.offset_s is None:
        return ""
    resid = "" if match.residual_s is None else f", median residual {match.residual_s:.3f} s"
    return f"camera − rig = {match.offset_s:.3f} s{resid}"


def _span(s: float) -> str:
    if s < 120:
        return f"{s:.1f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    if s < 172800:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.0f} days"


def date_words(walk, match) -> str:
    """'2011-08-14 22:41–22:46 (camera clock)', or why there is no date."""
    a, b, clock = walk_span(walk, match)
    if a is None:
        return "unknown (the rig clock is not set and no photo matched)"
    end = b.strftime("%H:%M") if b.date() == a.date() else b.strftime("%Y-%m-%d %H:%M")
    return f"{a.strftime('%Y-%m-%d %H:%M')}–{end} ({clock} clock)"


def time_words(walk, match, record: int) -> str:
    """A record's wall-clock time for a table, or '—' when there is none."""
    t, _clock = wall_time(walk, match, record)
    return "—" if t is None else t.isoformat(sep=" ", timespec="milliseconds")


def walk_day(walk, match) -> str | None:
    """The walk's date as 'YYYY-MM-DD' (its start, wall-clock), or None when unknown."""
    a, _b, _clock = walk_span(walk, match)
    return None if a is None else a.strftime("%Y-%m-%d")
