"""Look-up of the minerals in `tsjax.data.minerals` and `tsjax.data.biaxial_minerals`, and
the composition series (olivine, plagioclase, orthopyroxene) as functions of composition."""

from __future__ import annotations

import math
import numbers

import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array
from ..data.absorption import ABSORPTION
from ..data.biaxial_minerals import ALIASES, BIAXIAL_MINERALS, SERIES
from ..data.minerals import MINERALS, ROTATORY_POWER
from ._dispersion import Drude
from ._material import BiaxialMaterial, UniaxialMaterial

__all__ = ["mineral", "minerals", "biaxial_mineral", "biaxial_minerals", "olivine",
           "plagioclase", "orthopyroxene"]

_D_LINE = (589.3, 589.3)


def minerals() -> list[str]:
    """Names accepted by `mineral` (the uniaxial and isotropic minerals), sorted; the
    biaxial ones are listed by `biaxial_minerals`."""
    return sorted(MINERALS)


def biaxial_minerals() -> list[str]:
    """Names accepted by `biaxial_mineral`, sorted (aliases such as ``"sphene"`` are
    accepted too but not listed)."""
    return sorted(BIAXIAL_MINERALS)


def _absorption(key: str, absorbing, names) -> dict:
    """The keyword arguments of ``key``'s absorption (`tsjax.data.absorption`), or none;
    ValueError naming ``absorbing`` for a mineral without a model, or a non-boolean."""
    if absorbing not in (True, False):
        raise ValueError(f"absorbing must be True or False, got {absorbing!r}")
    if not absorbing:
        return {}
    models = sorted(k for k, v in ABSORPTION.items() if len(v.laws) == len(names))
    if key not in models:
        raise ValueError(f"absorbing: no absorption model for {key} in tsjax.data.absorption "
                         f"(models: {', '.join(models)})")
    return dict(zip(names, ABSORPTION[key].laws, strict=True))


def mineral(name: str, handedness: str | None = None, absorbing: bool = False
            ) -> UniaxialMaterial:
    """The uniaxial material called ``name`` (case-insensitive), e.g. ``"quartz"``.

    ``handedness``: ``"right"`` (dextrorotatory) or ``"left"`` gives an optically active
    mineral its rotatory power (`tsjax.data.minerals.ROTATORY_POWER`: quartz). None (the
    default) leaves the activity out, as thin sections may: 30 µm of quartz turns the
    light by 0.65°, while a basal plate of 1 mm turns it by 21.7° at 589 nm and shows a
    coloured centre instead of a dark cross.

    ``absorbing=True`` gives a coloured mineral its absorption (`tsjax.data.absorption`:
    ``"schorl"``), for its body colour and pleochroism in plane-polarised light
    (``Microscope(analyzer_deg=None)``); False (the default) leaves it clear."""
    if not isinstance(name, str) or name.strip().lower() not in MINERALS:
        raise ValueError(f"name: unknown mineral {name!r}; known: {', '.join(minerals())}")
    key = name.strip().lower()
    entry = MINERALS[key]
    activity = {}
    if handedness is not None:
        if handedness not in ("right", "left"):
            raise ValueError(f"handedness must be 'right', 'left' or None, got {handedness!r}")
        if key not in ROTATORY_POWER:
            raise ValueError(f"handedness: {key} is not optically active in the data "
                             f"(active: {', '.join(sorted(ROTATORY_POWER))})")
        law = ROTATORY_POWER[key]
        sign = 1.0 if handedness == "right" else -1.0
        activity = dict(rotatory_power=Drude(k=sign * law.along_axis.k,
                                             lambda2=law.along_axis.lambda2),
                        rotatory_ratio=law.ratio)
    return UniaxialMaterial(
        n_o=entry.n_o, n_e=entry.n_e, name=key, source=entry.source,
        valid_range_nm=entry.valid_range_nm, **activity,
        **_absorption(key, absorbing, ("kappa_o", "kappa_e")),
    )


def biaxial_mineral(name: str, absorbing: bool = False) -> BiaxialMaterial:
    """The biaxial material called ``name`` (case-insensitive) from
    `tsjax.data.biaxial_minerals`, e.g. ``"muscovite"``, ``"plagioclase"``,
    ``"olivine_fo90"`` (`biaxial_minerals` lists them; ``"sphene"`` and a few other
    aliases are accepted). Its indices are the entry's typical ones, constant with λ;
    for a composition between the entries use `olivine`, `plagioclase` or
    `orthopyroxene`. ``absorbing=True`` gives a coloured mineral its absorption along X, Y
    and Z (`tsjax.data.absorption`: ``"biotite"``, ``"hornblende"``, ``"glaucophane"``),
    for its pleochroism in plane-polarised light."""
    key = name.strip().lower() if isinstance(name, str) else None
    key = ALIASES.get(key, key)
    if key not in BIAXIAL_MINERALS:
        raise ValueError(f"name: unknown biaxial mineral {name!r}; known: "
                         f"{', '.join(biaxial_minerals())}")
    e = BIAXIAL_MINERALS[key]
    return BiaxialMaterial(e.n_alpha, e.n_beta, e.n_gamma, name=key, source=e.source,
                           valid_range_nm=e.valid_range_nm,
                           **_absorption(key, absorbing,
                                         ("kappa_alpha", "kappa_beta", "kappa_gamma")))


