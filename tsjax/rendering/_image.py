"""`Image`: a rendered image — its spectrum, the colours computed from it (XYZ, linear
sRGB, sRGB, CIELAB) and, from a Monte Carlo render with ``stderr=True``, their standard
errors; written to PNG by `Image.save`.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..colour import _cie as _colour

__all__ = ["Image"]


class Image(eqx.Module):
    """A rendered image.

    Attributes:
        spectrum: (H, W, L) mean transmittance per pixel and wavelength bin.
        wavelengths_nm: (L,) bin centres in nm.
        bin_edges_nm: (L + 1,) bin edges in nm.
        weights: (L, 3) CIE XYZ weight of each bin under the illuminant (Y of unit
            transmittance = 1).
        n_rays: the number of rays traced.
        map_nbytes: the memory of the interference map in bytes.
        white: XYZ (3,) of the illuminant with Y = 1 (the open microscope's white, CIELAB's
            reference white); None means D65's.
        illuminant: the illuminant's name (``"D65"``, ``"A"``, a user distribution's name).
        spectrum_stderr: (H, W, L) the Monte Carlo standard error of each value of
            ``spectrum`` (`render(..., stderr=True)`), else None: ``sqrt(s² / N)``, with
            ``s²`` the sample variance of the transmittance of the N rays of that pixel
            and bin — the standard deviation of ``spectrum`` over renders with other keys,
            estimated from this one (NaN where a pixel and bin got fewer than 2 rays).
            Different pixels and bins are traced by different rays, so their errors are
            independent; the colours' error bars follow by linear propagation
            (`xyz_covariance`, `xyz_stderr`, `linear_rgb_stderr`, `lab_stderr`), valid
            while the errors are small against the colour's own variation.

    Colour: ``xyz`` is normalised so that the illuminant through parallel polars with no
    specimen has Y = 1; ``lab`` is relative to that white, so an open microscope is
    L* = 100, a* = b* = 0 under any illuminant; ``linear_rgb`` and ``srgb`` convert XYZ
    with the sRGB matrix and no chromatic adaptation, like a camera white-balanced for
    daylight: under D65 the open field is (1, 1, 1), under "A" it is orange — what an
    uncorrected photograph of a tungsten-lit microscope shows.
    """

    spectrum: jax.Array
    wavelengths_nm: jax.Array
    bin_edges_nm: jax.Array
    weights: jax.Array
    n_rays: int = eqx.field(static=True)
    map_nbytes: int = eqx.field(static=True)
    white: tuple[float, float, float] | None = eqx.field(default=None, static=True)
    illuminant: str = eqx.field(default=_colour.DEFAULT_ILLUMINANT, static=True)
    spectrum_stderr: jax.Array | None = None

    @property
    def xyz(self):
        """(H, W, 3) CIE XYZ; the illuminant through parallel polars with no specimen gives
        Y = 1."""
        return _xyz(self.spectrum, self.weights)

    @property
    def linear_rgb(self):
        """(H, W, 3) linear sRGB (IEC 61966-2-1 primaries), not clipped and not adapted to
        the illuminant: the D65 white is (1, 1, 1)."""
        return _linear_rgb(self.spectrum, self.weights)

    @property
    def srgb(self):
        """(H, W, 3) IEC 61966-2-1 encoded sRGB in [0, 1] (gamut-clipped in linear RGB; no
        chromatic adaptation, see `Image`)."""
        return _srgb(self.spectrum, self.weights)

    @property
    def lab(self):
        """(H, W, 3) CIELAB relative to the illuminant's white with Y = 1 (`white`)."""
        white = _colour.white_xyz() if self.white is None else self.white
        return _lab(self.spectrum, self.weights, jnp.asarray(white, self.spectrum.dtype))

    def _need_stderr(self, name):
        if self.spectrum_stderr is None:
            raise ValueError(f"Image.{name}: this image carries no standard error; render "
                             "with a Monte Carlo sampler and stderr=True")
        return self.spectrum_stderr

    @property
    def xyz_covariance(self):
        """(H, W, 3, 3) covariance of `xyz` from the Monte Carlo error,
        ``Σ_l σ_l² w_l w_lᵀ`` (σ the `spectrum_stderr`, w the bin's XYZ `weights`): XYZ is
        linear in the spectrum, and the bins' errors are independent. Needs
        ``render(..., stderr=True)``."""
        return _xyz_cov(self._need_stderr("xyz_covariance"), self.weights)

    @property
    def xyz_stderr(self):
        """(H, W, 3) standard error of `xyz`, ``sqrt(Σ_l σ_l² w_l²)`` (the diagonal of
        `xyz_covariance`). Needs ``render(..., stderr=True)``."""
        return _xyz_err(self._need_stderr("xyz_stderr"), self.weights)

    @property
    def linear_rgb_stderr(self):
        """(H, W, 3) standard error of `linear_rgb` (a linear map of XYZ, so exact
        propagation of `xyz_covariance`). Needs ``render(..., stderr=True)``."""
        return _rgb_err(self._need_stderr("linear_rgb_stderr"), self.weights)

    @property
    def lab_stderr(self):
        """(H, W, 3) standard error of `lab` by linear propagation of `xyz_covariance`
        through CIELAB's Jacobian at each pixel's colour (first order: valid while the
        error is small against the colour's own scale). A ΔE error bar is
        ``sqrt(ΔL*² + Δa*² + Δb*²)`` of these only when the three are uncorrelated; for a
        full one use ``J Σ Jᵀ`` with ``jax.jacfwd(tsjax.xyz_to_lab)``. Needs
        ``render(..., stderr=True)``."""
        white = _colour.white_xyz() if self.white is None else self.white
        return _lab_err(self.spectrum, self._need_stderr("lab_stderr"), self.weights,
                        jnp.asarray(white, self.spectrum.dtype))

    def save(self, path, scale: int = 1):
        """Write the sRGB image to an 8-bit RGB PNG file (each value rounded to the nearest
        of the 256 levels), each pixel ``scale`` × ``scale``. Returns ``path``."""
        from PIL import Image  # (Pillow, not matplotlib: 0.05 s to import, not 0.5 s)

        if int(scale) != scale or scale < 1:
            raise ValueError(f"scale must be a positive integer, got {scale!r}")
        rgb = np.asarray(self.srgb, dtype=np.float64)
        if not np.all(np.isfinite(rgb)):
            raise ValueError("the image holds non-finite values: nothing written")
        u8 = np.round(rgb * 255.0).astype(np.uint8)  # (`srgb` is gamut-clipped to [0, 1])
        if scale > 1:
            u8 = np.repeat(np.repeat(u8, int(scale), axis=0), int(scale), axis=1)
        Image.fromarray(np.ascontiguousarray(u8)).save(path, format="PNG")
        return path


