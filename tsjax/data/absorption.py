"""Absorption of coloured minerals: κ(λ) per vibration direction, for their body colours and
pleochroism in plane-polarised light (`tsjax.mineral(name, absorbing=True)`,
`tsjax.biaxial_mineral(name, absorbing=True)`).

Each law is a `tsjax.AbsorptionBands`: Gaussian bands in wavenumber at the positions of the
bands that colour the mineral (approximate positions of the crystal-field, intervalence
charge-transfer and oxygen–metal charge-transfer bands, as assigned in R. G. Burns,
*Mineralogical Applications of Crystal Field Theory*, 2nd ed., Cambridge University Press,
1993 [Burns]; the ultraviolet edge as a band centred beyond the visible). **The heights are
not measured absorbances**: they are set here so that a 30 µm section between 380 and
780 nm under D65 shows the pleochroic scheme of the handbooks (W. A. Deer, R. A. Howie, J.
Zussman, *An Introduction to the Rock-Forming Minerals*, 3rd ed., 2013; W. D. Nesse,
*Introduction to Optical Mineralogy*, 4th ed., 2012), which the tests check as hue and
lightness. Real grains vary with their iron, titanium and oxidation state far more than
these single models do: read them as a typical member, for teaching and for making figures,
not as a measure of composition.

``ABSORPTION[name]`` is an `Absorption`: the laws along the principal directions (o and e
for uniaxial minerals; X, Y, Z for biaxial ones), the scheme they are set to, and the
sources.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from ..materials._dispersion import AbsorptionBands

__all__ = ["Absorption", "ABSORPTION"]

_BURNS = "band positions after Burns (1993), approximate; heights set to the scheme"


class Absorption(NamedTuple):
    """One mineral's absorption model.

    Attributes:
        laws: ``(κ_o, κ_e)`` of a uniaxial mineral, or ``(κ_α, κ_β, κ_γ)`` along X, Y, Z
            of a biaxial one, each a `tsjax.AbsorptionBands`.
        scheme: the pleochroic scheme the heights are set to (30 µm, D65).
        source: where the band positions and the scheme come from.
    """

    laws: tuple
    scheme: str
    source: str


def _bands(*bands, base=0.0):
    """``(centre cm⁻¹, width cm⁻¹, κ at the centre)`` triples → a law."""
    centres, widths, peaks = zip(*bands, strict=True)
    return AbsorptionBands(centre_cm=centres, width_cm=widths, peak=peaks, base=base)


# the oxygen → metal charge-transfer edge, centred in the near ultraviolet
def _edge(peak, centre=31000.0, width=4000.0):
    return (centre, width, peak)


class _Models(Mapping):
    """``ABSORPTION``: a read-only mapping whose models are made on first use. Each law holds
    JAX arrays checked as they are made (~0.2 s for the four at import, in a fresh process,
    which a render of a clear mineral never needs)."""

    def __init__(self, makers):
        self._makers, self._made = makers, {}

    def __getitem__(self, name) -> Absorption:
        if name not in self._made:
            self._made[name] = self._makers[name]()
        return self._made[name]

    def __iter__(self):
        return iter(self._makers)

    def __len__(self):
        return len(self._makers)

    def __repr__(self):
        return f"ABSORPTION({', '.join(self._makers)})"


ABSORPTION = _Models({
    # Fe-rich tourmaline: Fe²⁺ crystal-field (~13 500 cm⁻¹) and Fe²⁺–Fe³⁺ intervalence
    # (~18 000 cm⁻¹) bands, both polarised across c (E ⊥ c: the o wave).
    "schorl": lambda: Absorption(
        laws=(_bands((13500.0, 1800.0, 9.0e-3), (18000.0, 1800.0, 3.2e-3), _edge(2.2e-2)),
              _bands((13500.0, 1800.0, 1.5e-4), (18000.0, 1800.0, 1.5e-4), _edge(6.0e-3))),
        scheme="O dark blue-green, E pale yellow-brown (O > E)",
        source=f"{_BURNS}; scheme: DHZ, Nesse"),
    # biotite: Fe²⁺–Fe³⁺ (~13 800 cm⁻¹) and Fe²⁺–Ti⁴⁺ (~22 000 cm⁻¹) intervalence bands
    # polarised in the sheets (Y, Z), and the charge-transfer edge
    "biotite": lambda: Absorption(
        laws=(_bands((13800.0, 2000.0, 1.5e-4), (21000.0, 3000.0, 2.0e-4), _edge(3.0e-3)),
              _bands((13800.0, 2000.0, 2.4e-3), (21000.0, 3000.0, 6.0e-3), _edge(3.0e-2)),
              _bands((13800.0, 2000.0, 2.5e-3), (21000.0, 3000.0, 6.3e-3), _edge(3.2e-2))),
        scheme="X pale yellow, Y ≈ Z dark brown (Z ≥ Y ≫ X)",
        source=f"{_BURNS}; scheme: DHZ, Nesse"),
    # green hornblende: Fe²⁺–Fe³⁺ intervalence (~14 000 cm⁻¹) and Fe²⁺ crystal-field
    # (~10 000 cm⁻¹) bands, strongest along Z, and the edge: a window in the green
    "hornblende": lambda: Absorption(
        laws=(_bands((14000.0, 2500.0, 2.0e-4), (10000.0, 2000.0, 2.0e-4), _edge(4.0e-3)),
              _bands((14000.0, 2500.0, 2.4e-3), (10000.0, 2000.0, 2.0e-3), _edge(2.6e-2)),
              _bands((14000.0, 2500.0, 6.5e-3), (10000.0, 2000.0, 5.0e-3), _edge(6.5e-2))),
        scheme="X pale yellow-green, Y green, Z dark green (Z ≥ Y > X)",
        source=f"{_BURNS}; scheme: DHZ, Nesse"),
    # glaucophane: Fe²⁺–Fe³⁺ intervalence bands, at higher energy along Y (violet) than
    # along Z (blue)
    "glaucophane": lambda: Absorption(
        laws=(_bands((17000.0, 2000.0, 5.0e-5), _edge(2.0e-3)),
              _bands((18000.0, 2000.0, 1.2e-3), _edge(2.5e-3)),
              _bands((16000.0, 2200.0, 1.3e-3), _edge(2.5e-3))),
        scheme="X colourless to pale yellow, Y lavender-violet, Z blue",
        source=f"{_BURNS}; scheme: DHZ, Nesse"),
})
