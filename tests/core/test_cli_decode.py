"""`sims decode` as scripts use it: JSON keys of SPEC §4, one-line errors, no tracebacks."""
import json
import os
import subprocess

import pytest

from sims_core.formats import csvexport
from sims_core.formats.walklog import encode_records
from tests.conftest import SIMS, make_records


def sims(*args):
    return subprocess.run([SIMS, *map(str, args)], capture_output=True, text=True, timeout=120)


def test_decode_json_and_csv(tmp_path):
    recs = make_records(120, seed=9)
    data = encode_records(recs)
    log = tmp_path / "walk.dat"
    log.write_bytes(data[:660] + b"\x00" * 13 + data[660:-5])
    p = sims("decode", log, "-o", tmp_path / "out.csv", "--json")
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    assert j == {"records": 119, "partial_bytes": 61, "skipped_bytes": 13, "gaps": [[660, 13]]}
    assert "skipped 13 damaged bytes" in p.stderr
    lines = (tmp_path / "out.csv").read_text().splitlines()
    assert lines[0].split(",") == csvexport.COLUMNS and len(lines) == 120


@pytest.mark.parametrize("content", [b"", b"\x00" * 999, b"\xff\xd8\xff\xe0JFIF" + bytes(500), b'{"a": 1}'])
def test_decode_of_a_non_log_fails_with_one_line(tmp_path, content):
    p_in = tmp_path / "x.dat"
    p_in.write_bytes(content)
    p = sims("decode", p_in, "--json")
    assert p.returncode == 1
    assert "Traceback" not in p.stderr and p.stderr.count("\n") == 1 and str(p_in) in p.stderr


def test_decode_of_a_missing_file(tmp_path):
    p = sims("decode", tmp_path / "none.dat")
    assert p.returncode == 1 and "cannot read" in p.stderr and "Traceback" not in p.stderr


def test_no_subcommand_opens_the_window_or_says_why_not():
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    p = subprocess.run([SIMS], capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 1 and p.stderr.count("\n") == 1
    assert "no display" in p.stderr and "QT_QPA_PLATFORM=offscreen" in p.stderr


def test_decode_reads_a_pipe():
    from tests.conftest import SAMPLE
    import os
    with open(os.path.join(SAMPLE, "walk.dat"), "rb") as f:
        p = subprocess.run([SIMS, "decode", "/dev/stdin", "--json"], stdin=f,
                           capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and json.loads(p.stdout)["records"] > 5000


def test_an_output_over_its_input_is_refused(tmp_path):
    log = tmp_path / "walk.dat"
    data = encode_records(make_records(50))
    log.write_bytes(data)
    for args in (["decode", log, "-o", log], ["process", log, "--json", log]):
        p = sims(*args)
        assert p.returncode == 1 and "that is the input itself" in p.stderr
    assert log.read_bytes() == data


def test_a_full_disk_is_one_line(tmp_path):
    log = tmp_path / "walk.dat"
    log.write_bytes(encode_records(make_records(50)))
    with open("/dev/full", "w") as full:
        p = subprocess.run([SIMS, "decode", str(log), "--json"], stdout=full,
                           stderr=subprocess.PIPE, text=True, timeout=120)
    assert p.returncode == 1 and "cannot write the output" in p.stderr
    assert "Traceback" not in p.stderr


def test_process_json_is_one_key_a_line_and_the_same_data():
    """`--json` files are written by the C encoder (indentation would turn it off: 0.35 s
    on a 10 MB walk) one top-level key a line, so they still read and diff by key."""
    from sims_core.cli.main import dumps_readable
    obj = {"records": 3, "heading": [0.5, 1.25, float(2)], "evaluation": {"a": None},
           "notes": ["é \"quoted\"\nnewline"], "empty": {}}
    text = dumps_readable(obj)
    assert json.loads(text) == obj
    lines = text.splitlines()
    assert lines[0] == "{" and lines[-1] == "}" and len(lines) == len(obj) + 2
    for line, key in zip(lines[1:-1], obj):
        assert line.startswith(f' "{key}": ')
    assert dumps_readable([1, 2]) == "[1, 2]" and dumps_readable({}) == "{}"


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["simulate", "--help"]])
def test_the_command_lines_parser_loads_no_numerics(args):
    """`sims --help` answers in a fifth of a second: building the parser (every command's
    options, the simulator's too) imports neither numpy nor Qt."""
    import sys
    code = ("import sys; sys.argv = ['sims'] + sys.argv[1:]\n"
            "from sims_core.cli.main import main\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'PySide6', 'scipy') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"
