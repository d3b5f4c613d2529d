"""The polarising microscope: how the specimen is lit and imaged."""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array, check_finite
from ..colour._cie import SPECTRAL_RANGE_NM
from ..materials._dispersion import values_at
from ..materials._material import index_laws
from ..optics._absorption import Coupled, attenuated, coupled_vectors
from ..optics._biaxial_oblique import biaxial_oblique_vectors
from ..optics._biaxial_slab import biaxial_normal_incidence_vectors, biaxial_slab_vectors
from ..optics._gyration import active_phases
from ..optics._jones import Paths, coherent_intensity
from ..optics._modes import optic_axis
from ..optics._oblique import oblique_slab_vectors
from ..optics._slab import (
    active_slab_vectors,
    check_model,
    normal_incidence_active_vectors,
    normal_incidence_vectors,
    slab_vectors,
)
from ._accessory import Accessory, as_accessory, through_accessory
from ._mounting import Mounting, as_mounting, face_factors, normal_incidence_factor
from ._specimen import BiaxialLocal, Specimen, stage_turned

__all__ = ["Microscope", "MODES", "CONOSCOPES", "Tracer", "WaveTracer",
           "NormalIncidenceTracer", "wave_transmittance"]

MODES = ("orthoscopic", "conoscopic")
CONOSCOPES = ("aplanatic", "two_lens")


def _as_angle_or_none(v):
    """None (the analyser out), or an angle as a float array."""
    return None if v is None else as_float_array(v)


def _as_point(point):
    """None, or an (x, y) point in µm as a float array."""
    return None if point is None else as_float_array(point)


