"""A plate's extinction between crossed polars, at normal incidence: the vibration
directions of the two waves that travel along the plate normal, which of them is slow,
the retardation, and the extinction angle to a trace in the section (a cleavage, an
elongation, a twin plane) — the petrographer's parallel, symmetrical or inclined
extinction, for uniaxial and biaxial crystals alike.

The directions are in the specimen frame at stage 0 (degrees from +x towards +y, in
[0°, 180°)). Turning the stage counter-clockwise by θ brings a direction ψ to ψ + θ: the
plate is dark where one of them lies along the polariser (stage angles θ = P − ψ mod 90°)
and brightest halfway between.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._checks import check_finite
from ..materials._material import BiaxialMaterial
from ..optics._biaxial import section_indices
from ._specimen import Plate, _orientation_or_identity

__all__ = ["Extinction", "extinction"]


def _direction(deg):
    return jnp.mod(deg, 180.0)


def _angle_between_lines(a_deg, b_deg):
    """The angle (degrees, 0–90) between two lines at azimuths a and b."""
    d = jnp.mod(a_deg - b_deg, 180.0)
    return jnp.minimum(d, 180.0 - d)


class Extinction(NamedTuple):
    """The two vibration directions of a plate at normal incidence (`tsjax.extinction`).

    Attributes:
        fast_deg: the fast wave's vibration direction, degrees from +x towards +y, in
            [0, 180).
        slow_deg: the slow wave's, ``fast_deg + 90`` mod 180.
        retardation_nm: ``1e3 · d · (n_slow − n_fast)`` at the wavelength asked (≥ 0; 0
            in a section normal to an optic axis, which stays dark at every angle and
            whose directions are then arbitrary).
    """

    fast_deg: jax.Array
    slow_deg: jax.Array
    retardation_nm: jax.Array

    def angle_to(self, trace_deg):
        """The extinction angle: degrees (0–45) from a trace at azimuth ``trace_deg``
        (degrees from +x towards +y, in the section) to the nearer vibration direction;
        0 is parallel (or, for a trace at 45° to both, symmetrical) extinction."""
        return jnp.minimum(_angle_between_lines(self.slow_deg, trace_deg),
                           _angle_between_lines(self.fast_deg, trace_deg))

    def length_slow(self, trace_deg):
        """True where the slow direction is the nearer one to the trace (an elongated
        grain "length-slow"), False where the fast one is ("length-fast")."""
        return (_angle_between_lines(self.slow_deg, trace_deg)
                <= _angle_between_lines(self.fast_deg, trace_deg))


def extinction(plate: Plate, wavelength_nm=550.0) -> Extinction:
    """The vibration directions and the retardation of ``plate`` at normal incidence, at
    ``wavelength_nm`` (nm), in closed form.

    Uniaxial: the extraordinary wave vibrates along the optic axis' projection
    (``azimuth_deg``), and is the slow one in a positive crystal (n_e > n_o). Biaxial: the
    principal directions of the indicatrix section normal to the plate normal
    (`tsjax.optics._biaxial.section_indices`). A pure function of arrays (jit, vmap,
    grad).

    Raises:
        ValueError: ``plate`` not a `tsjax.Plate` (a grain section's grains are plates:
            ``Plate(material, d, tilt, azimuth)`` of each), or ``wavelength_nm`` not
            finite and positive (concrete values), naming the argument.
    """
    if not isinstance(plate, Plate):
        raise ValueError(f"plate must be a tsjax.Plate, got {type(plate).__name__}")
    check_finite("wavelength_nm", wavelength_nm, minimum=1e-9)
    material = plate.material
    lam = jnp.asarray(wavelength_nm, jnp.result_type(float))
    d = plate.thickness_um
    if isinstance(material, BiaxialMaterial):
        n_a, n_b, n_g = material.indices(lam)
        r = _orientation_or_identity(plate.orientation, jnp.result_type(n_a))
        _, dn, psi = section_indices(n_a, n_b, n_g, r)
        fast = _direction(jnp.rad2deg(psi))
        return Extinction(fast, _direction(fast + 90.0), 1e3 * d * dn)
    n_o, n_e = material.n_o(lam), material.n_e(lam)
    t = jnp.deg2rad(plate.tilt_deg)
    n_t = n_o * n_e / jnp.sqrt((n_e * jnp.cos(t)) ** 2 + (n_o * jnp.sin(t)) ** 2)
    e_dir = _direction(plate.azimuth_deg)
    o_dir = _direction(plate.azimuth_deg + 90.0)
    positive = n_e > n_o
    return Extinction(jnp.where(positive, o_dir, e_dir), jnp.where(positive, e_dir, o_dir),
                      1e3 * d * jnp.abs(n_t - n_o))
