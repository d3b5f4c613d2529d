"""Materials: uniaxial (an ordinary and an extraordinary index), biaxial (three principal
indices) and isotropic, each index a function of λ."""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array, check_finite
from ._dispersion import Constant, Dispersion, values_at

__all__ = ["UniaxialMaterial", "BiaxialMaterial", "IsotropicMaterial", "two_v_z_rad",
           "index_laws"]


def _as_dispersion(value) -> Dispersion | Callable:
    if isinstance(value, Dispersion) or callable(value):
        return value
    return Constant(value)


_VISIBLE_NM = (380.0, 780.0)  # where a law given as a formula is checked (∩ its valid range)


def _check_law(name: str, law, valid_range_nm, minimum: float | None) -> None:
    """A constant's value, or a formula's (a `tsjax.dispersion` law or any callable) at 9
    wavelengths of the visible part of its valid range: finite and ``>= minimum``. A law
    whose values are traced (a material built inside a jit), or whose valid range lies
    outside the visible, is not checked."""
    if law is None:
        return
    if isinstance(law, Constant):
        check_finite(name, law.value, minimum=minimum)
        return
    lo, hi = max(valid_range_nm[0], _VISIBLE_NM[0]), min(valid_range_nm[1], _VISIBLE_NM[1])
    if lo > hi:  # a formula for other light (renders extrapolate it, and warn)
        return
    lam = np.linspace(lo, hi, 9) if hi > lo else np.array([lo])
    try:
        values = values_at(law, lam)
    except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return
    bad = ~np.isfinite(values) | ((values < minimum) if minimum is not None else False)
    if np.any(bad):
        i = int(np.flatnonzero(np.broadcast_to(bad, lam.shape))[0])
        need = "finite" if minimum is None else f"finite and >= {minimum}"
        raise ValueError(f"{name} must be {need} over {lo:g}–{hi:g} nm, got "
                         f"{float(np.broadcast_to(values, lam.shape)[i])} at {lam[i]:g} nm")


def _check_index(name: str, value, valid_range_nm=(0.0, float("inf"))) -> None:
    _check_law(name, value, valid_range_nm, minimum=1.0)


def _as_kappa(value):
    return None if value is None else _as_dispersion(value)


def _check_kappas(material, names) -> None:
    """Absorption indices must be finite and >= 0 (`_check_law`); all or none given."""
    given = [getattr(material, n) is not None for n in names]
    if any(given) and not all(given):
        missing = [n for n, g in zip(names, given, strict=True) if not g]
        raise ValueError(f"{missing[0]}: give every absorption index of an absorbing "
                         f"crystal ({', '.join(names)}; 0 for a direction that does not "
                         "absorb), or none")
    for n in names:
        _check_law(n, getattr(material, n), material.valid_range_nm, minimum=0.0)


def _kappas(material, names, wavelength_nm):
    lam = as_float_array(wavelength_nm)
    return tuple(getattr(material, n)(lam) for n in names)