class Microscope(eqx.Module):
    """A transmitted-light polarising microscope with an ideal polariser and analyser.

    Arguments:
        specimen: what is looked at (a `Plate`, a `Wedge`, a `GrainSection`).
        mode: ``"orthoscopic"`` (parallel light along the normal; each pixel a point of
            the specimen) or ``"conoscopic"`` (an ideal aplanatic conoscope: each pixel a
            direction, ``(kx, ky) = na · (u, v)``, see `Microscope.image_to_wave`).
        polarizer_deg, analyzer_deg: transmission axes in degrees from +x towards +y;
            0 and 90 are crossed polars. ``analyzer_deg=None`` takes the analyser out:
            plane-polarised light, in which absorbing crystals show their body colours and
            pleochroism (`UniaxialMaterial`'s ``kappa_o``, ``kappa_e``) and transparent
            ones are colourless (the intensity is that behind two crossed analysers,
            summed: for every ray, so the two share their random rays).
        stage_deg: rotation of the specimen about z (counter-clockwise seen from the
            observer, the same sense as the azimuth), degrees, about the centre of the
            field of view: the optical axis, over which a centred stage turns. In
            orthoscopy that is the centre of the image, ``(fov/2, fov/2 · H/W)``; in
            conoscopy, which has no image of the specimen, the centre of the square field
            of side ``field_of_view_um``, ``(fov/2, fov/2)`` (see ``conoscope_point_um``).
        n_in, n_out: indices of the media before and after the specimen.
        field_of_view_um: width of the orthoscopic image on the specimen in µm; x = 0 at
            the left edge, +y up; the height follows from the image's aspect ratio.
        na: numerical aperture of the conoscope: below every index on the light's path
            (``n_in``, ``n_out``, the mounting's slide, balsam and cover glass, and the
            crystal's n_o and n_e, over 380–780 nm), or some of its directions would be
            evanescent there.
        model: ``"fresnel"`` (exact anisotropic Fresnel transmission at each face) or
            ``"projection"`` (no interface losses).
        accessory: None, ``"gypsum"`` (first-order red, 550 nm), ``"mica"`` (quarter wave,
            147 nm), ``"quartz_wedge"`` (`QuartzWedge`, half in: 1100 nm) or an
            `Accessory` such as `RetarderPlate`: an ideal retarder between the objective
            and the analyser, slow direction at +45° (NE–SW) by default, each with a
            dispersion of its birefringence (quartz's; see `tsjax.ACCESSORIES`).
        mounting: ``"standard"`` (the default: N-BK7 slide and cover glass, Canada
            balsam), a `Mounting`, or None (a bare crystal between ``n_in`` and
            ``n_out``, to compare with `plane_wave_transmittance`). The isotropic layers
            are crossed with one-pass Fresnel losses at every face in the ``"fresnel"``
            model; the lossless ``"projection"`` model ignores them.
        conoscope: how image points map to directions in conoscopy. ``"aplanatic"`` (the
            default: a real objective obeys the sine condition and the Bertrand lens images
            its back focal plane, so the radius in the image is ∝ sin θ); ``"two_lens"``
            (the paper's scheme: an ideal thin converging lens focuses the light from
            random source points into the centre of the section and a diverging lens
            after it makes the rays parallel again, so the image radius is ∝ tan θ of the
            ray leaving the section, in ``n_out``). Both put the aperture's edge, K = na,
            on the unit circle and agree near the centre; at high NA the two-lens figure
            draws its inner rings in towards the centre and spreads its outer ones apart.
        illumination: orthoscopy's parallel beam as its reduced transverse wave vector
            ``(kx, ky) = n sin θ (cos β, sin β)`` in the microscope's (stage-fixed) frame,
            the units of `plane_wave_transmittance` and of the conoscope's ``na · (u, v)``:
            ``(0, 0)``, the default, is normal incidence; a fabric analyser tilts the beam a
            few degrees (e.g. ``(0.1, 0)``, 5.7° in air) to see which way the c-axis dips.
            An oblique beam is solved exactly per ray (the conoscope's plane-wave physics,
            Fresnel faces and mounting included) and crosses every point of the field at
            the same angle; the walk-off of the rays inside the section is not modelled (a
            few µm at 30 µm). kx² + ky² must be below every index on the light's path.
            Conoscopy takes every direction of its cone, so it needs ``(0, 0)``. Which
            physics a microscope uses is fixed when it is made: a beam set to exactly
            ``(0, 0)`` uses the cheaper closed normal-incidence form, so replace the field
            (``eqx.tree_at``) only on a microscope made oblique, or traced.
        conoscope_point_um: in conoscopy, the point ``(x, y)`` in µm of the field of view
            that the conoscope looks through: the grain whose interference figure is seen.
            None (the default) is the centre of the field, ``(fov/2, fov/2)``. The
            conoscopic image has no extent on the specimen, so its field is the square of
            side ``field_of_view_um`` (a square orthoscopic image's field: x from the left
            edge, y up from the bottom edge) whatever the image's shape, and the grain
            under the conoscope does not depend on the shape. The point is fixed to the
            microscope, not to the specimen: the stage turns the specimen beneath it about
            the field's centre, as it turns orthoscopic pixels. At the centre — the optical
            axis, which the Bertrand lens looks along and a centred stage turns about — a
            stage turn only turns the figure, as on a real microscope; an off-centre point
            sweeps a circle over the specimen as the stage turns and other grains pass
            under it, as they do when a grain is not centred on the stage's axis. At stage
            0 the point is the specimen's own point (a `GrainSection`'s coordinates). To
            look through the centre of an H × W orthoscopic image, ``(fov/2, fov/2 · H/W)``,
            give that point (its stage turns about it; the conoscope's about the square
            field's centre, the same point when H = W). Ignored in orthoscopy.
    """

    specimen: Specimen
    mode: str = eqx.field(default="orthoscopic", static=True)
    polarizer_deg: jax.Array = eqx.field(default=0.0, converter=as_float_array)
    analyzer_deg: jax.Array | None = eqx.field(default=90.0, converter=_as_angle_or_none)
    stage_deg: jax.Array = eqx.field(default=0.0, converter=as_float_array)
    n_in: jax.Array = eqx.field(default=1.0, converter=as_float_array)
    n_out: jax.Array = eqx.field(default=1.0, converter=as_float_array)
    field_of_view_um: jax.Array = eqx.field(default=1000.0, converter=as_float_array)
    na: jax.Array = eqx.field(default=0.85, converter=as_float_array)
    model: str = eqx.field(default="fresnel", static=True)
    accessory: Accessory | None = eqx.field(default=None, converter=as_accessory)
    mounting: Mounting | None = eqx.field(default="standard", converter=as_mounting)
    conoscope: str = eqx.field(default="aplanatic", static=True)
    illumination: jax.Array = eqx.field(default=(0.0, 0.0), converter=as_float_array)
    conoscope_point_um: jax.Array | None = eqx.field(default=None, converter=_as_point)
    oblique: bool = eqx.field(init=False, static=True)

    def __post_init__(self):
        # whether orthoscopy needs the oblique-wave physics: static, so that renders and
        # fits that trace the beam (tracers: oblique) compile one program for it
        self.oblique = not _is_zero(self.illumination)

    def __check_init__(self):
        if not isinstance(self.specimen, Specimen):
            raise ValueError(
                f"specimen must be a Specimen (Plate, Wedge, GrainSection), got "
                f"{type(self.specimen).__name__}"
            )
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.conoscope not in CONOSCOPES:
            raise ValueError(f"conoscope must be one of {CONOSCOPES}, got {self.conoscope!r}")
        check_model(self.model)
        for name in ("polarizer_deg", "analyzer_deg", "stage_deg"):
            if getattr(self, name) is not None:  # analyzer_deg None: the analyser out
                check_finite(name, getattr(self, name))
        check_finite("n_in", self.n_in, minimum=1.0)
        check_finite("n_out", self.n_out, minimum=1.0)
        check_finite("field_of_view_um", self.field_of_view_um, minimum=1e-9)
        check_finite("na", self.na, minimum=0.0)
        if self.illumination.shape != (2,):
            raise ValueError(f"illumination must be a pair (kx, ky), got shape "
                             f"{self.illumination.shape}")
        check_finite("illumination", self.illumination)
        if self.conoscope_point_um is not None:
            if self.conoscope_point_um.shape != (2,):
                raise ValueError(f"conoscope_point_um must be a pair (x, y) in µm, got shape "
                                 f"{self.conoscope_point_um.shape}")
            check_finite("conoscope_point_um", self.conoscope_point_um)
        if self.mode == "conoscopic" and self.oblique:
            raise ValueError("illumination must be (0, 0) in conoscopy (the conoscope lights "
                             "the section from every direction of its cone)")
        if (self.mode == "conoscopic" or self.oblique) and not any(
            isinstance(v, jax.core.Tracer) for v in jax.tree.leaves(self)
        ):
            lam = np.linspace(*SPECTRAL_RANGE_NM, 81)
            layers = () if self.mounting is None else self.mounting.layers()
            n_min = min([float(self.n_in), float(self.n_out)] + [
                float(np.min(values_at(f, lam))) for m in self.specimen.materials()
                for f in index_laws(m)
            ] + [float(np.min(values_at(layer.n, lam))) for layer in layers])
            if self.mode == "conoscopic":
                name, k = "na", float(self.na)
            else:
                name, k = "illumination", float(np.hypot(*np.asarray(self.illumination)))
            if not k < n_min:
                raise ValueError(
                    f"{name} must be below every index on the light's path (n_in, n_out, the "
                    f"mounting's slide, balsam and cover glass, and the crystal's n_o, n_e "
                    f"over 380–780 nm): min {n_min:.4f}, got "
                    f"{'|(kx, ky)| = ' if name == 'illumination' else ''}{k:g}"
                )

    def _to_specimen(self, x_um, y_um, shape=None):
        """A point of the field of view in the specimen's own frame: the stage turns the
        specimen by ``stage_deg`` about the centre of the field — of an orthoscopic image of
        ``shape`` (H, W), ``(fov/2, fov/2 · H/W)``; with ``shape`` None (conoscopy), of the
        square field, ``(fov/2, fov/2)``."""
        cx = self.field_of_view_um / 2
        cy = cx if shape is None else cx * (shape[0] / shape[1])
        c, s = jnp.cos(jnp.deg2rad(self.stage_deg)), jnp.sin(jnp.deg2rad(self.stage_deg))
        dx, dy = x_um - cx, y_um - cy
        return cx + c * dx + s * dy, cy - s * dx + c * dy

    def conoscope_specimen_point(self):
        """``(x_um, y_um)``: the point of the specimen, in its own frame, that the
        conoscope looks through — ``conoscope_point_um`` (default the centre of the field)
        with the stage turned, independent of any image shape."""
        fov = self.field_of_view_um
        if self.conoscope_point_um is None:
            x = y = fov / 2
        else:
            x, y = self.conoscope_point_um[0], self.conoscope_point_um[1]
        return self._to_specimen(x, y)

    def image_to_wave(self, row, col, fx, fy, shape):
        """Image point (pixel ``row``, ``col`` plus offsets in [0, 1)) → specimen point and
        wave: ``(x_um, y_um, kx, ky, inside)``, all (R,).

        Orthoscopic: ``x = (col + fx) · p``, ``y = (H − row − fy) · p`` with the pixel size
        ``p = field_of_view_um / W`` (turned into the specimen's frame when the stage is
        turned), and ``(kx, ky)`` the microscope's ``illumination``. Conoscopic:
        ``u = (2(col + fx) − W) / min(H, W)``, ``v = (H − 2(row + fy)) / min(H, W)``,
        ``(kx, ky) = na · (u, v)`` (aplanatic; two lenses:
        ``n_out · t (u, v) / sqrt(1 + t² (u² + v²))``, t = tan θ_max);
        pixels whose centre has u² + v² > 1 lie outside the aperture (``inside`` false,
        black); every conoscopic ray goes through the specimen point under
        ``conoscope_point_um`` (`conoscope_specimen_point`), whatever the image shape.
        """
        h, w = shape
        dtype = fx.dtype
        xs = col.astype(dtype) + fx
        ys = row.astype(dtype) + fy
        if self.mode == "orthoscopic":
            pixel = self.field_of_view_um / w
            zero = jnp.zeros_like(fx)
            x, y = self._to_specimen(xs * pixel, (h - ys) * pixel, shape)
            kx, ky = (zero + self.illumination[i].astype(dtype) for i in (0, 1))
            return x, y, kx, ky, jnp.ones_like(fx, dtype=bool)
        m = min(h, w)
        u = (2 * xs - w) / m
        v = (h - 2 * ys) / m
        # a pixel is inside the aperture when its centre is; it averages its directions
        uc = (2 * col.astype(dtype) + 1 - w) / m
        vc = (h - 2 * row.astype(dtype) - 1) / m
        inside = uc * uc + vc * vc <= 1
        if self.conoscope == "aplanatic":
            scale = self.na
        else:  # tan θ = ρ tan θ_max after the section, and K = n_out sin θ along (u, v)
            tan_max = self.na / jnp.sqrt((self.n_out - self.na) * (self.n_out + self.na))
            scale = self.n_out * tan_max * jax.lax.rsqrt(1 + tan_max * tan_max * (u * u + v * v))
        kx = jnp.where(inside, scale * u, 0)
        ky = jnp.where(inside, scale * v, 0)
        x, y = self.conoscope_specimen_point()
        zero = jnp.zeros_like(fx)
        return zero + x.astype(dtype), zero + y.astype(dtype), kx, ky, inside

    def tracer(self) -> Tracer:
        """The per-ray physics for this microscope, prepared for one render."""
        if self.mode == "orthoscopic" and not self.oblique:
            return NormalIncidenceTracer(self)
        return WaveTracer(self)