def _composition(arg: str, value):
    """``value`` (mole percent, 0–100) as a scalar float array; ValueError naming ``arg``
    for a non-number, an array, NaN or a value outside 0–100 (traced values, inside
    `jax.grad` or `jit`, are not checked). Returns the array and its float value (None
    when traced)."""
    if isinstance(value, jax.core.Tracer):
        if value.ndim != 0:
            raise ValueError(f"{arg} must be a scalar (mole percent), got shape {value.shape}")
        return as_float_array(value), None
    if isinstance(value, (bool, np.bool_)) or not (
            isinstance(value, numbers.Real) or isinstance(value, (np.ndarray, jax.Array))):
        raise ValueError(f"{arg} must be a number (mole percent, 0-100), got {value!r}")
    v = np.asarray(value)
    if v.ndim != 0 or not (np.issubdtype(v.dtype, np.floating)
                           or np.issubdtype(v.dtype, np.integer)):
        raise ValueError(f"{arg} must be a real scalar (mole percent, 0-100), got {value!r}")
    x = float(v)
    if not math.isfinite(x) or not 0.0 <= x <= 100.0:
        raise ValueError(f"{arg} must be a mole percent in [0, 100], got {x}")
    return as_float_array(value), x


def _series_material(series_name: str, arg: str, value, label: str) -> BiaxialMaterial:
    s = SERIES[series_name]
    x, concrete = _composition(arg, value)
    grid = jnp.asarray(s.composition, dtype=x.dtype)
    a, b, g = (jnp.interp(x, grid, jnp.asarray(col, dtype=x.dtype))
               for col in (s.n_alpha, s.n_beta, s.n_gamma))
    name = series_name if concrete is None else f"{series_name} {label}{concrete:g}"
    source = f"{s.source}; interpolated linearly in {arg} between the rows of the table"
    return BiaxialMaterial(a, b, g, name=name, source=source, valid_range_nm=_D_LINE)


def olivine(fo) -> BiaxialMaterial:
    """Olivine of forsterite content ``fo`` (mole percent Mg2SiO4, 0 = fayalite, 100 =
    forsterite): a `BiaxialMaterial` whose indices (589.3 nm, constant with λ) are
    interpolated linearly in the table ``tsjax.data.biaxial_minerals.SERIES["olivine"]``.

    n_α and n_γ run linearly from fayalite (1.827, 1.879) to forsterite (1.635, 1.670),
    as in Deer, Howie & Zussman (2013) and Nesse (2012); n_β follows the handbooks' 2V
    curve, so that olivine is positive (2V_z 86° at Fo100) above about Fo85 and negative
    below it (2V_x 51° at Fo0; the handbooks quote 82° and 47°, from indices whose third
    decimals disagree slightly). Differentiable in ``fo`` (`jax.grad`); ValueError
    naming ``fo`` for a value outside 0–100, NaN or a non-number (when concrete).
    """
    return _series_material("olivine", "fo", fo, "Fo")


def plagioclase(an) -> BiaxialMaterial:
    """Plagioclase of anorthite content ``an`` (mole percent CaAl2Si2O8, 0 = albite, 100 =
    anorthite), low-temperature structural state: a `BiaxialMaterial` whose indices
    (589.3 nm, constant with λ) are interpolated linearly between the rows An0, An10, …,
    An100 of ``tsjax.data.biaxial_minerals.SERIES["plagioclase"]`` (the standard curves
    of Deer, Howie & Zussman 2013 and Nesse 2012, read at 10 % An: albite 1.527 / 1.531 /
    1.538, An50 1.554 / 1.557 / 1.562, anorthite 1.577 / 1.585 / 1.590).

    The optic sign alternates as in the handbooks: 2V_z passes 90° near An13, An37 and
    An77, so albite is positive, oligoclase negative, andesine either, labradorite
    positive, bytownite and anorthite negative. Volcanic (high-temperature) plagioclase
    differs, in 2V above all, and is not modelled. Differentiable in ``an``; ValueError
    naming ``an`` for a value outside 0–100, NaN or a non-number (when concrete).
    """
    return _series_material("plagioclase", "an", an, "An")


def orthopyroxene(en) -> BiaxialMaterial:
    """Orthopyroxene of enstatite content ``en`` (mole percent MgSiO3 of Mg + Fe, 0 =
    ferrosilite, 100 = enstatite; Ca neglected): a `BiaxialMaterial` whose indices
    (589.3 nm, constant with λ) are interpolated linearly in the table
    ``tsjax.data.biaxial_minerals.SERIES["orthopyroxene"]``.

    n_α and n_γ run linearly from En100 (1.650, 1.658) to Fs100 (1.768, 1.788); n_β
    follows the handbooks' 2V curve, so the sign alternates: positive En100–88, negative
    En88–12 (2V_x ≈ 50° near En50), positive again En12–0 (Deer, Howie & Zussman 2013;
    Nesse 2012; approximate). Differentiable in ``en``; ValueError naming ``en`` for a
    value outside 0–100, NaN or a non-number (when concrete).
    """
    return _series_material("orthopyroxene", "en", en, "En")
