"""The rig simulator: synthetic walks with photos, reference annotations and ground truth.

`sims simulate OUTDIR` writes `walk.dat`, `photos/`, `reference.txt` and `truth.json` (see
`writer`). The parts, by capability:

- `route`: the path (table laps or corridor legs), its stops and the room;
- `motion`: steps, torso trajectory and orientation, photo and button times (ground truth);
- `sensors`: sampling, torso compass/accelerometer/magnetometer/gyro, leg gyros, records;
- `camera`: the camera's true and measured orientation and the sonar;
- `scene`: the synthetic room and the ray-cast rendering of photos and panoramas;
- `photos`: camera clock, EXIF and files; `reference`: the ELAN export;
- `damage`: broken logs for tests; `calibration`: the magnetometer spin recording;
- `options`: every option and its default; `writer`: `simulate` and `run`.

The same seed and options give byte-identical files.
"""
from .options import SimOptions, add_arguments, options_from_args


def __getattr__(name):
    # the writer pulls in the whole simulator (Pillow, scipy): only when a walk is written
    if name in ("run", "simulate"):
        from . import writer
        return getattr(writer, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["SimOptions", "add_arguments", "options_from_args", "run", "simulate"]