# The colour of an image, each one compiled program (run op by op, each of its dozen small
# steps would be compiled on its own in a fresh process).
_xyz = jax.jit(_colour.spectrum_to_xyz)
_linear_rgb = jax.jit(lambda s, w: _colour.xyz_to_linear_srgb(_colour.spectrum_to_xyz(s, w)))
_srgb = jax.jit(lambda s, w: _colour.xyz_to_srgb(_colour.spectrum_to_xyz(s, w)))
_lab = jax.jit(lambda s, w, white: _colour.xyz_to_lab(_colour.spectrum_to_xyz(s, w), white))


def _cov_of(stderr, weights):
    """(H, W, 3, 3) covariance of ``spectrum @ weights`` for independent errors (H, W, L)."""
    return jnp.einsum("hwl,li,lj->hwij", stderr * stderr, weights, weights)


_xyz_cov = jax.jit(_cov_of)
_xyz_err = jax.jit(lambda e, w: jnp.sqrt(jnp.einsum("hwl,li->hwi", e * e, w * w)))
_rgb_err = jax.jit(lambda e, w: jnp.sqrt(jnp.einsum(
    "hwl,li->hwi", e * e, jnp.square(_colour.xyz_to_linear_srgb(w)))))


@jax.jit
def _lab_err(spectrum, stderr, weights, white):
    xyz = _colour.spectrum_to_xyz(spectrum, weights)
    jac = jax.vmap(jax.jacfwd(lambda c: _colour.xyz_to_lab(c, white)))(xyz.reshape(-1, 3))
    cov = _cov_of(stderr, weights).reshape(-1, 3, 3)
    var = jnp.einsum("pij,pjk,pik->pi", jac, cov, jac)
    return jnp.sqrt(jnp.maximum(var, 0)).reshape(xyz.shape)
