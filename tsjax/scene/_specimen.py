"""What is looked at: plates, wedges and grain sections of uniaxial and biaxial crystals."""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._checks import as_float_array, check_finite
from ..materials._material import BiaxialMaterial, UniaxialMaterial
from ..optics._modes import optic_axis

__all__ = ["Specimen", "Local", "BiaxialLocal", "Plate", "Wedge", "GrainSection",
           "voronoi_section", "check_rotation", "stage_turned"]


def _check_crystal(specimen, biaxial=False) -> None:
    allowed = (UniaxialMaterial, BiaxialMaterial) if biaxial else UniaxialMaterial
    if not isinstance(specimen.material, allowed):
        kinds = "a UniaxialMaterial or a BiaxialMaterial" if biaxial else "a UniaxialMaterial"
        raise ValueError(f"material must be {kinds}, got {type(specimen.material).__name__}")
    check_finite("thickness_um", specimen.thickness_um, minimum=0.0)
    check_finite("tilt_deg", specimen.tilt_deg)
    check_finite("azimuth_deg", specimen.azimuth_deg)


def _gyration(material, wavelength_nm):
    """A uniaxial material's ``(g_axis, g_across)`` if it is optically active, else None
    (static: an inactive crystal keeps the two-path physics)."""
    return material.gyration(wavelength_nm) if material.optically_active else None


def _absorption(material, wavelength_nm):
    """A material's absorption indices (`UniaxialMaterial.kappas`,
    `BiaxialMaterial.kappas`) if it absorbs, else None (static: the lossless physics)."""
    return material.kappas(wavelength_nm) if material.absorbing else None


class Local(NamedTuple):
    """What a ray meets at one point of a specimen: what `Specimen.local` returns.

    Each field is an array broadcastable to the rays' shape (R,) — a scalar where it is
    the same everywhere — in the dtype of the rays (derive it from the wavelengths and
    the specimen's own array fields; Python floats adapt):

    Attributes:
        n_o, n_e: the ordinary and extraordinary indices at the ray's wavelength.
        tilt_deg, azimuth_deg: the optic axis' tilt from the normal and azimuth from +x
            towards +y, degrees, in the specimen's frame (the microscope adds the stage).
        thickness_um: the thickness of crystal the ray crosses, µm (>= 0).
        gyration: None (an inactive crystal), or ``(g_axis, g_across)`` of an optically
            active one (`UniaxialMaterial.gyration`).
        absorption: None (a crystal that does not absorb), or ``(κ_o, κ_e)`` of an
            absorbing one (`UniaxialMaterial.kappas`).
    """

    n_o: jax.Array
    n_e: jax.Array
    tilt_deg: jax.Array
    azimuth_deg: jax.Array
    thickness_um: jax.Array
    gyration: tuple | None = None
    absorption: tuple | None = None


class BiaxialLocal(NamedTuple):
    """What a ray meets at one point of a biaxial specimen (`Specimen.local` of a biaxial
    `Plate`, or of a specimen of one's own; the microscope picks the biaxial physics
    from this type, at trace time).

    Attributes:
        n_alpha, n_beta, n_gamma: the principal indices at the ray's wavelength,
            broadcastable to the rays' shape (R,).
        orientation: (3, 3) or (R, 3, 3) rotation whose columns are the indicatrix X, Y, Z
            axes in the specimen's frame (x right, y up, z the plate normal towards the
            observer), before the stage turns it.
        thickness_um: the thickness of crystal the ray crosses, µm (>= 0).
        absorption: None, or ``(κ_α, κ_β, κ_γ)`` of an absorbing crystal
            (`BiaxialMaterial.kappas`).
    """

    n_alpha: jax.Array
    n_beta: jax.Array
    n_gamma: jax.Array
    orientation: jax.Array
    thickness_um: jax.Array
    absorption: tuple | None = None