class UniaxialMaterial(eqx.Module):
    """A uniaxial crystal: `n_o(wavelength_nm)` and `n_e(wavelength_nm)`.

    Arguments:
        n_o, n_e: ordinary and extraordinary indices, as floats (constant with λ), as
            `tsjax.dispersion` formulas, or as any callable of the wavelength in nm.
        name: a label, e.g. ``"quartz"``.
        source: where the indices come from.
        valid_range_nm: ``(lo, hi)`` wavelengths in nm over which the formula was fitted;
            outside it the formula is extrapolated.
        rotatory_power: optical activity: the rotation of the plane of polarisation along
            the optic axis, in degrees per mm, positive for a dextrorotatory (right-handed)
            crystal, which turns it clockwise as seen looking towards the light source
            (in tsjax's frame, z towards the observer: by −ρd); a float or a callable of
            the wavelength in nm (`tsjax.Drude`, as for quartz). None (the
            default): inactive.
        rotatory_ratio: ρ⊥/ρ∥, the activity across the axis over that along it (the
            gyration tensor's g₁₁/g₃₃); −0.5 (quartz's, about) by default.
        kappa_o, kappa_e: absorption indices for light vibrating across and along the
            optic axis (below); None (the default): a non-absorbing crystal. An
            absorbing crystal cannot also be optically active here.

    Every index must be finite and ≥ 1, every absorption index finite and ≥ 0: a constant
    where it is given, a formula or callable at 9 wavelengths of the visible part (380–780
    nm) of ``valid_range_nm``, unless its values are traced (built inside a jit). A
    ValueError names the argument and the first wavelength where it fails.

    Birefringence `n_e − n_o` is positive for optically positive crystals (quartz) and
    negative for optically negative ones (calcite).

    An active crystal's waves are elliptical near the axis: the renders couple the o and
    e modes by the gyration to first order in it (`tsjax.optics._gyration`), so that
    along the axis the plane of polarisation turns by ρd and off it the two effects
    combine as in an elliptical retarder; the tests check this against a Maxwell solve
    of the bianisotropic slab.

    **Absorption** (``kappa_*``): the imaginary part κ of the complex index n + iκ for
    light vibrating along each principal direction, as a float or a law of λ
    (`tsjax.AbsorptionBands`); intensity falls as exp(−4πκd/λ) along a path d. Each wave
    of the crystal is attenuated by ``Im k_z = E·ε''·E / (2 (E × H)_z)``, ε'' = 2nκ along
    each principal direction: the power it loses per unit length, to first order in κ,
    from its own lossless fields (the e wave's κ runs between κ_o and κ_e with its angle
    to the axis). The faces' Fresnel factors keep their lossless
    values (a change of order κ/n ≲ 1e-3), and the absorption axes are taken to be the
    indicatrix axes (exact in uniaxial and orthorhombic crystals). Plane-polarised light
    (``Microscope(analyzer_deg=None)``) shows the body colours and the pleochroism.
    Tourmaline absorbs most for light vibrating across its axis (κ_o > κ_e, "O > E"):
    ``tsjax.mineral("schorl", absorbing=True)``.
    """

    n_o: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    n_e: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    name: str = eqx.field(default="custom", static=True)
    source: str = eqx.field(default="user-supplied", static=True)
    valid_range_nm: tuple[float, float] = eqx.field(default=(0.0, float("inf")), static=True)
    rotatory_power: Dispersion | Callable | None = eqx.field(
        default=None, converter=lambda v: None if v is None else _as_dispersion(v))
    rotatory_ratio: float = eqx.field(default=-0.5, static=True)
    kappa_o: Dispersion | Callable | None = eqx.field(default=None, converter=_as_kappa)
    kappa_e: Dispersion | Callable | None = eqx.field(default=None, converter=_as_kappa)

    def __check_init__(self):
        _check_index("n_o", self.n_o, self.valid_range_nm)
        _check_index("n_e", self.n_e, self.valid_range_nm)
        _check_kappas(self, ("kappa_o", "kappa_e"))
        if self.absorbing and self.optically_active:
            raise ValueError("kappa_o, kappa_e: an absorbing crystal cannot also be "
                             "optically active (rotatory_power) in tsjax")
        _check_law("rotatory_power", self.rotatory_power, self.valid_range_nm, minimum=None)
        if not np.isfinite(self.rotatory_ratio):
            raise ValueError(f"rotatory_ratio must be finite, got {self.rotatory_ratio}")

    @property
    def optically_active(self) -> bool:
        """Whether the crystal has a rotatory power (static: picks the physics)."""
        return self.rotatory_power is not None

    @property
    def absorbing(self) -> bool:
        """Whether the crystal absorbs (static: picks the physics)."""
        return self.kappa_o is not None

    def kappas(self, wavelength_nm):
        """``(κ_o, κ_e)`` at ``wavelength_nm`` (nm); zeros for a non-absorbing crystal."""
        if not self.absorbing:
            z = jnp.zeros_like(as_float_array(wavelength_nm))
            return z, z
        return _kappas(self, ("kappa_o", "kappa_e"), wavelength_nm)

    def gyration(self, wavelength_nm):
        """``(g_axis, g_across)``: the dimensionless gyration along and across the optic
        axis at ``wavelength_nm`` (nm), ``g = ρ λ / 2π`` (half the difference of the two
        circular indices; ρ in rad/nm), positive for dextrorotation. Zeros when the
        crystal is inactive."""
        if self.rotatory_power is None:
            z = jnp.zeros_like(as_float_array(wavelength_nm))
            return z, z
        lam = as_float_array(wavelength_nm)
        g = self.rotatory_power(lam) * lam / 360e6  # (deg/mm)(π/180)/1e6 · λ / 2π
        return g, self.rotatory_ratio * g

    def birefringence(self, wavelength_nm):
        """`n_e(λ) − n_o(λ)` (signed), λ in nm."""
        return self.n_e(wavelength_nm) - self.n_o(wavelength_nm)


