"""The forward model of one grain at several stage angles: the crystal (known, or a
generic one of the retardation), the plate, the lamp, the mean colours of each image
through tsjax, the weak priors, and the reported values."""


from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

import tsjax

from ..core._common import _Tabulated
from ..core._engine import Prediction

_REFERENCE_NM = 550.0
_NOMINAL_UM = 30.0      # the generic crystal's thickness when the material is unknown
_GENERIC_N = 1.55       # and its ordinary index (only the retardation matters)
_PRIOR_WEIGHT = 1e-3    # a dispersion factor's prior: 1 ± 1 weighs as a 1e-3 residual
_C2_NM_MIRED = 14.388   # Planck's second radiation constant, nm per mired (1e6/K)
# the plain values that weak priors pull poorly determined values to (a dispersion as
# quartz's; a camera with no look: gains after the tone curve do its white balance), and
# the spread each prior allows (a value that far off weighs as a 1e-3 residual)
_PLAIN = {"dispersion": (1.0, 1.0), "plate_dispersion": (1.0, 1.0),
          "log_gain_r": (0.0, 1.0), "log_gain_g": (0.0, 1.0), "log_gain_b": (0.0, 1.0),
          "tone": (0.0, 0.5), "saturation": (1.0, 0.5), "lamp_mired": (0.0, 300.0),
          "lamp_led": (0.5, 1.0),
          "stray_light": (0.0, 0.02)}


def _quartz_relative_dispersion(lam):
    q = tsjax.mineral("quartz")
    return np.asarray(q.birefringence(lam)) / float(q.birefringence(_REFERENCE_NM))


def _plate_material(k, data):
    """A stand-in material whose Δn(λ)/Δn(550) is ``1 + k (D(λ) − 1)``: quartz's relative
    dispersion D scaled by the fitted ``k`` (k = 1: quartz; 0: none)."""
    base = data["plate_dispersion"]  # (L',) D at the table's wavelengths
    tab = data["table_nm"]
    n_e = 1.5 + 0.01 * (1.0 + k * (base - 1.0))
    return tsjax.UniaxialMaterial(n_o=_Tabulated(tab, jnp.full_like(tab, 1.5)),
                                  n_e=_Tabulated(tab, n_e))


def _crystal(values, data):
    """(material, thickness, tilt, azimuth) of the grain at stage 0."""
    if data["mode"] == "generic":  # retardation, slow direction and a dispersion only
        dn = values["retardation_nm"] / (1e3 * _NOMINAL_UM)
        relative = 1.0 + values["dispersion"] * (data["plate_dispersion"] - 1.0)
        tab = data["table_nm"]
        material = tsjax.UniaxialMaterial(
            n_o=_Tabulated(tab, jnp.full_like(tab, _GENERIC_N)),
            n_e=_Tabulated(tab, _GENERIC_N + dn * relative))
        return material, _NOMINAL_UM, 90.0, values["slow_axis_deg"]
    material = data["material"]
    if data["mode"] == "thickness":  # material known: the axis in the section
        dn = material.birefringence(_REFERENCE_NM)
        d = values["retardation_nm"] / (1e3 * jnp.abs(dn))
        az = values["slow_axis_deg"] + jnp.where(dn > 0, 0.0, 90.0)
        return material, d, 90.0, az
    return material, data["thickness_um"], values["tilt_deg"], values["azimuth_deg"]


def _lamp(values, data):
    """The colour weights (L, 3) and the open white (3,) under the lamp: the given
    illuminant tilted as a black body's spectrum is by a shift of its colour temperature
    of ``lamp_mired`` (Wien: exp(−c₂ Δ(1/T) / λ), normalised at 560 nm), after a fraction
    ``lamp_led`` of it is replaced by a white LED's (``led_weights``) of the same luminance: a
    halogen lamp, daylight and white LEDs are all near this family."""
    w = data["rgb_weights"]
    if "lamp_mired" not in values:
        return w, data["white"]
    w = w + values["lamp_led"] * (data["led_weights"] - w)
    f = jnp.exp(-_C2_NM_MIRED * values["lamp_mired"] * (1.0 / data["lam"] - 1.0 / 560.0))
    w = w * f[:, None]
    return w, w.sum(axis=0) / 2


def _model(values, data):
    material, d, tilt, az = _crystal(values, data)
    weights, white = _lamp(values, data)
    k = values.get("plate_dispersion", 1.0)
    plate_material = _plate_material(k, data)
    gamma_acc = values.get("plate_retardation_nm", 550.0)

    def one(stage, has_plate):
        acc = tsjax.RetarderPlate(gamma_acc * has_plate, data["plate_slow_deg"],
                                  plate_material)
        scope = tsjax.Microscope(
            tsjax.Plate(material, d, tilt, az), polarizer_deg=data["polarizer_deg"],
            analyzer_deg=data["analyzer_deg"], stage_deg=stage, n_in=data["n_in"],
            n_out=data["n_out"], accessory=acc, mounting=data["mounting"],
        )
        return tsjax.wave_transmittance(scope, data["lam"]) @ weights

    rgb = jax.vmap(one)(data["stage_deg"], data["has_plate"])
    if "stray_light" in values:  # unpolarised light reaching the camera (not crossed)
        rgb = rgb + values["stray_light"] * white[None, :]
    # weak priors keep values that the colours barely see near their plain ones
    # (``prior_weight``: 1e-3, or the residual's own scale for the rich camera's last pass)
    prior = [data["prior_weight"] * (values[k] - v0) / scale
             for k, (v0, scale) in _PLAIN.items() if k in values]
    return Prediction(rgb, prior=jnp.stack(prior) if prior else None)


def _derive(values, data):
    material, d, tilt, az = _crystal(values, data)
    lam = jnp.asarray(_REFERENCE_NM)
    out = {}
    if data["mode"] == "axis":
        n_o, n_e = material.n_o(lam), material.n_e(lam)
        t = jnp.deg2rad(tilt)
        n_t = n_o * n_e / jnp.sqrt((n_e * jnp.cos(t)) ** 2 + (n_o * jnp.sin(t)) ** 2)
        gamma = 1e3 * d * jnp.abs(n_t - n_o)
        tilt_r = jnp.mod(tilt, 180.0)
        tilt_r = jnp.where(tilt_r > 90.0, 180.0 - tilt_r, tilt_r)
        out.update(tilt_deg=tilt_r, azimuth_deg=jnp.mod(az, 180.0))
        slow = az + jnp.where(n_e > n_o, 0.0, 90.0)
    else:
        gamma = values["retardation_nm"]
        slow = values["slow_axis_deg"]
        if data["sign_known"]:
            out["azimuth_deg"] = jnp.mod(slow + jnp.where(data["sign"] > 0, 0.0, 90.0), 180.0)
        if data["mode"] == "thickness":
            out["thickness_um"] = d
    out["retardation_nm"] = gamma
    out["slow_axis_deg"] = jnp.mod(slow, 180.0)
    if data["thickness_known"]:
        out["apparent_birefringence"] = gamma / (1e3 * data["thickness_um"])
    for name in ("plate_retardation_nm", "plate_dispersion", "stray_light", "dispersion",
                 "tone", "saturation", "lamp_mired", "lamp_led"):
        if name in values:
            out[name] = values[name]
    return out
