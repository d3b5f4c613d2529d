"""Optical data of the biaxial minerals of thin sections, each entry with its source, its
valid wavelength range and its spread over composition; and the composition series
(olivine, plagioclase, orthopyroxene) that `tsjax.olivine`, `tsjax.plagioclase` and
`tsjax.orthopyroxene` interpolate.

Each `BiaxialEntry` carries:

- ``n_alpha ≤ n_beta ≤ n_gamma``: the typical principal indices, for light vibrating along
  the indicatrix X, Y and Z axes, constants for the sodium D line (589.3 nm) with no
  dispersion (``valid_range_nm == (589.3, 589.3)``, as for the constant entries of
  `tsjax.data.minerals`: the handbooks tabulate ranges of composition, not dispersion
  curves).
- ``sign`` (the optic sign, ``"+"``/``"-"``: ``"+"`` when Z is the acute bisectrix) and
  ``two_v_handbook_deg``: the acute 2V as tabulated (0–90°), measured about the acute
  bisectrix, so that it is **2V_z for a positive entry and 2V_x for a negative one**
  (`BiaxialEntry.two_v_about` says which). ``sign_varies`` marks minerals whose sign
  changes with composition (the typical one is given); for them ``two_v_handbook_deg`` is
  the range of the acute 2V over all their compositions, either sign, and
  ``two_v_z_range`` the range of 2V_z (0–180°, across Z; > 90° is negative), which
  `BiaxialEntry.two_v_z_bounds` also derives for the others. The 2V computed from the
  typical indices (`tsjax.BiaxialMaterial.acute_two_v_deg`) agrees with the handbook's to a
  few degrees: 2V is very sensitive to the indices' third decimal, and where a handbook's
  third decimal of n_β was uncertain it was chosen consistent with its 2V (the notes say
  "approximate").
- ``n_alpha_range``, ``n_beta_range``, ``n_gamma_range``, ``birefringence_range``: the
  spread over the compositions the handbooks list (``(x, x)`` where they give one value);
  the birefringence range is that of n_γ − n_α as the handbook quotes it, not the corners
  of the index ranges.
- ``system`` (the crystal system), ``dispersion`` (the handbooks' dispersion of the optic
  axes, in words: "r < v" where 2V about the acute bisectrix is larger in violet than in
  red light; the indices here are constant with λ, so the rendered optic axes do not
  disperse), ``extinction`` (parallel, symmetrical or inclined, with the angle between a
  vibration direction and a crystal axis or cleavage, e.g. "Z∧c 38–48°").
- ``colour`` (in thin section, in words) and ``pleochroism`` (per vibration direction X, Y,
  Z where the handbooks give it: the body colour seen in plane-polarised light with the
  polariser along that direction); ``members`` for group entries (``"olivine"``,
  ``"orthopyroxene"``, ``"plagioclase"``, ``"k-feldspar"``, ``"chlorite"``,
  ``"serpentine"``), which span their members' ranges; ``composition`` (the composition
  range an entry stands for, e.g. ``"An30–An50"``), ``note`` for what the numbers leave out.

The composition series (`SERIES`, each a `CompositionSeries`) tabulate n_α, n_β, n_γ and
2V_z against composition (forsterite, anorthite or enstatite mole percent); the entries of
their members (forsterite, fayalite, albite … anorthite, enstatite, hypersthene,
ferrosilite and the groups) are read from these tables, so that `tsjax.biaxial_mineral`
and the series functions agree.

The values are the standard handbook figures: W. A. Deer, R. A. Howie, J. Zussman, *An
Introduction to the Rock-Forming Minerals*, 3rd ed. (Mineralogical Society, 2013) [DHZ];
W. D. Nesse, *Introduction to Optical Mineralogy*, 4th ed. (Oxford University Press, 2012)
[Nesse]; J. W. Anthony, R. A. Bideaux, K. W. Bladh, M. C. Nichols, *Handbook of Mineralogy*
(Mineral Data Publishing / Mineralogical Society of America, 1990–2003) [HOM]; mindat.org.
Each entry's ``source`` names the ones it follows. Natural minerals vary with
composition: treat the typical values as typical, not as the properties of a specimen.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["BiaxialEntry", "BIAXIAL_MINERALS", "CompositionSeries", "SERIES", "ALIASES",
           "two_v_z_deg"]

_D_LINE = (589.3, 589.3)
_SOURCE = ("Deer, Howie & Zussman, An Introduction to the Rock-Forming Minerals, 3rd ed. "
           "(2013); Nesse, Introduction to Optical Mineralogy, 4th ed. (2012); values at "
           "589.3 nm, no dispersion")
_NO_DISPERSION = "values at 589.3 nm, no dispersion"
_DHZ = "Deer, Howie & Zussman, An Introduction to the Rock-Forming Minerals, 3rd ed. (2013)"
_NESSE = "Nesse, Introduction to Optical Mineralogy, 4th ed. (2012)"
_HOM = "Anthony et al., Handbook of Mineralogy (Mineral Data Publishing, 1990-2003)"
_MINDAT = "mindat.org"
_ND = f"{_NESSE}; {_DHZ}"


def two_v_z_deg(n_alpha: float, n_beta: float, n_gamma: float) -> float:
    """2V_z in degrees (0–180) from three ordered indices, in plain Python (the relation
    `tsjax.materials._material.two_v_z_rad` evaluates in JAX):
    ``tan V_z = n_γ sqrt(n_β² − n_α²) / (n_α sqrt(n_γ² − n_β²))``."""
    y = n_gamma * math.sqrt(max(n_beta**2 - n_alpha**2, 0.0))
    x = n_alpha * math.sqrt(max(n_gamma**2 - n_beta**2, 0.0))
    return 0.0 if x == y == 0.0 else 2.0 * math.degrees(math.atan2(y, x))


class BiaxialEntry(NamedTuple):
    """One biaxial mineral: typical indices, their source and valid range, the handbook's
    sign and 2V, and the spread over composition (see the module docstring)."""

    n_alpha: float
    n_beta: float
    n_gamma: float
    source: str
    valid_range_nm: tuple[float, float]
    system: str
    sign: str
    two_v_handbook_deg: tuple[float, float]
    note: str = ""
    optic_class: str = "biaxial"
    sign_varies: bool = False
    n_alpha_range: tuple[float, float] | None = None
    n_beta_range: tuple[float, float] | None = None
    n_gamma_range: tuple[float, float] | None = None
    birefringence_range: tuple[float, float] | None = None
    two_v_z_range: tuple[float, float] | None = None
    dispersion: str = ""
    colour: str = ""
    pleochroism: str = ""
    extinction: str = ""
    members: tuple[str, ...] = ()
    composition: str = ""

    @property
    def two_v_about(self) -> str:
        """The bisectrix ``two_v_handbook_deg`` is measured about: ``"z"`` for a positive
        entry (2V_z), ``"x"`` for a negative one (2V_x)."""
        return "z" if self.sign == "+" else "x"

    def indices_at_d(self) -> tuple[float, float, float]:
        """The typical ``(n_alpha, n_beta, n_gamma)`` at 589.3 nm, as floats."""
        return float(self.n_alpha), float(self.n_beta), float(self.n_gamma)

    def index_ranges(self) -> dict[str, tuple[float, float]]:
        """``{"n_alpha": (lo, hi), "n_beta": (lo, hi), "n_gamma": (lo, hi)}``; entries
        without ranges get the typical value as both ends."""
        out = {}
        for key, n in zip(("n_alpha", "n_beta", "n_gamma"), self.indices_at_d(), strict=True):
            r = getattr(self, f"{key}_range")
            out[key] = tuple(r) if r is not None else (n, n)
        return out

    def birefringence_bounds(self) -> tuple[float, float]:
        """The range of n_γ − n_α over composition (the typical value as both ends where
        the entry gives none)."""
        if self.birefringence_range is not None:
            return tuple(self.birefringence_range)
        a, _, g = self.indices_at_d()
        return g - a, g - a

    def two_v_z_bounds(self) -> tuple[float, float]:
        """The range of 2V_z (0–180°) over composition: ``two_v_z_range`` where given,
        else ``two_v_handbook_deg`` (positive) or 180° minus it (negative)."""
        if self.two_v_z_range is not None:
            return tuple(self.two_v_z_range)
        lo, hi = self.two_v_handbook_deg
        return (lo, hi) if self.sign == "+" else (180.0 - hi, 180.0 - lo)


class CompositionSeries(NamedTuple):
    """A solid-solution series: the principal indices (589.3 nm) and 2V_z tabulated
    against a composition in mole percent; `at` interpolates linearly between the rows
    (as `tsjax.olivine` and the other series functions do, differentiably)."""

    name: str
    variable: str
    composition: tuple[float, ...]
    n_alpha: tuple[float, ...]
    n_beta: tuple[float, ...]
    n_gamma: tuple[float, ...]
    two_v_z_deg: tuple[float, ...]
    source: str
    note: str = ""

    def at(self, x: float) -> tuple[float, float, float]:
        """``(n_alpha, n_beta, n_gamma)`` at composition ``x`` (plain floats)."""
        return tuple(_interp(x, self.composition, col)
                     for col in (self.n_alpha, self.n_beta, self.n_gamma))


def _interp(x, xs, ys) -> float:
    """Linear between the rows, the end rows beyond them (plain floats)."""
    return float(np.interp(x, xs, ys))


# ---- Composition series ------------------------------------------------------------------
# n_α and n_γ: the handbooks' curves; n_β: from n_α, n_γ and the 2V_z curve (the exact
# relation, 1/n_β² = 1/n_γ² + cos²V_z (1/n_α² − 1/n_γ²)), to four decimals, so that the
# interpolated indices give the handbooks' 2V and sign changes; n_β agrees with the
# handbooks' n_β curves to about ±0.001.

_OLIVINE = CompositionSeries(
    "olivine", "fo",
    (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0),
    (1.827, 1.8078, 1.7886, 1.7694, 1.7502, 1.731, 1.7118, 1.6926, 1.6734, 1.6542, 1.635),
    (1.869, 1.8465, 1.8241, 1.8018, 1.7797, 1.7577, 1.7359, 1.7143, 1.6929, 1.6718, 1.651),
    (1.879, 1.8581, 1.8372, 1.8163, 1.7954, 1.7745, 1.7536, 1.7327, 1.7118, 1.6909, 1.670),
    (128.9, 123.6, 118.5, 113.5, 108.8, 104.2, 99.8, 95.6, 91.8, 88.6, 86.0),
    f"{_ND}; end members forsterite (Fo100) and fayalite (Fo0) after Nesse; {_NO_DISPERSION}",
    note="Fo = 100 Mg/(Mg + Fe) (mole percent forsterite; Mn, Ca neglected). n_α, n_γ "
         "linear between the end members (the handbooks' curves are nearly straight, "
         "within ~0.003); 2V_z from the end members' indices (86° and 129°, the "
         "handbooks quote 82° and 133°: the third decimals disagree slightly), passing "
         "90° near Fo85 as the handbooks show, n_β from it: approximate",
)

_PLAGIOCLASE = CompositionSeries(
    "plagioclase", "an",
    (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0),
    (1.527, 1.533, 1.539, 1.543, 1.549, 1.554, 1.559, 1.563, 1.567, 1.572, 1.577),
    (1.5312, 1.5372, 1.5434, 1.5473, 1.5524, 1.5574, 1.5622, 1.5669, 1.5722, 1.5783,
     1.5849),
    (1.538, 1.542, 1.547, 1.551, 1.556, 1.562, 1.567, 1.572, 1.577, 1.583, 1.590),
    (77.0, 87.0, 96.0, 95.0, 88.0, 82.0, 79.0, 83.0, 93.0, 99.0, 103.0),
    f"{_ND}: low-temperature plagioclase curves, read at 10 % An (approximate); "
    f"{_NO_DISPERSION}",
    note="An = 100 Ca/(Ca + Na) (mole percent anorthite; K neglected). Low (plutonic and "
         "metamorphic) structural state: the indices rise non-linearly from albite to "
         "anorthite; 2V_z passes 90° three times (near An13, An37 and An77), so the sign "
         "is + for albite, − for oligoclase, either for andesine, + for labradorite and − "
         "for bytownite and anorthite. High-temperature (volcanic) plagioclase has "
         "slightly lower indices and a quite different 2V (high albite 2V_x ≈ 50°), not "
         "included",
)

_ORTHOPYROXENE = CompositionSeries(
    "orthopyroxene", "en",
    (0.0, 12.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 88.0, 100.0),
    (1.768, 1.7538, 1.7444, 1.7326, 1.7208, 1.709, 1.6972, 1.6854, 1.6736, 1.6642, 1.650),
    (1.7729, 1.763, 1.7559, 1.7449, 1.733, 1.7205, 1.7074, 1.6941, 1.6803, 1.6689,
     1.6517),
    (1.788, 1.7724, 1.762, 1.749, 1.736, 1.723, 1.710, 1.697, 1.684, 1.6736, 1.658),
    (60.0, 90.0, 108.0, 120.0, 128.0, 130.0, 127.0, 120.0, 107.0, 90.0, 55.0),
    f"{_ND}; {_HOM}; {_NO_DISPERSION}",
    note="En = 100 Mg/(Mg + Fe) (Ca, Mn, Al neglected: the Wo content of natural "
         "orthopyroxene, ≤ 5 %, raises the indices a little). n_α, n_γ linear between "
         "En100 (1.650, 1.658) and Fs100 (1.768, 1.788); 2V_z: positive En100–88 (2V_z 55° "
         "at En100), negative En88–12 (2V_x ≈ 50° near En50), positive again En12–0; n_β "
         "from it: approximate",
)

SERIES: dict[str, CompositionSeries] = {
    "olivine": _OLIVINE, "plagioclase": _PLAGIOCLASE, "orthopyroxene": _ORTHOPYROXENE,
}
"""The composition series by name."""


def _r(lo, hi):
    return (math.floor(lo * 1000 + 1e-6) / 1000, math.ceil(hi * 1000 - 1e-6) / 1000)


def _from_series(series, lo, hi, typical, sign, two_v, system, source, **kw):
    """An entry for the compositions ``lo``–``hi`` of ``series``: typical indices at
    ``typical`` (four decimals), index, birefringence and 2V_z ranges over ``lo``–``hi``
    (indices rounded outward to three decimals)."""
    xs = sorted({lo, hi, *(x for x in series.composition if lo < x < hi)})
    rows = [series.at(x) for x in xs]
    ranges = [_r(min(r[i] for r in rows), max(r[i] for r in rows)) for i in range(3)]
    biref = [r[2] - r[0] for r in rows]
    tz = [_interp(x, series.composition, series.two_v_z_deg) for x in xs]
    a, b, g = (round(n, 4) for n in series.at(typical))
    tz_range = (min(tz), max(tz))
    return _biaxial(
        (a, b, g), tuple(ranges), _r(min(biref), max(biref)), sign, two_v, system,
        f"{source}; {series.name} series table (`SERIES`)",
        sign_varies=tz_range[0] < 90.0 < tz_range[1], two_v_z_range=tz_range, **kw)


def _biaxial(indices, ranges, birefringence_range, sign, two_v, system, source, *,
             colour="colourless", pleochroism="none", dispersion="", extinction="",
             sign_varies=False, two_v_z_range=None, members=(), composition="", note=""):
    a_range, b_range, g_range = ranges
    return BiaxialEntry(
        *indices, f"{source}; {_NO_DISPERSION}", _D_LINE, system, sign, tuple(two_v),
        note=note, sign_varies=sign_varies, n_alpha_range=a_range, n_beta_range=b_range,
        n_gamma_range=g_range, birefringence_range=birefringence_range,
        two_v_z_range=two_v_z_range, dispersion=dispersion, colour=colour,
        pleochroism=pleochroism, extinction=extinction, members=tuple(members),
        composition=composition,
    )


_PLAG_COLOUR = "colourless, often clouded by alteration (sericite, saussurite)"
_PLAG_TWINS = ("albite and Carlsbad twins; symmetrical extinction of albite twins in "
               "sections ⊥ (010)")
_OL_EXT = "parallel to the prism zone and cleavage traces (orthorhombic)"
_OPX_EXT = "parallel in prismatic sections; symmetrical to the cleavages in basal sections"

BIAXIAL_MINERALS: dict[str, BiaxialEntry] = {
    # ---- The first entries (values unchanged) ------------------------------------------
    "muscovite": BiaxialEntry(
        1.560, 1.594, 1.599, _SOURCE, _D_LINE, "monoclinic", "-", (30.0, 47.0),
        note="ranges n_α 1.552-1.576, n_β 1.582-1.615, n_γ 1.587-1.618; the typical "
             "indices give 2V_x 41°; basal cleavage flakes show the acute-bisectrix "
             "figure (X nearly normal to (001))",
        n_alpha_range=(1.552, 1.576), n_beta_range=(1.582, 1.615),
        n_gamma_range=(1.587, 1.618), birefringence_range=(0.033, 0.049),
        dispersion="r > v, weak to distinct", colour="colourless",
        pleochroism="none (phengite: faint, X colourless, Y = Z pale green)",
        extinction="parallel to nearly parallel (0–3°) to the cleavage; 'birds-eye' "
                   "mottling near extinction"),
    "gypsum": BiaxialEntry(
        1.5205, 1.5226, 1.5296, _SOURCE, _D_LINE, "monoclinic", "+", (58.0, 58.0),
        note="n_α 1.519-1.521, n_β 1.522-1.526, n_γ 1.529-1.531; the typical indices "
             "give 2V_z 57°; strong inclined dispersion r > v",
        n_alpha_range=(1.519, 1.521), n_beta_range=(1.522, 1.526),
        n_gamma_range=(1.529, 1.531), birefringence_range=(0.009, 0.010),
        dispersion="r > v, strong, inclined", colour="colourless", pleochroism="none",
        extinction="inclined, Z∧c ≈ 52° in (010) sections; parallel to the {010} "
                   "cleavage traces in others"),
    "olivine_fo90": BiaxialEntry(
        1.655, 1.672, 1.690, _SOURCE, _D_LINE, "orthorhombic", "+", (85.0, 90.0),
        note="forsterite-rich olivine (Fo90, mantle peridotite), approximate values "
             "interpolated along the Fo-Fa series; the sign changes near Fo85: the "
             "typical indices give 2V_z 88°",
        dispersion="r < v, weak", colour="colourless", pleochroism="none",
        extinction=_OL_EXT, composition="Fo90"),
    # ---- Olivine group (series table) ----------------------------------------------
    "forsterite": _from_series(
        _OLIVINE, 90.0, 100.0, 100.0, "+", (82.0, 90.0), "orthorhombic", _ND,
        dispersion="r < v, weak", extinction=_OL_EXT, composition="Fo100–Fo90",
        note="the Mg end of the olivine series (IMA: forsterite is Fo > 50; intermediate "
             "compositions: `tsjax.olivine`); typical: the end member Fo100, whose "
             "indices give 2V_z 86° (handbook 82°)"),
    "fayalite": _from_series(
        _OLIVINE, 0.0, 10.0, 0.0, "-", (46.0, 57.0), "orthorhombic", f"{_ND}; {_HOM}",
        colour="colourless to pale yellow",
        pleochroism="weak: X = Z pale yellow, Y orange-yellow",
        dispersion="r > v, weak to moderate", extinction=_OL_EXT, composition="Fo10–Fo0",
        note="the Fe end of the olivine series; typical: the end member Fo0, whose "
             "indices give 2V_x 51° (handbook 47°)"),
    "olivine": _from_series(
        _OLIVINE, 0.0, 100.0, 80.0, "-", (46.0, 90.0), "orthorhombic", _ND,
        colour="colourless (pale yellow in Fe-rich olivine)",
        pleochroism="none (weak yellow in fayalite)",
        dispersion="weak; r < v in Mg-rich, r > v in Fe-rich olivine", extinction=_OL_EXT,
        members=("forsterite", "fayalite", "olivine_fo90"), composition="Fo100–Fo0",
        note="group (forsterite–fayalite series); typical: Fo80 (basaltic olivine), "
             "negative; positive above about Fo85. Alters to serpentine, iddingsite "
             "(red-brown) and bowlingite along fractures"),
    "monticellite": _biaxial(
        (1.646, 1.655, 1.660), ((1.639, 1.654), (1.646, 1.664), (1.653, 1.674)),
        (0.013, 0.020), "-", (72.0, 82.0), "orthorhombic", f"{_HOM}; {_DHZ}",
        dispersion="r > v, weak", extinction=_OL_EXT, composition="CaMgSiO4",
        note="Ca olivine of contact-metamorphosed dolomites and some alkaline rocks; n_β "
             "approximate"),
    # ---- Orthopyroxene (series table) ------------------------------------------------
    "enstatite": _from_series(
        _ORTHOPYROXENE, 50.0, 100.0, 90.0, "+", (50.0, 90.0), "orthorhombic",
        f"{_ND}; {_HOM}",
        colour="colourless to pale green or pink",
        pleochroism="none to weak (Fe-bearing): X pale pink, Y pale yellow, Z pale green",
        dispersion="r < v, weak to moderate", extinction=_OPX_EXT, composition="En100–En50",
        note="IMA enstatite, En100–50 (the older names: enstatite En100–88, bronzite, "
             "hypersthene); typical: En90 (mantle peridotite), positive; negative below "
             "En88, where the older name hypersthene applies"),
    "hypersthene": _from_series(
        _ORTHOPYROXENE, 50.0, 88.0, 70.0, "-", (50.0, 90.0), "orthorhombic",
        f"{_ND}; {_HOM}",
        colour="pale pink to pale green",
        pleochroism="weak to moderate: X pink to pale red-brown, Y pale yellow to "
                    "yellow-brown, Z pale green to grey-green",
        dispersion="r < v, weak to moderate", extinction=_OPX_EXT, composition="En88–En50",
        note="a discredited (pre-IMA) name kept because thin-section descriptions use it: "
             "Fe-bearing enstatite En88–50; typical: En70, with the pink–green "
             "pleochroism; exsolution lamellae of augite are common"),
    "ferrosilite": _from_series(
        _ORTHOPYROXENE, 0.0, 50.0, 30.0, "-", (50.0, 90.0), "orthorhombic",
        f"{_ND}; {_HOM}",
        colour="pale green to pale brown",
        pleochroism="moderate: X pink to red-brown, Y yellow-brown, Z green",
        dispersion="r > v, moderate", extinction=_OPX_EXT, composition="En50–En0",
        note="IMA ferrosilite, En50–0 (iron formations, some granulites and Fe-rich "
             "igneous rocks); typical: En30, negative; positive again below En12; the "
             "pleochroism is approximate"),
    "orthopyroxene": _from_series(
        _ORTHOPYROXENE, 0.0, 100.0, 75.0, "-", (50.0, 90.0), "orthorhombic",
        f"{_ND}; {_HOM}",
        colour="colourless to pale pink or green",
        pleochroism="none to moderate, stronger with Fe: X pink, Y yellow, Z green",
        dispersion="weak to moderate, r < v (Mg-rich) to r > v (Fe-rich)",
        extinction=_OPX_EXT, members=("enstatite", "ferrosilite", "hypersthene"),
        composition="En100–En0",
        note="group (enstatite–ferrosilite series); typical: En75; the sign alternates "
             "(+ En100–88, − En88–12, + En12–0)"),
    # ---- Clinopyroxenes ---------------------------------------------------------------
    "diopside": _biaxial(
        (1.665, 1.672, 1.695), ((1.664, 1.685), (1.672, 1.692), (1.694, 1.714)),
        (0.024, 0.031), "+", (56.0, 63.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale green",
        pleochroism="none to weak in pale green grains",
        dispersion="r > v, weak to moderate",
        extinction="inclined, Z∧c 38–44° in (010) sections",
        composition="CaMgSi2O6, Di100–Di70",
        note="the Mg end of the diopside–hedenbergite series"),
    "hedenbergite": _biaxial(
        (1.726, 1.732, 1.751), ((1.699, 1.739), (1.705, 1.745), (1.728, 1.757)),
        (0.018, 0.029), "+", (52.0, 63.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale green to brownish green",
        pleochroism="weak to moderate: X pale green to blue-green, Y pale brownish green, "
                    "Z pale yellow-green",
        dispersion="r > v, moderate", extinction="inclined, Z∧c 44–48°",
        composition="CaFeSi2O6", note="skarns and Fe-rich igneous rocks; approximate"),
    "augite": _biaxial(
        (1.695, 1.701, 1.722), ((1.671, 1.735), (1.672, 1.741), (1.703, 1.774)),
        (0.018, 0.033), "+", (25.0, 60.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale brown, grey-green or colourless; titanian augite pale violet-brown",
        pleochroism="weak: X pale green, Y pale brown to yellow-green, Z pale green; "
                    "titanian augite X pale violet, Y violet-brown, Z pale violet",
        dispersion="r > v, weak to moderate", extinction="inclined, Z∧c 35–48°",
        note="the common clinopyroxene of basalts and gabbros (Ca, Mg, Fe, Al, Ti); "
             "2V_z typically 45–60°; sector and hourglass zoning; n_β approximate"),
    "pigeonite": _biaxial(
        (1.700, 1.701, 1.725), ((1.682, 1.732), (1.684, 1.732), (1.705, 1.757)),
        (0.023, 0.029), "+", (0.0, 30.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale brown or green",
        pleochroism="none to weak: X colourless to pale green, Y pale brown, Z pale green",
        dispersion="moderate, r < v or r > v", extinction="inclined, Z∧c 37–44°",
        note="low-Ca clinopyroxene of quickly cooled basalts and andesites; small 2V "
             "distinguishes it from augite; optic plane ⊥ or ∥ (010); n_β approximate"),
    "aegirine": _biaxial(
        (1.763, 1.799, 1.813), ((1.750, 1.776), (1.780, 1.820), (1.795, 1.836)),
        (0.040, 0.060), "-", (60.0, 70.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="green to yellow-green, strongly coloured",
        pleochroism="strong: X emerald to bright green, Y grass- to yellow-green, "
                    "Z yellow-green to yellow-brown",
        dispersion="r > v, moderate to strong",
        extinction="nearly parallel, X∧c 0–10° (length-fast)",
        composition="NaFe3+Si2O6", note="Na-rich syenites, phonolites, carbonatites"),
    "aegirine-augite": _biaxial(
        (1.730, 1.752, 1.770), ((1.700, 1.760), (1.710, 1.800), (1.730, 1.813)),
        (0.030, 0.050), "-", (70.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(70.0, 110.0),
        colour="green to yellow-green",
        pleochroism="moderate to strong: X bright green, Y yellow-green, Z yellowish "
                    "green to brown",
        dispersion="r > v, moderate",
        extinction="inclined, X∧c ~10–30° (between aegirine and augite)",
        note="the intermediate Na–Ca pyroxene; 2V_z 70–110°, typical negative; the "
             "extinction angle and n_β are approximate"),
    "jadeite": _biaxial(
        (1.655, 1.659, 1.667), ((1.640, 1.681), (1.645, 1.684), (1.652, 1.692)),
        (0.012, 0.020), "+", (60.0, 85.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale green", pleochroism="none to weak, pale green",
        dispersion="r < v, moderate", extinction="inclined, Z∧c 33–40°",
        composition="NaAlSi2O6", note="blueschist and eclogite facies; approximate"),
    "omphacite": _biaxial(
        (1.680, 1.686, 1.701), ((1.662, 1.701), (1.670, 1.712), (1.685, 1.723)),
        (0.012, 0.028), "+", (56.0, 84.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale green",
        pleochroism="weak: X colourless to pale green, Y pale green, Z pale bluish green",
        dispersion="r > v, moderate", extinction="inclined, Z∧c 36–48°",
        note="Na–Ca pyroxene of eclogites (jadeite–diopside); approximate"),
    "spodumene": _biaxial(
        (1.660, 1.665, 1.676), ((1.648, 1.663), (1.655, 1.669), (1.662, 1.679)),
        (0.014, 0.027), "+", (54.0, 69.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless", pleochroism="none (thick kunzite: faint pink)",
        dispersion="r < v, weak", extinction="inclined, Z∧c 22–26°",
        composition="LiAlSi2O6", note="granitic pegmatites; n_β approximate"),
    # ---- Pyroxenoids --------------------------------------------------------------
    "wollastonite": _biaxial(
        (1.620, 1.632, 1.634), ((1.616, 1.640), (1.628, 1.650), (1.631, 1.653)),
        (0.013, 0.017), "-", (35.0, 63.0), "triclinic", f"{_ND}; {_HOM}",
        dispersion="r > v, weak",
        extinction="nearly parallel in sections elongate along b; inclined (up to ~40°) "
                   "in others",
        composition="CaSiO3", note="skarns and marbles; fibrous or bladed; approximate"),
    "rhodonite": _biaxial(
        (1.722, 1.726, 1.735), ((1.711, 1.738), (1.716, 1.741), (1.724, 1.751)),
        (0.010, 0.014), "+", (58.0, 73.0), "triclinic", f"{_HOM}; {_DHZ}",
        colour="colourless to pale pink",
        pleochroism="weak: X pale yellowish red, Y pinkish, Z pale yellow-red",
        dispersion="r < v, weak", extinction="inclined",
        composition="(Mn, Fe, Mg, Ca)SiO3", note="Mn-rich metamorphic rocks; approximate"),
    # ---- Amphiboles --------------------------------------------------------------------
    "tremolite": _biaxial(
        (1.606, 1.620, 1.631), ((1.599, 1.612), (1.612, 1.626), (1.622, 1.636)),
        (0.020, 0.027), "-", (80.0, 88.0), "monoclinic", f"{_ND}; {_HOM}",
        dispersion="r < v, weak",
        extinction="inclined, Z∧c 15–21°; symmetrical to the 56°/124° cleavages in basal "
                   "sections",
        composition="Ca2Mg5Si8O22(OH)2",
        note="marbles and Mg-rich metamorphic rocks; n_β approximate"),
    "actinolite": _biaxial(
        (1.630, 1.644, 1.655), ((1.613, 1.688), (1.625, 1.697), (1.638, 1.705)),
        (0.017, 0.027), "-", (75.0, 85.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale to medium green",
        pleochroism="weak to moderate: X pale yellow to yellowish green, Y pale green, "
                    "Z pale blue-green to green",
        dispersion="r < v, weak", extinction="inclined, Z∧c 10–17°",
        composition="Ca2(Mg, Fe)5Si8O22(OH)2",
        note="greenschist facies; ranges up to ferro-actinolite; approximate"),
    "hornblende": _biaxial(
        (1.652, 1.666, 1.675), ((1.600, 1.700), (1.605, 1.710), (1.620, 1.730)),
        (0.014, 0.034), "-", (35.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(50.0, 145.0),
        colour="green, blue-green or brown",
        pleochroism="moderate to strong, Z ≥ Y > X: X pale yellow-green to pale "
                    "yellow-brown, Y green to brown, Z dark green to dark brown",
        dispersion="r < v or r > v, weak to moderate",
        extinction="inclined, Z∧c 12–34°; symmetrical to the 56°/124° cleavages in basal "
                   "sections",
        note="the common calcic amphibole (magnesio- to ferro-hornblende, pargasite, "
             "edenite...); usually negative with 2V_x 35–90°, rarely positive; green in "
             "amphibolites and granitoids, brown in high-grade and volcanic rocks"),
    "kaersutite": _biaxial(
        (1.680, 1.700, 1.710), ((1.670, 1.689), (1.690, 1.741), (1.700, 1.772)),
        (0.019, 0.083), "-", (66.0, 82.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="brown to red-brown, strongly coloured",
        pleochroism="strong, Z ≥ Y > X: X pale yellow to yellow-brown, Y reddish brown, "
                    "Z dark red-brown",
        dispersion="r > v, moderate", extinction="inclined, Z∧c 0–19°",
        note="Ti-rich calcic amphibole of alkali basalts and their megacrysts; oxidised "
             "'basaltic hornblende' reaches the high birefringence; approximate"),
    "glaucophane": _biaxial(
        (1.615, 1.633, 1.635), ((1.594, 1.647), (1.612, 1.663), (1.618, 1.663)),
        (0.008, 0.022), "-", (0.0, 50.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="blue to lavender",
        pleochroism="moderate to strong: X colourless to pale yellow, Y lavender-blue to "
                    "violet, Z blue to sky blue",
        dispersion="r < v, moderate", extinction="inclined, Z∧c 4–14°; length-slow",
        composition="Na2(Mg3Al2)Si8O22(OH)2",
        note="blueschist facies; 2V_x typically 10–45°; n_β approximate"),
    "riebeckite": _biaxial(
        (1.690, 1.699, 1.704), ((1.654, 1.701), (1.662, 1.711), (1.668, 1.717)),
        (0.006, 0.016), "-", (40.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="dark blue, strongly coloured",
        pleochroism="strong: X dark (Prussian) blue, Y grey-blue to indigo, Z yellow-brown "
                    "to yellow-green",
        dispersion="strong, r > v or r < v",
        extinction="small, X∧c ≲ 20° (nearly parallel); length-fast",
        composition="Na2(Fe2+3Fe3+2)Si8O22(OH)2",
        note="alkali granites and iron formations (crocidolite asbestos); interference "
             "colours masked by the body colour; approximate"),
    "arfvedsonite": _biaxial(
        (1.688, 1.698, 1.700), ((1.674, 1.700), (1.679, 1.709), (1.686, 1.710)),
        (0.005, 0.012), "-", (0.0, 50.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="deep blue-green to grey-violet, strongly coloured",
        pleochroism="strong: X blue-green to indigo, Y grey-violet to lavender, Z pale "
                    "greenish yellow to brown",
        dispersion="strong, r > v", extinction="inclined, X∧c 0–20° (length-fast)",
        note="alkali granites, syenites; anomalous interference colours from the strong "
             "dispersion; approximate"),
    "cummingtonite": _biaxial(
        (1.644, 1.654, 1.670), ((1.630, 1.671), (1.638, 1.684), (1.655, 1.698)),
        (0.020, 0.045), "+", (65.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale green or brown", pleochroism="weak, Z pale green",
        dispersion="r < v, weak", extinction="inclined, Z∧c 10–21°",
        note="Mg–Fe clinoamphibole of amphibolites; fine polysynthetic twins on {100}; "
             "positive, unlike most amphiboles; n_β approximate"),
    "grunerite": _biaxial(
        (1.686, 1.705, 1.723), ((1.685, 1.696), (1.697, 1.709), (1.717, 1.731)),
        (0.030, 0.045), "-", (84.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale brown", pleochroism="weak, in pale brown",
        dispersion="r > v, weak", extinction="inclined, Z∧c 10–15°",
        note="the Fe-rich end of the cummingtonite series, iron formations; polysynthetic "
             "twins; n_β approximate"),
    "anthophyllite": _biaxial(
        (1.620, 1.633, 1.641), ((1.596, 1.694), (1.615, 1.710), (1.625, 1.722)),
        (0.013, 0.028), "-", (57.0, 90.0), "orthorhombic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(65.0, 123.0),
        colour="colourless to pale brown",
        pleochroism="weak: X = Y colourless to pale brown, Z pale brown to grey",
        dispersion="weak", extinction="parallel; length-slow",
        note="Mg–Fe orthoamphibole of ultramafic and cordierite-bearing rocks; negative "
             "or positive; approximate"),
    "gedrite": _biaxial(
        (1.655, 1.664, 1.676), ((1.640, 1.690), (1.650, 1.700), (1.660, 1.710)),
        (0.013, 0.028), "+", (70.0, 90.0), "orthorhombic", f"{_NESSE}; {_HOM}",
        sign_varies=True, two_v_z_range=(70.0, 110.0),
        colour="colourless to pale brown or green",
        pleochroism="weak: X = Y pale brown, Z pale greenish brown",
        dispersion="weak", extinction="parallel; length-slow",
        note="Al-rich orthoamphibole (with anthophyllite, cordierite, garnet); usually "
             "positive; approximate"),
    # ---- Micas and other sheet silicates ----------------------------------------------
    "biotite": _biaxial(
        (1.590, 1.640, 1.641), ((1.522, 1.625), (1.548, 1.672), (1.549, 1.696)),
        (0.030, 0.070), "-", (0.0, 25.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="brown, red-brown or green",
        pleochroism="strong: X pale yellow, pale brown or pale green; Y = Z dark brown, "
                    "red-brown or dark green (darkest with the cleavage along the "
                    "polariser)",
        dispersion="r < v, weak (Fe-rich: r > v)",
        extinction="parallel to nearly parallel (0–3°) to the cleavage; 'birds-eye' "
                   "mottling",
        note="the phlogopite–annite series; pleochroic haloes around zircon and monazite; "
             "interference colours masked in dark grains"),
    "phlogopite": _biaxial(
        (1.550, 1.591, 1.5915), ((1.530, 1.590), (1.557, 1.637), (1.558, 1.637)),
        (0.028, 0.049), "-", (0.0, 15.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale brown",
        pleochroism="weak to moderate: X colourless to pale yellow, Y = Z pale brown to "
                    "pale yellow-brown",
        dispersion="r < v, weak", extinction="parallel to nearly parallel to the cleavage",
        note="Mg mica of marbles, kimberlites, ultramafic rocks; n_γ approximate"),
    "lepidolite": _biaxial(
        (1.535, 1.560, 1.563), ((1.525, 1.548), (1.548, 1.585), (1.551, 1.587)),
        (0.018, 0.038), "-", (0.0, 58.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="colourless (pale lilac in thick grains)", pleochroism="none to faint pink",
        dispersion="r > v, weak", extinction="nearly parallel to the cleavage",
        note="Li mica of granitic pegmatites; approximate"),
    "paragonite": _biaxial(
        (1.570, 1.600, 1.603), ((1.564, 1.580), (1.594, 1.609), (1.600, 1.609)),
        (0.028, 0.038), "-", (0.0, 40.0), "monoclinic", f"{_NESSE}; {_HOM}",
        dispersion="r > v, weak", extinction="nearly parallel to the cleavage",
        note="Na mica of schists, optically like muscovite; approximate"),
    "clinochlore": _biaxial(
        (1.575, 1.576, 1.585), ((1.571, 1.588), (1.571, 1.589), (1.576, 1.599)),
        (0.004, 0.011), "+", (0.0, 50.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale green",
        pleochroism="weak: X = Y pale green, Z colourless to pale yellow",
        dispersion="r < v, weak", extinction="nearly parallel to the cleavage; length-fast",
        note="Mg-rich chlorite; anomalous brown to violet interference colours are "
             "common; approximate"),
    "chamosite": _biaxial(
        (1.645, 1.652, 1.6525), ((1.620, 1.660), (1.630, 1.680), (1.630, 1.680)),
        (0.000, 0.010), "-", (0.0, 30.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="green",
        pleochroism="moderate: X pale yellow to colourless, Y = Z green",
        dispersion="r > v", extinction="nearly parallel to the cleavage; length-slow",
        note="Fe-rich chlorite; anomalous Berlin-blue interference colours in some "
             "intermediate chlorites; approximate"),
    "chlorite": _biaxial(
        (1.600, 1.6015, 1.607), ((1.550, 1.670), (1.550, 1.690), (1.550, 1.690)),
        (0.000, 0.011), "+", (0.0, 60.0), "monoclinic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(0.0, 180.0),
        colour="colourless to green",
        pleochroism="weak to moderate in greens: the vibrations in the cleavage plane "
                    "darker",
        dispersion="weak, r < v (Mg-rich) to r > v (Fe-rich)",
        extinction="nearly parallel to the cleavage", members=("clinochlore", "chamosite"),
        note="group: Mg-rich chlorites positive and length-fast, Fe-rich ones negative and "
             "length-slow, 2V 0–60° about either bisectrix; anomalous interference "
             "colours; typical intermediate, approximate"),
    "talc": _biaxial(
        (1.540, 1.589, 1.590), ((1.538, 1.550), (1.575, 1.594), (1.575, 1.600)),
        (0.035, 0.050), "-", (0.0, 30.0), "monoclinic", f"{_ND}; {_HOM}",
        dispersion="r > v, weak", extinction="parallel to nearly parallel to the cleavage",
        note="fine flakes, bright third-order colours; like muscovite but lower n_β"),
    "pyrophyllite": _biaxial(
        (1.552, 1.588, 1.600), ((1.534, 1.556), (1.586, 1.589), (1.596, 1.601)),
        (0.045, 0.062), "-", (53.0, 62.0), "monoclinic", f"{_NESSE}; {_HOM}",
        dispersion="r > v, weak", extinction="nearly parallel to the cleavage",
        note="Al-rich low-grade rocks; larger 2V than talc; approximate"),
    "antigorite": _biaxial(
        (1.560, 1.566, 1.567), ((1.555, 1.567), (1.560, 1.573), (1.562, 1.574)),
        (0.004, 0.009), "-", (37.0, 61.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="colourless to pale green",
        pleochroism="weak: X pale yellow-green, Y = Z pale green",
        dispersion="r > v, weak", extinction="parallel to the blades; length-slow",
        note="bladed (interpenetrating) serpentine; approximate"),
    "chrysotile": _biaxial(
        (1.540, 1.5415, 1.552), ((1.532, 1.549), (1.533, 1.550), (1.545, 1.556)),
        (0.008, 0.017), "+", (20.0, 50.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="colourless to pale green", pleochroism="weak, in pale green",
        dispersion="weak", extinction="parallel to the fibres; length-slow",
        note="fibrous serpentine (cross-fibre veins); the optics of fibre aggregates are "
             "poorly defined: approximate"),
    "lizardite": _biaxial(
        (1.546, 1.5535, 1.554), ((1.538, 1.554), (1.546, 1.560), (1.546, 1.560)),
        (0.004, 0.008), "-", (0.0, 50.0), "trigonal", f"{_NESSE}; {_HOM}",
        colour="colourless to pale green", pleochroism="weak, in pale green",
        dispersion="weak", extinction="parallel; length-fast or length-slow",
        note="the main serpentine of mesh textures after olivine; optically biaxial "
             "negative with a small 2V in most reports (nominally trigonal, nearly "
             "uniaxial): approximate"),
    "serpentine": _biaxial(
        (1.552, 1.558, 1.559), ((1.532, 1.567), (1.533, 1.573), (1.545, 1.574)),
        (0.004, 0.017), "-", (0.0, 61.0), "monoclinic or trigonal", f"{_NESSE}; {_HOM}",
        sign_varies=True, two_v_z_range=(20.0, 180.0),
        colour="colourless to pale green", pleochroism="weak, in pale green",
        dispersion="weak", extinction="parallel to fibres and blades",
        members=("antigorite", "chrysotile", "lizardite"),
        note="group; first-order grey interference colours; typical antigorite/lizardite-"
             "like, approximate"),
    "kaolinite": _biaxial(
        (1.558, 1.564, 1.565), ((1.553, 1.565), (1.559, 1.569), (1.560, 1.570)),
        (0.005, 0.007), "-", (24.0, 50.0), "triclinic", f"{_NESSE}; {_HOM}",
        dispersion="r > v, weak", extinction="nearly parallel to the cleavage",
        note="fine-grained (a few µm), usually seen as aggregates after feldspar; "
             "approximate"),
    "stilpnomelane": _biaxial(
        (1.575, 1.640, 1.640), ((1.543, 1.634), (1.576, 1.745), (1.576, 1.745)),
        (0.030, 0.110), "-", (0.0, 10.0), "triclinic", f"{_NESSE}; {_HOM}",
        colour="golden brown to dark green",
        pleochroism="strong: X pale yellow to golden yellow, Y = Z dark brown, dark green "
                    "or nearly black",
        dispersion="weak", extinction="parallel to nearly parallel to the cleavage",
        note="like biotite but without the birds-eye extinction and with a cross-fracture; "
             "low-grade Fe-rich rocks; nearly uniaxial; approximate"),
    "glauconite": _biaxial(
        (1.600, 1.625, 1.626), ((1.590, 1.612), (1.609, 1.643), (1.610, 1.644)),
        (0.014, 0.032), "-", (0.0, 24.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="green to yellow-green",
        pleochroism="weak to moderate: X yellow-green, Y = Z green to blue-green",
        dispersion="r < v", extinction="nearly parallel (in the rare flakes)",
        note="pellets in marine sandstones, usually fine aggregates with mottled "
             "extinction; approximate"),
    # ---- K-feldspars -------------------------------------------------------------------
    "orthoclase": _biaxial(
        (1.519, 1.523, 1.524), ((1.518, 1.520), (1.522, 1.524), (1.522, 1.525)),
        (0.005, 0.007), "-", (35.0, 70.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless, often clouded by alteration (kaolinite, sericite)",
        dispersion="r > v, weak",
        extinction="inclined, X∧a 5–12° in (010) sections; parallel in (001) sections",
        composition="KAlSi3O8",
        note="Carlsbad twins, perthitic exsolution; approximate"),
    "sanidine": _biaxial(
        (1.521, 1.526, 1.5263), ((1.518, 1.525), (1.523, 1.530), (1.524, 1.531)),
        (0.005, 0.008), "-", (0.0, 30.0), "monoclinic", f"{_ND}; {_HOM}",
        dispersion="r > v or r < v, moderate",
        extinction="inclined, X∧a ~5° in (010) sections; parallel in (001) sections",
        composition="(K, Na)AlSi3O8",
        note="high-temperature K-feldspar of volcanic rocks, clear; optic plane ∥ or ⊥ "
             "(010) (low and high sanidine), small 2V; approximate"),
    "microcline": _biaxial(
        (1.518, 1.522, 1.525), ((1.514, 1.529), (1.518, 1.533), (1.521, 1.539)),
        (0.006, 0.008), "-", (65.0, 88.0), "triclinic", f"{_ND}; {_HOM}",
        colour="colourless, often clouded by alteration",
        dispersion="r > v, weak",
        extinction="inclined, ~15–20° to the (010) trace in (001) sections",
        composition="KAlSi3O8",
        note="low-temperature K-feldspar; cross-hatched 'tartan' (albite + pericline) "
             "twinning; perthitic; approximate"),
    "anorthoclase": _biaxial(
        (1.524, 1.5295, 1.5305), ((1.519, 1.529), (1.524, 1.534), (1.527, 1.536)),
        (0.005, 0.008), "-", (34.0, 60.0), "triclinic", f"{_NESSE}; {_HOM}",
        dispersion="r > v, weak to moderate", extinction="inclined, small angles",
        composition="(Na, K)AlSi3O8",
        note="Na-rich high-temperature alkali feldspar of trachytes and phonolites; fine "
             "cross-hatched twinning; approximate"),
    "k-feldspar": _biaxial(
        (1.519, 1.523, 1.524), ((1.514, 1.529), (1.518, 1.533), (1.521, 1.539)),
        (0.005, 0.008), "-", (0.0, 88.0), "monoclinic or triclinic", f"{_ND}; {_HOM}",
        colour="colourless, often clouded by alteration",
        dispersion="r > v, weak", extinction="inclined, small angles",
        members=("orthoclase", "sanidine", "microcline"), composition="KAlSi3O8",
        note="group (sanidine, orthoclase, microcline); typical: orthoclase; 2V_x rises "
             "with structural order, sanidine < 30°, orthoclase 35–70°, microcline "
             "65–88°; n < balsam (1.54), unlike quartz"),
    # ---- Plagioclase (series table) ---------------------------------------------------
    "albite": _from_series(
        _PLAGIOCLASE, 0.0, 10.0, 5.0, "+", (77.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="r < v, weak",
        extinction=f"{_PLAG_TWINS} up to ~19° (An0), falling towards An10 (approximate)",
        composition="An0–An10",
        note="low albite (greenschist-facies rocks, spilites, granites); chessboard "
             "albite in some; high albite of volcanic rocks is negative, 2V_x ≈ 50°"),
    "oligoclase": _from_series(
        _PLAGIOCLASE, 10.0, 30.0, 20.0, "-", (82.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="weak",
        extinction=f"{_PLAG_TWINS} small, 0–13° (approximate)", composition="An10–An30",
        note="granites, gneisses; positive at its sodic end (below about An13); n_β ≈ "
             "balsam (1.54): low relief"),
    "andesine": _from_series(
        _PLAGIOCLASE, 30.0, 50.0, 40.0, "+", (78.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="weak",
        extinction=f"{_PLAG_TWINS} 13–27° (approximate)", composition="An30–An50",
        note="andesites, diorites; the sign changes near An37 (− below, + above); "
             "typical An40 positive with 2V near 90°"),
    "labradorite": _from_series(
        _PLAGIOCLASE, 50.0, 70.0, 60.0, "+", (76.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="r < v, weak",
        extinction=f"{_PLAG_TWINS} 27–39° (approximate)", composition="An50–An70",
        note="basalts, gabbros, anorthosites; schiller inclusions in some"),
    "bytownite": _from_series(
        _PLAGIOCLASE, 70.0, 90.0, 80.0, "-", (78.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="r > v, weak",
        extinction=f"{_PLAG_TWINS} 39–51° (approximate)", composition="An70–An90",
        note="gabbros, troctolites; positive at its sodic end (below about An77)"),
    "anorthite": _from_series(
        _PLAGIOCLASE, 90.0, 100.0, 95.0, "-", (75.0, 85.0), "triclinic", f"{_ND}; {_HOM}",
        colour=_PLAG_COLOUR, dispersion="r > v, weak",
        extinction=f"{_PLAG_TWINS} above ~51° (approximate)", composition="An90–An100",
        note="Ca-rich gabbros, some metamorphosed limestones, lunar anorthosite"),
    "plagioclase": _from_series(
        _PLAGIOCLASE, 0.0, 100.0, 50.0, "+", (75.0, 90.0), "triclinic", _ND,
        colour=_PLAG_COLOUR, dispersion="weak",
        extinction=f"{_PLAG_TWINS}, whose maximum measures the An content (Michel-Lévy)",
        members=("albite", "oligoclase", "andesine", "labradorite", "bytownite",
                 "anorthite"),
        composition="An0–An100",
        note="group (albite–anorthite series, low structural state); typical: An50; "
             "compositions between: `tsjax.plagioclase`"),
    # ---- Sulphates, carbonates ------------------------------------------------------
    "anhydrite": _biaxial(
        (1.570, 1.576, 1.614), ((1.569, 1.574), (1.574, 1.579), (1.609, 1.618)),
        (0.040, 0.044), "+", (42.0, 44.0), "orthorhombic", f"{_ND}; {_HOM}",
        dispersion="r < v, moderate",
        extinction="parallel to the cleavages (three at 90°)", composition="CaSO4",
        note="evaporites, cap rocks; pseudo-cubic cleavage fragments"),
    "barite": _biaxial(
        (1.636, 1.6372, 1.648), ((1.634, 1.637), (1.636, 1.638), (1.646, 1.648)),
        (0.011, 0.012), "+", (36.0, 40.0), "orthorhombic", f"{_HOM}; {_NESSE}",
        dispersion="r < v, weak", extinction="parallel to the cleavages",
        composition="BaSO4", note="hydrothermal veins, sediments; n_β approximate"),
    "celestine": _biaxial(
        (1.622, 1.6236, 1.631), ((1.618, 1.622), (1.620, 1.624), (1.627, 1.632)),
        (0.009, 0.010), "+", (50.0, 51.0), "orthorhombic", f"{_HOM}; {_NESSE}",
        dispersion="r < v, moderate", extinction="parallel to the cleavages",
        composition="SrSO4", note="evaporites and carbonate rocks; n_β approximate"),
    "aragonite": _biaxial(
        (1.530, 1.6805, 1.685), ((1.529, 1.530), (1.680, 1.681), (1.685, 1.686)),
        (0.155, 0.156), "-", (18.0, 18.5), "orthorhombic", f"{_ND}; {_HOM}",
        dispersion="r < v, weak", extinction="parallel; length-fast",
        composition="CaCO3",
        note="shells, blueschists, cave deposits; n_β 1.6805 (1.680–1.681); no "
             "rhombohedral cleavage, unlike calcite; strong twinkling (change of relief) "
             "on rotation"),
    "strontianite": _biaxial(
        (1.520, 1.667, 1.668), ((1.516, 1.520), (1.664, 1.667), (1.666, 1.668)),
        (0.148, 0.150), "-", (7.0, 10.0), "orthorhombic", f"{_HOM}; {_MINDAT}",
        dispersion="r < v, weak", extinction="parallel", composition="SrCO3",
        note="aragonite group; approximate"),
    "witherite": _biaxial(
        (1.529, 1.674, 1.677), ((1.529, 1.529), (1.674, 1.676), (1.677, 1.677)),
        (0.148, 0.148), "-", (16.0, 16.0), "orthorhombic", f"{_HOM}; {_MINDAT}",
        dispersion="r > v, weak", extinction="parallel", composition="BaCO3",
        note="aragonite group; n_β 1.674 chosen consistent with the handbook's 2V_x 16° "
             "(HOM quotes 1.676, which gives 9°): approximate"),
    "cerussite": _biaxial(
        (1.803, 2.074, 2.076), ((1.803, 1.803), (2.074, 2.074), (2.076, 2.076)),
        (0.273, 0.273), "-", (8.0, 9.0), "orthorhombic", f"{_HOM}; {_MINDAT}",
        dispersion="r > v, strong", extinction="parallel", composition="PbCO3",
        note="aragonite group, oxidised Pb ores; extreme birefringence"),
    # ---- Aluminosilicates, staurolite, cordierite, topaz ------------------------------
    "kyanite": _biaxial(
        (1.712, 1.721, 1.728), ((1.710, 1.718), (1.719, 1.725), (1.724, 1.734)),
        (0.012, 0.016), "-", (78.0, 83.0), "triclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale blue",
        pleochroism="weak, in blue grains: X colourless, Y pale violet-blue, Z pale "
                    "cobalt blue",
        dispersion="r > v, weak",
        extinction="inclined, Z∧c ≈ 27–32° in (100) sections, small (5–8°) in (010) "
                   "sections",
        composition="Al2SiO5", note="medium- to high-pressure pelites"),
    "sillimanite": _biaxial(
        (1.658, 1.659, 1.678), ((1.654, 1.661), (1.658, 1.662), (1.673, 1.683)),
        (0.018, 0.022), "+", (21.0, 30.0), "orthorhombic", f"{_ND}; {_HOM}",
        dispersion="r > v, strong", extinction="parallel; length-slow",
        composition="Al2SiO5",
        note="high-grade pelites; needles and fibrous mats (fibrolite); diamond-shaped "
             "basal sections with one cleavage"),
    "andalusite": _biaxial(
        (1.633, 1.639, 1.643), ((1.629, 1.640), (1.633, 1.644), (1.638, 1.650)),
        (0.009, 0.011), "-", (73.0, 86.0), "orthorhombic", f"{_ND}; {_HOM}",
        colour="colourless or pink",
        pleochroism="in pink grains: X rose-pink, Y = Z colourless to greenish yellow",
        dispersion="r < v, weak", extinction="parallel; length-fast",
        composition="Al2SiO5",
        note="contact aureoles, low-pressure pelites; chiastolite with carbonaceous "
             "inclusions in a cross; n_β approximate"),
    "staurolite": _biaxial(
        (1.740, 1.745, 1.752), ((1.736, 1.747), (1.740, 1.754), (1.745, 1.762)),
        (0.009, 0.015), "+", (80.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale golden yellow",
        pleochroism="moderate: X colourless to pale yellow, Y pale yellow, Z golden yellow",
        dispersion="r > v, weak", extinction="parallel (pseudo-orthorhombic)",
        note="medium-grade pelites; sieve texture with quartz inclusions; cruciform "
             "twins"),
    "cordierite": _biaxial(
        (1.540, 1.546, 1.549), ((1.522, 1.560), (1.524, 1.574), (1.527, 1.578)),
        (0.005, 0.018), "-", (35.0, 90.0), "orthorhombic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(74.0, 145.0),
        colour="colourless",
        pleochroism="none in thin section; yellow pleochroic haloes around zircon and "
                    "monazite; thick Fe-rich grains: X colourless to pale yellow, Y violet, "
                    "Z pale blue",
        dispersion="r < v, weak to moderate", extinction="parallel",
        note="hornfelses, high-grade pelites; sector (cyclic) twins; alters to yellow "
             "pinite; like quartz and feldspar at low birefringence, told by the biaxial "
             "figure and the haloes; usually negative"),
    "topaz": _biaxial(
        (1.614, 1.6165, 1.6235), ((1.606, 1.634), (1.609, 1.637), (1.616, 1.644)),
        (0.008, 0.011), "+", (48.0, 68.0), "orthorhombic", f"{_ND}; {_HOM}",
        dispersion="r > v, distinct", extinction="parallel to the {001} cleavage",
        composition="Al2SiO4(F, OH)2",
        note="greisens, pegmatites, rhyolite cavities; F-rich topaz has the lower indices "
             "and larger 2V; n_β approximate"),
    "sapphirine": _biaxial(
        (1.712, 1.716, 1.718), ((1.701, 1.725), (1.703, 1.728), (1.705, 1.732)),
        (0.004, 0.007), "-", (50.0, 90.0), "monoclinic", f"{_NESSE}; {_HOM}",
        sign_varies=True, two_v_z_range=(66.0, 130.0),
        colour="pale blue to blue",
        pleochroism="moderate: X colourless to pale yellow or pale red, Y = Z light blue "
                    "to sky blue",
        dispersion="r < v, strong", extinction="inclined, small angles",
        note="ultra-high-temperature granulites, Mg–Al rich; approximate"),
    "chondrodite": _biaxial(
        (1.603, 1.614, 1.633), ((1.592, 1.615), (1.602, 1.627), (1.621, 1.646)),
        (0.028, 0.034), "+", (71.0, 85.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="pale yellow",
        pleochroism="weak to moderate: X golden yellow, Y = Z pale yellow to colourless",
        dispersion="r > v, weak", extinction="inclined, polysynthetic twins",
        note="humite group, marbles; approximate"),
    # ---- Epidote group and Ca–Al silicates ----------------------------------------------
    "epidote": _biaxial(
        (1.730, 1.750, 1.765), ((1.715, 1.751), (1.725, 1.784), (1.734, 1.797)),
        (0.015, 0.049), "-", (64.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale yellow-green (pistachio)",
        pleochroism="weak to moderate: X colourless to pale yellow, Y yellow-green, "
                    "Z colourless to pale green",
        dispersion="r > v, strong",
        extinction="parallel in sections elongate along b; inclined, X∧c 0–15°, in (010) "
                   "sections",
        note="greenschist and epidote-amphibolite facies, saussurite; anomalous "
             "interference colours; birefringence rises with Fe3+; n_β approximate"),
    "clinozoisite": _biaxial(
        (1.710, 1.713, 1.720), ((1.670, 1.715), (1.674, 1.725), (1.690, 1.734)),
        (0.005, 0.015), "+", (14.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        dispersion="r < v, moderate",
        extinction="parallel to inclined (up to ~15°) to the elongation",
        note="Fe-poor epidote; anomalous Berlin-blue interference colours; approximate"),
    "zoisite": _biaxial(
        (1.696, 1.697, 1.702), ((1.685, 1.707), (1.688, 1.711), (1.697, 1.725)),
        (0.004, 0.008), "+", (0.0, 69.0), "orthorhombic", f"{_ND}; {_HOM}",
        colour="colourless (thulite: pink)", pleochroism="none (thulite: pink to yellow)",
        dispersion="strong, r > v or r < v", extinction="parallel",
        note="Ca–Al metamorphic rocks, saussurite; anomalous blue interference colours; "
             "approximate"),
    "allanite": _biaxial(
        (1.730, 1.750, 1.760), ((1.690, 1.791), (1.700, 1.815), (1.706, 1.828)),
        (0.013, 0.036), "-", (40.0, 90.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="brown to red-brown, strongly coloured, often zoned",
        pleochroism="strong: X light brown to reddish brown, Y dark brown to brownish "
                    "yellow, Z dark reddish brown to greenish brown",
        dispersion="r > v, strong", extinction="inclined, small to moderate angles",
        note="REE epidote of granitoids; often partly metamict (lower indices, nearly "
             "isotropic), with radial cracks; approximate"),
    "piemontite": _biaxial(
        (1.748, 1.763, 1.790), ((1.725, 1.794), (1.730, 1.807), (1.750, 1.832)),
        (0.025, 0.088), "+", (50.0, 86.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="pink to red-violet, strongly coloured",
        pleochroism="strong: X yellow to orange-yellow, Y amethyst to violet, Z red to "
                    "carmine",
        dispersion="r > v, strong", extinction="inclined, small angles (X∧c ~2–9°)",
        note="Mn3+ epidote of Mn-rich schists and volcanic rocks; approximate"),
    "prehnite": _biaxial(
        (1.618, 1.6275, 1.649), ((1.611, 1.632), (1.615, 1.642), (1.632, 1.665)),
        (0.021, 0.033), "+", (65.0, 69.0), "orthorhombic", f"{_ND}; {_HOM}",
        dispersion="r > v, weak", extinction="parallel",
        note="sheaf-like ('bow-tie') aggregates in veins and amygdales, prehnite–"
             "pumpellyite facies; n_β approximate"),
    "pumpellyite": _biaxial(
        (1.680, 1.685, 1.695), ((1.665, 1.710), (1.670, 1.720), (1.683, 1.726)),
        (0.010, 0.020), "+", (10.0, 85.0), "monoclinic", f"{_NESSE}; {_HOM}",
        colour="green to colourless",
        pleochroism="moderate in Fe-rich grains: X colourless to pale yellow-green, Y "
                    "blue-green to green, Z colourless to yellow-brown",
        dispersion="r < v, strong", extinction="parallel to inclined (up to ~30°)",
        note="low-grade metabasites; anomalous interference colours; approximate"),
    "lawsonite": _biaxial(
        (1.665, 1.6735, 1.685), ((1.665, 1.665), (1.672, 1.676), (1.684, 1.686)),
        (0.019, 0.021), "+", (76.0, 87.0), "orthorhombic", f"{_ND}; {_HOM}",
        colour="colourless to pale blue-green",
        pleochroism="weak in coloured grains: X pale blue, Y yellow to yellowish green, "
                    "Z colourless",
        dispersion="r > v, strong", extinction="parallel",
        note="blueschist facies, rectangular crystals with polysynthetic twins; n_β "
             "approximate"),
    "titanite": _biaxial(
        (1.900, 1.907, 2.034), ((1.843, 1.950), (1.870, 2.034), (1.943, 2.110)),
        (0.100, 0.192), "+", (17.0, 40.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="pale brown (honey brown) to colourless",
        pleochroism="weak to moderate: X pale yellow to colourless, Y pale yellow-brown "
                    "to pinkish, Z pinkish brown to orange-brown",
        dispersion="r > v, strong (no sharp extinction)",
        extinction="inclined, poorly defined (strong dispersion)",
        composition="CaTiSiO5",
        note="sphene; wedge-shaped crystals; very high relief and extreme birefringence "
             "(white high-order colours); n_β approximate"),
    "monazite": _biaxial(
        (1.786, 1.787, 1.838), ((1.770, 1.800), (1.777, 1.801), (1.823, 1.849)),
        (0.045, 0.075), "+", (6.0, 19.0), "monoclinic", f"{_ND}; {_HOM}",
        colour="colourless to pale yellow",
        pleochroism="weak: X = Z colourless to pale yellow, Y pale yellow",
        dispersion="r < v, weak", extinction="inclined, small angles",
        composition="(Ce, La, Nd, Th)PO4",
        note="accessory in granites and pelites; pleochroic haloes in biotite; n_β "
             "approximate"),
    "chloritoid": _biaxial(
        (1.718, 1.720, 1.727), ((1.705, 1.730), (1.708, 1.734), (1.712, 1.740)),
        (0.006, 0.022), "+", (36.0, 68.0), "monoclinic", f"{_ND}; {_HOM}",
        sign_varies=True, two_v_z_range=(36.0, 135.0),
        colour="grey-green to green",
        pleochroism="moderate: X grey-green to olive green, Y grey-blue to indigo, Z "
                    "colourless to pale yellow",
        dispersion="r > v, strong", extinction="inclined, small to moderate angles",
        note="Al-rich low- to medium-grade pelites; hourglass inclusion patterns, "
             "polysynthetic twins, anomalous interference colours; some negative; "
             "approximate"),
    "axinite": _biaxial(
        (1.680, 1.687, 1.690), ((1.674, 1.693), (1.681, 1.701), (1.684, 1.704)),
        (0.009, 0.012), "-", (63.0, 80.0), "triclinic", f"{_HOM}; {_NESSE}",
        colour="colourless to pale violet-brown",
        pleochroism="weak: X pale brown to olive, Y violet to lavender-blue, Z colourless "
                    "to pale yellow",
        dispersion="r < v, strong", extinction="inclined",
        note="skarns, hydrothermally altered basic rocks; wedge-shaped crystals; "
             "approximate"),
    "datolite": _biaxial(
        (1.624, 1.652, 1.668), ((1.622, 1.626), (1.649, 1.654), (1.666, 1.670)),
        (0.044, 0.047), "-", (72.0, 75.0), "monoclinic", f"{_HOM}; {_MINDAT}",
        dispersion="r > v, weak", extinction="inclined", composition="CaBSiO4(OH)",
        note="veins and amygdales in basalts; approximate"),
    "lazulite": _biaxial(
        (1.615, 1.638, 1.647), ((1.603, 1.639), (1.632, 1.667), (1.639, 1.675)),
        (0.031, 0.036), "-", (61.0, 70.0), "monoclinic", f"{_HOM}; {_NESSE}",
        colour="blue", pleochroism="strong: X colourless, Y = Z azure to deep blue",
        dispersion="r < v, weak", extinction="inclined",
        composition="MgAl2(PO4)2(OH)2", note="quartzites, pegmatites; approximate"),
    # ---- Zeolites, silica, hydroxides -------------------------------------------------
    "heulandite": _biaxial(
        (1.496, 1.497, 1.501), ((1.476, 1.505), (1.479, 1.506), (1.482, 1.512)),
        (0.003, 0.007), "+", (0.0, 70.0), "monoclinic", f"{_NESSE}; {_HOM}",
        dispersion="r > v, weak", extinction="inclined, small angles",
        note="amygdales, altered tuffs; n below balsam; approximate"),
    "natrolite": _biaxial(
        (1.480, 1.483, 1.492), ((1.473, 1.483), (1.476, 1.486), (1.485, 1.496)),
        (0.011, 0.013), "+", (58.0, 64.0), "orthorhombic", f"{_NESSE}; {_HOM}",
        dispersion="r < v, weak", extinction="parallel; length-slow",
        composition="Na2Al2Si3O10·2H2O",
        note="radiating needles in amygdales of basalts and phonolites; approximate"),
    "stilbite": _biaxial(
        (1.489, 1.4985, 1.500), ((1.482, 1.500), (1.491, 1.507), (1.493, 1.513)),
        (0.006, 0.011), "-", (30.0, 49.0), "monoclinic", f"{_NESSE}; {_HOM}",
        dispersion="r < v, weak", extinction="inclined, small angles (≈ 5°)",
        note="sheaf-like aggregates in amygdales; cruciform twins; approximate"),
    "laumontite": _biaxial(
        (1.507, 1.517, 1.518), ((1.502, 1.514), (1.512, 1.522), (1.514, 1.525)),
        (0.008, 0.012), "-", (25.0, 47.0), "monoclinic", f"{_NESSE}; {_HOM}",
        dispersion="r < v, distinct", extinction="inclined, Z∧c 8–40°",
        note="zeolite facies, veins and sandstone cements; partly dehydrated grains have "
             "lower indices; approximate"),
    "tridymite": _biaxial(
        (1.471, 1.472, 1.475), ((1.468, 1.482), (1.470, 1.484), (1.473, 1.486)),
        (0.002, 0.004), "+", (40.0, 90.0), "orthorhombic", f"{_NESSE}; {_HOM}",
        dispersion="weak", extinction="parallel in the thin wedge-shaped twins",
        composition="SiO2",
        note="low tridymite of silicic volcanic rocks (cavities, groundmass), overlapping "
             "wedge-shaped twins; approximate"),
    "gibbsite": _biaxial(
        (1.568, 1.5685, 1.587), ((1.568, 1.570), (1.568, 1.570), (1.586, 1.587)),
        (0.016, 0.019), "+", (0.0, 40.0), "monoclinic", f"{_HOM}; {_NESSE}",
        dispersion="r > v, moderate", extinction="inclined, small angles",
        composition="Al(OH)3", note="bauxites, laterites; n_β approximate"),
    "diaspore": _biaxial(
        (1.702, 1.7235, 1.750), ((1.682, 1.706), (1.705, 1.725), (1.730, 1.752)),
        (0.040, 0.048), "+", (84.0, 86.0), "orthorhombic", f"{_HOM}; {_NESSE}",
        colour="colourless", pleochroism="none (Mn-bearing: weak violet)",
        dispersion="r < v, weak", extinction="parallel", composition="AlO(OH)",
        note="bauxites, emery, Al-rich metamorphic rocks; n_β approximate"),
    "brookite": _biaxial(
        (2.583, 2.584, 2.700), ((2.583, 2.583), (2.584, 2.586), (2.700, 2.741)),
        (0.117, 0.158), "+", (0.0, 30.0), "orthorhombic", f"{_HOM}; {_MINDAT}",
        colour="yellow-brown to red-brown",
        pleochroism="weak: yellowish to orange-brown",
        dispersion="very strong, crossed axial dispersion (the optic plane changes with "
                   "λ): r < v, 2V ≈ 0° near 555 nm",
        extinction="parallel",
        composition="TiO2", note="accessory in sediments and veins; approximate"),
}

ALIASES: dict[str, str] = {
    "sphene": "titanite",
    "celestite": "celestine",
    "k feldspar": "k-feldspar",
    "k_feldspar": "k-feldspar",
    "aegirine augite": "aegirine-augite",
    "aegirine_augite": "aegirine-augite",
}
"""Other names `tsjax.biaxial_mineral` accepts, and the entry each stands for."""
