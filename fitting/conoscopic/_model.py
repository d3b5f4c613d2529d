"""The forward model of a conoscopic figure: the photograph's geometry (pupil, stretch,
blur), the scope that tsjax renders at every working cell, the camera-ready colours, the
reported values, and the orders a solution puts at given pixels.

The photograph's geometry: a pixel offset ``(x − cx, cy − y)`` from the microscope's axis
(the pupil's centre) maps to the direction ``K = NA · S⁻¹ · offset / radius``, with
``S = exp([[a, s], [s, −a]])`` a symmetric, unit-determinant stretch (pixel aspect
``e^{2a}``, shear ``s``): a resized or anamorphic photograph's circles are ellipses. (A
rotation of the camera is the polariser's and the azimuth's, which are fitted in the
image's frame.)
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

import tsjax
from tsjax.internal import coherent_intensity

from ..core._engine import Prediction

_REFERENCE_NM = 550.0  # where retardation and birefringence are reported
_EDGE_CELLS = 0.35     # softness of the aperture edge, working cells
_BLUR_TAPS = 4         # half-width of the blur kernel, working cells
_SCALE_PRIOR = 1.5     # no rim in view, thickness unknown: the rim ~1.2 × the
#                       half-diagonal, ×/÷ 1.5
_PRIOR_SCALE = 0.1     # a prior's standard score in residual units (one pixel off by 0.1)



def _axis_angles(sx, sy):
    """Tilt and azimuth (degrees) of the axis ``c ∝ (2 sx, 2 sy, 1 − s²)`` given by its
    stereographic coordinates ``s = tan(t/2) (cos a, sin a)``: smooth through t = 0."""
    r2 = sx * sx + sy * sy
    small = r2 < 1e-24
    r = jnp.sqrt(jnp.where(small, 1.0, r2))
    tilt = 2 * jnp.arctan(jnp.where(small, 0.0, r))
    az = jnp.arctan2(jnp.where(small, 0.0, sy), jnp.where(small, 1.0, sx))
    return jnp.rad2deg(tilt), jnp.rad2deg(az)


# a biaxial figure's orientation: Q (columns the obtuse bisectrix, the optic normal Y and
# the acute bisectrix) from modified Rodrigues parameters (3 values, smooth through every
# rotation short of a full turn); the indicatrix R (columns X, Y, Z) is Q for a positive
# crystal (Z acute) and Q · _SWAP_XZ for a negative one (X acute)
_ORIENT = ("orient_1", "orient_2", "orient_3")
_SWAP_XZ = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def _mrp_rotation(s):
    """The rotation (3, 3) of modified Rodrigues parameters ``s = n tan(φ/4)`` (3,)."""
    s2 = s @ s
    q0 = (1 - s2) / (1 + s2)
    q = 2 * s / (1 + s2)
    k = jnp.array([[0.0, -q[2], q[1]], [q[2], 0.0, -q[0]], [-q[1], q[0], 0.0]], s.dtype)
    return (q0 * q0 - q @ q) * jnp.eye(3, dtype=s.dtype) + 2 * jnp.outer(q, q) + 2 * q0 * k


def mrp_of(rotation):
    """Modified Rodrigues parameters (3,) of a concrete rotation (3, 3), |s| ≤ 1: the
    quaternion as the largest eigenvector of Bar-Itzhack's symmetric 4 × 4 matrix."""
    r = np.asarray(rotation, float)
    k = np.array([
        [r[0, 0] - r[1, 1] - r[2, 2], r[1, 0] + r[0, 1], r[2, 0] + r[0, 2], r[2, 1] - r[1, 2]],
        [r[1, 0] + r[0, 1], r[1, 1] - r[0, 0] - r[2, 2], r[2, 1] + r[1, 2], r[0, 2] - r[2, 0]],
        [r[2, 0] + r[0, 2], r[2, 1] + r[1, 2], r[2, 2] - r[0, 0] - r[1, 1], r[1, 0] - r[0, 1]],
        [r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1], r[0, 0] + r[1, 1] + r[2, 2]],
    ]) / 3.0
    w, v = np.linalg.eigh(k)
    x, y, z, q0 = v[:, -1]
    if q0 < 0:
        x, y, z, q0 = -x, -y, -z, -q0
    return np.array([x, y, z]) / (1 + q0)


