"""Optical data of a few biaxial minerals, each entry with its source and valid range.

Each `BiaxialEntry` carries the typical principal indices ``n_alpha ≤ n_beta ≤ n_gamma``
for the sodium D line (589.3 nm, no dispersion: ``valid_range_nm == (589.3, 589.3)``,
as for the constant entries of `tsjax.data.minerals`), the handbook's 2V and optic sign
(``two_v_handbook_deg``: the acute 2V as tabulated; the value computed from the typical
indices, `tsjax.BiaxialMaterial.two_v_deg`, agrees with it to a few degrees: 2V is very
sensitive to the indices' third decimal), the crystal system and a note. Values: W. A.
Deer, R. A. Howie, J. Zussman, *An Introduction to the Rock-Forming Minerals*, 3rd ed.
(2013) [DHZ] and W. D. Nesse, *Introduction to Optical Mineralogy*, 4th ed. (2012)
[Nesse]; typical values inside their ranges. Natural minerals vary with composition:
treat these as typical, not as the properties of a specimen.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["BiaxialEntry", "BIAXIAL_MINERALS"]

_D_LINE = (589.3, 589.3)
_SOURCE = ("Deer, Howie & Zussman, An Introduction to the Rock-Forming Minerals, 3rd ed. "
           "(2013); Nesse, Introduction to Optical Mineralogy, 4th ed. (2012); values at "
           "589.3 nm, no dispersion")


class BiaxialEntry(NamedTuple):
    """One biaxial mineral (see the module docstring)."""

    n_alpha: float
    n_beta: float
    n_gamma: float
    source: str
    valid_range_nm: tuple[float, float]
    system: str
    sign: str
    two_v_handbook_deg: tuple[float, float]
    note: str = ""


BIAXIAL_MINERALS: dict[str, BiaxialEntry] = {
    "muscovite": BiaxialEntry(
        1.560, 1.594, 1.599, _SOURCE, _D_LINE, "monoclinic", "-", (30.0, 47.0),
        note="ranges n_α 1.552-1.576, n_β 1.582-1.615, n_γ 1.587-1.618; the typical "
             "indices give 2V_x 41°; basal cleavage flakes show the acute-bisectrix "
             "figure (X nearly normal to (001))"),
    "gypsum": BiaxialEntry(
        1.5205, 1.5226, 1.5296, _SOURCE, _D_LINE, "monoclinic", "+", (58.0, 58.0),
        note="n_α 1.519-1.521, n_β 1.522-1.526, n_γ 1.529-1.531; the typical indices "
             "give 2V_z 57°; strong inclined dispersion r > v"),
    "olivine_fo90": BiaxialEntry(
        1.655, 1.672, 1.690, _SOURCE, _D_LINE, "orthorhombic", "+", (85.0, 90.0),
        note="forsterite-rich olivine (Fo90, mantle peridotite), approximate values "
             "interpolated along the Fo-Fa series; the sign changes near Fo85: the "
             "typical indices give 2V_z 88°"),
}
