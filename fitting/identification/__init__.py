"""`identify`: ranking the minerals of `tsjax.data.MINERALS` from fits or explicit values
(this ``__init__`` imports nothing; not ``identify/``: `fitting.identify` is the
function).
"""
