"""Live capture over real pseudo-terminals, with the rig emulator in another process."""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from sims_core.formats.walklog import decode_bytes, decode_file
from sims_core.live.ports import PortIdentity, explain
from tests.conftest import SAMPLE, SIMS

LOG = os.path.join(SAMPLE, "walk.dat")
pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs pseudo-terminals")


class Rig:
    """`sims rig --pty` in its own process; `.port` is the path it announced."""

    def __init__(self, *args, log=LOG):
        self.p = subprocess.Popen([SIMS, "rig", "--pty", str(log), *map(str, args)],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.p.stdout.readline().strip()
        assert line, self.p.stderr.read()
        self.port = line.split(" -> ")[0]

    def close(self):
        if self.p.poll() is None:
            self.p.terminate()
        self.p.wait(10)
        return self.p.stderr.read()


@pytest.fixture
def rigs():
    made = []
    yield lambda *a, **k: made.append(Rig(*a, **k)) or made[-1]
    for r in made:
        r.close()


def capture(port, out, seconds, *extra):
    p = subprocess.run([SIMS, "capture", port, "-o", str(out), "--seconds", str(seconds),
                        *extra], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_a_capture_equals_the_source_bytes_and_decodes_to_the_same_records(rigs, tmp_path):
    rig = rigs("--speed", "100")
    out = tmp_path / "cap.dat"
    code, stdout, err = capture(rig.port, out, 5)
    assert code == 0, err
    summary = json.loads(stdout)
    src = open(LOG, "rb").read()
    assert out.read_bytes() == src
    assert summary["bytes"] == len(src) and summary["records"] == len(decode_bytes(src).records)
    assert decode_file(out).records.tobytes() == decode_bytes(src).records.tobytes()
    assert "Traceback" not in err


def test_garbage_and_a_hangup_mid_stream_and_the_device_coming_back(rigs, tmp_path):
    link = tmp_path / "rigport"
    rig = rigs("--speed", "100", "--link", link, "--garbage-every", "400", "--hangup-at", "80",
               "--return-after", "1")
    out = tmp_path / "cap.dat"
    code, stdout, err = capture(str(link), out, 7)
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["reconnections"] == 1
    assert "disconnected" in err and "reconnected" in err
    got = decode_file(out)
    want = decode_bytes(open(LOG, "rb").read()).records
    # every record the rig sent arrived once: garbage was skipped, nothing was lost
    assert got.records.tobytes() == want.tobytes()
    assert got.skipped_bytes == summary["skipped_bytes"] > 0
    assert "hanging up" in rig.close()


def test_an_existing_capture_is_never_overwritten(rigs, tmp_path):
    rig = rigs("--speed", "100")
    out = tmp_path / "cap.dat"
    out.write_bytes(b"an earlier walk")
    code, stdout, err = capture(rig.port, out, 2)
    assert code == 1 and stdout == ""
    assert err.count("\n") == 1 and "already exists" in err and str(out) in err
    assert out.read_bytes() == b"an earlier walk"


def test_a_killed_capturer_leaves_a_file_with_every_record_up_to_the_last_second(rigs,
                                                                                tmp_path):
    rig = rigs("--speed", "20")
    out = tmp_path / "cap.dat"
    p = subprocess.Popen([SIMS, "capture", rig.port, "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = 0
    t0 = time.monotonic()
    lines = []
    while time.monotonic() - t0 < 30:   # read progress lines until well into the walk
        line = p.stderr.readline()
        lines.append(line)
        if " records (" in line:
            seen = int(line.split(" bytes, ")[1].split(" records")[0])
            if seen > 1500:
                break
    # what it reported is on disk (it writes through as bytes arrive): then killed
    _until(lambda: len(decode_bytes(out.read_bytes()).records) >= seen, 30)
    p.send_signal(signal.SIGKILL)
    p.wait(10)
    assert seen > 1500, "".join(lines)
    data = out.read_bytes()
    src = open(LOG, "rb").read()
    assert src.startswith(data)            # exactly the bytes received, nothing else
    got = decode_bytes(data).records
    assert len(got) >= seen
    assert got.tobytes() == decode_bytes(src).records[: len(got)].tobytes()


def test_a_wrong_port_is_one_line(tmp_path):
    code, stdout, err = capture("/dev/does-not-exist", tmp_path / "c.dat", 1)
    assert code == 1 and err.count("\n") == 1 and "no such port" in err
    assert not (tmp_path / "c.dat").exists()


def test_a_port_the_user_may_not_open_says_how_to_fix_it():
    e = PermissionError(errno.EACCES, "Permission denied: '/dev/ttyUSB0'")
    msg = explain("/dev/ttyUSB0", e)
    assert "permission denied" in msg and ("dialout" in msg or not sys.platform.startswith(
        "linux"))
    if sys.platform.startswith("linux"):
        assert "usermod -aG dialout" in msg


def test_reconnection_finds_the_same_device_by_identity_not_by_name():
    before = [{"device": "/dev/ttyUSB0", "vid": 0x0403, "pid": 0x6001, "serial_number": "A1"},
              {"device": "/dev/ttyUSB1", "vid": 0x0403, "pid": 0x6001, "serial_number": "B2"}]
    ident = PortIdentity.of("/dev/ttyUSB0", before)
    assert ident.by_usb and ident.serial_number == "A1"
    # unplugged and back under another name, with the other adapter now at its old name
    after = [{"device": "/dev/ttyUSB0", "vid": 0x0403, "pid": 0x6001, "serial_number": "B2"},
             {"device": "/dev/ttyUSB2", "vid": 0x0403, "pid": 0x6001, "serial_number": "A1"}]
    assert ident.resolve(after) == "/dev/ttyUSB2"
    assert ident.resolve([after[0]]) is None        # never a different device
    assert PortIdentity("/dev/pts/99").resolve([]) is None


def test_capture_list_prints_the_ports_as_json():
    p = subprocess.run([SIMS, "capture", "--list"], capture_output=True, text=True)
    assert p.returncode == 0
    from sims_core.live.ports import list_ports
    got = json.loads(p.stdout)
    # the same ports as the library lists, each with the keys a script reads
    assert [q["device"] for q in got] == [q["device"] for q in list_ports()]
    assert all({"device", "description", "vid", "pid"} <= set(q) for q in got)


def test_the_rig_streams_at_its_recorded_pace(rigs, tmp_path):
    """199 s of walk at 40x takes about 5 s: a second after the capture began, the rig has
    not sent the whole log (as fast as the line allows, it would have); and in the end
    every byte arrives. (A loaded machine only slows it: nothing here times an upper
    bound; the pace itself is measured in benchmarks/live.py.)"""
    rig = rigs("--speed", "40")
    out = tmp_path / "cap.dat"
    p = subprocess.Popen([SIMS, "capture", rig.port, "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    src = os.path.getsize(LOG)
    _until(lambda: out.exists() and out.stat().st_size > 0, 30)
    t0 = time.monotonic()
    _until(lambda: time.monotonic() - t0 >= 1.0, 5)
    early = out.stat().st_size
    assert early < src / 2, (early, src)
    _until(lambda: out.stat().st_size >= src, 60)
    p.send_signal(signal.SIGINT)
    stdout, _ = p.communicate(timeout=20)
    assert json.loads(stdout)["interrupted"] is True
    assert out.stat().st_size == src


def _until(cond, timeout_s: float) -> None:
    """Wait for `cond()` (polling), failing after `timeout_s`."""
    end = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout_s} s")
        time.sleep(0.02)


def test_the_reader_decodes_in_batches_not_a_record_at_a_time(rigs, tmp_path):
    """At 40x the sample walk is about 2,400 records a second in writes of a record or two:
    the reader gathers what arrives over BATCH_S before decoding (one call per piece held
    the interpreter from the window), and still keeps every byte."""
    from sims_core.live.reader import BATCH_S, LiveReader
    rig = rigs("--speed", "40")
    out = tmp_path / "cap.dat"
    reader = LiveReader(rig.port, out, route_hz=0)
    calls = []
    feed = reader.decoder.feed
    reader.decoder.feed = lambda data: calls.append(len(data)) or feed(data)
    reader.start()
    t0 = time.monotonic()
    _until(lambda: reader.stats()["records"] > 1_500, 30)
    reader.stop()
    took = time.monotonic() - t0
    records = reader.stats()["records"]
    assert records > 1_000, records
    assert len(calls) <= took / BATCH_S * 1.2 + 5, (len(calls), records)
    src = open(LOG, "rb").read()
    assert out.read_bytes() == src[:out.stat().st_size]


def test_bytes_read_before_the_port_fails_mid_batch_are_kept(tmp_path, monkeypatch):
    """The adapter unplugged while a batch gathers: what was read is captured and decoded
    before the disconnection is handled."""
    import serial
    from sims_core.live import reader as reader_mod
    src = open(LOG, "rb").read()[:20_000]

    class Unplugged:
        """Gives the first 20,000 bytes, then fails as a pulled USB adapter does."""
        def __init__(self):
            self.reads = 0

        @property
        def in_waiting(self):
            if self.reads:
                raise serial.SerialException("device reports readiness to read but "
                                             "returned no data")
            return len(src)

        def read(self, n):
            self.reads += 1
            return src[:n]

        def close(self):
            pass

    monkeypatch.setattr(reader_mod, "open_port", lambda *a, **k: Unplugged())
    out = tmp_path / "cap.dat"
    r = reader_mod.LiveReader(str(tmp_path / "ttyFAKE"), out, reconnect=False, route_hz=0)
    r.start()
    r._thread.join(5)
    r.stop()
    assert out.read_bytes() == src
    assert r.stats()["records"] == len(decode_bytes(src).records)
    assert any("disconnected" in m for _, m in r.events())


def test_a_pseudo_terminal_name_taken_by_another_is_not_reconnected(tmp_path):
    """The kernel gives a closed pseudo-terminal's name to the next one opened: after the
    rig's closed, a reader that reopened the name captured another program's bytes and
    locked its port. The name is the same device only while its node is the same."""
    import tty
    from sims_core.live.reader import LiveReader
    src = open(LOG, "rb").read()[:30_000]
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    ident = PortIdentity.of(path, [])
    assert ident.pty is not None and ident.resolve([]) == path and not ident.replaced()
    assert PortIdentity(path, pty=ident.pty - 1).resolve([]) is None      # another node
    out = tmp_path / "cap.dat"
    r = LiveReader(path, out, route_hz=0)
    r.start()
    os.close(slave)
    try:
        os.write(master, src)
        deadline = time.monotonic() + 10
        while r.stats()["bytes"] < len(src) and time.monotonic() < deadline:
            time.sleep(0.05)
        os.close(master)                  # the rig's end closes: its name is free
        _until(lambda: not r.stats()["connected"], 30)
        held = []                         # open pseudo-terminals until one takes the name
        try:
            for _ in range(64):
                m, s = os.openpty()
                held.append((m, s))
                if os.ttyname(s) == path:
                    break
            else:
                pytest.skip(f"no new pseudo-terminal was named {path}")
            assert ident.replaced() and ident.resolve([]) is None
            os.write(held[-1][0], b"\xa5\x5a another program's bytes " * 200)
            notes = []                    # (events() hands each event over once)
            _until(lambda: notes.extend(m for _, m in r.events())
                   or any("does not reconnect" in m for m in notes), 30)
            assert any("does not reconnect" in m for m in notes), notes
            assert not any(m.startswith("reconnected") for m in notes), notes
        finally:
            for m, s in held:
                os.close(m)
                os.close(s)
    finally:
        r.stop()
    assert out.read_bytes() == src


def test_the_port_link_never_replaces_a_file_and_is_gone_after(rigs, tmp_path):
    """--link names a new symbolic link: an existing file (the log being streamed, say) or
    another link is refused and kept; the link the rig made is removed when it stops."""
    kept = tmp_path / "walk.dat"
    kept.write_bytes(open(LOG, "rb").read())
    other = tmp_path / "to-log"
    os.symlink(kept, other)
    for path in (kept, other):
        p = subprocess.run([SIMS, "rig", "--pty", str(kept), "--link", str(path)],
                           capture_output=True, text=True, timeout=30)
        assert p.returncode == 1 and str(path) in p.stderr and "Traceback" not in p.stderr
    assert kept.read_bytes() == open(LOG, "rb").read()
    assert os.readlink(other) == str(kept)
    link = tmp_path / "port"
    rig = rigs("--speed", "100", "--link", link)
    assert os.path.islink(link) and os.readlink(link).startswith("/dev/")
    rig.close()                                     # stopped (SIGTERM) mid-stream
    assert not os.path.lexists(link)


def test_a_capture_on_a_full_disk_stops_says_so_and_counts_what_was_written(rigs, tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("no small filesystem can be mounted here to fill (needs root)")
    try:
        rig = rigs("--speed", "100")
        out = mnt / "cap.dat"
        code, stdout, err = capture(rig.port, out, 10)
        assert code == 1 and "cannot write" in err and str(out) in err
        summary = json.loads(stdout)                 # the summary, even so
        assert summary["error"] and summary["bytes"] == out.stat().st_size > 0
        assert open(LOG, "rb").read().startswith(out.read_bytes())
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)
