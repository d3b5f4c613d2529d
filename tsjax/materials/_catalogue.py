"""Look-up of the minerals in `tsjax.data.minerals`."""

from __future__ import annotations

from ..data.biaxial_minerals import BIAXIAL_MINERALS
from ..data.minerals import MINERALS
from ._material import BiaxialMaterial, UniaxialMaterial

__all__ = ["mineral", "minerals", "biaxial_mineral"]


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


def biaxial_mineral(name: str) -> BiaxialMaterial:
    """The biaxial material called ``name`` (case-insensitive) from
    `tsjax.data.biaxial_minerals`, e.g. ``"muscovite"``, ``"gypsum"``,
    ``"olivine_fo90"``."""
    key = name.strip().lower() if isinstance(name, str) else None
    if key not in BIAXIAL_MINERALS:
        raise ValueError(f"name: unknown biaxial mineral {name!r}; known: "
                         f"{', '.join(sorted(BIAXIAL_MINERALS))}")
    e = BIAXIAL_MINERALS[key]
    return BiaxialMaterial(e.n_alpha, e.n_beta, e.n_gamma, name=key, source=e.source,
                           valid_range_nm=e.valid_range_nm)
