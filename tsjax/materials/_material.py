"""Uniaxial materials: an ordinary and an extraordinary index, each a function of λ."""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx

from .._checks import check_finite
from ._dispersion import Constant, Dispersion

__all__ = ["UniaxialMaterial", "IsotropicMaterial"]


def _as_dispersion(value) -> Dispersion | Callable:
    if isinstance(value, Dispersion) or callable(value):
        return value
    return Constant(value)


def _check_index(name: str, value) -> None:
    if isinstance(value, Constant):
        check_finite(name, value.value, minimum=1.0)


class UniaxialMaterial(eqx.Module):
    """A uniaxial crystal: `n_o(wavelength_nm)` and `n_e(wavelength_nm)`.

    Arguments:
        n_o, n_e: ordinary and extraordinary indices, as floats (constant with λ), as
            `tsjax.dispersion` formulas, or as any callable of the wavelength in nm.
        name: a label, e.g. ``"quartz"``.
        source: where the indices come from.
        valid_range_nm: ``(lo, hi)`` wavelengths in nm over which the formula was fitted;
            outside it the formula is extrapolated.

    Birefringence `n_e − n_o` is positive for optically positive crystals (quartz) and
    negative for optically negative ones (calcite).
    """

    n_o: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    n_e: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    name: str = eqx.field(default="custom", static=True)
    source: str = eqx.field(default="user-supplied", static=True)
    valid_range_nm: tuple[float, float] = eqx.field(default=(0.0, float("inf")), static=True)

    def __check_init__(self):
        _check_index("n_o", self.n_o)
        _check_index("n_e", self.n_e)

    def birefringence(self, wavelength_nm):
        """`n_e(λ) − n_o(λ)` (signed), λ in nm."""
        return self.n_e(wavelength_nm) - self.n_o(wavelength_nm)


class IsotropicMaterial(eqx.Module):
    """An isotropic medium `n(wavelength_nm)` (glass, balsam, immersion oil)."""

    n: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    name: str = eqx.field(default="custom", static=True)
    source: str = eqx.field(default="user-supplied", static=True)

    def __check_init__(self):
        _check_index("n", self.n)