def figure_frame(tilt_deg, azimuth_deg, plane_deg):
    """Q (3, 3) whose acute bisectrix (column 3) is tilted ``tilt_deg`` towards
    ``azimuth_deg`` and whose optic plane (columns 1, 3) meets the section along
    ``plane_deg`` (degrees from +x; for a tilted bisectrix, the plane's turn about it from
    the vertical plane through ``azimuth_deg + plane_deg``)."""
    t, a, p = (math.radians(v) for v in (tilt_deg, azimuth_deg, plane_deg))

    def rz(x):
        return np.array([[math.cos(x), -math.sin(x), 0], [math.sin(x), math.cos(x), 0],
                         [0, 0, 1.0]])

    ry = np.array([[math.cos(t), 0, math.sin(t)], [0, 1.0, 0], [-math.sin(t), 0, math.cos(t)]])
    return rz(a) @ ry @ rz(p)


def _biaxial_frame(values, data):
    """(Q, R): the fitted figure frame and the indicatrix axes (columns X, Y, Z)."""
    q = _mrp_rotation(jnp.stack([values[k] for k in _ORIENT]))
    return q, jnp.where(data["sign"] > 0, q, q @ jnp.asarray(_SWAP_XZ, q.dtype))


def _biaxial_material(values, data):
    """With the material unknown: n_α, n_γ = n̄ ∓ δ/2 (δ = d·(n_γ − n_α) / d) and n_β
    from the acute 2V: the optic axes at V_z (= V positive, 90° − V negative) from Z,
    1/n_β² = cos² V_z / n_α² + sin² V_z / n_γ²."""
    dn = values["birefringence_thickness_nm"] / (1e3 * data["nominal_um"])
    n = values["n_mean"]
    n_a, n_g = n - dn / 2, n + dn / 2
    v = jnp.deg2rad(values["two_v_deg"]) / 2
    vz = jnp.where(data["sign"] > 0, v, jnp.pi / 2 - v)
    n_b = 1 / jnp.sqrt(jnp.cos(vz) ** 2 / n_a**2 + jnp.sin(vz) ** 2 / n_g**2)
    return tsjax.BiaxialMaterial(n_alpha=n_a, n_beta=n_b, n_gamma=n_g)


def _kernel(var, dtype):
    k = jnp.arange(-_BLUR_TAPS, _BLUR_TAPS + 1, dtype=dtype)
    w = jnp.exp(-0.5 * k * k / (var + 0.1**2))  # σ → 0: the identity, smoothly
    return w / w.sum()


@functools.cache
def _taps(n):
    """(2·taps + 1, n, n) one-hot: row i of tap t picks the edge-padded sample i + t − taps."""
    t = np.arange(-_BLUR_TAPS, _BLUR_TAPS + 1)[:, None]
    j = np.clip(np.arange(n)[None, :] + t, 0, n - 1)
    return np.eye(n)[j]


def _blur(img, var_y, var_x=None):
    """Separable Gaussian blur of (H, W, 3), variances in cells² along rows (y) and
    columns (x) (edge-padded), as two small matrix products: a fit's Jacobian carries
    every parameter's tangent through it, and XLA compiles a product in a fraction of
    the time that 2 × 9 shifted slices take (the same sums, in another order)."""
    var_x = var_y if var_x is None else var_x
    h, wd = img.shape[:2]
    ky = jnp.einsum("t,tij->ij", _kernel(var_y, img.dtype), jnp.asarray(_taps(h), img.dtype))
    kx = jnp.einsum("t,tij->ij", _kernel(var_x, img.dtype), jnp.asarray(_taps(wd), img.dtype))
    return jnp.einsum("ij,jwc,vw->ivc", ky, img, kx)