def _is_zero(v) -> bool:
    """Whether ``v`` is concretely all zeros (False for tracers)."""
    if any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree.leaves(v)):
        return False
    return bool(np.all(np.asarray(v, dtype=float) == 0))


class Tracer(eqx.Module):
    """Per-ray physics: the descendants of each ray after the analyser."""

    def paths(self, x_um, y_um, kx, ky, rays, inside) -> Paths:
        raise NotImplementedError


def _orientation(local, stage_deg):
    """The optic axis' tilt and azimuth (stage turned) in radians, broadcast together (a
    specimen may vary one across the field and not the other: its `Local` gives a scalar
    for the other)."""
    return jnp.broadcast_arrays(jnp.deg2rad(local.tilt_deg),
                                jnp.deg2rad(local.azimuth_deg + stage_deg))


def _analysed(vectors, phase, reference_phase, wavelength_nm, microscope):
    """The descendants through the accessory (if any) and the analyser: a `Paths`; with
    the analyser out (``analyzer_deg`` None), a pair of them, behind analysers along x
    and y, whose intensities add (`coherent_intensity` takes either)."""
    if microscope.analyzer_deg is None:
        return tuple(through_accessory(vectors, phase, reference_phase, angle, wavelength_nm,
                                       microscope.accessory) for angle in (0.0, jnp.pi / 2))
    return through_accessory(vectors, phase, reference_phase,
                             jnp.deg2rad(microscope.analyzer_deg), wavelength_nm,
                             microscope.accessory)


