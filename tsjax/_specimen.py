"""What is looked at: sections of a uniaxial crystal."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ._checks import as_float_array, check_finite
from ._material import UniaxialMaterial
from ._uniaxial import optic_axis

__all__ = ["Specimen", "Plate", "Wedge"]


def _check_crystal(specimen) -> None:
    if not isinstance(specimen.material, UniaxialMaterial):
        raise ValueError(
            f"material must be a UniaxialMaterial, got {type(specimen.material).__name__}"
        )
    check_finite("thickness_um", specimen.thickness_um, minimum=0.0)
    check_finite("tilt_deg", specimen.tilt_deg)
    check_finite("azimuth_deg", specimen.azimuth_deg)


class Specimen(eqx.Module):
    """Abstract section of one uniaxial crystal: a material, an optic axis
    ``c = (sin t cos a, sin t sin a, cos t)`` and a thickness that may vary across it."""

    def axis(self, stage_deg=0.0):
        """The optic axis (..., 3) with the stage turned by ``stage_deg`` (degrees)."""
        raise NotImplementedError

    def thickness_at(self, x_um, y_um):
        """Thickness in µm at the specimen point (x_um, y_um); x = 0 at the left edge of the
        field of view, +y up."""
        raise NotImplementedError


def _axis(tilt_deg, azimuth_deg, stage_deg):
    return optic_axis(jnp.deg2rad(tilt_deg), jnp.deg2rad(azimuth_deg + stage_deg))


class Plate(Specimen):
    """A plane-parallel section of a uniaxial crystal, faces at z = 0 and z = d.

    Arguments:
        material: a `UniaxialMaterial` (e.g. ``tsjax.mineral("quartz")``).
        thickness_um: d in µm (>= 0).
        tilt_deg: angle t of the optic axis from the plate normal, degrees.
        azimuth_deg: azimuth a of the optic axis from +x towards +y, degrees.
    """

    material: UniaxialMaterial
    thickness_um: jax.Array = eqx.field(converter=as_float_array)
    tilt_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    azimuth_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)

    def __check_init__(self):
        _check_crystal(self)

    def axis(self, stage_deg=0.0):
        return _axis(self.tilt_deg, self.azimuth_deg, stage_deg)

    def thickness_at(self, x_um, y_um):
        return jnp.broadcast_to(self.thickness_um, jnp.shape(x_um)).astype(jnp.result_type(x_um))


class Wedge(Specimen):
    """A wedge-shaped section: thickness ``d(x) = thickness_um + x · tan(angle_deg)``,
    growing along +x from ``thickness_um`` at the left edge of the field of view.

    Arguments:
        material: a `UniaxialMaterial`.
        angle_deg: the wedge angle α in degrees, 0 <= α < 90.
        thickness_um: thickness at x = 0 in µm (>= 0).
        tilt_deg, azimuth_deg: the optic axis (default: in the section, along x).

    Under crossed polars its dark fringes lie where ``|Δn| d = mλ``, spaced
    ``λ / (|Δn| tan α)`` apart.
    """

    material: UniaxialMaterial
    angle_deg: jax.Array = eqx.field(converter=as_float_array)
    thickness_um: jax.Array = eqx.field(converter=as_float_array, default=0.0)
    tilt_deg: jax.Array = eqx.field(converter=as_float_array, default=90.0)
    azimuth_deg: jax.Array = eqx.field(converter=as_float_array, default=0.0)

    def __check_init__(self):
        _check_crystal(self)
        check_finite("angle_deg", self.angle_deg, minimum=0.0)
        if not isinstance(self.angle_deg, jax.core.Tracer) and self.angle_deg >= 90:
            raise ValueError(f"angle_deg must be below 90, got {self.angle_deg}")

    def axis(self, stage_deg=0.0):
        return _axis(self.tilt_deg, self.azimuth_deg, stage_deg)

    def thickness_at(self, x_um, y_um):
        del y_um
        return self.thickness_um + x_um * jnp.tan(jnp.deg2rad(self.angle_deg))
