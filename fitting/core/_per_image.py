"""One setting per image of a stack, from one value for all or a value each.

Apart from `fitting.core._common` because it imports nothing (JAX included): the ``tsjax``
command checks its flags with it before the fits load.
"""

from __future__ import annotations

__all__ = ["per_image"]


def per_image(value, n, name, default=None):
    """``value`` as a list of ``n``, one per image: a list, tuple or array (1-d or more) of
    ``n`` values as given; anything else (None: ``default``) repeated. ValueError naming
    ``name`` when a sequence's length is not ``n``."""
    if value is None:
        value = default
    if isinstance(value, (list, tuple)) or getattr(value, "ndim", 0) >= 1:
        if len(value) != n:
            raise ValueError(f"{name}: one value per image ({n}), got {len(value)}")
        return list(value)
    return [value] * n