def _pupil(values, data):
    """Each cell's direction in units of the NA, ``(u, v)``, through the affine map."""
    dx = data["x"] - values["centre_x"]
    dy = values["centre_y"] - data["y"]
    a = 0.5 * jnp.log(values["aspect"])
    s = values["shear"]
    q2 = a * a + s * s  # |a|, |s| < 0.3: the series are exact to 1e-9
    ch = 1 + q2 / 2 + q2 * q2 / 24 + q2**3 / 720
    sh = 1 + q2 / 6 + q2 * q2 / 120 + q2**3 / 5040
    r = values["radius"]
    # S⁻¹ = exp(−A) = cosh q · I − (sinh q / q) · A
    u = (ch * dx - sh * (a * dx + s * dy)) / r
    v = (ch * dy - sh * (s * dx - a * dy)) / r
    return u, v


def _scope(values, data):
    p = values["polarizer_deg"]
    acc = data["accessory"]
    if acc is not None:
        acc = tsjax.RetarderPlate(acc.retardation_550_nm, acc.slow_axis_deg + p,
                                  acc.dispersion, acc.name)
    if _ORIENT[0] in values:  # a biaxial crystal
        if data["material"] is None:
            material, thickness = _biaxial_material(values, data), data["nominal_um"]
        else:
            material, thickness = data["material"], values["thickness_um"]
        plate = tsjax.Plate(material, thickness, orientation=_biaxial_frame(values, data)[1])
        return tsjax.Microscope(
            plate, mode="conoscopic", na=data["na"], polarizer_deg=p,
            analyzer_deg=p + 90.0, n_in=data["n_in"], n_out=data["n_out"], accessory=acc,
            mounting=data["mounting"])
    if data["material"] is None:
        dn = data["sign"] * values["birefringence_thickness_nm"] / (1e3 * data["nominal_um"])
        n = values["n_mean"]
        material = tsjax.UniaxialMaterial(n_o=n - dn / 2, n_e=n + dn / 2)
        thickness = data["nominal_um"]
    else:
        material, thickness = data["material"], values["thickness_um"]
    tilt, az = _axis_angles(values["axis_sx"], values["axis_sy"])
    return tsjax.Microscope(
        tsjax.Plate(material, thickness, tilt, az), mode="conoscopic", na=data["na"],
        polarizer_deg=p, analyzer_deg=p + 90.0, n_in=data["n_in"], n_out=data["n_out"],
        accessory=acc, mounting=data["mounting"],
    )


# the values that enter the crystal's physics (`_scope`); every other one (the pupil's
# geometry, blur, camera) reaches it only through each cell's direction (kx, ky), or not
_SCOPE_VALUES = ("axis_sx", "axis_sy", *_ORIENT, "polarizer_deg", "thickness_um",
                 "birefringence_thickness_nm", "n_mean", "two_v_deg")


