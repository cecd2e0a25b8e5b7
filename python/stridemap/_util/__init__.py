"""Internals shared by every room of the package: argument validation (:mod:`.validate`),
the one progress bar (:mod:`.progress`), the quadratic form (:mod:`.quadratic`), the chunked evaluation engine of sweeps and
sampled basins (:mod:`.engine`, :mod:`.chunks`, its store :mod:`.store` and the
fingerprints of what a stored sweep computed, :mod:`.fingerprint`), and the record of
names that moved (:mod:`.deprecation`). Nothing here names a model or a paper; nothing here
imports the rest of the package."""