def _safe_sqrt(x):
    ok = x > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, x, 1)), 0)


def two_v_z_rad(n_alpha, n_beta, n_gamma):
    """2V_z in radians from the principal indices (arrays, broadcast together).

    V_z is the angle between each optic axis and the indicatrix Z axis (the γ vibration
    direction), in the X–Z plane:

        cos² V_z = n_α² (n_γ − n_β)(n_γ + n_β) / (n_β² (n_γ − n_α)(n_γ + n_α)),

    evaluated as ``V_z = atan2(n_γ sqrt((n_β − n_α)(n_β + n_α)), n_α sqrt((n_γ − n_β)(n_γ +
    n_β)))`` (the same formula with the differences of squares factored, so that neither
    a small 2V nor one near 180° loses digits). 2V_z runs from 0 (uniaxial positive,
    n_α = n_β) to π (uniaxial negative, n_β = n_γ); it is 0 for an isotropic medium.
    """
    y = n_gamma * _safe_sqrt((n_beta - n_alpha) * (n_beta + n_alpha))
    x = n_alpha * _safe_sqrt((n_gamma - n_beta) * (n_gamma + n_beta))
    both = (x > 0) | (y > 0)
    return 2 * jnp.where(both, jnp.arctan2(y, jnp.where(both, x, 1)), 0)


def _concrete(d):
    """A constant index as a float, or None (a formula, or a traced value)."""
    if isinstance(d, Constant) and not isinstance(d.value, jax.core.Tracer):
        v = np.asarray(d.value)
        return float(v) if v.ndim == 0 else None
    return None


_SIGN_NM = 589.3  # the optic sign is that at the sodium D line


