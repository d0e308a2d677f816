"""The Problems panel's rows: what went wrong with a walk's log, its processing, its
reference and its photos, one plain sentence each, and the clock offset in words."""
from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass
class Problem:
    kind: str                   # damaged bytes | photo file | unmatched photo | ...
    subject: str                # the file (or record) it is about
    text: str
    details: str = ""           # for the curious: a raw value (the tooltip, the appendix)
    info: bool = False          # information, not something to check (the clock, found)


def offset_words(seconds: float) -> str:
    """A clock offset a person can read: '+1634 y 183 d 05:29:06.1', '−2 min 03.5 s'."""
    sign = "−" if seconds < 0 else "+"
    s = abs(float(seconds))
    years, s = divmod(s, 365.2425 * 86400)
    days, s = divmod(s, 86400)
    h, s = divmod(s, 3600)
    mnt, s = divmod(s, 60)
    if years or days:
        return (f"{sign}{int(years)} y " if years else sign) + f"{int(days)} d " \
            f"{int(h):02d}:{int(mnt):02d}:{s:04.1f}"
    if h:
        return f"{sign}{int(h)} h {int(mnt):02d} min {s:04.1f} s"
    if mnt:
        return f"{sign}{int(mnt)} min {s:04.1f} s"
    return f"{sign}{s:.1f} s"


def find(walk, processed, m, log_path, photos_dir, reference_error,
         correction_error=None, origin=None) -> list:
    """What the Problems panel lists for a walk, its processing and its photo match `m`
    (`origin`: how its offset came about, `clock.ORIGINS`)."""
    out = []
    if correction_error:
        out.append(Problem("route correction", "", correction_error))
    for note in walk.notes:
        kind = "damaged bytes" if "damaged" in note or "incomplete" in note else "log"
        out.append(Problem(kind, os.path.basename(walk.source), note))
    for note in processed.notes:
        if note not in walk.notes:
            kind = "route correction" if note.startswith("the constraints") else "processing"
            out.append(Problem(kind, os.path.basename(walk.source), note))
    if reference_error:
        subject, _, text = reference_error.partition(": ")
        out.append(Problem("reference", os.path.basename(subject), text or subject))
    if log_path is not None and photos_dir is None and len(walk.snapshot_idx):
        out.append(Problem("photos", "", f"no photo folder: the {len(walk.snapshot_idx)} "
                           f"snapshot(s) show no photos (File ▸ Open photo folder)"))
    if m is not None:
        found = m.offset_s is not None
        if not found:
            # first, why the photos' times settle no offset (too few pairs, chance, a
            # tie): every photo and snapshot is unmatched for that one reason
            out.append(Problem("clock offset", "", "not found: " + (
                m.refused or "no photo matches a snapshot")
                + "; give the offset (Photos ▸ Clock offset)"))
        for p in m.problems:
            subject, _, text = p.partition(": ")
            out.append(Problem("photo file", os.path.basename(subject), text or p))
        for name in m.unmatched_photos:
            out.append(Problem("unmatched photo", name,
                               "no snapshot of the walk at its time (taken with the rig "
                               "off, or from another walk)" if found
                               else "not matched: no clock offset"))
        if found:
            for r in m.unmatched_snapshots:
                out.append(Problem("unmatched snapshot", f"record {int(r)}",
                                   f"no photo at {walk.t_s[int(r)]:.1f} s (deleted from "
                                   f"the camera?)"))
            from sims_core.photos import clock
            out.append(Problem("clock", "", clock.describe(walk, m, origin),
                               details=clock.offset_details(m), info=True))
        elif m.unmatched_snapshots:
            n = len(m.unmatched_snapshots)
            out.append(Problem("unmatched snapshot", f"{n} record(s)",
                               f"no photo matched to the walk's {n} snapshot(s): no "
                               f"clock offset"))
        for note in m.notes:
            if note.startswith(("nearly ambiguous", "weak match")):
                out.append(Problem("clock offset", "", note.replace(
                    "(offset_s)", "(Photos ▸ Clock offset)")))
    return out
