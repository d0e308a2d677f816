"""Live streaming from the rig over serial (SPEC §1.2): the reader, the ports, the emulator.

`reader.LiveReader` reads a port in a thread, appends every byte unmodified to a capture
file, decodes with the same `StreamDecoder` as files and feeds the incremental processor;
`ports` lists serial ports and finds a device again by its identity; `rig` is the emulator
that streams a log's bytes at its recorded pace, over a port or a pseudo-terminal.
"""