class BiaxialMaterial(eqx.Module):
    """A biaxial crystal: principal indices `n_alpha ≤ n_beta ≤ n_gamma`, each a function
    of the wavelength in nm.

    Arguments:
        n_alpha, n_beta, n_gamma: the principal indices for light vibrating along the
            indicatrix X, Y and Z axes, as floats (constant with λ), as `tsjax.dispersion`
            formulas, or as any callable of the wavelength in nm (as `UniaxialMaterial`
            takes them, and checked as it checks them: finite and ≥ 1). Constant indices
            must be ordered n_α ≤ n_β ≤ n_γ; formulas are not checked for their order, so
            keep it over the wavelengths used (where two dispersion curves cross, the
            labels X, Y, Z of the axes would swap).
        name, source, valid_range_nm: as for `UniaxialMaterial`.
        kappa_alpha, kappa_beta, kappa_gamma: absorption indices for light vibrating
            along X, Y and Z (below); None (the default): a non-absorbing crystal.

    Conventions: 2V_z (`two_v_deg`) is the angle between the two optic axes measured
    across Z (0–180°); the crystal is optically positive (``optic_sign == "+"``) when
    2V_z < 90° at 589.3 nm, negative (``"-"``) when 2V_z > 90° (exactly 90°: ``"+"``,
    by this convention). n_α = n_β is a uniaxial positive crystal (optic axis Z), n_β =
    n_γ a uniaxial negative one (optic axis X); both are computed exactly by the biaxial
    physics.
    """

    n_alpha: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    n_beta: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    n_gamma: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    name: str = eqx.field(default="custom", static=True)
    source: str = eqx.field(default="user-supplied", static=True)
    valid_range_nm: tuple[float, float] = eqx.field(default=(0.0, float("inf")), static=True)
    kappa_alpha: Dispersion | Callable | None = eqx.field(default=None, converter=_as_kappa)
    kappa_beta: Dispersion | Callable | None = eqx.field(default=None, converter=_as_kappa)
    kappa_gamma: Dispersion | Callable | None = eqx.field(default=None, converter=_as_kappa)

    def __check_init__(self):
        for name in ("n_alpha", "n_beta", "n_gamma"):
            _check_index(name, getattr(self, name), self.valid_range_nm)
        _check_kappas(self, ("kappa_alpha", "kappa_beta", "kappa_gamma"))
        a, b, g = (_concrete(getattr(self, n)) for n in ("n_alpha", "n_beta", "n_gamma"))
        if a is not None and b is not None and a > b:
            raise ValueError(f"n_beta must be >= n_alpha (n_alpha ≤ n_beta ≤ n_gamma), got "
                             f"n_alpha={a}, n_beta={b}")
        if b is not None and g is not None and b > g:
            raise ValueError(f"n_gamma must be >= n_beta (n_alpha ≤ n_beta ≤ n_gamma), got "
                             f"n_beta={b}, n_gamma={g}")
        if a is not None and g is not None and a > g:
            raise ValueError(f"n_gamma must be >= n_alpha (n_alpha ≤ n_beta ≤ n_gamma), got "
                             f"n_alpha={a}, n_gamma={g}")

    def indices(self, wavelength_nm):
        """``(n_α, n_β, n_γ)`` at ``wavelength_nm`` (nm)."""
        return (self.n_alpha(wavelength_nm), self.n_beta(wavelength_nm),
                self.n_gamma(wavelength_nm))

    @property
    def absorbing(self) -> bool:
        """Whether the crystal absorbs (static: picks the physics)."""
        return self.kappa_alpha is not None

    def kappas(self, wavelength_nm):
        """``(κ_α, κ_β, κ_γ)`` at ``wavelength_nm`` (nm); zeros for a non-absorbing
        crystal."""
        if not self.absorbing:
            z = jnp.zeros_like(as_float_array(wavelength_nm))
            return z, z, z
        return _kappas(self, ("kappa_alpha", "kappa_beta", "kappa_gamma"), wavelength_nm)

    def birefringence(self, wavelength_nm):
        """The maximum birefringence `n_γ(λ) − n_α(λ)` (≥ 0), λ in nm."""
        return self.n_gamma(wavelength_nm) - self.n_alpha(wavelength_nm)

    def two_v_deg(self, wavelength_nm=_SIGN_NM):
        """2V_z in degrees (0–180): the angle between the optic axes across Z, at
        ``wavelength_nm`` (nm; any shape). Its change with λ is the dispersion of the
        optic axes (r < v where 2V_z of the acute bisectrix grows towards the violet)."""
        return jnp.rad2deg(two_v_z_rad(*self.indices(as_float_array(wavelength_nm))))

    def acute_two_v_deg(self, wavelength_nm=_SIGN_NM):
        """The acute 2V in degrees (0–90): 2V_z for a positive crystal, 180° − 2V_z (that
        is 2V_x) for a negative one."""
        t = self.two_v_deg(wavelength_nm)
        return jnp.minimum(t, 180 - t)

    @property
    def optic_sign(self) -> str:
        """``"+"`` if 2V_z < 90° at 589.3 nm (Z the acute bisectrix), else ``"-"``
        (ASCII, as in `tsjax.data.minerals`). Needs concrete indices."""
        return "+" if float(self.two_v_deg(_SIGN_NM)) <= 90.0 else "-"


class IsotropicMaterial(eqx.Module):
    """An isotropic medium `n(wavelength_nm)` (glass, balsam, immersion oil)."""

    n: Dispersion | Callable = eqx.field(converter=_as_dispersion)
    name: str = eqx.field(default="custom", static=True)
    source: str = eqx.field(default="user-supplied", static=True)

    def __check_init__(self):
        _check_index("n", self.n)


def index_laws(material) -> tuple:
    """The index formulas of a crystal: ``(n_o, n_e)`` of a `UniaxialMaterial`,
    ``(n_alpha, n_beta, n_gamma)`` of a `BiaxialMaterial`, ``(n,)`` of an isotropic one."""
    if isinstance(material, BiaxialMaterial):
        return (material.n_alpha, material.n_beta, material.n_gamma)
    if isinstance(material, IsotropicMaterial):
        return (material.n,)
    return (material.n_o, material.n_e)
