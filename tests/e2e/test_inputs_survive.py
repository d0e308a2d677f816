"""No command can alter an input: every output option of every subcommand pointed at each
of its inputs, by path, by symbolic link and by hard link, is refused and changes nothing."""
from __future__ import annotations

import hashlib
import os
import shutil

import pytest

from sims_core.cli.main import main
from tests.conftest import SAMPLE


def _digest(path) -> str:
    h = hashlib.sha256()
    if os.path.isdir(path):
        for root, dirs, files in os.walk(path):
            dirs.sort()
            for f in sorted(files):
                p = os.path.join(root, f)
                h.update(os.path.relpath(p, path).encode())
                h.update(open(p, "rb").read())
        return h.hexdigest()
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    """A copy of the sample walk with settings, a calibration and its recording."""
    from sims_core import sim
    root = tmp_path_factory.mktemp("survive")
    w = root / "w"
    shutil.copytree(SAMPLE, w)
    (w / "truth.json").unlink()  # a walk from the rig: no simulation's ground truth
    spin = root / "spin"
    sim.simulate(spin, sim.SimOptions(seed=3, laps=1, photos=False, calibration_spin=True))
    assert main(["magcal", str(spin / "mag_calibration.dat"), "-o", str(root / "cal.json")]) == 0
    (root / "s.json").write_text('{"leg_threshold": 100}')
    return {"root": root, "w": w, "log": w / "walk.dat", "photos": w / "photos",
            "photo": w / "photos" / "SAM_0003.JPG", "ref": w / "reference.txt",
            "settings": root / "s.json", "cal": root / "cal.json",
            "rec": spin / "mag_calibration.dat"}


# command -> (arguments with {names}, the output options, the inputs it reads)
COMMANDS = {
    "decode": (["decode", "{log}", "-o", "{OUT}"], ["-o"], ["log", "ref"]),
    # the log given as its folder: the files beside walk.dat are the walk's too
    "process-folder": (["process", "{w}", "--json", "{OUT}"], ["--json"], ["log", "ref"]),
    "process": (["process", "{log}", "--photos", "{photos}", "--reference", "{ref}",
                 "--settings", "{settings}", "--set", "mag_calibration={cal}", "--json",
                 "{OUT}"], ["--json"], ["log", "photo", "ref", "settings", "cal"]),
    "composite": (["composite", "{log}", "--photos", "{photos}", "--viewpoint", "0",
                   "--settings", "{settings}", "--set", "mag_calibration={cal}", "-o",
                   "{OUT}"], ["-o"], ["log", "photo", "settings", "cal"]),
    "composite-pto": (["composite", "{log}", "--photos", "{photos}", "--viewpoint", "0",
                       "-o", "{root}/ok.png", "--pto", "{OUT}"], ["--pto"],
                      ["log", "photo", "ref"]),
    "magcal": (["magcal", "{rec}", "-o", "{OUT}"], ["-o"], ["rec"]),
    "tag": (["tag", "{log}", "--photos", "{photos}", "--settings", "{settings}", "--set",
             "mag_calibration={cal}", "-o", "{OUT}"], ["-o"], ["log", "photo", "settings",
                                                           "cal"]),
    "simulate": (["simulate", "{OUT}", "--laps", "1"], ["OUTDIR"], ["log", "ref", "photo"]),
    "calibrate": (["calibrate", "{w}", "--setting", "leg_threshold", "--range", "100:120:10",
                   "--set", "mag_calibration={cal}", "--json", "{OUT}"], ["--json"],
                  ["log", "ref", "cal"]),
}

CASES = [(cmd, inp, how) for cmd, (_, _, inputs) in COMMANDS.items() for inp in inputs
         for how in ("path", "symlink", "hard link")]


def _target(walk, tmp_path, inp, how):
    src = walk[inp]
    if how == "path":
        return src
    t = tmp_path / f"alias-{inp}{os.path.splitext(str(src))[1]}"
    if how == "symlink":
        t.symlink_to(src)
    else:
        os.link(src, t)
    return t