def _colours(values, data, kx, ky):
    """Each cell's linear RGB (M, 3) between the polars at the direction ``(kx, ky)``
    (M,), before the aperture and blur.

    Its derivative is built from the cell-local one: each cell's colour depends on its
    own (kx, ky) and on the few scope values, so forward mode needs 2 + q tangents
    through the physics (q ≤ 4 scope values), computed from the primal point alone. The
    fit's Jacobian (the engine's ``jacfwd`` over every free parameter, ~12) then costs
    those few tangents once and a contraction per parameter, instead of a pass of the
    physics per parameter."""
    if "table_amp" in data:  # a figure's descendants tabulated once (`path_table`)
        return _tabulated_colours(values, data)
    names = tuple(k for k in _SCOPE_VALUES if k in values)

    def physics(kx_, ky_, s):
        scope = _scope(dict(values, **{k: s[i] for i, k in enumerate(names)}), data)
        t = tsjax.wave_transmittance(scope, data["lam"][None, :], kx_[:, None], ky_[:, None])
        return t @ data["rgb_weights"]

    @jax.custom_jvp
    def colours(kx_, ky_, s):
        return physics(kx_, ky_, s)

    @colours.defjvp
    def _jvp(primals, tangents):
        kx_, ky_, s = primals
        dkx, dky, ds = tangents
        q = s.shape[0]
        ones, zeros = jnp.ones_like(kx_), jnp.zeros_like(kx_)
        basis_k = jnp.stack([ones, zeros] + [zeros] * q)
        basis_l = jnp.stack([zeros, ones] + [zeros] * q)
        basis_s = jnp.concatenate([jnp.zeros((2, q), s.dtype), jnp.eye(q, dtype=s.dtype)])
        out, local = jax.vmap(lambda a, b, c: jax.jvp(physics, (kx_, ky_, s), (a, b, c)),
                              out_axes=(None, 0))(basis_k, basis_l, basis_s)
        return out, (local[0] * dkx[:, None] + local[1] * dky[:, None]
                     + jnp.einsum("qmc,q->mc", local[2:], ds))

    return colours(kx, ky, jnp.stack([values[k] for k in names]))


def _directions(values, data):
    """Each cell's wave direction ``(kx, ky)`` (M,) and its pupil radius ρ in units of the
    aperture (the directions past the rim are the rim's)."""
    u, v = _pupil(values, data)
    rho2 = u * u + v * v
    rho = jnp.sqrt(rho2 + 1e-12)
    shrink = jnp.minimum(1.0, 0.999 / rho)
    na = data["na"]
    return na * u * shrink, na * v * shrink, rho2, rho


def path_table(values, data):
    """A figure's descendants (`tsjax.wave_paths`) at every cell and wavelength, for the
    crystal's orientation and scope in ``values`` and a known material: their amplitudes,
    which do not depend on the thickness, and their phases at ``values["thickness_um"]``
    and per µm, which are exactly linear in it. With these in ``data`` the model renders
    the figure at any thickness for the cost of the sum (`_tabulated_colours`): the global
    stage scores a crystal orientation's whole grid of thicknesses from one evaluation of
    its physics."""
    kx, ky, _, _ = _directions(values, data)
    d = values["thickness_um"]

    def paths(thickness):
        scope = _scope(dict(values, thickness_um=thickness), data)
        p = tsjax.wave_paths(scope, data["lam"][None, :], kx[:, None], ky[:, None])
        # each descendant stored on its own: XLA on CPU computes a stored stack of them
        # (..., M) in one loop over M, an element at a time (a biaxial crystal behind the
        # gypsum plate, M = 4: 7 s an orientation where apart it is 0.08 s)
        m = p.amplitude.shape[-1]
        return ([p.amplitude[..., i] for i in range(m)],
                [p.phase[..., i] for i in range(m)])

    # the phases per µm as the forward derivative: the thickness enters the physics only
    # where the waves cross the crystal, so the tangent costs a fraction of a second call
    (amp, phase), (_, rate) = jax.jvp(paths, (d,), (jnp.ones_like(d),))
    return dict(table_amp=amp, table_phase=phase, table_rate=rate, table_thickness=d)


def _tabulated_colours(values, data):
    """Each cell's linear RGB (M, 3) from `path_table`'s descendants at the thickness in
    ``values``: ``Σ_m Σ_k a_m a_k cos 2π(φ_m − φ_k)``, weighted over the wavelengths."""
    shift = values["thickness_um"] - data["table_thickness"]
    phase = jnp.stack([p + shift * r for p, r in zip(data["table_phase"], data["table_rate"],
                                                      strict=True)], axis=-1)
    amp = jnp.stack(data["table_amp"], axis=-1)
    paths = tsjax.Paths(amp, phase, jnp.zeros_like(phase[..., 0]))
    return coherent_intensity(paths) @ data["rgb_weights"]