def _specimen_paths(kernel_out, thickness_um, wavelength_nm, microscope, inside=None):
    """The specimen's two paths, through the accessory (if any) and the analyser, from a
    kernel's ``(w_o, w_e, kz_o, dkz[, absorption])``: with ``absorption`` each path's
    ``Im k_z`` (its wave attenuated on its own: uniaxial crystals), or the waves coupled
    by it (`tsjax.optics._absorption.Coupled`: biaxial ones); ``inside`` darkens the rays
    outside."""
    w_o, w_e, kz_o, dkz, *extra = kernel_out
    cycles = thickness_um * 1e3 / wavelength_nm
    zero = jnp.zeros_like(dkz * cycles)
    if extra and isinstance(extra[0], Coupled):
        # waves coupled by their absorption: one complex field, its real and imaginary
        # parts a quarter cycle apart, at wave 0's phase
        w_o, w_e = coupled_vectors(extra[0], dkz, thickness_um, wavelength_nm)
        phase = jnp.stack([zero, zero + 0.25], axis=-1)
    else:
        if extra:  # each wave attenuated by its own absorption
            w_o, w_e = attenuated((w_o, w_e), extra[0], thickness_um, wavelength_nm)
        phase = jnp.stack([zero, dkz * cycles], axis=-1)
    if inside is not None:
        w_o, w_e = ((jnp.where(inside, w[0], 0), jnp.where(inside, w[1], 0))
                    for w in (w_o, w_e))
    return _analysed((w_o, w_e), phase, kz_o * cycles, wavelength_nm, microscope)


