"""`fit_orthoscopic_map`: the c-axis of every pixel (and, after `OrientationMap.segment`,
of every grain) of a thin section from a stack of orthoscopic images.

The stack holds one section at several settings: stage angles (the specimen turned, so
the images are registered back to the stage-0 frame here), polariser angles (the crossed
polars turned together, the stage fixed: the fabric analyser's way, images already
registered), the first-order red plate in or out, and oblique parallel beams
(`tsjax.Microscope`'s ``illumination``), which tell which way a c-axis dips.

Method, per pixel (vectorised, chunked on the host, sharded over every JAX device):

1. the extinction direction mod 90° in closed form, from the 4θ harmonic of the crossed
   normal-incidence images (I ∝ sin² 2(φ + θ − P)), and the colour at 45° to the polars;
2. the order: that colour against the colour curve of the crystal (tsjax physics at 45°)
   over every tilt (material known) or retardation (unknown), the two best minima kept;
3. the slow/fast and dip choices (φ or φ + 90°, the axis dipping one way or the other)
   and the order, by the whole stack's residual, with the exact tsjax physics (Fresnel
   faces, the plate, oblique beams) — only the choices that the stack can tell apart;
4. damped Gauss–Newton steps on the whole stack with that physics, then the Jacobian for
   the standard errors (the delta method; optimistic where pixels are correlated).

The camera's per-channel gains are common to the stack and solved in closed form, first
on a sample of pixels. Grains (`OrientationMap.segment`): a watershed of the
misorientation between neighbouring pixels (scikit-image), then each grain's mean colours
refined with the same physics and more steps.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

import tsjax

from ..core._common import as_fit_accessory, as_material, per_image, rgb_weights, tabulated
from ..core._degrade import frame_rho2
from ._gains import _solve_camera, camera_units, corrected
from ._input import _as_stack, _register
from ._physics import _GENERIC_N, _NOMINAL_UM, _REFERENCE_NM, _curve, _Setup
from ._results import (
    BELIEVED_CHI2,
    OrientationMap,
    _axis_sigma_deg,
    _derived,
    _dip_resolved,
    _lower_c_axis,
    _retardation,
)
from ._thickness import fit_thickness_scale
from ._tiles import _run_tiled

_NOISE_FLOOR = 2e-3   # linear RGB: half an 8-bit step at mid-grey, and what the model's
#                       wavelength sampling leaves
_THICKNESS_ROUNDS = 5  # a common thickness: scans, each with the gains solved again

__all__ = ["fit_orthoscopic_map"]


def fit_orthoscopic_map(images, *, stage_deg=None, polarizer_deg=None, accessory=None,
                        illumination=None, material=None, thickness_um=None, mask=None,
                        analyzer_offset_deg=90.0, mounting="standard", registered=False,
                        pixel_um=None, illuminant="D65", wavelength_bins=None, steps=1,
                        max_retardation_nm=3000.0, tile_pixels=2**11, devices=None,
                        gain_samples=2048, gain_iterations=6, background=False,
                        vignetting=True, fit_thickness=False,
                        progress=None) -> OrientationMap:
    """Fit the orientation of every pixel of a section from a stack of orthoscopic images.

    Arguments:
        images: an (N, H, W, 3) stack or a list of N images of one section (float arrays:
            linear RGB in [0, 1]; integer arrays or paths: sRGB-encoded files).
        stage_deg: the stage angle of each image in degrees (N,), or None (all 0). Images
            taken with the stage turned show the specimen turned: they are registered back
            to the stage-0 frame (about the image centre) unless ``registered=True``.
        polarizer_deg: the polariser of each image, degrees (N,) or one value (default 0);
            the analyser is at ``polarizer_deg + analyzer_offset_deg`` (crossed: 90).
            Turning the crossed polars together with the stage fixed keeps the images
            registered.
        accessory: None, ``"gypsum"`` or a `tsjax.RetarderPlate`, one value or one per
            image (None for the images without it); one plate for the stack, at its nominal
            retardation.
        illumination: None, or one ``(kx, ky)`` per image (None or (0, 0) for normal
            incidence): oblique parallel beams as in `tsjax.Microscope`, which tell the
            dip of the c-axis.
        material: a mineral name or `tsjax.UniaxialMaterial`: gives the optic sign (the
            c-axis azimuth) and, with ``thickness_um``, the tilt and the c-axis. A
            `tsjax.BiaxialMaterial` (or a biaxial mineral's name) gives the retardation
            and extinction (slow-direction) maps of its sections, as with no material
            (with ``thickness_um``, retardations searched up to 1.2 d (n_γ − n_α) only),
            and a note in ``.notes`` that the stack fixes no c-axis or indicatrix
            orientation (normal incidence only).
        thickness_um: the section's thickness in µm.
        mask: (H, W) bool, the pixels to fit (default all).
        analyzer_offset_deg, mounting, illuminant: as in `tsjax.Microscope` and
            `tsjax.render` (mounting default: ``"standard"``, a covered thin section;
            None for a bare crystal).
        pixel_um: the pixel size in µm, for coordinates in exports (default 1: pixels).
        wavelength_bins: wavelength samples of the physics over 380–780 nm (default: 12,
            or one per 75 nm of the largest retardation possible, up to 64).
        steps: Gauss–Newton steps per pixel (`OrientationMap.segment` refits grains with
            more).
        max_retardation_nm: the largest retardation searched (material unknown).
        tile_pixels: pixels per device per compiled call (memory is bounded by it; 2¹¹ is
            as fast as larger tiles here, and larger ones stalled XLA's CPU runtime with
            several forced host devices).
        devices: the JAX devices to shard the pixels over (default all of the default
            backend's).
        gain_samples, gain_iterations: pixels and rounds used to solve the camera first.
        background: fit a per-channel background common to the stack (stray light, a
            black level: ``OrientationMap.background``) where extinct grains are grey, not
            black; else 0 (the default: a constant background also takes up the sensor's
            clipping of the noise in the dark images, which is not constant, and that
            costs the dip of ~1 % of the grains of `benchmarks/fabric.py`).
        vignetting: fit a radial fall-off common to the stack, the camera seeing
            ``1 + vignetting · ρ²`` times the light (ρ a pixel's distance from the frame's
            centre over its half-diagonal: `fitting.degrade`'s ``vignetting``;
            ``OrientationMap.vignetting``), else 0. With both, the camera is
            ``model · gains · (1 + v ρ²) + background`` per channel: the stage turns the
            section, not the camera, so the fall-off stays centred in registered images.
        fit_thickness: with the material, ``thickness_um`` and oblique ``illumination``
            given, fit one thickness for the whole section (0.7–1.4 × ``thickness_um``,
            which is then the nominal value): at normal incidence a wrong thickness trades
            against every tilt and fits as well, while the oblique beams pin it, weakly at
            a pixel and well over many grains. The scan uses up to 4096 pixels; the
            result is ``OrientationMap.thickness_um`` with ``thickness_sigma_um`` (a block
            jackknife over the frame), and every tilt follows from it.
        progress: show a progress bar over tiles (None: for maps of more than 2¹⁸ pixels).

    Returns:
        An `OrientationMap`.
    """
    stack = _as_stack(images)
    n, h, w, _ = stack.shape
    if n < 3:
        raise ValueError(f"images: at least three images are needed, got {n}")
    stage = np.asarray(per_image(stage_deg, n, "stage_deg", 0.0), float)
    pol = np.asarray(per_image(polarizer_deg, n, "polarizer_deg", 0.0), float)
    for name, v in (("stage_deg", stage), ("polarizer_deg", pol)):
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ValueError(f"{name} must hold one finite angle per image ({n})")
    if not math.isfinite(float(analyzer_offset_deg)):
        raise ValueError(f"analyzer_offset_deg must be finite, got {analyzer_offset_deg}")
    accs = [as_fit_accessory(a, f"accessory[{i}]") for i, a in
            enumerate(per_image(accessory, n, "accessory", None))]
    plates = [a for a in accs if a is not None]
    if len({(float(a.retardation_550_nm), float(a.slow_axis_deg)) for a in plates}) > 1:
        raise ValueError("accessory: the images must share one plate (or none)")
    illum = []
    if illumination is not None and not isinstance(illumination, (list, tuple, np.ndarray)):
        raise ValueError("illumination must be None or one (kx, ky) or None per image")
    for i, k in enumerate([None] * n if illumination is None else
                          per_image(illumination, n, "illumination", None)):
        k = (0.0, 0.0) if k is None else k
        k = np.asarray(k, float)
        if k.shape != (2,) or not np.all(np.isfinite(k)):
            raise ValueError(f"illumination[{i}] must be None or a finite (kx, ky), got {k}")
        illum.append(k)
    illum = np.stack(illum)
    material = as_material(material, biaxial=True)
    if thickness_um is not None and not (math.isfinite(thickness_um) and thickness_um > 0):
        raise ValueError(f"thickness_um must be positive, got {thickness_um}")
    notes, given_thickness = [], thickness_um
    if isinstance(material, tsjax.BiaxialMaterial):
        # a biaxial section at normal incidence is a linear retarder: the retardation and
        # extinction maps are an unknown crystal's; there is no one axis to map
        if any(np.any(k != 0) for k in illum) or fit_thickness:
            raise ValueError("material: a biaxial phase has no one c-axis whose dip oblique "
                             "beams (illumination) or the thickness fit would tell; map it "
                             "at normal incidence (its retardation and extinction)")
        notes.append(f"biaxial ({material.name}): the retardation and slow-direction "
                     "(extinction) maps are the sections'; the stack does not fix the "
                     "indicatrix orientation (three angles) nor a c-axis: no azimuth, tilt "
                     "or c_axis map")
        if material.absorbing:
            notes.append(f"{material.name}'s absorption is not modelled here: the sections "
                         "are fitted as clear retarders")
        if thickness_um is not None:  # no section is more birefringent than n_γ − n_α
            top = 1.2e3 * thickness_um * float(material.birefringence(_REFERENCE_NM))
            max_retardation_nm = min(max_retardation_nm, top)
        material = thickness_um = None  # the thickness bounds the search, nothing else
    if mask is None:
        mask = np.ones((h, w), bool)
    mask = np.asarray(mask)
    if mask.shape != (h, w):
        raise ValueError(f"mask must have the images' shape {(h, w)}, got {mask.shape}")
    mask = mask.astype(bool)
    if not mask.any():
        raise ValueError("mask selects no pixel")
    if pixel_um is not None and not (math.isfinite(pixel_um) and pixel_um > 0):
        raise ValueError(f"pixel_um must be positive, got {pixel_um}")
    if int(steps) != steps or steps < 0:
        raise ValueError(f"steps must be a non-negative integer, got {steps}")
    oblique = tuple(i for i in range(n) if np.any(illum[i] != 0))
    normal = tuple(i for i in range(n) if i not in oblique)
    crossed = tuple(i for i in normal if accs[i] is None)
    rel = np.mod(stage[list(crossed)] - pol[list(crossed)], 90.0) if crossed else []
    if len(np.unique(np.round(rel, 3))) < 3:
        raise ValueError("images: at least three crossed-polar images at normal incidence, "
                         "without the plate, at distinct stage − polariser angles mod 90°, "
                         "are needed (the extinction's closed form)")
    if fit_thickness not in (True, False):
        raise ValueError(f"fit_thickness must be True or False, got {fit_thickness!r}")
    if fit_thickness and (material is None or thickness_um is None or not oblique):
        raise ValueError("fit_thickness: the thickness is pinned by oblique beams with the "
                         "material known: give material, thickness_um (the nominal value) "
                         "and illumination")
    if oblique and material is None:
        raise ValueError("illumination: oblique beams tell the dip of a c-axis, which "
                         "needs material (and thickness_um)")

    if not registered and np.any(stage != 0):
        stack, valid = _register(stack, stage)
    else:
        valid = np.ones((n, h, w), bool)
    mode = "generic" if material is None else ("axis" if thickness_um is not None
                                                else "thickness")
    if wavelength_bins is None:  # the spectrum's fringes are λ²/Γ apart: sample them
        top = max_retardation_nm if mode != "axis" else 1e3 * thickness_um * abs(
            float(material.birefringence(_REFERENCE_NM)))
        top *= 1.4 if fit_thickness else 1.0  # the thickest one searched
        wavelength_bins = int(np.clip(np.ceil(top / 75.0), 12, 64))
    if int(wavelength_bins) != wavelength_bins or wavelength_bins < 4:
        raise ValueError(f"wavelength_bins must be an integer of at least 4, got "
                         f"{wavelength_bins}")
    lam, rgb_w = rgb_weights(int(wavelength_bins), illuminant)
    table = np.unique(np.concatenate([lam, [550.0, 589.3]]))
    q = tsjax.mineral("quartz")
    rel_disp = np.asarray(q.birefringence(table)) / float(q.birefringence(_REFERENCE_NM))
    from ..core._common import _Tabulated

    plate = plates[0] if plates else None
    if plate is not None:
        disp = plate.dispersion
        if isinstance(disp, tsjax.UniaxialMaterial):
            disp = tabulated(disp, lam)
        plate = tsjax.RetarderPlate(float(plate.retardation_550_nm),
                                    float(plate.slow_axis_deg), disp)
    data = dict(
        lam=jnp.asarray(lam, float), rgb_weights=jnp.asarray(rgb_w, float),
        stage_deg=jnp.asarray(stage, float), polarizer_deg=jnp.asarray(pol, float),
        has_plate=jnp.asarray([a is not None for a in accs], float),
        illumination=jnp.asarray(illum, float),
        analyzer_offset_deg=jnp.asarray(float(analyzer_offset_deg)),
        mounting=tsjax.Microscope(tsjax.Plate(q, 1.0), mounting=mounting).mounting,
        material=None if material is None else tabulated(material, lam),
        thickness_um=jnp.asarray(float(thickness_um or _NOMINAL_UM)),
        table_nm=jnp.asarray(table, float),
        relative_dispersion=jnp.asarray(rel_disp, float),
        generic_n_o=_Tabulated(jnp.asarray(table, float), jnp.full(len(table), _GENERIC_N)),
        plate=plate,
    )
    # which choices the stack can tell: slow from fast (the plate or an oblique beam),
    # the dip (oblique beams, the c-axis known), the order (anything but crossed images)
    tellable = bool(plate is not None or oblique)
    setup = _Setup(mode=mode, normal=normal, oblique=oblique, crossed=crossed, n_images=n,
                   n_orders=2 if (tellable or len(normal) > len(crossed)) else 1,
                   n_az=2 if tellable else 1, n_dip=2 if (oblique and mode == "axis") else 1,
                   steps=int(steps))
    values, curve, gap = _curve(data, setup, max_retardation_nm)
    data.update(curve=curve, curve_values=values, curve_gap=gap)

    devices = list(jax.devices()) if devices is None else list(devices)
    if not devices:
        raise ValueError("devices must name at least one JAX device")
    flat = np.moveaxis(stack, 0, 2).reshape(h * w, n, 3)
    vflat = np.moveaxis(valid, 0, 2).reshape(h * w, n).astype(float)
    pick = np.flatnonzero(mask.reshape(-1) & (vflat.sum(1) >= 3))
    if pick.size == 0:
        raise ValueError("mask: no pixel is seen in enough images once registered")
    tile = int(tile_pixels)
    if tile < 1:
        raise ValueError(f"tile_pixels must be positive, got {tile_pixels}")

    if background not in (True, False) or vignetting not in (True, False):
        raise ValueError(f"background and vignetting must be True or False, got "
                         f"{background!r} and {vignetting!r}")
    r2 = frame_rho2((h, w)).reshape(-1)

    def solve_camera():
        cam = _solve_camera(setup, flat, vflat, r2, pick, data, tile, devices, gain_samples,
                            gain_iterations, background, vignetting)
        return (cam,) + corrected(flat, vflat, r2, cam)

    cam, target, weight = solve_camera()
    thickness_sigma = None
    for round_ in range(_THICKNESS_ROUNDS if fit_thickness else 0):
        if round_:  # the camera again at the new thickness, which it had made up for
            cam, target, weight = solve_camera()
        before = float(thickness_um)
        thickness_um, thickness_sigma, _ = fit_thickness_scale(
            setup, target, weight, pick, (h, w), jnp.asarray(cam.gains, float), data, tile,
            devices, max_retardation_nm, before, coarse=round_ == 0)
        data.update(thickness_um=jnp.asarray(thickness_um))
        values, curve, gap = _curve(data, setup, max_retardation_nm)
        data.update(curve=curve, curve_values=values, curve_gap=gap)
        if round_ and abs(thickness_um - before) < max(thickness_sigma, 2e-3 * before):
            break
    show = pick.size > 2**18 if progress is None else bool(progress)
    gains = cam.gains
    u, cost, ata, ratio = _run_tiled(setup, target[pick], weight[pick],
                                     jnp.asarray(gains, float), data, tile, devices,
                                     progress=show)
    out = _derived(u, mode, material)
    n_obs = 3 * vflat[pick].sum(1)  # the images that see the pixel
    sigma = _axis_sigma_deg(u if mode == "axis" else None, ata, cost, int(3 * n) - 2)
    resolved = _dip_resolved(ratio, setup, n_obs)

    def full(v, fill=np.nan):
        a = np.full(h * w, fill, dtype=np.asarray(v).dtype if fill is not np.nan else float)
        a[pick] = v
        return a.reshape(h, w)

    fitted = full(np.ones(pick.size, bool), False).astype(bool)
    # goodness of fit against the stack's own noise (neighbouring pixels' differences, in
    # the camera's units)
    noise = _stack_noise(target, vflat, weight, (h, w), mask)
    chi2 = cost / np.maximum(n_obs - 2, 1) / noise**2
    c_axis = tilt = az = None
    if mode == "axis":
        tilt, az = out["tilt_deg"], out["azimuth_deg"]
        c = np.zeros((h * w, 3))
        c[pick] = _lower_c_axis(tilt, az)
        c_axis = c.reshape(h, w, 3)
        gamma = _retardation(material, thickness_um, tilt)
        tilt, az = full(tilt), full(az)
    else:
        gamma = out["retardation_nm"]
        az = full(out["azimuth_deg"]) if "azimuth_deg" in out else None
    # valid: which images see a pixel; weight: the camera-corrected weights of its fits
    problem = dict(target=target, valid=vflat, weight=weight,
                   gains=jnp.asarray(gains, float), data=data,
                   setup=setup, tile=tile, devices=devices, material=material,
                   thickness_um=thickness_um)
    return OrientationMap(
        retardation_nm=full(gamma), slow_axis_deg=full(out["slow_axis_deg"]),
        azimuth_deg=az, tilt_deg=tilt, c_axis=c_axis,
        dip_resolved=full(resolved, False).astype(bool),
        uncertainty_deg=full(sigma), quality=full(np.sqrt(cost / np.maximum(n_obs, 1))),
        noise=noise, chi2_reduced=full(chi2), believed=full(chi2 < BELIEVED_CHI2,
                                                              False).astype(bool),
        mask=fitted, gains=np.asarray(gains), background=np.asarray(cam.background),
        vignetting=float(cam.vignetting), pixel_um=float(pixel_um or 1.0),
        _problem=problem, thickness_um=None if given_thickness is None
        else float(thickness_um if thickness_um is not None else given_thickness),
        thickness_sigma_um=thickness_sigma, notes=tuple(notes))


def _stack_noise(target, valid, weight, shape, mask):
    """The noise of one colour value (linear RGB, the camera's units), from the stack
    itself: the median squared difference of horizontally and vertically neighbouring
    pixels, over every image and channel, halved (most pairs lie inside a grain, where
    the colours differ by the noise alone), scaled to a standard deviation, and at least
    `_NOISE_FLOOR` (a noiseless render's neighbours are equal)."""
    h, w = shape
    t = camera_units(target, valid, weight).reshape(h, w, -1, 3)
    ok = (valid > 0).reshape(h, w, -1) & mask[..., None]
    d2 = []
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        both = ok[a] & ok[b]
        d2.append(((t[a] - t[b]) ** 2)[both].reshape(-1))
    d2 = np.concatenate(d2)
    if d2.size == 0:
        return float("nan")
    # the median of a χ²₁ variable is 0.455 of its mean; floored at _NOISE_FLOOR
    return float(max(np.sqrt(np.median(d2) / 0.455 / 2), _NOISE_FLOOR))