def _model(values, data):
    g = data["shape"]
    kx, ky, rho2, rho = _directions(values, data)
    cell = data["cell"]  # (cell_y, cell_x) in pixels
    edge = _EDGE_CELLS * jnp.sqrt(cell[0] * cell[1]) / values["radius"]
    aperture = jax.nn.sigmoid((1.0 - rho) / edge)
    rgb = (_colours(values, data, kx, ky) * aperture[:, None]).reshape(g, g, 3)
    # the optics' blur in linear light; the cells' own area (variance 1/12 a cell);
    # image software's blur and resampling in encoded (sRGB) space
    b = values["blur_px"]
    rgb = _blur(rgb, b * b / cell[0] ** 2 + 1 / 12, b * b / cell[1] ** 2 + 1 / 12)
    if "blur_encoded_px" in values:
        be = values["blur_encoded_px"]
        clipped = 0.5 * (rgb + jnp.sqrt(rgb * rgb + 1e-6))
        rgb = tsjax.srgb_decode(_blur(tsjax.srgb_encode(clipped), be * be / cell[0] ** 2,
                                      be * be / cell[1] ** 2))
    rgb = rgb.reshape(-1, 3)
    if data["axis_prior"]:
        # no rim in view: the camera's fall-off is about the frame's centre, so that it
        # cannot move the axis (which only the rings' shapes and the prior place)
        fx = (data["x"] - data["frame_centre"][0]) / values["radius"]
        fy = (data["y"] - data["frame_centre"][1]) / values["radius"]
        rho2 = fx * fx + fy * fy
    modulators = (rho2 * aperture)[:, None] if data["vignetting"] else None
    prior = []
    if data["material"] is None:  # a weak prior keeps an undetermined mean index sane
        prior.append(((values["n_mean"] - 1.6) / 0.3)[None])
    if data["axis_prior"]:  # no rim in view: the axis near the frame's centre
        prior.append(((values["centre_x"] - data["frame_centre"][0]) / data["centre_sd"][0]
                      )[None])
        prior.append(((values["centre_y"] - data["frame_centre"][1]) / data["centre_sd"][1]
                      )[None])
    if data["scale_prior"]:  # and, the thickness unknown, the scale near the frame's
        prior.append((jnp.log(values["radius"] / data["radius_guess"])
                      / math.log(_SCALE_PRIOR))[None])
    prior = jnp.concatenate(prior) * _PRIOR_SCALE if prior else None
    if data.get("chroma", False):
        # the colours' chromaticity at the target's own brightness: crossed polars scale
        # every wavelength alike by sin² 2φ (the vibration directions' angle to the
        # polars), so this depends on the retardation alone, not on the polariser
        total = rgb.sum(axis=-1, keepdims=True)
        rgb = rgb * data["brightness"][:, None] / (total + 1e-3)
    return Prediction(rgb, modulators, prior)


def _geometry_values(values):
    out = dict(centre_x=values["centre_x"], centre_y=values["centre_y"],
               radius_px=values["radius"], blur_px=values["blur_px"],
               aspect=values["aspect"], shear=values["shear"])
    for k in ("blur_encoded_px", "gamma", "tone"):
        if k in values:
            out[k] = values[k]
    return out


def _safe_azimuth(x, y):
    """atan2(y, x) in degrees, 0 (with zero gradients) where (x, y) vanishes."""
    small = x * x + y * y < 1e-24
    return jnp.rad2deg(jnp.arctan2(jnp.where(small, 0.0, y), jnp.where(small, 1.0, x)))


