"""The rig's binary walk log (SPEC §1.1, thesis §6.2.3 and Appendix D): one place to import.

The pieces live in their own modules, each importable alone:

- `records`: the record layout (`RECORD_DTYPE`, sizes, `encode_records`, `empty_records`);
- `walklog_scan`: the compiled scanner, its state layout and `decode_bytes`;
- `walklog_file`: `decode_file`, reading and scanning a file in two threads;
- `walklog_stream`: `StreamDecoder`, bytes arriving in chunks (equal to decoding whole).

This module imports them and imports nothing back, so there is no circle.
"""
from .records import (MARKER, MAX_TICKS, RECORD_DTYPE, RECORD_SIZE,
                      TICKS_PER_SECOND, empty_records, encode_records)
from .walklog_file import READ_CHUNK, SPLICE_BYTES, decode_file
from .walklog_scan import (LOOKAHEAD, TIME_WINDOW, DecodeResult, decode_bytes,
                           explain_empty, repeated_mask, without_repeats)
from .walklog_stream import StreamDecoder

__all__ = ["MARKER", "MAX_TICKS", "RECORD_DTYPE", "RECORD_SIZE", "TICKS_PER_SECOND",
           "empty_records", "encode_records", "READ_CHUNK", "SPLICE_BYTES", "decode_file",
           "LOOKAHEAD", "TIME_WINDOW", "DecodeResult", "decode_bytes", "explain_empty",
           "repeated_mask", "without_repeats",
           "StreamDecoder"]
