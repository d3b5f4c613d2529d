"""Accessory plates: retarders slid into the tube between the objective and the analyser.

An accessory acts on the field in the pupil (in conoscopy each pupil point is one wave
direction through the specimen), as an ideal linear retarder at normal incidence: its
slow and fast vibration directions split each of the specimen's descendants in two, and
the slow one lags by ``Γ_acc(λ)``. The descendants of one emitted ray — now four — add
coherently after the analyser, so addition and subtraction of retardations, and the
optic sign in conoscopy, come out of the same interference sum as everything else.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from ._checks import as_float_array, check_finite
from ._jones import Paths
from ._material import UniaxialMaterial

__all__ = ["Accessory", "RetarderPlate", "ACCESSORIES", "as_accessory", "through_accessory"]

_REFERENCE_NM = 550.0


class Accessory(eqx.Module):
    """Abstract accessory: a slow direction and a retardation Γ(λ) in nm."""

    def slow_axis_rad(self):
        raise NotImplementedError

    def retardation_nm(self, wavelength_nm):
        raise NotImplementedError


class RetarderPlate(Accessory):
    """A plate of fixed retardation (the first-order red plate, the quarter-wave plate).

    Arguments:
        retardation_nm: Γ at 550 nm, in nm (> 0).
        slow_axis_deg: the slow vibration direction, degrees from +x towards +y
            (default +45°: NE–SW in the image, the usual insertion).
        dispersion: None (Γ the same at every wavelength) or a `UniaxialMaterial` whose
            Δn(λ)/Δn(550 nm) scales Γ (e.g. quartz for a quartz plate).
        name: a label.
    """

    retardation_550_nm: jax.Array = eqx.field(converter=as_float_array)
    slow_axis_deg: jax.Array = eqx.field(converter=as_float_array, default=45.0)
    dispersion: UniaxialMaterial | None = None
    name: str = eqx.field(default="retarder", static=True)

    def __check_init__(self):
        check_finite("retardation_nm", self.retardation_550_nm, minimum=0.0)
        check_finite("slow_axis_deg", self.slow_axis_deg)
        if self.dispersion is not None and not isinstance(self.dispersion, UniaxialMaterial):
            raise ValueError("dispersion must be None or a UniaxialMaterial")

    def slow_axis_rad(self):
        return jnp.deg2rad(self.slow_axis_deg)

    def retardation_nm(self, wavelength_nm):
        if self.dispersion is None:
            return self.retardation_550_nm + 0 * wavelength_nm
        ratio = self.dispersion.birefringence(wavelength_nm) / self.dispersion.birefringence(
            _REFERENCE_NM
        )
        return self.retardation_550_nm * ratio


# Gypsum and muscovite are biaxial; as accessories only the retardation between the two
# vibration directions of the plate matters. Their dispersion is not in the data module,
# so these presets are dispersion-free (a known simplification, stated in the README).
ACCESSORIES = {
    "gypsum": RetarderPlate(550.0, 45.0, None, "gypsum (first-order red, 550 nm)"),
    "mica": RetarderPlate(147.0, 45.0, None, "mica (quarter wave, 147 nm)"),
}


def as_accessory(accessory):
    """None, a preset name (``"gypsum"``, ``"mica"``) or an `Accessory`."""
    if accessory is None or isinstance(accessory, Accessory):
        return accessory
    if isinstance(accessory, str) and accessory in ACCESSORIES:
        return ACCESSORIES[accessory]
    raise ValueError(
        f"accessory must be None, one of {sorted(ACCESSORIES)} or an Accessory, "
        f"got {accessory!r}"
    )


def through_accessory(vectors, phase, reference_phase, analyzer_rad, wavelength_nm,
                      accessory):
    """The descendants after an optional accessory and the analyser.

    Arguments:
        vectors: per specimen path, its field in the pupil as a pair ``(w_x, w_y)``.
        phase: (..., M) the paths' phases in cycles, relative to path 0.
        reference_phase: (...,) path 0's absolute phase in cycles.
        analyzer_rad: the analyser's transmission axis.
        accessory: None or an `Accessory`.
    """
    ca, sa = jnp.cos(analyzer_rad), jnp.sin(analyzer_rad)
    if accessory is None:
        amp = [ca * w[0] + sa * w[1] for w in vectors]
        return Paths(jnp.stack(amp, axis=-1), phase, reference_phase)
    t = accessory.slow_axis_rad()
    us, uf = (jnp.cos(t), jnp.sin(t)), (-jnp.sin(t), jnp.cos(t))
    lag = accessory.retardation_nm(wavelength_nm) / wavelength_nm  # cycles, slow behind fast
    amp, ph = [], []
    for q, u in ((0, uf), (1, us)):
        a_u = ca * u[0] + sa * u[1]
        for m, w in enumerate(vectors):
            amp.append(a_u * (u[0] * w[0] + u[1] * w[1]))
            ph.append(phase[..., m] + (lag if q == 1 else 0))
    return Paths(jnp.stack(amp, axis=-1), jnp.stack(ph, axis=-1), reference_phase)
