"""Accessory plates: retarders slid into the tube between the objective and the analyser.

An accessory acts on the field in the pupil (in conoscopy each pupil point is one wave
direction through the specimen), as an ideal linear retarder at normal incidence: its
slow and fast vibration directions split each of the specimen's descendants in two, and
the slow one lags by ``Γ_acc(λ)``. The descendants of one emitted ray — now four — add
coherently after the analyser, so addition and subtraction of retardations, and the
optic sign in conoscopy, come out of the same interference sum as everything else.

Reference wavelength: an accessory's retardation is quoted at 550 nm
(``retardation_550_nm``, ``QuartzWedge.max_retardation_nm``), as plates are sold and as
the first-order red is defined (the sensitive tint at Γ = 550 nm, the middle of the
eye's sensitivity); a dispersive accessory's Γ(λ) is ``Γ_550 · Δn(λ) / Δn(550 nm)``. The
specimen side is different: minerals' birefringences are tabulated at the sodium D line,
589.3 nm (the data module's constant entries are 589.3 nm values), and `michel_levy` takes
a specimen's Γ = |Δn| d there by default. To put an accessory on the chart pass its
``retardation_550_nm`` with ``reference_nm=550.0`` (``michel_levy(Γ_550,
dispersion=…, reference_nm=550.0)``). Without dispersion the reference is immaterial.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from .._checks import as_float_array, check_finite
from ..materials._catalogue import mineral
from ..materials._material import UniaxialMaterial
from ..optics._jones import Paths

__all__ = ["Accessory", "RetarderPlate", "QuartzWedge", "ACCESSORIES", "as_accessory",
           "through_accessory"]

# where accessories' retardations are quoted (michel_levy's specimen Γ: 589.3 nm by
# default; see the module's docstring)
_REFERENCE_NM = 550.0


def _reference(wavelength_nm):
    """550 nm in the dtype of ``wavelength_nm`` (float32 renders stay float32)."""
    return jnp.asarray(_REFERENCE_NM, jnp.result_type(as_float_array(wavelength_nm)))


class Accessory(eqx.Module):
    """Abstract accessory: a slow direction and a retardation Γ(λ) in nm."""

    def slow_axis_rad(self):
        raise NotImplementedError

    def retardation_nm(self, wavelength_nm):
        raise NotImplementedError


class RetarderPlate(Accessory):
    """A plate of fixed retardation (the first-order red plate, the quarter-wave plate).

    Arguments:
        retardation_550_nm: Γ at 550 nm, in nm (>= 0): accessories are quoted at 550 nm,
            unlike `michel_levy`'s specimen retardations (589.3 nm, the line at which
            minerals' Δn are tabulated; see `tsjax.michel_levy`'s ``reference_nm``).
        slow_axis_deg: the slow vibration direction, degrees from +x towards +y
            (default +45°: NE–SW in the image, the usual insertion).
        dispersion: None (Γ the same at every wavelength) or a `UniaxialMaterial` whose
            Δn(λ)/Δn(550 nm) scales Γ: ``Γ(λ) = retardation_550_nm · Δn(λ)/Δn(550)``
            (e.g. quartz for a quartz plate).
        name: a label.

    Its colour alone between crossed polars, slow direction at 45°, is
    ``michel_levy(retardation_550_nm, dispersion=dispersion, reference_nm=550.0)``.
    """

    retardation_550_nm: jax.Array = eqx.field(converter=as_float_array)
    slow_axis_deg: jax.Array = eqx.field(converter=as_float_array, default=45.0)
    dispersion: UniaxialMaterial | None = None
    name: str = eqx.field(default="retarder", static=True)

    def __check_init__(self):
        check_finite("retardation_550_nm", self.retardation_550_nm, minimum=0.0)
        check_finite("slow_axis_deg", self.slow_axis_deg)
        if self.dispersion is not None and not isinstance(self.dispersion, UniaxialMaterial):
            raise ValueError("dispersion must be None or a UniaxialMaterial")

    def slow_axis_rad(self):
        return jnp.deg2rad(self.slow_axis_deg)

    def retardation_nm(self, wavelength_nm):
        """Γ(λ) in nm at ``wavelength_nm`` (nm): ``retardation_550_nm`` scaled by the
        dispersion's Δn(λ)/Δn(550 nm)."""
        if self.dispersion is None:
            return self.retardation_550_nm + 0 * wavelength_nm
        reference = self.dispersion.birefringence(_reference(wavelength_nm))
        return self.retardation_550_nm * self.dispersion.birefringence(wavelength_nm) / reference