def _derive_biaxial(values, data):
    """A biaxial solution's values: the acute bisectrix's tilt and azimuth (``tilt_deg``,
    ``azimuth_deg``, upper hemisphere), the optic plane's trace on the section
    (``optic_plane_deg``, mod 180), the acute 2V, the optic axes' tilts, and the indicatrix
    R (``R00`` … ``R22``, columns X, Y, Z, with the acute bisectrix pointing up)."""
    q, _ = _biaxial_frame(values, data)
    up = jnp.where(q[2, 2] < 0, -1.0, 1.0)
    q = q * jnp.stack([up, jnp.ones_like(up), up])[None, :]  # (Bxo, Y, Bxa) → both flipped
    r = jnp.where(data["sign"] > 0, q, q @ jnp.asarray(_SWAP_XZ, q.dtype))
    bxa = q[:, 2]
    tilt = jnp.rad2deg(jnp.arccos(jnp.clip(bxa[2], -1.0, 1.0)))
    az = jnp.mod(_safe_azimuth(bxa[0], bxa[1]), 360.0)
    y = q[:, 1]
    plane = jnp.mod(_safe_azimuth(y[1], -y[0]), 180.0)  # the trace ⟂ Y in the section
    p = jnp.mod(values["polarizer_deg"] + data["p_period"] / 2, data["p_period"]) \
        - data["p_period"] / 2
    out = dict(tilt_deg=tilt, azimuth_deg=az, optic_plane_deg=plane, polarizer_deg=p,
               **_geometry_values(values))
    lam = jnp.asarray(_REFERENCE_NM)
    if data["material"] is None:
        material = _biaxial_material(values, data)
        d = data["nominal_um"]
        out["birefringence_thickness_nm"] = values["birefringence_thickness_nm"]
        out["n_mean"] = values["n_mean"]
        out["two_v_deg"] = values["two_v_deg"]
        if data["thickness_known"]:
            out["birefringence"] = material.birefringence(lam)
            out["thickness_um"] = jnp.asarray(d)
    else:
        material, d = data["material"], values["thickness_um"]
        out["thickness_um"] = d
        out["birefringence"] = material.birefringence(lam)
        out["birefringence_thickness_nm"] = 1e3 * d * material.birefringence(lam)
        vz = material.two_v_deg(jnp.asarray(589.3))
        out["two_v_deg"] = jnp.where(vz > 90.0, 180.0 - vz, vz)
    plate = tsjax.Plate(material, d, orientation=r)
    out["retardation_nm"] = tsjax.extinction(plate, _REFERENCE_NM).retardation_nm
    n_a, n_b, n_g = material.indices(jnp.asarray(589.3))
    vz = jnp.deg2rad(material.two_v_deg(jnp.asarray(589.3))) / 2
    for i, sgn in enumerate((1.0, -1.0)):  # the optic axes, cos V_z Z ± sin V_z X
        axis = jnp.cos(vz) * r[:, 2] + sgn * jnp.sin(vz) * r[:, 0]
        out[f"optic_axis_{i + 1}_tilt_deg"] = jnp.rad2deg(jnp.arccos(jnp.clip(
            jnp.abs(axis[2]), 0.0, 1.0)))
    out["n_beta"] = n_b
    # the apparent angle in air (Mallard: sin E = n_β sin V), which the figure itself
    # measures; undefined where the optic axes emerge past the critical angle (reported
    # as 180° here, and left out of the fit's values)
    s = n_b * jnp.sin(jnp.deg2rad(out["two_v_deg"]) / 2)
    ok = s < 1.0 - 1e-6
    out["two_e_deg"] = jnp.where(ok, 2 * jnp.rad2deg(jnp.arcsin(jnp.where(ok, s, 0.5))), 180.0)
    for i in range(3):
        for j in range(3):
            out[f"R{i}{j}"] = r[i, j]
    return out