def _active_specimen_paths(active, thickness_um, wavelength_nm, microscope, inside=None):
    """An optically active specimen's four descendants (`tsjax.optics._gyration`), through
    the accessory (if any) and the analyser; ``inside`` darkens the rays outside."""
    vectors, rates, offsets, kz_0 = active
    if inside is not None:
        vectors = [(jnp.where(inside, v[0], 0), jnp.where(inside, v[1], 0)) for v in vectors]
    phase, reference = active_phases(rates, offsets, kz_0, thickness_um, wavelength_nm)
    return _analysed(vectors, phase, reference, wavelength_nm, microscope)


class WaveTracer(Tracer):
    """Evaluates the full plane-wave physics (modes, Fresnel faces) for every ray."""

    microscope: Microscope

    def paths(self, x_um, y_um, kx, ky, rays, inside):
        m = self.microscope
        lam = rays.wavelength_nm
        local = m.specimen.local(x_um, y_um, lam)
        biaxial = isinstance(local, BiaxialLocal)  # static: the physics is chosen here
        n_crystal = local.n_alpha if biaxial else jnp.minimum(local.n_o, local.n_e)
        n_min = jnp.minimum(n_crystal, jnp.minimum(m.n_in, m.n_out))
        layers = None
        if m.mounting is not None and m.model != "projection":
            # the mounting's faces are solved too: a wave evanescent in its glass or balsam
            # is totally reflected there
            layers = m.mounting.indices(lam)
            for n_layer in layers:
                n_min = jnp.minimum(n_min, n_layer)
        # an evanescent direction (NA above an index; excluded for concrete scenes by
        # Microscope's check) carries no light rather than a NaN
        inside = inside & (kx * kx + ky * ky < n_min * n_min)
        kx, ky = jnp.where(inside, kx, 0), jnp.where(inside, ky, 0)
        b = lambda v: jnp.broadcast_to(v, lam.shape)
        polarizer = jnp.deg2rad(m.polarizer_deg)
        if biaxial:
            return _specimen_paths(_biaxial_vectors(m, local, lam, kx, ky, polarizer, layers, b),
                                   local.thickness_um, lam, m, inside)
        tilt, azimuth = _orientation(local, m.stage_deg)
        active = local.gyration is not None  # static: an optically active crystal
        if m.model == "projection":
            args = (b(local.n_o), b(local.n_e), optic_axis(b(tilt), b(azimuth)), kx, ky,
                    b(polarizer), b(m.n_in), b(m.n_out), m.model)
            if active:
                return _active_specimen_paths(active_slab_vectors(
                    *args, tuple(b(g) for g in local.gyration)), local.thickness_um, lam, m,
                    inside)
            out = slab_vectors(*args, absorption=_broadcast(local.absorption, b))
        else:
            st = jnp.sin(tilt)
            axis = (st * jnp.cos(azimuth), st * jnp.sin(azimuth), jnp.cos(tilt))
            if m.mounting is None:
                n_in, n_out, pre, post, factor = m.n_in, m.n_out, (1.0, 1.0), (1.0, 1.0), None
            else:
                n_in, pre, post, factor = face_factors(m.mounting, lam, kx, ky, m.n_in,
                                                       m.n_out, layers)
                n_out = n_in
            if active:
                return _active_specimen_paths(oblique_slab_vectors(
                    local.n_o, local.n_e, axis, kx, ky, polarizer, n_in, n_out, pre, post,
                    factor, gyration=local.gyration), local.thickness_um, lam, m, inside)
            out = oblique_slab_vectors(local.n_o, local.n_e, axis, kx, ky, polarizer, n_in,
                                       n_out, pre, post, factor, absorption=local.absorption)
        return _specimen_paths(out, local.thickness_um, lam, m, inside)


