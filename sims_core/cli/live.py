"""`sims capture` (record a live stream headless) and `sims rig` (the rig emulator), SPEC §4.

    sims capture PORT -o OUT.dat [--baud N] [--seconds S]      summary JSON on stdout
    sims capture --list                                        the serial ports, as JSON
    sims rig PORT LOG.dat [--speed X] [faults]                 stream over an existing port
    sims rig --pty LOG.dat [--speed X] [--link PATH] [faults]  over a new pseudo-terminal;
                                                               the first stdout line names it
"""
from __future__ import annotations

import json
import signal
import sys
import time

from ..errors import SimsError, read_bytes


def check_number(name: str, v: float, lo: float, hi: float, open_low: bool = False) -> None:
    """SimsError unless lo <= v <= hi (lo < v with open_low), v finite."""
    import math
    if not math.isfinite(v) or v < lo or v > hi or (open_low and v == lo):
        raise SimsError(f"{name} {v:g}: must be {'above' if open_low else 'at least'} {lo:g} "
                        f"and at most {hi:g}")


def _say(prog: str, msg: str) -> None:
    print(f"sims {prog}: {msg}", file=sys.stderr, flush=True)


def add_parsers(sub) -> None:
    ca = sub.add_parser("capture", help="record a live stream from the rig (headless)",
                        description="Read the rig's stream from a serial port and append "
                                    "every byte, unmodified, to OUT.dat (fsynced every half "
                                    "second), reconnecting to the same device when it comes "
                                    "back. Ends after --seconds or on Ctrl-C, and prints a "
                                    "summary JSON; progress goes to stderr.")
    ca.add_argument("port", nargs="?", metavar="PORT",
                    help="serial port (/dev/ttyUSB0, COM3, a pseudo-terminal, loop://)")
    ca.add_argument("-o", "--output", metavar="OUT.dat", help="the capture file (must not exist)")
    ca.add_argument("--baud", type=int, default=115200, help="bits per second (default 115200)")
    ca.add_argument("--seconds", type=float, default=None,
                    help="stop after this long (default: until Ctrl-C)")
    ca.add_argument("--list", action="store_true", help="list the serial ports and exit")
    ca.set_defaults(func=cmd_capture)

    rg = sub.add_parser("rig", help="the rig emulator: stream a log over a serial port",
                        description="Stream a walk log's bytes unchanged over a serial port "
                                    "at the pace they were recorded (pauses included), "
                                    "--speed times faster. With --pty, make a pseudo-terminal "
                                    "pair, print the port to open as the first stdout line, "
                                    "and stream once a reader opens it.")
    rg.add_argument("args", nargs="+", metavar="PORT LOG.dat | --pty LOG.dat")
    rg.add_argument("--pty", action="store_true", help="serve a new pseudo-terminal")
    rg.add_argument("--speed", type=float, default=1.0, help="times the recorded pace")
    rg.add_argument("--baud", type=int, default=115200)
    rg.add_argument("--link", metavar="PATH",
                    help="with --pty: a symbolic link to the port, kept pointing at it when "
                         "the emulator comes back after --hangup-at (a stable name to open)")
    rg.add_argument("--garbage-every", type=int, default=0, metavar="N",
                    help="insert 7 random bytes after every Nth record")
    rg.add_argument("--drop-every", type=int, default=0, metavar="N",
                    help="drop one byte of every Nth record")
    rg.add_argument("--pause-at", type=float, metavar="S", help="pause at S s of log time")
    rg.add_argument("--pause-for", type=float, default=0.0, metavar="S",
                    help="... for S wall-clock seconds")
    rg.add_argument("--hangup-at", type=float, metavar="S", help="hang up at S s of log time")
    rg.add_argument("--return-after", type=float, metavar="S",
                    help="with --pty: come back S s after the hang-up on a new pseudo-terminal")
    rg.set_defaults(func=cmd_rig)


def cmd_capture(args) -> int:
    from ..output import Outputs
    if args.list:
        from ..live.ports import list_ports
        print(json.dumps(list_ports()))
        return 0
    if not args.port or not args.output:
        raise SimsError("capture needs PORT and -o OUT.dat (or --list for the ports)")
    if args.seconds is not None:
        check_number("--seconds", args.seconds, 0, 7 * 86400)
    from ..live.reader import LiveReader
    reader = LiveReader(args.port, args.output, args.baud, outputs=Outputs())
    stopping = []

    def on_signal(signum, frame):
        stopping.append(signum)

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        reader.start()
        t0 = time.monotonic()
        next_report = t0 + 1.0
        while not stopping and reader.running:
            if args.seconds is not None and time.monotonic() - t0 >= args.seconds:
                break
            time.sleep(0.05)
            for _, msg in reader.events():
                _say("capture", msg)
            if time.monotonic() >= next_report:
                st = reader.stats()
                _say("capture", f"{st['bytes']} bytes, {st['records']} records "
                                f"({st['records_per_s']:g}/s), {st['skipped_bytes']} skipped"
                                + ("" if st["connected"] else ", disconnected"))
                next_report += 1.0
    finally:
        reader.stop()
        for s, h in old.items():
            signal.signal(s, h)
    for _, msg in reader.events():
        _say("capture", msg)
    st = reader.stats()
    # the summary always: what reached the capture, even when writing it failed
    print(json.dumps({"port": args.port, "capture": args.output, "bytes": st["bytes"],
                      "records": st["records"], "skipped_bytes": st["skipped_bytes"],
                      "reconnections": st["reconnections"], "seconds": st["seconds"],
                      "interrupted": bool(stopping), "error": st["error"]}))
    if st["error"]:
        raise SimsError(st["error"])
    return 0


def cmd_rig(args) -> int:
    from ..live import rig
    check_number("--speed", args.speed, 1e-3, 1e4, open_low=True)
    for name in ("pause_at", "pause_for", "hangup_at", "return_after"):
        v = getattr(args, name)
        if v is not None:
            check_number("--" + name.replace("_", "-"), v, 0, 1e7)
    for name in ("garbage_every", "drop_every"):
        if getattr(args, name) < 0:
            raise SimsError(f"--{name.replace('_', '-')} must not be negative")
    faults = rig.Faults(garbage_every=args.garbage_every, drop_every=args.drop_every,
                        pause_at=args.pause_at, pause_s=args.pause_for,
                        hangup_at=args.hangup_at)
    if args.pty:
        if len(args.args) != 1:
            raise SimsError("rig --pty takes one LOG.dat")
        log_path = args.args[0]
        read_bytes(log_path)  # a missing log is an error before the port is announced

        def announce(port):
            print(port, flush=True)

        if args.link:
            rig.check_link(args.link)      # before the port is announced
            import signal                  # a stop (SIGTERM) removes the link, as an end does
            signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
        summary = rig.serve_pty(log_path, args.speed, faults, announce, link=args.link,
                                return_after=args.return_after,
                                log=lambda m: _say("rig", m))
    else:
        if len(args.args) != 2:
            raise SimsError("rig takes PORT LOG.dat (or --pty LOG.dat)")
        port, log_path = args.args
        summary = rig.stream_file(log_path, port, args.speed, args.baud, faults,
                                  log=lambda m: _say("rig", m))
    _say("rig", json.dumps(summary))
    return 0
