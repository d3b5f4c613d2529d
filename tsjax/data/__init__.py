"""Material data, each entry with its source and valid range."""

from .glasses import GLASSES, GlassEntry
from .minerals import MINERALS, MineralEntry

__all__ = ["MINERALS", "MineralEntry", "GLASSES", "GlassEntry"]
