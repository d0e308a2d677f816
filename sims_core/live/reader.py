"""The live reader: a thread that keeps every byte the rig sends and the route it makes.

    reader = LiveReader("/dev/ttyUSB0", "walk-live.dat")   # refuses an existing capture
    reader.start()                                          # SimsError if the port won't open
    ... reader.stats(), reader.processed(), reader.events() ...
    reader.stop()

The thread reads the port, appends every received byte unmodified to the capture (written
at once, fsynced at least every `fsync_s`), feeds `StreamDecoder` (the file decoder, so the
capture decodes to exactly the records seen live) and the incremental `LiveProcessor`. When
the port fails (an unplugged adapter: pyserial raises SerialException or reads nothing; the
far end hangs up), it says so, keeps the capture open and reopens the same device by its
identity (USB vendor, product and serial number, or its path) when it returns; the capture
keeps every byte received across reconnections.
"""
from __future__ import annotations

import collections
import os
import threading
import time

from ..errors import SimsError
from ..formats.walklog_stream import StreamDecoder
from ..output import Outputs, fsync_file
from ..processing.pipeline import LiveProcessor
from .ports import PortIdentity, explain, open_port

#: a pause of the rig longer than this is reported (and shown in the statistics)
SILENCE_S = 3.0
#: bytes are decoded and processed at most this often: those that arrive sooner after the
#: last batch wait and go with the next. Read as they came (a record or less at a time at
#: 2,000 records a second), the decoder's and processor's work per call held the
#: interpreter for 40 % of the time, and the window's thread waited for it; the wait adds
#: at most this much to the latency (`benchmarks/live.py`)
BATCH_S = 0.025