def _broadcast(values, b):
    """A tuple of arrays broadcast by ``b``, or None."""
    return None if values is None else tuple(b(v) for v in values)


def _biaxial_vectors(m, local, lam, kx, ky, polarizer, layers, b):
    """A biaxial crystal's two paths in the pupil (`biaxial_slab_vectors`), the stage
    turning its indicatrix, with the mounting's faces when it has one."""
    r = stage_turned(local.orientation, m.stage_deg)
    indices = (local.n_alpha, local.n_beta, local.n_gamma)
    if m.model == "projection":
        return biaxial_slab_vectors(*(b(n) for n in indices), r, kx, ky, b(polarizer),
                                    b(m.n_in), b(m.n_out), m.model,
                                    absorption=_broadcast(local.absorption, b))
    if m.mounting is None:
        n_in, n_out, pre, post, factor = m.n_in, m.n_out, (1.0, 1.0), (1.0, 1.0), None
    else:
        n_in, pre, post, factor = face_factors(m.mounting, lam, kx, ky, m.n_in, m.n_out,
                                               layers)
        n_out = n_in
    return biaxial_oblique_vectors(*indices, r, kx, ky, polarizer, n_in, n_out, pre, post,
                                   factor, absorption=local.absorption)


class NormalIncidenceTracer(Tracer):
    """Orthoscopy: every ray travels along the normal, so the closed normal-incidence form
    of the slab applies (`normal_incidence_vectors`). For a single crystal the orientation
    is a scalar and its projections cost nothing per ray; only the dispersion, the
    Fresnel factors and the phase are evaluated for every ray."""

    microscope: Microscope

    def paths(self, x_um, y_um, kx, ky, rays, inside):
        del kx, ky, inside  # the same wave everywhere, all inside
        m = self.microscope
        lam = rays.wavelength_nm
        local = m.specimen.local(x_um, y_um, lam)
        if m.mounting is None or m.model == "projection":
            n_in, n_out, factor = m.n_in, m.n_out, 1.0
        else:
            n_side, factor = normal_incidence_factor(m.mounting, lam, m.n_in, m.n_out)
            n_in = n_out = n_side
        if isinstance(local, BiaxialLocal):  # static: the indicatrix section normal to z
            r = stage_turned(local.orientation, m.stage_deg)
            out = biaxial_normal_incidence_vectors(
                local.n_alpha, local.n_beta, local.n_gamma, r, jnp.deg2rad(m.polarizer_deg),
                n_in, n_out, m.model, factor, absorption=local.absorption)
            return _specimen_paths(out, local.thickness_um, lam, m)
        tilt, azimuth = _orientation(local, m.stage_deg)
        axis = optic_axis(tilt, azimuth)
        if local.gyration is not None:  # static: an optically active crystal
            return _active_specimen_paths(normal_incidence_active_vectors(
                local.n_o, local.n_e, axis, azimuth, jnp.deg2rad(m.polarizer_deg), n_in,
                n_out, m.model, local.gyration, factor), local.thickness_um, lam, m)
        out = normal_incidence_vectors(
            local.n_o, local.n_e, axis, azimuth, jnp.deg2rad(m.polarizer_deg), n_in, n_out,
            m.model, factor, absorption=local.absorption,
        )
        return _specimen_paths(out, local.thickness_um, lam, m)


class _Wavelengths(NamedTuple):
    wavelength_nm: jax.Array


