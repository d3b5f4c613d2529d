"""Look-up of the minerals in `tsjax.data.minerals`."""

from __future__ import annotations

from ..data.minerals import MINERALS
from ._material import UniaxialMaterial

__all__ = ["mineral", "minerals"]


def minerals() -> list[str]:
    """Names accepted by `mineral`, sorted."""
    return sorted(MINERALS)


def mineral(name: str) -> UniaxialMaterial:
    """The uniaxial material called ``name`` (case-insensitive), e.g. ``"quartz"``."""
    if not isinstance(name, str) or name.strip().lower() not in MINERALS:
        raise ValueError(f"name: unknown mineral {name!r}; known: {', '.join(minerals())}")
    key = name.strip().lower()
    entry = MINERALS[key]
    return UniaxialMaterial(
        n_o=entry.n_o, n_e=entry.n_e, name=key, source=entry.source,
        valid_range_nm=entry.valid_range_nm,
    )