def check_rotation(name: str, r, tolerance: float = 1e-5) -> None:
    """Raise ValueError naming ``name`` unless a concrete ``r`` is a finite (3, 3) proper
    rotation: ``|RᵀR − I| ≤ tolerance`` elementwise and det R > 0."""
    if r.shape != (3, 3):
        raise ValueError(f"{name} must be a 3 × 3 rotation matrix, got shape {r.shape}")
    if isinstance(r, jax.core.Tracer):
        return
    m = np.asarray(r, dtype=float)
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite, got {m}")
    err = float(np.max(np.abs(m.T @ m - np.eye(3))))
    if err > tolerance:
        raise ValueError(f"{name} must be orthonormal (its columns the indicatrix X, Y, Z "
                         f"axes as unit vectors): |RᵀR − I| = {err:.3g} > {tolerance:g}")
    if np.linalg.det(m) <= 0:
        raise ValueError(f"{name} must be a proper rotation (det +1, right-handed X, Y, Z), "
                         f"got det {np.linalg.det(m):.6g}")


def _check_rotations(name: str, r, tolerance: float = 1e-5) -> None:
    """`check_rotation` of each of a concrete (G, 3, 3) stack at once, naming the first
    that fails as ``name[k]``."""
    m = np.asarray(r, dtype=float)
    bad = ~np.all(np.isfinite(m), axis=(1, 2))
    if not bad.any():
        err = np.max(np.abs(np.einsum("gji,gjk->gik", m, m) - np.eye(3)), axis=(1, 2))
        bad = (err > tolerance) | (np.linalg.det(m) <= 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        check_rotation(f"{name}[{k}]", jnp.asarray(m[k]), tolerance)


def stage_turned(orientation, stage_deg):
    """``Rz(stage) · R``: the indicatrix axes (columns of ``orientation``, (..., 3, 3))
    with the stage turned by ``stage_deg`` (degrees, counter-clockwise seen from the
    observer) about z."""
    t = jnp.deg2rad(as_float_array(stage_deg))
    x, y, z = orientation[..., 0, :], orientation[..., 1, :], orientation[..., 2, :]
    shape = jnp.broadcast_shapes(t.shape + (1,), x.shape)
    c, s = (jnp.broadcast_to(f(t)[..., None], shape) for f in (jnp.cos, jnp.sin))
    x, y, z = (jnp.broadcast_to(v, shape) for v in (x, y, z))
    return jnp.stack([c * x - s * y, s * x + c * y, z], axis=-2)


def _as_rotation(r):
    return None if r is None else as_float_array(r)


class Specimen(eqx.Module):
    """Abstract section of uniaxial crystal: at every point a material, an optic axis
    ``c = (sin t cos a, sin t sin a, cos t)`` and a thickness.

    Points are in µm, x = 0 at the left edge of the field of view, +y up, in the
    specimen's own frame (the microscope turns them with the stage).

    To write a specimen of your own, subclass it as an `equinox.Module` (fields that may
    be traced or cast to the render's dtype as arrays, materials as fields) and give
    `local`, which returns a `tsjax.Local` for arrays of points and wavelengths, and
    `materials`, which lists the materials (for the NA check and the valid-range
    warnings). A quartz crystal bent across the field, whose c-axis azimuth turns by
    ``bend_deg`` from its left edge to its right — undulose extinction, a band of
    extinction that sweeps across the grain as the stage turns::

        import equinox as eqx
        import jax
        import tsjax

        class BentCrystal(tsjax.Specimen):
            material: tsjax.UniaxialMaterial
            thickness_um: jax.Array = eqx.field(converter=jax.numpy.asarray)
            bend_deg: jax.Array = eqx.field(converter=jax.numpy.asarray)
            width_um: float = eqx.field(default=1000.0, static=True)

            def local(self, x_um, y_um, wavelength_nm):
                azimuth = self.bend_deg * (x_um / self.width_um - 0.5)  # 0 at the centre
                return tsjax.Local(self.material.n_o(wavelength_nm),
                                   self.material.n_e(wavelength_nm),
                                   90.0, azimuth, self.thickness_um)

            def materials(self):
                return (self.material,)

        crystal = BentCrystal(tsjax.mineral("quartz"), 30.0, bend_deg=40.0)
        image = tsjax.render(tsjax.Microscope(crystal, stage_deg=30.0), shape=(8, 32))

    Every column of that image is the plate of its own azimuth (the tests check it), it
    renders in conoscopy too (the point under the conoscope), and it is differentiable in
    ``thickness_um`` and ``bend_deg``.
    """

    def local(self, x_um, y_um, wavelength_nm) -> Local:
        """The `Local` description at the points ``(x_um, y_um)`` (µm, arrays (R,)) for
        rays of ``wavelength_nm`` (nm, (R,))."""
        raise NotImplementedError

    def materials(self) -> tuple[UniaxialMaterial, ...]:
        """The materials the specimen is made of."""
        raise NotImplementedError

    @property
    def biaxial(self) -> bool:
        """Whether any of its materials is a `BiaxialMaterial` (static: the specimen is
        then rendered with the biaxial physics)."""
        return any(isinstance(m, BiaxialMaterial) for m in self.materials())


def _check_orientation(specimen, what: str) -> None:
    """A single crystal's ``orientation``: a rotation for a biaxial material (or None, the
    identity), and None for a uniaxial one, which ``tilt_deg``/``azimuth_deg`` orient."""
    if specimen.biaxial:
        if specimen.orientation is not None:
            check_rotation("orientation", specimen.orientation)
    elif specimen.orientation is not None:
        raise ValueError(f"orientation is for a BiaxialMaterial; orient a uniaxial {what} by "
                         "tilt_deg and azimuth_deg")


def _orientation_or_identity(orientation, dtype):
    return jnp.eye(3, dtype=dtype) if orientation is None else orientation.astype(dtype)


def _axis(tilt_deg, azimuth_deg, stage_deg):
    return optic_axis(jnp.deg2rad(tilt_deg), jnp.deg2rad(azimuth_deg + stage_deg))


def _cell_index(coordinate_um, extent_um, n):
    """Index of the cell of an n-cell grid over [0, extent) holding the coordinate (the
    edges of the field clamp to the border cells)."""
    i = jnp.floor(coordinate_um * (n / extent_um)).astype(jnp.int32)
    return jnp.clip(i, 0, n - 1)


class Plate(Specimen):
    """A plane-parallel section of a uniaxial or biaxial crystal, faces at z = 0 and z = d.

    Arguments:
        material: a `UniaxialMaterial` (e.g. ``tsjax.mineral("quartz")``) or a
            `BiaxialMaterial`.
        thickness_um: d in µm (>= 0).
        tilt_deg: angle t of the optic axis from the plate normal, degrees (uniaxial).
        azimuth_deg: azimuth a of the optic axis from +x towards +y, degrees (uniaxial).
        orientation: biaxial only: a 3 × 3 rotation R whose columns are the indicatrix X,
            Y and Z axes (the α, β and γ vibration directions) in the specimen frame: x
            right, y up, z the plate normal towards the observer (the frame of
            ``tilt_deg`` and ``azimuth_deg``). Default the identity: X along x, Y along
            y, Z normal to the plate. It must be finite, orthonormal (to 1e-5) and
            right-handed (det +1). The stage turns it about z: ``Rz(stage) · R``.

    A uniaxial plate is oriented by ``tilt_deg`` and ``azimuth_deg`` and takes no
    ``orientation``; a biaxial plate is oriented by ``orientation`` alone and leaves
    ``tilt_deg`` and ``azimuth_deg`` at 0 (either mix raises). A uniaxial crystal may
    also be given as a `BiaxialMaterial` with n_α = n_β (optic axis Z) or n_β = n_γ
    (optic axis X): it gives the same results through the biaxial physics, more slowly.
    """

    material: UniaxialMaterial | BiaxialMaterial
    thickness_um: jax.Array = eqx.field(converter=as_float_array)
    tilt_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    azimuth_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    orientation: jax.Array | None = eqx.field(converter=_as_rotation, default=None)

    def __check_init__(self):
        _check_crystal(self, biaxial=True)
        _check_orientation(self, "plate")
        if self.biaxial:
            for name in ("tilt_deg", "azimuth_deg"):
                v = getattr(self, name)
                if not isinstance(v, jax.core.Tracer) and np.any(np.asarray(v) != 0):
                    raise ValueError(f"{name}: a biaxial plate is oriented by orientation "
                                     f"(a 3 × 3 rotation), not by {name}; got {v}")

    def axis(self, stage_deg=0.0):
        """The optic axis (..., 3) with the stage turned by ``stage_deg`` (degrees);
        uniaxial plates only (a biaxial one has two: see `rotation`)."""
        if self.biaxial:
            raise ValueError("axis: a biaxial plate has two optic axes; use rotation()")
        return _axis(self.tilt_deg, self.azimuth_deg, stage_deg)

    def rotation(self, stage_deg=0.0):
        """The indicatrix axes as the columns of a (3, 3) rotation with the stage turned
        by ``stage_deg`` (degrees); biaxial plates only."""
        if not self.biaxial:
            raise ValueError("rotation: a uniaxial plate is oriented by its axis(); "
                             "rotation() is for biaxial plates")
        return stage_turned(self._orientation(), stage_deg)

    def _orientation(self):
        if self.orientation is None:
            return jnp.eye(3, dtype=jnp.result_type(self.thickness_um))
        return self.orientation

    def local(self, x_um, y_um, wavelength_nm):
        del x_um, y_um
        if self.biaxial:
            r = _orientation_or_identity(self.orientation, jnp.result_type(wavelength_nm))
            return BiaxialLocal(*self.material.indices(wavelength_nm), r, self.thickness_um,
                                _absorption(self.material, wavelength_nm))
        return Local(self.material.n_o(wavelength_nm), self.material.n_e(wavelength_nm),
                     self.tilt_deg, self.azimuth_deg, self.thickness_um,
                     _gyration(self.material, wavelength_nm),
                     _absorption(self.material, wavelength_nm))

    def materials(self):
        return (self.material,)


class Wedge(Specimen):
    """A wedge-shaped section: thickness ``d(x) = thickness_um + x · tan(angle_deg)``,
    growing along +x from ``thickness_um`` at the left edge of the field of view.

    Arguments:
        material: a `UniaxialMaterial` or a `BiaxialMaterial`.
        angle_deg: the wedge angle α in degrees, 0 <= α < 90.
        thickness_um: thickness at x = 0 in µm (>= 0).
        tilt_deg, azimuth_deg: the optic axis of a uniaxial wedge (default: in the
            section, along x).
        orientation: a biaxial wedge's indicatrix axes X, Y, Z as the columns of a 3 × 3
            rotation, as `Plate` takes it (default the identity: X along x, Y along y).

    Under crossed polars its dark fringes lie where ``δ d = mλ``, δ the birefringence of
    the section (``|n_e(t) − n_o|``, or for a biaxial wedge the difference of the two
    indices of the indicatrix section normal to z), spaced ``λ / (δ tan α)`` apart. The
    wedge ends at its thin edge: where the formula gives d < 0 (points left of it, e.g.
    field corners with the stage turned) there is no crystal, d = 0.
    """

    material: UniaxialMaterial | BiaxialMaterial
    angle_deg: jax.Array = eqx.field(converter=as_float_array)
    thickness_um: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    tilt_deg: jax.Array = eqx.field(converter=as_float_array, default=90.0)
    azimuth_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    orientation: jax.Array | None = eqx.field(converter=_as_rotation, default=None)

    def __check_init__(self):
        _check_crystal(self, biaxial=True)
        check_finite("angle_deg", self.angle_deg, minimum=0.0)
        if not isinstance(self.angle_deg, jax.core.Tracer) and self.angle_deg >= 90:
            raise ValueError(f"angle_deg must be below 90, got {self.angle_deg}")
        _check_orientation(self, "wedge")

    def local(self, x_um, y_um, wavelength_nm):
        del y_um
        d = self.thickness_um + x_um * jnp.tan(jnp.deg2rad(self.angle_deg))
        # beyond the thin edge (x < −thickness/tan α: field corners with the stage turned)
        # there is no crystal, not a negative thickness
        d = jnp.maximum(d, 0.0)
        if self.biaxial:
            r = _orientation_or_identity(self.orientation, jnp.result_type(wavelength_nm))
            return BiaxialLocal(*self.material.indices(wavelength_nm), r, d,
                                _absorption(self.material, wavelength_nm))
        return Local(self.material.n_o(wavelength_nm), self.material.n_e(wavelength_nm),
                     self.tilt_deg, self.azimuth_deg, d, _gyration(self.material, wavelength_nm),
                     _absorption(self.material, wavelength_nm))

    def materials(self):
        return (self.material,)


class GrainSection(Specimen):
    """A polycrystalline section: a label image of grains over the field of view, each grain
    with its own material and orientation, and a thickness (uniform or a map).

    Arguments:
        labels: (h, w) integer grain index of each cell of a grid over the field of view
            (row 0 at the top, +y up), independent of the rendered image's resolution.
        width_um: the width of that grid in µm (its height follows from its aspect).
        tilt_deg, azimuth_deg: (G,) optic axis of each grain, degrees (the uniaxial
            grains'; ignored for biaxial ones).
        grain_materials: a tuple of `UniaxialMaterial`s and `BiaxialMaterial`s (one
            mineral, or several: a rock of mixed phases).
        material_index: (G,) which of them each grain is made of (needed for several).
        thickness_um: a scalar, or an (h, w) map over the same grid, in µm.
        orientation: (G, 3, 3), where any material is biaxial: each grain's indicatrix
            axes X, Y, Z as the columns of a rotation, as `Plate`'s ``orientation`` (the
            biaxial grains'; ignored for uniaxial ones). Each must be finite,
            orthonormal (to 1e-5) and right-handed.

    Points beyond the grid (the corners of a field turned by the stage) take the nearest
    border cell.

    A section with a biaxial material is rendered with the biaxial physics throughout:
    its uniaxial grains enter as biaxial crystals with two equal indices (n_α = n_β = n_o
    and Z along c where n_e > n_o, n_β = n_γ = n_o and X along c where n_e < n_o, at each
    wavelength), which gives the uniaxial results (the tests check it), more slowly. A
    section of uniaxial grains only keeps the uniaxial physics and its speed.
    """

    labels: jax.Array
    width_um: jax.Array = eqx.field(converter=as_float_array)
    tilt_deg: jax.Array = eqx.field(converter=as_float_array)
    azimuth_deg: jax.Array = eqx.field(converter=as_float_array)
    grain_materials: tuple = eqx.field(default=())
    material_index: jax.Array | None = None
    thickness_um: jax.Array = eqx.field(converter=as_float_array, default=30.0)
    orientation: jax.Array | None = eqx.field(converter=_as_rotation, default=None)

    def __check_init__(self):
        labels = self.labels
        if not isinstance(labels, jax.Array) or labels.ndim != 2 or not jnp.issubdtype(
            labels.dtype, jnp.integer
        ):
            raise ValueError("labels must be a 2-D integer array of grain indices")
        g = self.tilt_deg.shape
        if self.tilt_deg.ndim != 1 or self.azimuth_deg.shape != g:
            raise ValueError("tilt_deg and azimuth_deg must be 1-D arrays, one per grain")
        if not self.grain_materials or not all(
            isinstance(m, (UniaxialMaterial, BiaxialMaterial)) for m in self.grain_materials
        ):
            raise ValueError("grain_materials must be a non-empty tuple of UniaxialMaterial "
                             "and BiaxialMaterial")
        if len(self.grain_materials) > 1 and (
            self.material_index is None or self.material_index.shape != g
        ):
            raise ValueError("material_index must give one of grain_materials per grain")
        if self.biaxial and any(getattr(m, "optically_active", False)
                                for m in self.grain_materials):
            raise ValueError("grain_materials: optical activity is modelled for uniaxial "
                             "crystals, and a section that mixes them with biaxial grains "
                             "renders every grain by the biaxial physics; give its "
                             "uniaxial materials without rotatory_power")
        if (any(getattr(m, "optically_active", False) for m in self.grain_materials)
                and any(m.absorbing for m in self.grain_materials)):
            raise ValueError("grain_materials: a section that mixes optically active grains "
                             "with absorbing ones is not modelled (the active physics has no "
                             "absorption); give the active ones without rotatory_power or "
                             "the absorbing ones without kappa")
        if self.biaxial:
            r = self.orientation
            if r is None or r.shape != g + (3, 3):
                raise ValueError(
                    f"orientation must be a ({g[0]}, 3, 3) array of rotations (one per grain) "
                    "where grain_materials holds a BiaxialMaterial, got "
                    f"{None if r is None else r.shape}")
            if not isinstance(r, jax.core.Tracer):
                _check_rotations("orientation", r)
        elif self.orientation is not None:
            raise ValueError("orientation is for sections with a BiaxialMaterial; orient "
                             "uniaxial grains by tilt_deg and azimuth_deg")
        if self.thickness_um.ndim not in (0, 2) or (
            self.thickness_um.ndim == 2 and self.thickness_um.shape != labels.shape
        ):
            raise ValueError("thickness_um must be a scalar or a map of the labels' shape")
        check_finite("width_um", self.width_um, minimum=1e-9)
        check_finite("tilt_deg", self.tilt_deg)
        check_finite("azimuth_deg", self.azimuth_deg)
        check_finite("thickness_um", self.thickness_um, minimum=0.0)
        if not isinstance(labels, jax.core.Tracer):
            lo, hi = int(labels.min()), int(labels.max())
            if lo < 0 or hi >= g[0]:
                raise ValueError(f"labels must index the {g[0]} grains, got {lo}..{hi}")

    def local(self, x_um, y_um, wavelength_nm):
        h, w = self.labels.shape
        height = self.width_um * (h / w)
        col = _cell_index(x_um, self.width_um, w)
        row = _cell_index(height - y_um, height, h)
        grain = self.labels[row, col]
        d = self.thickness_um if self.thickness_um.ndim == 0 else self.thickness_um[row, col]
        which = None if len(self.grain_materials) == 1 else self.material_index[grain]

        def pick(values):  # one value per material → the ray's grain's
            return values[0] if which is None else jnp.choose(which, values, mode="clip")

        def uniaxial_indices(m):  # a biaxial material's n_β stands in (unused there)
            if isinstance(m, BiaxialMaterial):
                n_b = m.n_beta(wavelength_nm)
                return n_b, n_b
            return m.n_o(wavelength_nm), m.n_e(wavelength_nm)

        n_o, n_e = (pick(list(v)) for v in zip(
            *(uniaxial_indices(m) for m in self.grain_materials), strict=True))
        if not self.biaxial:
            gyration = None
            if any(m.optically_active for m in self.grain_materials):
                g = [m.gyration(wavelength_nm) for m in self.grain_materials]
                gyration = tuple(pick([jnp.broadcast_to(v[k], jnp.shape(n_o)) for v in g])
                                 for k in range(2))
            absorption = None
            if any(m.absorbing for m in self.grain_materials):
                k = [m.kappas(wavelength_nm) for m in self.grain_materials]
                absorption = tuple(pick([jnp.broadcast_to(v[i], jnp.shape(n_o)) for v in k])
                                   for i in range(2))
            return Local(n_o, n_e, self.tilt_deg[grain], self.azimuth_deg[grain], d, gyration,
                         absorption)
        # the uniaxial grains as biaxial crystals with two equal indices
        dtype = jnp.result_type(wavelength_nm)
        t = jnp.deg2rad(self.tilt_deg[grain]).astype(dtype)
        a = jnp.deg2rad(self.azimuth_deg[grain]).astype(dtype)
        ct, st, ca, sa = jnp.cos(t), jnp.sin(t), jnp.cos(a), jnp.sin(a)
        c = jnp.stack([st * ca, st * sa, ct], -1)
        e_t = jnp.stack([ct * ca, ct * sa, -st], -1)
        e_a = jnp.stack([-sa, ca, jnp.zeros_like(sa)], -1)
        positive = (n_e >= n_o)[..., None, None]
        r_uni = jnp.where(positive, jnp.stack([e_t, e_a, c], -1), jnp.stack([c, e_t, e_a], -1))
        kinds = jnp.asarray([isinstance(m, BiaxialMaterial) for m in self.grain_materials])
        is_biaxial = kinds[0] if which is None else kinds[which]
        r = jnp.where(jnp.asarray(is_biaxial)[..., None, None],
                      self.orientation.astype(dtype)[grain], r_uni)
        uni = (jnp.minimum(n_o, n_e), n_o, jnp.maximum(n_o, n_e))
        # a uniaxial material's entry is the ray's own (already picked above)
        per = [m.indices(wavelength_nm) if isinstance(m, BiaxialMaterial) else uni
               for m in self.grain_materials]
        indices = [pick([jnp.broadcast_to(p[k], jnp.shape(grain)) for p in per])
                   for k in range(3)]
        absorption = None
        if any(m.absorbing for m in self.grain_materials):
            per_k = []  # a uniaxial grain's κ_o on its two equal axes, κ_e on c
            for m in self.grain_materials:
                if isinstance(m, BiaxialMaterial):
                    per_k.append(m.kappas(wavelength_nm))
                else:
                    k_o, k_e = (jnp.broadcast_to(v, jnp.shape(grain))
                                for v in m.kappas(wavelength_nm))
                    pos = n_e >= n_o  # the ray's own grain's sign (as r_uni above)
                    per_k.append((jnp.where(pos, k_o, k_e), k_o, jnp.where(pos, k_e, k_o)))
            absorption = tuple(pick([jnp.broadcast_to(p[k], jnp.shape(grain)) for p in per_k])
                               for k in range(3))
        return BiaxialLocal(*indices, r, d, absorption)

    def materials(self):
        return tuple(self.grain_materials)


def _random_rotations(key, n):
    """``n`` rotations uniform over SO(3) (normalised Gaussian quaternions), (n, 3, 3)."""
    q = jax.random.normal(key, (n, 4))
    w, x, y, z = jnp.moveaxis(q / jnp.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return jnp.stack([jnp.stack(row, -1) for row in rows], -2)


def voronoi_section(material, n_grains, width_um, key, labels_shape=(256, 256),
                    thickness_um=30.0, c_axes="random", orientation=None, fractions=None):
    """A Voronoi grain section: of one mineral (a quartzite, a marble, a dunite) or of
    several (a granite's quartz and feldspars, a gabbro).

    Arguments:
        material: the `UniaxialMaterial` or `BiaxialMaterial` of every grain, or a
            sequence of them (a rock of mixed phases; each grain is one of them, drawn
            at random with ``fractions``).
        n_grains: the number of grains.
        width_um: the width of the section's field in µm.
        key: a JAX PRNG key (grain centres, phases and random orientations).
        labels_shape: (h, w) of the label grid.
        thickness_um: the section's thickness.
        c_axes: the uniaxial grains' optic axes: ``"random"`` (uniform on the sphere) or
            ``(tilt_deg, azimuth_deg)`` arrays of length n_grains (a prescribed fabric).
        orientation: the biaxial grains' indicatrix axes, (n_grains, 3, 3) rotations as
            `GrainSection` takes them; default uniformly random rotations.
        fractions: for several materials, the probability of each (default equal).
    """
    if int(n_grains) != n_grains or n_grains < 1:
        raise ValueError(f"n_grains must be a positive integer, got {n_grains}")
    n_grains = int(n_grains)
    materials = (tuple(material) if isinstance(material, (list, tuple)) else (material,))
    if not materials:
        raise ValueError("material must be a material or a non-empty sequence of them")
    h, w = (int(v) for v in labels_shape)
    k_seeds, k_axes = jax.random.split(key)
    seeds = np.asarray(jax.random.uniform(k_seeds, (n_grains, 2)))
    yy, xx = np.mgrid[0:h, 0:w]
    pts = np.stack([(xx + 0.5) / w, (yy + 0.5) / h * (h / w)], -1).reshape(-1, 1, 2)
    centres = seeds * np.array([1.0, h / w])
    labels = np.argmin(((pts - centres[None]) ** 2).sum(-1), axis=-1).reshape(h, w)
    if isinstance(c_axes, str):
        if c_axes != "random":
            raise ValueError(f"c_axes must be 'random' or (tilt_deg, azimuth_deg), got {c_axes}")
        u = jax.random.uniform(k_axes, (n_grains, 2))
        tilt = jnp.rad2deg(jnp.arccos(1 - 2 * u[:, 0]))
        azimuth = 360.0 * u[:, 1] - 180.0
    else:
        tilt, azimuth = (as_float_array(v) for v in c_axes)
        if tilt.shape != (n_grains,) or azimuth.shape != (n_grains,):
            raise ValueError("c_axes must give one (tilt_deg, azimuth_deg) per grain")
    index = None
    if len(materials) > 1:
        p = np.full(len(materials), 1.0 / len(materials)) if fractions is None else (
            np.asarray(fractions, float))
        if p.shape != (len(materials),) or not np.all(np.isfinite(p)) or np.any(p < 0) or (
                p.sum() <= 0):
            raise ValueError(f"fractions must be {len(materials)} non-negative numbers, one "
                             f"per material, got {fractions!r}")
        index = jax.random.choice(jax.random.fold_in(key, 1), len(materials), (n_grains,),
                                  p=jnp.asarray(p / p.sum()))
    elif fractions is not None:
        raise ValueError("fractions is for several materials; got one material")
    if any(isinstance(m, BiaxialMaterial) for m in materials):
        if orientation is None:
            orientation = _random_rotations(jax.random.fold_in(key, 2), n_grains)
    elif orientation is not None:
        raise ValueError("orientation is for biaxial materials; orient uniaxial grains by "
                         "c_axes")
    return GrainSection(jnp.asarray(labels, jnp.int32), width_um, tilt, azimuth, materials,
                        index, thickness_um, orientation)