@pytest.mark.parametrize("cmd, inp, how", CASES)
def test_an_output_on_an_input_is_refused_and_nothing_changes(walk, tmp_path, capsys, cmd,
                                                              inp, how):
    args, _, inputs = COMMANDS[cmd]
    before = {k: _digest(walk[k]) for k in ("log", "photos", "ref", "settings", "cal", "rec")}
    target = _target(walk, tmp_path, inp, how)
    names = {k: str(v) for k, v in walk.items()} | {"OUT": str(target)}
    argv = [a.format(**names) for a in args]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 1, (argv, err)
    assert err.count("\n") == 1 and str(target) in err, err
    assert {k: _digest(walk[k]) for k in before} == before


@pytest.mark.parametrize("json_input", ["settings", "cal"])
def test_the_composites_placements_beside_it_never_land_on_an_input(walk, capsys, json_input):
    before = _digest(walk[json_input])
    png = os.path.splitext(str(walk[json_input]))[0] + ".png"
    code = main(["composite", str(walk["log"]), "--photos", str(walk["photos"]), "--viewpoint",
                 "0", "--settings", str(walk["settings"]), "--set",
                 f"mag_calibration={walk['cal']}", "-o", png])
    assert code == 1 and "input" in capsys.readouterr().err
    assert _digest(walk[json_input]) == before and not os.path.exists(png)


@pytest.mark.parametrize("where", ["photos", "inside photos", "photos by symlink"])
def test_tag_and_every_output_refuse_the_photo_folder(walk, tmp_path, capsys, where):
    before = _digest(walk["photos"])
    target = {"photos": walk["photos"], "inside photos": walk["photos"] / "tagged"}.get(where)
    if target is None:
        target = tmp_path / "alias"
        target.symlink_to(walk["photos"])
    assert main(["tag", str(walk["log"]), "--photos", str(walk["photos"]), "-o",
                 str(target)]) == 1
    assert "photo folder" in capsys.readouterr().err
    assert main(["process", str(walk["log"]), "--photos", str(walk["photos"]), "--json",
                 str(walk["photos"] / "out.json")]) == 1
    assert "photo folder" in capsys.readouterr().err
    assert _digest(walk["photos"]) == before


@pytest.mark.parametrize("folder", ["w", "photos"])
def test_simulate_never_writes_into_a_real_walk(walk, capsys, folder):
    before = _digest(walk["w"])
    assert main(["simulate", str(walk[folder]), "--laps", "1"]) == 1
    err = capsys.readouterr().err
    assert "not made by sims simulate" in err and err.count("\n") == 1
    assert _digest(walk["w"]) == before


def test_simulate_rewrites_its_own_folder_and_fills_an_empty_one(tmp_path, capsys):
    d = tmp_path / "sim"
    d.mkdir()
    assert main(["simulate", str(d), "--laps", "1", "--no-photos"]) == 0
    first = (d / "walk.dat").read_bytes()
    assert main(["simulate", str(d), "--laps", "1", "--no-photos", "--seed", "5"]) == 0
    assert (d / "walk.dat").read_bytes() != first
    (d / "truth.json").write_text('{"format": "something else"}')
    assert main(["simulate", str(d), "--laps", "1", "--no-photos"]) == 1


@pytest.mark.parametrize("inp", ["log", "ref"])
def test_the_report_of_a_walk_folder_never_lands_on_its_files(walk, inp):
    """`sims report FOLDER -o FOLDER/walk.dat` (or its reference.txt): refused, intact."""
    import subprocess
    from tests.conftest import SIMS
    before = _digest(walk[inp])
    r = subprocess.run([SIMS, "report", str(walk["w"]), "--photos", str(walk["photos"]),
                        "-o", str(walk[inp])], capture_output=True, text=True,
                       env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    assert r.returncode == 1 and str(walk[inp]) in r.stderr and "Traceback" not in r.stderr
    assert _digest(walk[inp]) == before
