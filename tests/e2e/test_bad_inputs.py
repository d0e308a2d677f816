"""Bad input is one line naming the file and what is wrong, exit 1, never a traceback."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from sims_core.cli.main import main
from sims_core.formats.walklog import encode_records
from tests.conftest import SAMPLE, SIMS, make_records

W = SAMPLE
LOG = os.path.join(SAMPLE, "walk.dat")


def run(*argv):
    """The real command in its own process: stderr holds everything a user sees."""
    p = subprocess.run([SIMS, *map(str, argv)], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def one_line(err: str, *needles) -> None:
    assert "Traceback" not in err and "Warning" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for n in needles:
        assert str(n) in lines[0], err


def test_a_reference_without_a_steps_tier_with_json(tmp_path):
    ref = tmp_path / "nosteps.txt"
    ref.write_text("".join(line for line in open(os.path.join(SAMPLE, "reference.txt"))
                           if not line.startswith("Steps")))
    code, _, err = run("process", W, "--reference", ref, "--json", tmp_path / "o.json")
    assert code == 0, err
    assert "no Steps tier" in err and "Traceback" not in err
    out = json.loads((tmp_path / "o.json").read_text())
    assert out["evaluation"]["step_error"] is None and out["evaluation"]["turn_error_deg"] > 0


@pytest.mark.parametrize("option", ["--settings", "--set"])
def test_deeply_nested_json(tmp_path, option):
    deep = tmp_path / "deep.json"
    deep.write_text('{"a":' * 100_000 + "1" + "}" * 100_000)
    argv = ["process", W, "--settings", deep] if option == "--settings" else \
        ["process", W, "--set", f"mag_calibration={deep}"]
    code, _, err = run(*argv)
    assert code == 1
    one_line(err, deep, "nested too deeply")


@pytest.mark.parametrize("rng", ["0:1e308:1e-308", "-1e308:1e308:1", "0:1:1e-320"])
def test_a_range_that_overflows(tmp_path, rng):
    code, _, err = run("calibrate", W, "--setting", "leg_threshold", f"--range={rng}",
                       "--json", tmp_path / "c.json")
    assert code == 1
    one_line(err, "--range", "values")
    assert not (tmp_path / "c.json").exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_simulate_with_a_start_heading_that_is_not_finite(tmp_path, value):
    code, _, err = run("simulate", tmp_path / "s", f"--start-heading={value}")
    assert code == 1
    one_line(err, "--start-heading", "finite")
    assert not (tmp_path / "s").exists()


def test_a_csv_with_invalid_utf8(tmp_path):
    good = tmp_path / "good.csv"
    assert run("decode", LOG, "-o", good)[0] == 0
    data = good.read_bytes()
    i = data.index(b"\n", 2000)
    bad = tmp_path / "bad.csv"
    bad.write_bytes(data[:i] + b"\xff\xfe" + data[i:])
    code, _, err = run("process", bad)
    assert code == 1
    one_line(err, bad, "UTF-8")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_endless_devices_are_given_up_on(device):
    code, _, err = run("decode", device)
    assert code == 1
    one_line(err, device, "64 MiB without a record")


def test_a_sparse_file_larger_than_memory(tmp_path):
    big = tmp_path / "huge.dat"
    with open(big, "wb") as f:
        f.truncate(100 << 30)  # 100 GB of holes: nothing on disk
    code, _, err = run("decode", big)
    assert code == 1
    one_line(err, big, "no record in the first 64 MiB")


def test_a_valid_log_larger_than_memory_is_refused_in_words(tmp_path, monkeypatch):
    from sims_core.formats import walklog_file
    path = tmp_path / "walk.dat"
    path.write_bytes(encode_records(make_records(500)))
    monkeypatch.setattr(walklog_file, "_memory_bytes", lambda: 1000)
    from sims_core.errors import SimsError
    with pytest.raises(SimsError, match="larger than this machine's memory"):
        walklog_file.decode_file(path)


_WARN = ("import sys, warnings, numpy as np; from sims_core.cli import main as m; "
         "real = m.cmd_decode; "
         "m.cmd_decode = lambda a: (np.mean(np.zeros(0)), warnings.warn('w', UserWarning), "
         "real(a))[2]; sys.exit(m.main(['decode', sys.argv[1], '--json']))")


@pytest.mark.parametrize("debug", ["0", "1"])
def test_library_warnings_never_reach_the_user(debug):
    """numpy's 'Mean of empty slice' and a UserWarning raised inside a subcommand: silent on
    the command line; SIMS_DEBUG=1 shows them (so this test can see them at all)."""
    env = dict(os.environ, SIMS_DEBUG=debug)
    p = subprocess.run([sys.executable, "-c", _WARN, LOG], capture_output=True, text=True,
                       env=env)
    assert p.returncode == 0 and json.loads(p.stdout)["records"] > 0
    if debug == "1":
        assert "RuntimeWarning" in p.stderr and "UserWarning" in p.stderr
    else:
        assert p.stderr == ""


# --- data the decoder should not accept silently -------------------------------------------

def test_a_duplicated_block_is_reported_and_counted_once(tmp_path):
    recs = make_records(600, seed=4)
    data = encode_records(recs)
    dup = data[: 200 * 66] + data[100 * 66: 200 * 66] + data[200 * 66:]  # records 100-199 again
    path = tmp_path / "dup.dat"
    path.write_bytes(dup)
    code, out, err = run("decode", path, "--json")
    assert code == 0
    summary = json.loads(out)
    assert summary["records"] == 600
    assert summary["gaps"] == [[200 * 66, 100 * 66]]
    assert "100 record(s) at byte 13200 repeat an earlier stretch" in err
    code, out, err = run("process", path)
    assert json.loads(out)["records"] == 600


def test_the_csv_reader_drops_what_the_decoder_would(tmp_path):
    from sims_core.formats.csvexport import format_csv, read_csv_report
    recs = make_records(200, seed=5)
    lines = format_csv(recs).splitlines()
    row = lines[51].split(",")
    row[1] = "400"                      # camera yaw out of range
    lines[51] = ",".join(row)
    row = lines[101].split(",")
    row[0] = "1"                        # one stray timestamp back at the start
    lines[101] = ",".join(row)
    path = tmp_path / "w.csv"
    path.write_text("\n".join(lines) + "\n")
    got, notes = read_csv_report(path)
    assert len(got) == 198
    assert any("out of range, first at line 52" in n for n in notes)
    assert any("out of time order" in n for n in notes)
    assert (np.diff(got["timestamp"]) >= 0).all()
    code, out, err = run("process", path)
    assert code == 0 and "dropped 1 row(s) with a value out of range" in err


def test_documented_setting_ranges_are_the_enforced_ones():
    from sims_core.errors import SimsError
    from sims_core.settings import Settings, describe
    readme = open(os.path.join(os.path.dirname(SAMPLE), "..", "README.md"),
                  encoding="utf-8").read()
    for name, default, unit, rng, doc, ref in describe():
        assert f"`{name}`" in readme and rng.replace("|", "\\|") in readme, name
        if not rng.startswith(("[", "(")):
            continue
        lo, hi = (float(v) for v in rng.split(" or ")[0][1:-1].split(","))
        for inside in (lo if rng[0] == "[" else None, hi):
            if inside is not None and np.isfinite(inside):
                try:
                    Settings().replace(**{name: inside})
                except SimsError as e:  # another rule (re-arm <= threshold) may refuse it
                    assert "must not exceed" in str(e) or "must not be below" in str(e), \
                        (name, inside, e)
        for outside in (lo - 1e-6 * max(1, abs(lo)) if rng[0] == "[" else lo,
                        hi + 1e-6 * max(1, abs(hi))):
            if np.isfinite(outside):
                with pytest.raises(SimsError):
                    Settings().replace(**{name: outside})


# --- exit status tells the truth ------------------------------------------------------------

def test_calibrate_exits_1_when_no_walk_could_be_scored(tmp_path):
    w = tmp_path / "w"
    w.mkdir()
    (w / "walk.dat").write_bytes(open(LOG, "rb").read())
    (w / "reference.txt").write_text("".join(
        line for line in open(os.path.join(SAMPLE, "reference.txt"))
        if not line.startswith("Turns")))
    code, _, err = run("calibrate", w, "--setting", "comp_z", "--range", "0:1:0.5",
                       "--metric", "turn_error_deg", "--json", tmp_path / "z.json")
    assert code == 1 and "no walk could be scored" in err
    assert not (tmp_path / "z.json").exists()


def test_photos_on_an_unreadable_folder_is_an_error(tmp_path, monkeypatch, capsys):
    photos = tmp_path / "photos"
    photos.mkdir()
    real = os.listdir

    def denied(path="."):
        if os.fspath(path) == str(photos):
            raise PermissionError(13, "Permission denied")
        return real(path)

    monkeypatch.setattr(os, "listdir", denied)
    assert main(["process", W, "--photos", str(photos)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(photos) in err and "Permission denied" in err


def test_tag_exits_1_when_any_copy_failed(tmp_path):
    out = tmp_path / "tagged"
    out.mkdir()
    (out / "SAM_0005.JPG").write_bytes(b"already here")
    code, stdout, err = run("tag", W, "--photos", os.path.join(SAMPLE, "photos"), "-o", out)
    assert code == 1
    assert json.loads(stdout)["failed"] == ["SAM_0005.JPG"]
    assert "1 of 30 copies failed: SAM_0005.JPG" in err
    assert (out / "SAM_0005.JPG").read_bytes() == b"already here"
    assert len(os.listdir(out)) == 30


def test_a_named_pipe_or_an_endless_device_never_hangs_a_command(tmp_path):
    """A FIFO with no writer as the walk log (the open of one waits for ever), or a
    folder of walks holding one; `sims rig --pty /dev/zero` (which read without end)."""
    import subprocess
    from tests.conftest import SIMS
    fifo = tmp_path / "walk.dat"
    os.mkfifo(fifo)
    for argv in (["process", str(fifo)], ["decode", str(fifo)],
                 ["calibrate", str(tmp_path), "--setting", "leg_threshold", "--range",
                  "100:110:10"],
                 ["rig", "--pty", "/dev/zero"]):
        r = subprocess.run([SIMS, *argv], capture_output=True, text=True, timeout=60)
        assert r.returncode != 0 and "Traceback" not in r.stderr, (argv, r.stderr)
    r = subprocess.run([SIMS, "rig", "--pty", "/dev/zero"], capture_output=True, text=True,
                       timeout=60)
    assert "/dev/zero: a device or pipe that goes on past" in r.stderr
