"""Spectrum → CIE XYZ → sRGB and CIELAB, differentiable, with CIE data from colour-science.

The observer is the CIE 1931 2° standard observer; the illuminant is CIE D65 unless
another is named: any spectral distribution in ``colour.SDS_ILLUMINANTS`` ("A" for a
tungsten-halogen lamp, the CIE LED illuminants "LED-B1" … "LED-V2", …) or a user's
``colour.SpectralDistribution``; all tables come from colour-science (never retyped).
XYZ is normalised so that the illuminant's light passing with transmittance 1 over
380–780 nm (parallel polars, no specimen) has Y = 1.
"""

from __future__ import annotations

import functools
import hashlib
import os

import jax.numpy as jnp
import numpy as np

__all__ = [
    "SPECTRAL_RANGE_NM",
    "DEFAULT_ILLUMINANT",
    "illuminant_name",
    "bin_edges",
    "bin_weights",
    "sample_weights",
    "white_xyz",
    "spectrum_to_xyz",
    "xyz_to_linear_srgb",
    "srgb_encode",
    "xyz_to_srgb",
    "xyz_to_lab",
]

SPECTRAL_RANGE_NM = (380.0, 780.0)
DEFAULT_ILLUMINANT = "D65"
_FINE_STEP_NM = 0.05


def _resolve(illuminant):
    """``(cache key, name, spectral distribution)`` of an illuminant name or a
    ``colour.SpectralDistribution``; ValueError naming ``illuminant`` otherwise."""
    import colour

    if isinstance(illuminant, str):
        try:
            sd = colour.SDS_ILLUMINANTS[illuminant]
        except KeyError:
            known = ", ".join(colour.SDS_ILLUMINANTS)
            raise ValueError(
                f"illuminant: unknown name {illuminant!r}; known (colour.SDS_ILLUMINANTS): "
                f"{known}; or pass a colour.SpectralDistribution"
            ) from None
        return ("name", sd.name), sd.name, sd
    if isinstance(illuminant, colour.SpectralDistribution):
        digest = hashlib.sha1(np.ascontiguousarray(illuminant.wavelengths, float).tobytes()
                              + np.ascontiguousarray(illuminant.values, float).tobytes())
        return ("sd", illuminant.name, digest.hexdigest()), illuminant.name, illuminant
    raise ValueError(
        "illuminant must be a name in colour.SDS_ILLUMINANTS (e.g. 'D65', 'A', 'LED-B3') or "
        f"a colour.SpectralDistribution, got {type(illuminant).__name__}"
    )


def illuminant_name(illuminant=DEFAULT_ILLUMINANT) -> str:
    """The name of an illuminant (checked as `bin_weights` checks it)."""
    if isinstance(illuminant, str) and _stored_tables(illuminant) is not None:
        return _ALIASES[illuminant]
    return _resolve(illuminant)[1]


_TABLES: dict = {}  # per illuminant (its name, or a user distribution's digest)
_ALIASES: dict = {}  # a built-in illuminant's name as given → its name in _TABLES

# colour-science's import takes about a second (it brings scipy and matplotlib.pyplot
# with it), and a render needs from it only these tables, which depend on nothing but
# colour-science's data: for its built-in illuminants they are kept on disk, one small
# file per illuminant and colour-science version, beside tsjax's compilation cache (the
# same switches: TSJAX_NO_CACHE=1 or TSJAX_CACHE_DIR="" turn it off), and colour-science
# is imported only to make them. The values are the ones computed here, bit for bit.
_STORED_ILLUMINANTS = frozenset(
    ["D65", "A"] + [f"LED-{n}" for n in ("B1", "B2", "B3", "B4", "B5", "BH1", "RGB1", "V1",
                                         "V2")]
)
_TABLE_FORMAT = 1


@functools.lru_cache(maxsize=1)
def _table_dir():
    """The folder of the stored tables and the colour-science version they belong to, or
    None (storage off, or colour-science's version unknown)."""
    if os.environ.get("TSJAX_NO_CACHE", "").strip() not in ("", "0"):
        return None
    env = os.environ.get("TSJAX_CACHE_DIR")
    if env == "":
        return None
    if env:
        folder = os.path.join(env, "colour-tables")
    else:
        base = (os.environ.get("XDG_CACHE_HOME")
                or os.path.join(os.path.expanduser("~"), ".cache"))
        folder = os.path.join(base, "tsjax", "colour-tables")
    try:
        from importlib.metadata import version

        return folder, version("colour-science")
    except Exception:  # noqa: BLE001 - no version, no storage
        return None


