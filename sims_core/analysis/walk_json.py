"""The JSON of a processed walk (SPEC §4's `sims process`): what the command writes and the
window's automation surface returns, made in one place."""
from __future__ import annotations


def process_json(p, evaluation=None, match=None, photos_dir=None) -> dict:
    """The `sims process` JSON of SPEC §4 for a Processed walk: with `evaluation` (against
    reference annotations) as its `evaluation`, and with a photo `match` (of the folder
    `photos_dir`) its photos' files, angles of view and `photo_match` filled in. A route
    corrected with constraints gives its corrected steps and viewpoints, with `units`,
    `constraints` (each with its residual), `correction` and the `uncorrected` route;
    `loop_closure` and `path_length` stay those of the route as walked (the measurement)."""
    walk, route = p.walk, p.route
    rec = walk.records
    dec = walk.decode.summary() if walk.decode is not None else {
        "records": len(walk), "partial_bytes": 0, "skipped_bytes": 0}
    steps = [{"t_s": round(float(t), 4), "x": round(float(x), 4), "y": round(float(y), 4)}
             for t, x, y in zip(route.steps.t_s, route.x, route.y)]
    vps = []
    for vp in route.viewpoints:
        photos = []
        for r in vp.records.tolist():
            photos.append({"record": int(r), "t_s": round(float(walk.t_s[r]), 4), "file": None,
                           "yaw": round(float(rec["camera_yaw"][r]), 3),
                           "pitch": round(float(rec["camera_pitch"][r]), 3),
                           "roll": round(float(rec["camera_roll"][r]), 3),
                           "range_in": int(rec["sonar_range"][r]),
                           "category": int(rec["category"][r]),
                           "focal_mm": None, "hfov": None, "vfov": None})
        vps.append({"x": round(vp.x, 4), "y": round(vp.y, 4), "t_s": round(vp.t_s, 4),
                    "after_step": vp.after_step, "photos": photos})
    out = {
        "source": walk.source, "records": int(dec["records"]),
        "partial_bytes": int(dec["partial_bytes"]), "skipped_bytes": int(dec["skipped_bytes"]),
        "duration_s": round(walk.duration_s, 3), "method": p.method,
        "settings": p.settings.to_dict(), "gyro_bias_applied": round(p.gyro_bias, 4),
        "step_count": len(route.steps), "steps": steps,
        "path_length": round(route.path_length, 4),
        "loop_closure": {"error": round(route.loop_closure_error, 4),
                         "percent_of_path": round(route.loop_closure_percent, 3)},
        "viewpoints": vps,
        "photo_match": {"offset_s": None, "matched": 0, "unmatched_photos": [],
                        "unmatched_snapshots": [int(r) for vp in route.viewpoints
                                                for r in vp.records.tolist()]},
        "notes": p.notes,
        "units": p.units,
    }
    if p.correction is not None:
        from ..processing.correction import corrected_json
        out.update(corrected_json(p.walked, p.correction, p.constraints))
        walked = p.walked
        out["loop_closure"] = {"error": round(walked.loop_closure_error, 4),
                               "percent_of_path": round(walked.loop_closure_percent, 3)}
        out["path_length"] = round(walked.path_length, 4)
    if evaluation is not None:
        out["evaluation"] = evaluation
    if match is not None:
        from ..photos.matching import apply_to_process_json
        apply_to_process_json(out, match, photos_dir)
    return out