class QuartzWedge(Accessory):
    """The quartz wedge compensator: a long, thin quartz wedge (optic axis in its plane)
    slid into the tube slot, slow direction across it.

    The slot sits near the objective's back focal plane, so the wedge is not imaged in
    orthoscopy: the whole field gets the retardation of the part of the wedge that is in
    the light, which rises as the wedge goes in (the classic demonstration: the colours
    of a section climb or fall through the orders and, in the subtraction position, go
    black where the wedge's retardation equals the specimen's). Its dispersion is
    quartz's own (Ghosh 1999).

    Arguments:
        insertion: how far the wedge is pushed in, 0 (thin end) to 1 (all the way).
        max_retardation_nm: Γ at 550 nm (the accessories' reference wavelength) at full
            insertion (default 2200 nm, four orders); Γ(λ) follows quartz's Δn(λ).
        slow_axis_deg: the slow vibration direction (default +45°, NE–SW).
    """

    insertion: jax.Array = eqx.field(converter=as_float_array, default=0.5)
    max_retardation_nm: jax.Array = eqx.field(converter=as_float_array, default=2200.0)
    slow_axis_deg: jax.Array = eqx.field(converter=as_float_array, default=45.0)
    name: str = eqx.field(default="quartz wedge", static=True)

    def __check_init__(self):
        check_finite("insertion", self.insertion, minimum=0.0)
        if not isinstance(self.insertion, jax.core.Tracer) and float(self.insertion) > 1:
            raise ValueError(f"insertion must be in [0, 1], got {float(self.insertion)}")
        check_finite("max_retardation_nm", self.max_retardation_nm, minimum=0.0)
        check_finite("slow_axis_deg", self.slow_axis_deg)

    def slow_axis_rad(self):
        return jnp.deg2rad(self.slow_axis_deg)

    def thickness_um(self, wavelength_nm=_REFERENCE_NM):
        """The thickness of quartz in the light, in µm (in the dtype of
        ``wavelength_nm``)."""
        birefringence = _quartz().birefringence(_reference(wavelength_nm))
        return self.insertion * self.max_retardation_nm * 1e-3 / birefringence

    def retardation_nm(self, wavelength_nm):
        """Γ(λ) in nm: the quartz in the light times quartz's Δn(λ)."""
        return self.thickness_um(wavelength_nm) * 1e3 * _quartz().birefringence(wavelength_nm)


def _quartz():
    return mineral("quartz")


def _presets():
    # Gypsum (selenite) and muscovite are biaxial; as accessories only the retardation
    # between the plate's two vibration directions matters. The dispersion of their
    # birefringence is not in the data module, so they borrow quartz's relative dispersion
    # Δn(λ)/Δn(550 nm) (all three are weakly and normally dispersive; first-order red
    # plates are often quartz today). Quartz's own is the quartz wedge's.
    quartz = _quartz()
    return {
        "gypsum": RetarderPlate(550.0, 45.0, quartz, "gypsum (first-order red, 550 nm)"),
        "mica": RetarderPlate(147.0, 45.0, quartz, "mica (quarter wave, 147 nm)"),
        "quartz_wedge": QuartzWedge(),
    }


ACCESSORIES = _presets()


def as_accessory(accessory):
    """None, a preset name (``"gypsum"``, ``"mica"``, ``"quartz_wedge"``) or an
    `Accessory`."""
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