class LiveReader:
    """Read a serial port into a capture file and the incremental processor (see module)."""

    def __init__(self, port: str, capture, baud: int = 115200, settings=None,
                 outputs: Outputs | None = None, reconnect: bool = True,
                 fsync_s: float = 0.5, read_timeout_s: float = 0.02,
                 route_hz: float = 10.0, prepare=None, batch_s: float = BATCH_S):
        self.port = os.fspath(port)
        # prepare(processed): called here, on the reader's thread, with each route it
        # rebuilds, before a view takes it (a window works out what it will draw)
        self.prepare = prepare
        self.baud = baud
        self.capture = os.fspath(capture)
        self.reconnect = reconnect
        self.fsync_s = fsync_s
        self.read_timeout_s = read_timeout_s
        self.route_hz = route_hz
        self.batch_s = batch_s
        self._latest = None           # the route so far, rebuilt here at most route_hz a second
        self._latest_records = -1
        self._outputs = outputs if outputs is not None else Outputs()
        self.identity = PortIdentity.of(self.port)
        self.decoder = StreamDecoder()
        self.processor = LiveProcessor(settings, source=self.capture)
        self._lock = threading.Lock()           # the processor: fed here, read by the views
        self._events = collections.deque(maxlen=500)
        self._stop = threading.Event()
        self._thread = None
        self._file = None
        self._serial = None
        self._started = None
        self._bytes = 0
        self._records = 0
        self._reconnections = 0
        self._connected = False
        self._last_record = None
        self._silent_noted = False
        self._rate = collections.deque(maxlen=7)    # (time, records), the last 3 s
        self._error = None

    # --- control --------------------------------------------------------------------------
    def start(self) -> "LiveReader":
        """Open the port and the capture, then read in a thread. SimsError (and nothing
        created) when the port cannot be opened or the capture exists."""
        self._outputs.check(self.capture)
        self._warm()
        self._serial = open_port(self.port, self.baud, self.read_timeout_s)
        try:
            self._file = self._outputs.append_new(self.capture)
        except SimsError:
            self._serial.close()
            raise
        self._connected = True
        self._started = time.monotonic()
        self._note(f"connected to {self.identity.describe()} at {self.baud} baud; "
                   f"capturing to {self.capture}")
        self._thread = threading.Thread(target=self._run, name="sims-live", daemon=True)
        self._thread.start()
        return self

    def _warm(self) -> None:
        """Load the compiled decoder and filters before the port opens: a serial line's
        buffer holds well under a second, so the first bytes must not wait for them."""
        from ..processing.pipeline import warm_up
        warm_up()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop reading, decide the last records, and close the capture (fsynced)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
        self._close_port()
        with self._lock:
            last = self.decoder.finish()
            if len(last):
                self.processor.feed(last)
                self._records += len(last)
        if self._file is not None:
            try:
                fsync_file(self._file)
            except OSError:
                pass
            self._file.close()
            self._file = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # --- what the views read --------------------------------------------------------------
    def stats(self) -> dict:
        now = time.monotonic()
        rate = 0.0
        if len(self._rate) >= 2:
            (t0, r0), (t1, r1) = self._rate[0], self._rate[-1]
            rate = (r1 - r0) / (t1 - t0) if t1 > t0 else 0.0
        return {"connected": self._connected, "bytes": self._bytes, "records": self._records,
                "records_per_s": round(rate, 1),
                "skipped_bytes": int(sum(n for _, n in self.decoder.gaps)),
                "since_last_record_s": (None if self._last_record is None
                                        else round(now - self._last_record, 2)),
                "reconnections": self._reconnections, "port": self.identity.describe(),
                "capture": self.capture,
                "seconds": round(now - self._started, 2) if self._started else 0.0,
                "error": self._error}

    def processed(self, final: bool = False):
        """The route so far (what `sims process` would give on the records received)."""
        with self._lock:
            return self.processor.result(final=final)

    def latest(self):
        """The route as the reader thread last rebuilt it (at most `route_hz` a second,
        when records arrived): a view takes it without rebuilding on its own thread.
        None before the first records."""
        return self._latest

    def events(self) -> list:
        """Messages since the last call: (seconds since start, one line)."""
        out = []
        while self._events:
            out.append(self._events.popleft())
        return out

    # --- the thread -----------------------------------------------------------------------
    def _note(self, msg: str) -> None:
        t = time.monotonic() - self._started if self._started else 0.0
        self._events.append((round(t, 2), msg))

    def _fail_write(self, e: OSError) -> None:
        """The capture cannot be written (a full disk): the stream stops, and says so; the
        statistics say disconnected and count only the bytes written."""
        self._error = f"{self.capture}: cannot write: {e.strerror or e}"
        self._connected = False
        self._note(self._error + "; capture stopped (the bytes before it are kept)")

    def set_settings(self, settings) -> None:
        """New settings while streaming: the route so far is worked out again with them,
        here, and the views get it at the next redraw."""
        with self._lock:
            records = self.processor.walk().records.copy()
            p = LiveProcessor(settings, source=self.capture)
            if len(records):
                p.feed(records)
            self.processor = p
            self._latest_records = -1

    def _close_port(self) -> None:
        s, self._serial = self._serial, None
        if s is not None:
            try:
                s.close()
            except Exception:
                pass

    def _run(self) -> None:
        import serial
        last_sync = last_route = last_batch = time.monotonic()
        waiting_noted = False
        while not self._stop.is_set():
            if self._serial is None:
                if not self.reconnect:
                    break
                dev = self.identity.resolve()
                if dev is None and not waiting_noted and self.identity.replaced():
                    self._note(f"{self.identity.path}: that pseudo-terminal closed and its "
                               f"name now belongs to a new one, not the rig's: SIMS does not "
                               f"reconnect to it (the emulator's --link gives a name that "
                               f"follows the rig)")
                    waiting_noted = True
                if dev is not None:
                    try:
                        self._serial = open_port(dev, self.baud, self.read_timeout_s)
                    except SimsError as e:
                        if not waiting_noted:
                            self._note(f"waiting for the device: {e}")
                            waiting_noted = True
                if self._serial is None:
                    self._stop.wait(0.2)
                    continue
                self._connected = True
                self._reconnections += 1
                waiting_noted = False
                self._note(f"reconnected to {self.identity.describe()} (as {dev}); the "
                           f"capture continues")
            lost = None               # the port failed; bytes read before it are kept
            try:
                waiting = self._serial.in_waiting
                data = self._serial.read(min(max(waiting, 1), 1 << 16))
            except (serial.SerialException, OSError, TypeError, AttributeError) as e:
                data, lost = b"", e
            rest = self.batch_s - (time.monotonic() - last_batch)
            if data and lost is None and rest > 0 and self._stop.wait(rest) is False:
                try:
                    more = self._serial.in_waiting
                    if more:
                        data += self._serial.read(min(more, 1 << 16))
                except (serial.SerialException, OSError, TypeError, AttributeError) as e:
                    lost = e
            now = time.monotonic()
            if data:
                last_batch = now
                written, failed = _write_all(self._file, data)
                self._bytes += written          # only what reached the file
                if failed is not None:
                    self._fail_write(failed)
                    break
                recs = self.decoder.feed(data)
                if len(recs):
                    with self._lock:
                        self.processor.feed(recs)
                    self._records += len(recs)
                    self._last_record = now
                    self._silent_noted = False
            if self._last_record is not None and not self._silent_noted \
                    and now - self._last_record > SILENCE_S:
                self._note(f"no record for {SILENCE_S:.0f} s: the rig is paused or silent")
                self._silent_noted = True
            if self.route_hz and self._records != self._latest_records \
                    and now - last_route >= 1.0 / self.route_hz:
                latest = self.processed()
                if self.prepare is not None:
                    try:
                        self.prepare(latest)
                    except Exception as e:   # a view's preparation never stops the capture
                        self._note(f"preparing the route for the window failed: {e}")
                        self.prepare = None
                self._latest = latest
                self._latest_records = self._records
                last_route = now
            if lost is not None:
                self._connected = False
                self._close_port()
                self._note(f"disconnected: {explain(self.port, lost)}"
                           + ("; waiting for it to return" if self.reconnect else ""))
                continue
            if now - last_sync >= self.fsync_s:
                try:
                    fsync_file(self._file)
                except OSError as e:        # a full disk shows here as often as at write
                    self._fail_write(e)
                    break
                last_sync = now
                self._rate.append((now, self._records))


def _write_all(f, data: bytes):
    """Write all of `data` to the unbuffered capture (a write may take only part of it):
    (bytes written, None), or (bytes written before it failed, the OSError)."""
    view = memoryview(data)
    done = 0
    while done < len(view):
        try:
            n = f.write(view[done:])
        except OSError as e:
            return done, e
        if n is None:               # would block: try again
            continue
        if n == 0:
            import errno
            return done, OSError(errno.ENOSPC, "No space left on device")
        done += n
    return done, None
