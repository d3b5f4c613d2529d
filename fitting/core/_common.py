"""Pieces the fit cases share: argument checks, materials tabulated for one compiled
program, accessories, colour weights, hashable model closures."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import tsjax
import tsjax.internal

from ._per_image import per_image

__all__ = ["Bound", "as_material", "as_mineral", "tabulated", "as_fit_accessory", "as_target",
           "check_mask", "per_image", "rgb_weights"]


class Bound:
    """``fn(values, data)`` with static settings merged into ``data``: hashable, so that
    the compiled fit is found again for the next target with the same settings."""

    def __init__(self, fn, static=()):
        self.fn, self.static = fn, tuple(static)

    def __call__(self, values, data):
        return self.fn(values, {**data, **dict(self.static)})

    def __hash__(self):
        return hash((self.fn, self.static))

    def __eq__(self, other):
        return isinstance(other, Bound) and (self.fn, self.static) == (other.fn, other.static)


class _Tabulated(eqx.Module):
    """An index tabulated at the fit's wavelengths (linear in between): every material
    then has one pytree structure, so one compiled fit serves them all."""

    wavelength_nm: jax.Array
    index: jax.Array

    def __call__(self, wavelength_nm):
        return jnp.interp(wavelength_nm, self.wavelength_nm, self.index)


def as_mineral(name, argname="material", biaxial=False):
    """`tsjax.mineral` (``name`` a mineral's name, any case), its ValueError naming
    ``argname``; with ``biaxial``, a name of `tsjax.biaxial_minerals` gives its
    `tsjax.BiaxialMaterial`."""
    if biaxial and isinstance(name, str):
        try:
            return tsjax.biaxial_mineral(name)
        except ValueError:
            pass
    try:
        return tsjax.mineral(name)
    except ValueError as e:  # its message names its own argument, ``name``
        extra = " (or a biaxial one: tsjax.biaxial_minerals())" if biaxial else ""
        raise ValueError(f"{argname}: {str(e).removeprefix('name: ')}{extra}") from None


def as_material(material, biaxial=False):
    """None, a mineral name or a `tsjax.UniaxialMaterial` → a UniaxialMaterial or None;
    with ``biaxial``, a `tsjax.BiaxialMaterial` or a biaxial mineral's name too."""
    if material is None or isinstance(material, tsjax.UniaxialMaterial):
        return material
    if biaxial and isinstance(material, tsjax.BiaxialMaterial):
        return material
    if isinstance(material, str):
        return as_mineral(material, biaxial=biaxial)
    kinds = "a UniaxialMaterial or a BiaxialMaterial" if biaxial else "a UniaxialMaterial"
    raise ValueError(f"material must be None, a mineral name or {kinds}, got {material!r}")


def tabulated(material, wavelengths_nm, n_o=None, n_e=None):
    """``material`` with its indices tabulated at ``wavelengths_nm`` (plus 550 and 589.3
    nm, where values are reported); or, with ``material=None``, the tables ``n_o``/``n_e``
    given as functions of the wavelength. A `tsjax.BiaxialMaterial` keeps its kind."""
    lam = np.unique(np.concatenate([np.asarray(wavelengths_nm, float), [550.0, 589.3]]))
    tab = lambda f: _Tabulated(jnp.asarray(lam, float), jnp.asarray(np.asarray(f(lam)), float))
    # an absorbing crystal keeps its absorption (its κ tabulated too)
    absorbing = material is not None and material.absorbing
    if isinstance(material, tsjax.BiaxialMaterial):
        t = [_Tabulated(jnp.asarray(lam, float), jnp.asarray(np.asarray(n), float))
             for n in material.indices(lam)]
        kappas = {} if not absorbing else {
            k: tab(getattr(material, k)) for k in ("kappa_alpha", "kappa_beta", "kappa_gamma")}
        return tsjax.BiaxialMaterial(n_alpha=t[0], n_beta=t[1], n_gamma=t[2],
                                     name=material.name, source=material.source, **kappas)
    f_o = material.n_o if material is not None else n_o
    f_e = material.n_e if material is not None else n_e
    # an optically active crystal keeps its activity (its rotatory power tabulated too)
    activity = ({} if material is None or not material.optically_active else dict(
        rotatory_power=tab(material.rotatory_power), rotatory_ratio=material.rotatory_ratio))
    if absorbing:
        activity.update(kappa_o=tab(material.kappa_o), kappa_e=tab(material.kappa_e))
    return tsjax.UniaxialMaterial(n_o=tab(f_o), n_e=tab(f_e), **activity)


def as_fit_accessory(accessory, name="accessory"):
    """None, a preset name or a `tsjax.RetarderPlate` (a quartz wedge is not fitted)."""
    if accessory is None:
        return None
    if isinstance(accessory, str):
        if accessory not in tsjax.ACCESSORIES:
            raise ValueError(f"{name} must be None, one of {sorted(tsjax.ACCESSORIES)} or a "
                             f"RetarderPlate, got {accessory!r}")
        accessory = tsjax.ACCESSORIES[accessory]
    if not isinstance(accessory, tsjax.RetarderPlate):
        raise ValueError(f"{name}: fits take None, 'gypsum', 'mica' or a RetarderPlate, "
                         f"got {type(accessory).__name__}")
    return accessory


def as_target(image, name="image", allow_constant=False):
    """A fit's target as linear RGB (H, W, 3): a path (decoded by `load_image`), an
    integer array (8/16-bit, sRGB-encoded as a file holds it: decoded), or a float array
    already in linear RGB. ``allow_constant``: a uniform image is a valid target (a grain
    at extinction is black)."""
    from ._image import load_image

    if not isinstance(image, (np.ndarray, jax.Array)):
        return load_image(image)
    a = np.asarray(image)
    if a.dtype.kind in "iub":
        return load_image(a)
    if not allow_constant:
        return load_image(a, linear=True)
    a = a.astype(float)
    if a.ndim != 3 or a.shape[-1] != 3 or a.size == 0:
        raise ValueError(f"{name} must be an (H, W, 3) linear-RGB image, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} holds NaN or inf")
    if a.min() < 0 or a.max() > 1:
        raise ValueError(f"{name}: linear RGB must lie in [0, 1], got {a.min()}–{a.max()}")
    return a


def check_mask(mask, shape, name="mask"):
    """A mask as float weights of ``shape`` (None: all ones)."""
    if mask is None:
        return np.ones(shape)
    m = np.asarray(mask)
    if m.shape != tuple(shape):
        raise ValueError(f"{name} must have the image's shape {tuple(shape)}, got {m.shape}")
    m = m.astype(float)
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise ValueError(f"{name} must be boolean or non-negative finite weights")
    if not np.any(m > 0):
        raise ValueError(f"{name} selects no pixel")
    return m


def rgb_weights(wavelength_bins, illuminant):
    """Midpoints (L,) of equal wavelength bins over 380–780 nm and their linear-sRGB
    weights (L, 3) under ``illuminant`` (unit transmittance → the illuminant's white)."""
    edges = tsjax.internal.bin_edges(wavelength_bins)
    lam = 0.5 * (edges[1:] + edges[:-1])
    xyz = tsjax.internal.bin_weights(edges, illuminant)
    return lam, xyz @ np.asarray(tsjax.internal.xyz_to_rgb_matrix()).T
