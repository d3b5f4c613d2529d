"""`tsjax.extinction`: a plate's vibration directions at normal incidence, against the
uniaxial closed form, numpy's eigenvectors of the section's impermeability, and the
dark stage angles of the microscope's own crossed-polar transmittance."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.optics._biaxial import euler_rotation


def _line_error(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), 180.0)
    return np.minimum(d, 180.0 - d)


@pytest.mark.parametrize("name, slow_along_axis", [("quartz", True), ("calcite", False)])
def test_uniaxial_slow_direction_follows_the_sign(name, slow_along_axis):
    m = tsjax.mineral(name)
    ext = tsjax.extinction(tsjax.Plate(m, 30.0, 40.0, 205.0), 589.3)
    axis = 25.0  # 205° mod 180
    assert _line_error(ext.slow_deg if slow_along_axis else ext.fast_deg, axis) < 1e-9
    assert _line_error(ext.slow_deg, ext.fast_deg) == pytest.approx(90.0)
    n_o, n_e = float(m.n_o(589.3)), float(m.n_e(589.3))
    t = np.deg2rad(40.0)
    n_t = n_o * n_e / np.hypot(n_e * np.cos(t), n_o * np.sin(t))
    assert float(ext.retardation_nm) == pytest.approx(3e4 * abs(n_t - n_o), rel=1e-12)
    # parallel extinction to the axis' trace, and length-slow for a positive crystal
    assert float(ext.angle_to(axis)) < 1e-9 and float(ext.angle_to(axis + 45.0)) == \
        pytest.approx(45.0)
    assert bool(ext.length_slow(axis)) is slow_along_axis


def test_biaxial_directions_are_the_sections_eigenvectors():
    """Against numpy: the slow wave vibrates along the eigenvector of the 2 × 2
    impermeability block (ε⁻¹ restricted to the section) with the smaller eigenvalue."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = np.sort(rng.uniform(1.5, 1.8, 3))
        angles = rng.uniform(-np.pi, np.pi, 3)
        r = np.asarray(euler_rotation(*(jnp.asarray(a) for a in angles)))
        plate = tsjax.Plate(tsjax.BiaxialMaterial(*n), 25.0, orientation=r)
        ext = tsjax.extinction(plate)
        eta = r @ np.diag(1 / n**2) @ r.T
        w, v = np.linalg.eigh(eta[:2, :2])
        slow = np.rad2deg(np.arctan2(v[1, 0], v[0, 0]))
        assert _line_error(ext.slow_deg, slow) < 1e-7
        dn = 1 / np.sqrt(w[0]) - 1 / np.sqrt(w[1])
        assert float(ext.retardation_nm) == pytest.approx(25e3 * dn, rel=1e-9)


def test_the_plate_is_dark_at_the_extinction_angles():
    """The microscope's crossed-polar transmittance (Fresnel faces, the stage turned) is
    least where a vibration direction lies along the polariser: stage θ = P − ψ."""
    plate = tsjax.Plate(tsjax.biaxial_mineral("augite"), 30.0,
                        orientation=euler_rotation(jnp.asarray(0.4), jnp.asarray(1.1),
                                                   jnp.asarray(-0.7)))
    ext = tsjax.extinction(plate, 550.0)
    pol = 10.0
    stages = np.linspace(0.0, 90.0, 721)
    light = [float(tsjax.wave_transmittance(tsjax.Microscope(
        plate, stage_deg=s, polarizer_deg=pol, analyzer_deg=pol + 90.0, mounting=None),
        jnp.asarray(550.0))) for s in (pol - float(ext.fast_deg),
                                        pol - float(ext.fast_deg) + 45.0)]
    assert light[0] < 1e-12 * light[1] + 1e-14 and light[1] > 1e-3
    # and no other stage angle within the quarter turn is darker (a coarse scan)
    scan = [float(tsjax.wave_transmittance(tsjax.Microscope(
        plate, stage_deg=s, polarizer_deg=pol, analyzer_deg=pol + 90.0, mounting=None),
        jnp.asarray(550.0))) for s in stages[::40]]
    assert min(scan) >= light[0]


def test_an_isotropic_section_and_bad_input():
    """A cubic mineral (equal indices), or a section normal to an optic axis, retards
    nothing: the directions are arbitrary but finite."""
    ext = tsjax.extinction(tsjax.Plate(tsjax.mineral("garnet"), 30.0, 30.0, 10.0))
    assert float(ext.retardation_nm) == 0.0 and np.isfinite(float(ext.slow_deg))
    with pytest.raises(ValueError, match="plate must be a tsjax.Plate"):
        tsjax.extinction(tsjax.mineral("quartz"))
    plate = tsjax.Plate(tsjax.mineral("quartz"), 30.0, 30.0, 10.0)
    for bad in (-550.0, np.nan):
        with pytest.raises(ValueError, match="wavelength_nm"):
            tsjax.extinction(plate, bad)


def test_gradients_match_central_differences():
    """The slow direction and the retardation of a biaxial plate in its Euler angles and
    thickness (reverse mode, x64), against central differences."""
    n = (1.58, 1.60, 1.63)

    def f(x):
        r = euler_rotation(x[0], x[1], x[2])
        ext = tsjax.extinction(tsjax.Plate(tsjax.BiaxialMaterial(*n), x[3], orientation=r))
        return jnp.stack([ext.slow_deg, ext.retardation_nm])

    x0 = jnp.asarray([0.3, 0.8, -0.5, 25.0])
    jac = np.asarray(jax.jacrev(f)(x0))
    h = 1e-6
    for i in range(4):
        e = np.zeros(4)
        e[i] = h
        fd = (np.asarray(f(x0 + e)) - np.asarray(f(x0 - e))) / (2 * h)
        np.testing.assert_allclose(jac[:, i], fd, rtol=1e-5, atol=1e-6)
    assert np.all(np.isfinite(jac))