def _table_path(stem: str):
    where = _table_dir()
    if where is None:
        return None
    folder, colour_version = where
    return os.path.join(folder, f"{stem}-colour{colour_version}-v{_TABLE_FORMAT}.npz")


def _read_table(stem: str):
    path = _table_path(stem)
    if path is None or not os.path.exists(path):
        return None
    try:
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in f.files}
    except Exception:  # noqa: BLE001 - an unreadable file is made again
        return None


def _write_table(stem: str, **arrays) -> None:
    path = _table_path(stem)
    if path is None:
        return
    try:
        import tempfile

        os.makedirs(os.path.dirname(path), exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)  # atomic: a concurrent reader sees all or nothing
    except OSError:
        pass


def _stored_tables(name: str):
    """`_fine_tables` of a built-in illuminant without colour-science: from memory or
    disk; None when not stored."""
    if name in _ALIASES:
        return _TABLES[("name", _ALIASES[name])]
    if name not in _STORED_ILLUMINANTS:
        return None
    stored = _read_table(f"illuminant-{name}")
    if stored is None:
        return None
    canonical = str(stored["name"])
    key = ("name", canonical)
    if key not in _TABLES:
        _TABLES[key] = stored["lam"], stored["w"]
    _ALIASES[name] = canonical
    return _TABLES[key]


def _fine_tables(illuminant=DEFAULT_ILLUMINANT):
    """S × CMF on a fine grid over 380–780 nm, float64, for the illuminant S: (λ (F,),
    S·cmf (F, 3)), normalised so that the ȳ column sums to 1. Cached per illuminant (and
    on disk for the built-in ones, see `_STORED_ILLUMINANTS`)."""
    if isinstance(illuminant, str) and _stored_tables(illuminant) is not None:
        return _stored_tables(illuminant)
    key, name, sd = _resolve(illuminant)
    if key in _TABLES:
        return _TABLES[key]
    import colour

    lo, hi = SPECTRAL_RANGE_NM
    wl = np.asarray(sd.wavelengths, dtype=float)
    if wl.min() > lo or wl.max() < hi:
        raise ValueError(
            f"illuminant: {name!r} is tabulated over {wl.min():g}–{wl.max():g} nm, which does "
            f"not cover {lo:g}–{hi:g} nm; extend it first (e.g. sd.copy().extrapolate("
            f"colour.SpectralShape({lo:g}, {hi:g}, 1)))"
        )
    in_range = np.asarray(sd.values, dtype=float)[(wl >= lo) & (wl <= hi)]
    if not np.all(np.isfinite(in_range)) or np.any(in_range < 0) or not np.any(in_range > 0):
        raise ValueError(
            f"illuminant: {name!r} must be finite, non-negative and not zero over "
            f"{lo:g}–{hi:g} nm"
        )
    shape = colour.SpectralShape(360, 830, 1)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    spd = sd.copy().align(shape)  # CIE-recommended interpolation
    n = round((hi - lo) / _FINE_STEP_NM)
    lam = lo + (np.arange(n) + 0.5) * _FINE_STEP_NM  # midpoints of the fine cells
    # interpolating a spiky (LED, fluorescent) table can ring below zero next to its zeros
    s = np.maximum(np.interp(lam, spd.wavelengths, spd.values), 0.0)
    cmf = np.stack([np.interp(lam, cmfs.wavelengths, cmfs.values[:, k]) for k in range(3)], -1)
    w = s[:, None] * cmf * _FINE_STEP_NM
    _TABLES[key] = lam, w / w[:, 1].sum()
    if isinstance(illuminant, str) and illuminant in _STORED_ILLUMINANTS:
        _write_table(f"illuminant-{illuminant}", name=np.array(name), lam=_TABLES[key][0],
                     w=_TABLES[key][1])
        _ALIASES[illuminant] = name
    return _TABLES[key]


def bin_edges(n_bins: int) -> np.ndarray:
    """Edges (n_bins + 1,) in nm of ``n_bins`` equal wavelength bins over 380–780 nm."""
    if int(n_bins) != n_bins or n_bins < 1:
        raise ValueError(f"wavelength_bins must be a positive integer, got {n_bins}")
    lo, hi = SPECTRAL_RANGE_NM
    return np.linspace(lo, hi, int(n_bins) + 1)


def bin_weights(edges_nm, illuminant=DEFAULT_ILLUMINANT) -> np.ndarray:
    """XYZ weights (L, 3) of wavelength bins: ``∫_bin S · cmf dλ / ∫ S ȳ dλ`` over
    380–780 nm, for the illuminant S (default D65; a name in ``colour.SDS_ILLUMINANTS`` or
    a ``colour.SpectralDistribution``).

    A spectrum of bin-mean transmittances dotted with these gives XYZ.
    """
    lam, w = _fine_tables(illuminant)
    edges = np.asarray(edges_nm, dtype=float)
    idx = np.searchsorted(edges, lam, side="right") - 1
    out = np.zeros((len(edges) - 1, 3))
    ok = (idx >= 0) & (idx < len(edges) - 1)
    np.add.at(out, idx[ok], w[ok])
    return out


