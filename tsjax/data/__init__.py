"""Material data, each entry with its source and valid range."""

from .absorption import ABSORPTION, Absorption
from .biaxial_minerals import BIAXIAL_MINERALS, BiaxialEntry
from .glasses import GLASSES, GlassEntry
from .minerals import MINERALS, MineralEntry

__all__ = ["MINERALS", "MineralEntry", "BIAXIAL_MINERALS", "BiaxialEntry", "GLASSES",
           "GlassEntry", "ABSORPTION", "Absorption"]