def _derive(values, data):
    if _ORIENT[0] in values:
        return _derive_biaxial(values, data)
    tilt, az = _axis_angles(values["axis_sx"], values["axis_sy"])
    flip = tilt > 90.0  # c and −c are one axis: report the upper hemisphere
    tilt = jnp.where(flip, 180.0 - tilt, tilt)
    az = jnp.mod(jnp.where(flip, az + 180.0, az), 360.0)
    p = jnp.mod(values["polarizer_deg"] + data["p_period"] / 2, data["p_period"]) \
        - data["p_period"] / 2
    out = dict(tilt_deg=tilt, azimuth_deg=az, polarizer_deg=p, **_geometry_values(values))
    lam = jnp.asarray(_REFERENCE_NM)
    if data["material"] is None:
        g = values["birefringence_thickness_nm"]
        dn = g / (1e3 * data["nominal_um"])
        n = values["n_mean"]
        n_o, n_e = n - data["sign"] * dn / 2, n + data["sign"] * dn / 2
        out["birefringence_thickness_nm"] = g
        out["n_mean"] = n
        d = data["nominal_um"]
        if data["thickness_known"]:
            out["birefringence"] = dn
            out["thickness_um"] = jnp.asarray(d)
    else:
        m = data["material"]
        n_o, n_e = m.n_o(lam), m.n_e(lam)
        d = values["thickness_um"]
        out["thickness_um"] = d
        out["birefringence"] = jnp.abs(n_e - n_o)
        out["birefringence_thickness_nm"] = 1e3 * d * jnp.abs(n_e - n_o)
    t = jnp.deg2rad(tilt)
    n_t = n_o * n_e / jnp.sqrt((n_e * jnp.cos(t)) ** 2 + (n_o * jnp.sin(t)) ** 2)
    out["retardation_nm"] = 1e3 * d * jnp.abs(n_t - n_o)
    return out

def _orders(p, na, n, xs, ys):
    """The interference order ``m = d·|Δn| sin²ψ / (cos θ λ̄)`` that the solution ``p``
    (derived values) puts at the pixels ``(xs, ys)`` (ψ the wave normal's angle to the
    axis, θ its angle to the normal, inside a crystal of index n; λ̄ = 550 nm; the
    paraxial-in-Δn estimate; biaxial: sin ψ₁ sin ψ₂ of the angles to the two optic axes),
    and the pupil radius ρ there."""
    a = 0.5 * math.log(p["aspect"])
    sinv = _expm_sym(-a, -p["shear"])
    dx, dy = xs - p["centre_x"], p["centre_y"] - ys
    u = (sinv[0, 0] * dx + sinv[0, 1] * dy) / p["radius_px"]
    v = (sinv[1, 0] * dx + sinv[1, 1] * dy) / p["radius_px"]
    kx, ky = na * u, na * v
    k2 = np.minimum(kx * kx + ky * ky, 0.98 * n * n)
    cos_t = np.sqrt(1 - k2 / (n * n))
    if "R00" in p:  # biaxial: the optic axes at V_z from Z in the X–Z plane
        r = np.array([[p[f"R{i}{j}"] for j in range(3)] for i in range(3)])
        v = math.radians(p["two_v_deg"]) / 2  # the acute bisectrix is Z or X
        t, az = math.radians(p["tilt_deg"]), math.radians(p["azimuth_deg"])
        bxa = np.array((math.sin(t) * math.cos(az), math.sin(t) * math.sin(az), math.cos(t)))
        z_acute = abs(bxa @ r[:, 2]) >= abs(bxa @ r[:, 0])
        bxo = r[:, 0] if z_acute else r[:, 2]
        axes = [math.cos(v) * bxa + s * math.sin(v) * bxo for s in (1.0, -1.0)]
    else:
        t, az = math.radians(p["tilt_deg"]), math.radians(p["azimuth_deg"])
        axes = [np.array((math.sin(t) * math.cos(az), math.sin(t) * math.sin(az),
                          math.cos(t)))] * 2
    sin2 = 1.0
    for c in axes:
        cos_psi = (kx * c[0] + ky * c[1]) / n + cos_t * c[2]
        sin2 = sin2 * np.sqrt(np.maximum(1 - cos_psi**2, 0.0))
    m = p["birefringence_thickness_nm"] * sin2 / cos_t / 550.0
    return m, np.hypot(u, v)

def _expm_sym(a, s):
    """exp([[a, s], [s, −a]])."""
    q = math.hypot(a, s)
    sh = math.sinh(q) / q if q > 0 else 1.0
    return np.array([[math.cosh(q) + sh * a, sh * s], [sh * s, math.cosh(q) - sh * a]])
