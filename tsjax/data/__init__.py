"""Material data, each entry with its source and valid range."""

from .minerals import MINERALS, MineralEntry

__all__ = ["MINERALS", "MineralEntry"]
