"""Refractive-index formulas n(λ), as small pytrees.

Each formula is an `equinox.Module` holding its coefficients as arrays, so that an index
is differentiable with respect to them; `__call__` takes the vacuum wavelength in nm (any
shape) and returns the index with the same shape. The coefficients of real minerals live
in `tsjax.data.minerals`, each with its source and valid range.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array

__all__ = ["Dispersion", "Constant", "Sellmeier", "InversePole", "Cauchy", "Drude",
           "AbsorptionBands", "values_at"]



def _um2(wavelength_nm) -> jax.Array:
    lam = as_float_array(wavelength_nm) * 1e-3
    return lam * lam


def _like(coefficient, x):
    """A coefficient in the dtype of the wavelengths it meets (float32 stays float32)."""
    return coefficient.astype(x.dtype)


def _pole_sum(x, b, c):
    """``Σ_i b_i / (x − c_i)`` over one common denominator: a single division (each is a
    loop of its own in XLA's ray kernels), the products written out (a tiny reduction would
    not fuse)."""
    d = [x - c[i] for i in range(b.shape[0])]
    num, den = b[0] + 0 * x, d[0]
    for i in range(1, len(d)):
        num, den = num * d[i] + b[i] * den, den * d[i]
    return num / den


class Dispersion(eqx.Module):
    """Abstract refractive-index formula: `n = formula(wavelength_nm)`."""

    def __call__(self, wavelength_nm) -> jax.Array:
        raise NotImplementedError


@eqx.filter_jit
def _evaluated(law, wavelength_nm):
    return law(wavelength_nm)


def values_at(law, wavelength_nm) -> np.ndarray:
    """A law's values at concrete wavelengths (nm), as a NumPy array, for the checks made
    when a material or a microscope is built: a `Dispersion` through one compiled program
    (per law type and shape), not op by op (a Sellmeier law is ~10 small operations, each
    a lowering and a cache lookup in a fresh process); any other callable as it is.
    Raises JAX's tracer errors when the law's coefficients are traced."""
    lam = np.asarray(wavelength_nm, dtype=float)
    if isinstance(law, Dispersion):
        return np.asarray(_evaluated(law, jax.device_put(lam.astype(jnp.result_type(float)))))
    return np.asarray(law(jnp.asarray(lam)))


class Constant(Dispersion):
    """A wavelength-independent index."""

    value: jax.Array = eqx.field(converter=as_float_array)

    def __call__(self, wavelength_nm):
        return jnp.broadcast_to(self.value, jnp.shape(wavelength_nm)).astype(
            jnp.result_type(self.value, jnp.asarray(wavelength_nm))
        )


class Sellmeier(Dispersion):
    """`n² = a + Σ_i b_i λ² / (λ² − c_i)`, λ in µm, c_i in µm².

    Ghosh (1999) writes `n² − 1 = A + …`, so its `a` here is `1 + A`; Malitson & Dodge
    (1972) have `a = 1`.
    """

    a: jax.Array = eqx.field(converter=as_float_array)
    b: jax.Array = eqx.field(converter=as_float_array)
    c: jax.Array = eqx.field(converter=as_float_array)

    def __call__(self, wavelength_nm):
        lam2 = _um2(wavelength_nm)
        a, b, c = (_like(v, lam2) for v in (self.a, self.b, self.c))
        return jnp.sqrt(a + lam2 * _pole_sum(lam2, b, c))


class InversePole(Dispersion):
    """`n² = a + Σ_i b_i / (λ² − c_i)`, λ in µm (the form of DeVore 1951 for rutile)."""

    a: jax.Array = eqx.field(converter=as_float_array)
    b: jax.Array = eqx.field(converter=as_float_array)
    c: jax.Array = eqx.field(converter=as_float_array)

    def __call__(self, wavelength_nm):
        lam2 = _um2(wavelength_nm)
        a, b, c = (_like(v, lam2) for v in (self.a, self.b, self.c))
        return jnp.sqrt(a + _pole_sum(lam2, b, c))


class Cauchy(Dispersion):
    """`n = Σ_k A_k / λ^(2k)`, λ in µm: `coefficients = (A_0, A_1, …)`."""

    coefficients: jax.Array = eqx.field(converter=as_float_array)

    def __call__(self, wavelength_nm):
        inv = 1.0 / _um2(wavelength_nm)
        coefficients = _like(self.coefficients, inv)
        n = jnp.zeros_like(inv)
        for i in range(coefficients.shape[0] - 1, -1, -1):
            n = n * inv + coefficients[i]
        return n


class Drude(Dispersion):
    """Drude's rotatory dispersion, `ρ = Σ_i k_i / (λ² − λ_i²)`, λ in µm, λ_i² in µm²:
    a crystal's rotatory power (degrees per mm with ``k`` in °·µm²/mm) as a function of
    the wavelength in nm, for `UniaxialMaterial(rotatory_power=...)`."""

    k: jax.Array = eqx.field(converter=as_float_array)
    lambda2: jax.Array = eqx.field(converter=as_float_array)

    def __call__(self, wavelength_nm):
        lam2 = _um2(wavelength_nm)
        k, c = (_like(v, lam2) for v in (self.k, self.lambda2))
        return _pole_sum(lam2, k, c)


class AbsorptionBands(Dispersion):
    """An absorption index κ(λ) (the imaginary part of the complex index n + iκ) as a sum
    of Gaussian bands in wavenumber, the form in which the polarised absorption spectra of
    minerals are resolved into their crystal-field, charge-transfer and intervalence bands:

        κ(λ) = base + Σ_i peak_i · exp(−½ ((ν − centre_i) / width_i)²),  ν = 10⁷ / λ_nm,

    ``centre_cm`` and ``width_cm`` in cm⁻¹ (wavenumbers), ``peak`` the κ at each band's
    centre (dimensionless), ``base`` a constant background. A band centred in the
    ultraviolet (ν ≳ 26 000 cm⁻¹) gives the absorption edge whose tail colours so many
    minerals yellow to brown. Light of intensity I₀ falls to I₀ exp(−4πκd/λ) over a path
    d; for `UniaxialMaterial(kappa_o=..., kappa_e=...)` and
    `BiaxialMaterial(kappa_alpha=..., ...)`."""

    centre_cm: jax.Array = eqx.field(converter=as_float_array)
    width_cm: jax.Array = eqx.field(converter=as_float_array)
    peak: jax.Array = eqx.field(converter=as_float_array)
    base: jax.Array = eqx.field(default=0.0, converter=as_float_array)

    def __check_init__(self):
        shapes = {jnp.shape(v) for v in (self.centre_cm, self.width_cm, self.peak)}
        if len(shapes) != 1 or jnp.ndim(self.centre_cm) != 1:
            raise ValueError("centre_cm, width_cm and peak must be 1-D arrays of one length "
                             f"(one entry per band), got shapes {sorted(shapes)}")
        if not isinstance(self.width_cm, jax.core.Tracer) and not bool(
                jnp.all(self.width_cm > 0)):
            raise ValueError(f"width_cm must be positive, got {self.width_cm}")
        for name in ("peak", "base"):
            v = getattr(self, name)
            if not isinstance(v, jax.core.Tracer) and not bool(jnp.all(v >= 0)):
                raise ValueError(f"{name} must be >= 0 (κ cannot be negative), got {v}")

    def __call__(self, wavelength_nm):
        lam = as_float_array(wavelength_nm)
        nu = 1e7 / lam
        c, w, h = (_like(v, nu) for v in (self.centre_cm, self.width_cm, self.peak))
        total = _like(self.base, nu) + 0 * nu
        for i in range(c.shape[0]):  # written out: a tiny reduction would not fuse
            z = (nu - c[i]) / w[i]
            total = total + h[i] * jnp.exp(-0.5 * z * z)
        return total
