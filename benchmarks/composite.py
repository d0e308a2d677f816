"""Composite of nine 10-megapixel photos on a 2,000-pixel canvas against decoding them alone.

    .venv/bin/python benchmarks/composite.py [--repeat 7] [--json OUT.json]

Renders once (into bench-data/composite/) nine 3648 × 2736 photos of the simulator's room
from one spot, a 3 × 3 fan of yaws and pitches with small rolls, as the ES15 at no zoom would
take them (51.9° × 40.1°), with sensor noise and vignetting, JPEG quality 90. Then, in the
same run and with the same files, it times the median of several rounds (the variants take
turns within each round) of

- decode: each photo decoded at the canvas's scale as `composite.decode_scaled` does (draft
  mode + Lanczos resize to the photo's size on the canvas), one after another, and with as
  many threads as the renderer's default workers;
- render: `composite.render` of the layout (decode, rotate, border, paste), with one worker
  thread and with the default number; and, with one worker, forcing every photo through
  the Lanczos resize before it is turned (the renderer skips that resize for a turned photo
  decoded within 4/3 of its canvas size, resampling it once instead of twice);
- composite: `composite.composite`, render plus writing the PNG and the JSON;

and prints each, the ratios of render to decode (like for like: one thread against one,
and the default workers against as many decoding threads) and the goals (render under 1 s,
at most 1.5 × decode).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from PIL import Image  # noqa: E402

from sims_core.photos import composite as cp  # noqa: E402
from sims_core.sim import options as sim_options, route as sim_route, scene  # noqa: E402
from sims_core.sim.common import angle_of_view, rng_for  # noqa: E402

DATA = os.path.join(ROOT, "bench-data", "composite")
W, H = 3648, 2736
SEED = 11
HFOV, VFOV = angle_of_view(6.3)


def shots():
    """(file, yaw, pitch, roll) of the nine photos: yaws 35° apart, pitches 28° apart."""
    rng = np.random.default_rng(SEED)
    out = []
    for r, pitch in enumerate((26.0, -2.0, -30.0)):
        for c, yaw in enumerate((-35.0, 0.0, 35.0)):
            out.append((f"BENCH_{3 * r + c + 1:02d}.JPG", float(np.mod(yaw + 20.0, 360.0)
                                                                 + rng.normal(0, 2)),
                        pitch + float(rng.normal(0, 2)), float(rng.normal(0, 4))))
    return out


def render_photo(scn, origin, yaw, pitch, roll, rng):
    """One full-size photo, ray cast a million pixels at a time (vignette and noise as the
    simulator's photos, slightly stronger noise as a 10-megapixel sensor has)."""
    d = scene.view_directions(yaw, pitch, roll, HFOV, W, H)
    col = np.empty((W * H, 3), dtype=np.float32)
    step = 1 << 20
    for a in range(0, len(d), step):
        dd = d[a:a + step]
        t, surf, u, z = scene.cast(scn, origin, dd)
        col[a:a + step] = scene.shade(scn, t, surf, u, z, dd)
    img = col.reshape(H, W, 3)
    xx = ((np.arange(W, dtype=np.float32) - W / 2) / (W / 2)) ** 2
    yy = ((np.arange(H, dtype=np.float32) - H / 2) / (H / 2)) ** 2
    vig = 1.0 - 0.18 * (xx[None, :] * W ** 2 + yy[:, None] * H ** 2) / (W ** 2 + H ** 2)
    img *= (255.0 * vig)[..., None]
    img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(3.0)
    np.clip(img, 0, 255, out=img)
    return np.rint(img).astype(np.uint8)


def make_photos():
    os.makedirs(DATA, exist_ok=True)
    plan = shots()
    if all(os.path.exists(os.path.join(DATA, f)) for f, *_ in plan):
        return plan
    o = sim_options.SimOptions(seed=SEED)
    route = sim_route.make_route(o, rng_for(SEED, "route"))
    scn = scene.build_scene(route, rng_for(SEED, "scene"))
    origin = (0.0, 0.0, 1.45)
    for f, yaw, pitch, roll in plan:
        path = os.path.join(DATA, f)
        if os.path.exists(path):
            continue
        print(f"rendering {f} ...", file=sys.stderr)
        img = render_photo(scn, origin, yaw, pitch, roll, rng_for(SEED, f))
        Image.fromarray(img).save(path + ".part", "JPEG", quality=90)
        os.replace(path + ".part", path)
    return plan


def interleaved(fns: dict, repeat: int) -> dict:
    """name → run times, the variants taking turns round after round so that a change in
    the machine's load affects them alike (one warm-up round first)."""
    for fn in fns.values():
        fn()
    runs = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            t = time.perf_counter()
            fn()
            runs[name].append(time.perf_counter() - t)
    return runs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", metavar="OUT")
    args = ap.parse_args(argv)

    plan = make_photos()
    items = [cp.CompositeItem(os.path.join(DATA, f), k, yaw, pitch, roll, HFOV, VFOV,
                              range_in=60 + 10 * k, focal_mm=6.3, category=1 + k % 4)
             for k, (f, yaw, pitch, roll) in enumerate(plan)]
    opts = cp.CompositeOptions(canvas_width=2000, border_px=4, highlight_category=2)
    one = cp.CompositeOptions(canvas_width=2000, border_px=4, highlight_category=2, workers=1)
    lay = cp.layout(items, opts)
    sizes = [(p.item.path, (p.image_width, p.image_height)) for p in lay.placements]

    def decode_all():
        for path, size in sizes:
            cp.decode_scaled(path, size)

    def decode_threads():
        with ThreadPoolExecutor(max_workers=opts.workers) as pool:
            list(pool.map(lambda s: cp.decode_scaled(*s), sizes))

    def render_all(o):
        img = cp.render(cp.layout(items, o), o)
        assert img.size == (lay.width, lay.height)

    def render_resize_first():
        slack, cp._SLACK = cp._SLACK, 1.0       # every photo resized, then turned
        try:
            render_all(one)
        finally:
            cp._SLACK = slack

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench.png")
        runs = interleaved({"decode": decode_all, "decode_threads": decode_threads,
                            "render_1_worker": lambda: render_all(one),
                            "render_1_worker_resize_first": render_resize_first,
                            "render": lambda: render_all(opts),
                            "composite": lambda: cp.composite(items, out, opts)}, args.repeat)
        png_mb = os.path.getsize(out) / 1e6
    med = {k: statistics.median(v) for k, v in runs.items()}
    t_dec, t_dec2, t_one, t_rf, t_ren, t_cmp = (med[k] for k in (
        "decode", "decode_threads", "render_1_worker", "render_1_worker_resize_first",
        "render", "composite"))

    _, decoded = cp.decode_scaled(*sizes[0])
    result = {
        "photos": len(items), "photo_size": [W, H],
        "photo_mb": round(sum(os.path.getsize(p) for p, _ in sizes) / len(sizes) / 1e6, 2),
        "canvas": [lay.width, lay.height], "px_per_deg": round(lay.px_per_deg, 3),
        "target_size_first": list(sizes[0][1]), "decoded_size_first": list(decoded),
        "repeat": args.repeat, "workers": opts.workers,
        "decode_s": round(t_dec, 4), "decode_threads_s": round(t_dec2, 4),
        "render_s": round(t_ren, 4),
        "render_1_worker_s": round(t_one, 4),
        "render_1_worker_resize_first_s": round(t_rf, 4),
        "composite_with_png_s": round(t_cmp, 4),
        "png_mb": round(png_mb, 2),
        "ratio_render_to_decode": round(t_ren / t_dec, 3),
        "ratio_render_1_worker_to_decode": round(t_one / t_dec, 3),
        "ratio_render_1_worker_resize_first_to_decode": round(t_rf / t_dec, 3),
        "ratio_render_to_decode_threads": round(t_ren / t_dec2, 3),
        "runs": runs,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "pillow": Image.__version__, "platform": platform.platform()},
    }
    print(f"{len(items)} photos {W}×{H} ({result['photo_mb']} MB each) → canvas "
          f"{lay.width}×{lay.height} ({lay.px_per_deg:.2f} px/deg); photo "
          f"{sizes[0][1][0]}×{sizes[0][1][1]} decoded at {decoded[0]}×{decoded[1]}")
    print(f"decode (draft + resize), 1 thread: {t_dec * 1000:7.1f} ms")
    print(f"decode, {opts.workers} threads:                 {t_dec2 * 1000:7.1f} ms")
    print(f"render, 1 worker:                  {t_one * 1000:7.1f} ms   "
          f"ratio to decode (1 thread) {t_one / t_dec:.2f}")
    print(f"render, 1 worker, resize first:    {t_rf * 1000:7.1f} ms   "
          f"ratio to decode (1 thread) {t_rf / t_dec:.2f}")
    print(f"render, {opts.workers} workers (default):       {t_ren * 1000:7.1f} ms   "
          f"ratio to decode (1 thread) {t_ren / t_dec:.2f}, to decode ({opts.workers} threads) "
          f"{t_ren / t_dec2:.2f}")
    print(f"composite (render + PNG + JSON):    {t_cmp * 1000:7.1f} ms   PNG {png_mb:.1f} MB")
    print(f"goals: render < 1 s: {'met' if t_ren < 1 else 'MISSED'}; render ≤ 1.5 × decode, "
          f"like for like: 1 worker {'met' if t_one <= 1.5 * t_dec else 'MISSED'}, "
          f"{opts.workers} workers {'met' if t_ren <= 1.5 * t_dec2 else 'MISSED'}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
    return result


if __name__ == "__main__":
    main()
