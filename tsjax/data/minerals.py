"""Refractive-index data of uniaxial minerals, each entry with its source and valid range.

The formulas' coefficients are in µm units (see `tsjax._dispersion`); the materials
built from them are called with wavelengths in nm. Entries given as
constants are the indices for the sodium D line (589.3 nm) and carry no dispersion: the
mineral handbooks tabulate ranges of composition rather than dispersion curves for them,
so a constant mid-range value is the honest entry. Natural minerals vary with composition:
treat these as typical values, not as the properties of a given specimen.
"""

from __future__ import annotations

from typing import NamedTuple

from .._dispersion import InversePole, Sellmeier

__all__ = ["MineralEntry", "MINERALS"]

_DHZ = (
    "W. A. Deer, R. A. Howie, J. Zussman, An Introduction to the Rock-Forming Minerals, "
    "3rd ed. (Mineralogical Society, 2013); typical values at 589.3 nm, no dispersion"
)


class MineralEntry(NamedTuple):
    n_o: object
    n_e: object
    source: str
    valid_range_nm: tuple[float, float]


MINERALS: dict[str, MineralEntry] = {
    # G. Ghosh, Opt. Commun. 163, 95 (1999), table 1 (20 °C): n² − 1 = A + Bλ²/(λ²−C) +
    # Dλ²/(λ²−E), λ in µm.
    "quartz": MineralEntry(
        n_o=Sellmeier(a=1.28604141, b=(1.07044083, 1.10202242), c=(1.00585997e-2, 100.0)),
        n_e=Sellmeier(a=1.28851804, b=(1.09509924, 1.15662475), c=(1.02101864e-2, 100.0)),
        source="G. Ghosh, Opt. Commun. 163, 95 (1999): Sellmeier fit, 20 °C",
        valid_range_nm=(198.0, 2050.0),
    ),
    "calcite": MineralEntry(
        n_o=Sellmeier(a=1.73358749, b=(0.96464345, 1.82831454), c=(1.94325203e-2, 120.0)),
        n_e=Sellmeier(a=1.35859695, b=(0.82427830, 0.14429128), c=(1.06689543e-2, 120.0)),
        source="G. Ghosh, Opt. Commun. 163, 95 (1999): Sellmeier fit, 20 °C",
        valid_range_nm=(204.0, 2172.0),
    ),
    # I. H. Malitson, M. J. Dodge, J. Opt. Soc. Am. 62, 1405 (1972), synthetic sapphire,
    # 20 °C: n² − 1 = Σ B_i λ²/(λ² − C_i²).
    "corundum": MineralEntry(
        n_o=Sellmeier(
            a=1.0,
            b=(1.4313493, 0.65054713, 5.3414021),
            c=(0.0726631**2, 0.1193242**2, 18.028251**2),
        ),
        n_e=Sellmeier(
            a=1.0,
            b=(1.5039759, 0.55069141, 6.5927379),
            c=(0.0740288**2, 0.1216529**2, 20.072248**2),
        ),
        source="I. H. Malitson, M. J. Dodge, J. Opt. Soc. Am. 62, 1405 (1972): sapphire",
        valid_range_nm=(200.0, 5000.0),
    ),
    # J. R. DeVore, J. Opt. Soc. Am. 41, 416 (1951): n² = A + B/(λ² − C).
    "rutile": MineralEntry(
        n_o=InversePole(a=5.913, b=(0.2441,), c=(0.0803,)),
        n_e=InversePole(a=7.197, b=(0.3322,), c=(0.0843,)),
        source="J. R. DeVore, J. Opt. Soc. Am. 41, 416 (1951): synthetic rutile; "
        "extrapolated below 430 nm, where rutile begins to absorb",
        valid_range_nm=(430.0, 1530.0),
    ),
    "beryl": MineralEntry(1.581, 1.575, _DHZ, (589.3, 589.3)),
    "apatite": MineralEntry(1.633, 1.630, _DHZ + " (fluorapatite)", (589.3, 589.3)),
    "tourmaline": MineralEntry(1.655, 1.630, _DHZ + " (schorl)", (589.3, 589.3)),
    "zircon": MineralEntry(1.925, 1.985, _DHZ, (589.3, 589.3)),
    "nepheline": MineralEntry(1.537, 1.533, _DHZ, (589.3, 589.3)),
    "dolomite": MineralEntry(1.679, 1.500, _DHZ, (589.3, 589.3)),
    "magnesite": MineralEntry(1.700, 1.509, _DHZ, (589.3, 589.3)),
    "siderite": MineralEntry(1.875, 1.633, _DHZ, (589.3, 589.3)),
    "ice": MineralEntry(
        1.3090,
        1.3104,
        "P. V. Hobbs, Ice Physics (Oxford, 1974), ice Ih at 589.3 nm, −3 °C; no dispersion",
        (589.3, 589.3),
    ),
}