def wave_transmittance(microscope: Microscope, wavelength_nm, kx=0.0, ky=0.0, x_um=None,
                       y_um=None):
    """Transmittance of one plane wave through the whole microscope: polariser, mounted
    specimen at the point ``(x_um, y_um)`` of its field, stage, accessory and analyser.

    The coherent sum of `wave_paths`' descendants (the arguments are its). Returns the
    transmittance relative to the light leaving the ideal polariser.
    """
    return coherent_intensity(wave_paths(microscope, wavelength_nm, kx, ky, x_um, y_um))


def wave_paths(microscope: Microscope, wavelength_nm, kx=0.0, ky=0.0, x_um=None,
               y_um=None) -> Paths:
    """The descendants of one plane wave through the whole microscope (polariser, mounted
    specimen at the point ``(x_um, y_um)`` of its field, stage, accessory and analyser):
    one per path through the crystal's two modes and the accessory's, each with its real
    signed amplitude after the analyser and its phase. `wave_transmittance` is their
    coherent sum, ``|Σ_m a_m exp(2πi φ_m)|²``.

    The per-ray physics of `render`, without the image plane: the building block of fits
    that map image pixels to directions or points of their own (a photograph's pupil
    centre and radius). A pure function of arrays, usable inside jit, vmap, grad and
    jacfwd.

    Arguments (broadcast together):
        microscope: the `Microscope`; its ``mode`` picks the physics: ``"orthoscopic"``
            ignores ``kx, ky`` and takes the microscope's ``illumination`` (normal
            incidence by default), ``"conoscopic"`` solves the oblique slab exactly for
            the wave ``(kx, ky)``.
        wavelength_nm: vacuum wavelength in nm.
        kx, ky: reduced transverse wave vector (units of 2π/λ), with kx² + ky² below
            every index on the path (an evanescent wave carries no light).
        x_um, y_um: the point of the specimen in µm, in the specimen's own frame (the
            stage turns the crystal's axes here, not this point); matters for sections that
            vary from point to point. Default: the point under the conoscope,
            `Microscope.conoscope_specimen_point` (``conoscope_point_um`` with the stage
            turned; the centre of the field unless set), so that a conoscopic
            ``wave_transmittance`` is `render`'s pixel of that direction.

    Returns:
        A `Paths`: ``amplitude`` (..., M) in square-root transmittance units, ``phase``
        (..., M) in cycles relative to descendant 0 and ``reference_phase`` (...,) that
        of descendant 0 from the entrance face. The amplitudes do not depend on the
        crystal's thickness; its phases grow in proportion to it (the accessory's do
        not), so that one evaluation gives a plate's figure at every thickness. An
        absorbing crystal's amplitudes decay with the thickness (`UniaxialMaterial`'s
        ``kappa_o``, ``kappa_e``). With the analyser out (``analyzer_deg`` None): a pair
        of `Paths`, behind analysers along x and along y, whose intensities add.

    To return the amplitudes and phases from a jit (a table kept for later), return each
    descendant apart (``[p.amplitude[..., i] for i in range(M)]``, and the same for the
    phases): on CPU, a jit returning the (..., M) stack itself was measured 25–400 ×
    slower (a biaxial crystal behind the gypsum plate, 2304 directions × 8 wavelengths:
    1.5 s against 4 ms). Read inside the jit (`wave_transmittance`), the stack costs
    little.
    """
    if not isinstance(microscope, Microscope):
        raise ValueError(f"microscope must be a Microscope, got {type(microscope).__name__}")
    lam = jnp.asarray(wavelength_nm)
    if x_um is None or y_um is None:
        px, py = microscope.conoscope_specimen_point()
    x = px if x_um is None else x_um
    y = py if y_um is None else y_um
    if microscope.mode == "orthoscopic":
        kx, ky = microscope.illumination[0], microscope.illumination[1]
    kx, ky, x, y = jnp.broadcast_arrays(kx, ky, x, y)
    shape = jnp.broadcast_shapes(lam.shape, kx.shape)
    kx, ky, x, y = (jnp.broadcast_to(a, shape) for a in (kx, ky, x, y))
    # the wavelengths keep their own (broadcastable) shape, so that what depends on them
    # alone (the dispersion of every index on the path) is evaluated once per wavelength,
    # not once per wave: (M, 1) directions at (1, L) wavelengths cost L index evaluations
    lam = lam.reshape((1,) * (len(shape) - lam.ndim) + lam.shape)
    inside = jnp.ones(shape, dtype=bool)
    return microscope.tracer().paths(x, y, kx, ky, _Wavelengths(lam), inside)