def sample_weights(wavelengths_nm, illuminant=DEFAULT_ILLUMINANT) -> np.ndarray:
    """XYZ weights (L, 3) of monochromatic samples at ``wavelengths_nm`` (nm).

    Each sample's weight is S × cmf at that wavelength for the illuminant S (default D65),
    normalised so that unit transmittance at every sample gives Y = 1 (the light is a set
    of equal-energy lines scaled by S).
    """
    lam, w = _fine_tables(illuminant)
    wl = np.asarray(wavelengths_nm, dtype=float).reshape(-1)
    lo, hi = SPECTRAL_RANGE_NM
    if wl.size == 0 or not np.all(np.isfinite(wl)) or np.any((wl < lo) | (wl > hi)):
        raise ValueError(f"wavelengths_nm must lie within {lo}–{hi} nm, got {wl}")
    out = np.stack([np.interp(wl, lam, w[:, k]) for k in range(3)], -1)
    return out / out[:, 1].sum()


def white_xyz(illuminant=DEFAULT_ILLUMINANT) -> np.ndarray:
    """XYZ (3,) of the illuminant (default D65) over 380–780 nm with Y = 1: the white of
    an open microscope (parallel polars, no specimen) and the reference white of CIELAB.

    ``illuminant``: a name in ``colour.SDS_ILLUMINANTS`` ("D65", "A", "LED-B3", …) or a
    ``colour.SpectralDistribution``.
    """
    return _fine_tables(illuminant)[1].sum(axis=0)


def spectrum_to_xyz(spectrum, weights):
    """XYZ (..., 3) of a spectrum (..., L) under weights (L, 3)."""
    return jnp.einsum("...l,lk->...k", spectrum, jnp.asarray(weights, dtype=spectrum.dtype))


@functools.lru_cache(maxsize=1)
def _xyz_to_rgb_matrix() -> np.ndarray:
    stored = _read_table("srgb-matrix")
    if stored is not None:
        return stored["matrix"]
    import colour

    matrix = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, dtype=float)
    _write_table("srgb-matrix", matrix=matrix)
    return matrix


def xyz_to_linear_srgb(xyz):
    """Linear sRGB (..., 3) of XYZ (..., 3) (IEC 61966-2-1 primaries, D65 white), not
    clipped. No chromatic adaptation: the D65 white with Y = 1 maps to (1, 1, 1), any other
    illuminant's white to its own colour (an A-lit field is orange)."""
    m = jnp.asarray(_xyz_to_rgb_matrix(), dtype=xyz.dtype)
    return jnp.einsum("kj,...j->...k", m, xyz)


def srgb_encode(linear):
    """IEC 61966-2-1 transfer function (gradient finite at 0)."""
    small = linear <= 0.0031308
    safe = jnp.where(small, 1.0, linear)
    return jnp.where(small, 12.92 * linear, 1.055 * safe ** (1 / 2.4) - 0.055)


def srgb_decode(encoded):
    """The inverse of `srgb_encode`: encoded sRGB values → linear light (gradient finite
    everywhere; negative inputs stay on the linear segment)."""
    small = encoded <= 0.04045
    safe = jnp.where(small, 1.0, encoded)
    return jnp.where(small, encoded / 12.92, ((safe + 0.055) / 1.055) ** 2.4)


def xyz_to_srgb(xyz):
    """Encoded sRGB in [0, 1], (..., 3). Colours outside the sRGB gamut are clipped in
    linear RGB before encoding (they are the saturated high-order colours' extremes)."""
    return srgb_encode(jnp.clip(xyz_to_linear_srgb(xyz), 0.0, 1.0))


def _lab_f(t):
    d = 6 / 29
    big = t > d**3
    safe = jnp.where(big, t, 1.0)
    return jnp.where(big, jnp.cbrt(safe), t / (3 * d * d) + 4 / 29)


def xyz_to_lab(xyz, white=None):
    """CIELAB (..., 3) of XYZ (..., 3), relative to ``white`` (XYZ (3,); default: D65 with
    Y = 1, `white_xyz()`)."""
    w = jnp.asarray(white_xyz() if white is None else white, dtype=xyz.dtype)
    f = _lab_f(xyz / jnp.broadcast_to(w, xyz.shape))
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    return jnp.stack([116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)], axis=-1)
