"""File formats: one home per format, declaring itself (``FORMATS``) beside its readers.

Each format's package or module declares its sniff, extensions, readers, writer and reader
options; :mod:`.registry` lists the packages and derives the rest (the formats, their
extensions, detection).  Formats sit above :mod:`rotframes.run` and below the scenarios,
recorders and replay: they import no checks, no scenarios, no recorders and no replay
(docs/architecture.md).
"""
