"""Grain sections with biaxial grains, and rocks of mixed phases (`tsjax.GrainSection`,
`tsjax.voronoi_section`): each grain renders as the plate of its own orientation, and the
uniaxial grains of a mixed section, which then go through the biaxial physics, render as
they do through the uniaxial physics."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.optics._biaxial import euler_rotation

QUARTZ = tsjax.mineral("quartz")
CALCITE = tsjax.mineral("calcite")
OLIVINE = tsjax.BiaxialMaterial(1.651, 1.669, 1.688)   # Fo90, constant indices
R_A = np.asarray(euler_rotation(0.4, 1.1, -0.3))
R_B = np.asarray(euler_rotation(-1.2, 0.5, 0.8))
KW = dict(shape=(4, 8), sampler=tsjax.Quadrature(samples_per_bin=1), wavelength_bins=8,
          dtype=jnp.float64)


def _quarters():
    """Four grains, one per quarter of a 4 × 8 grid (left to right, top and bottom)."""
    labels = np.zeros((4, 8), np.int32)
    labels[:, 4:] = 1
    labels[2:] += 2
    return jnp.asarray(labels)


def _spectrum(specimen, mode="orthoscopic", dtype=jnp.float64, point=None):
    scope = tsjax.Microscope(specimen, field_of_view_um=800.0, mode=mode,
                             conoscope_point_um=point)
    return np.asarray(tsjax.render(scope, **{**KW, "dtype": dtype}).spectrum, float)


def test_biaxial_grains_render_as_their_plates():
    """Two olivine grains of different orientations and a quartz and a calcite grain:
    every pixel of a biaxial grain is the biaxial plate of its orientation (the same
    physics, so to rounding), and every pixel of a uniaxial grain is today's uniaxial plate
    (through the biaxial physics with two equal indices: the uniaxial limit, 1e-10)."""
    r = np.stack([R_A, R_B, np.eye(3), np.eye(3)])
    section = tsjax.GrainSection(_quarters(), 800.0, tilt_deg=[0.0, 0.0, 40.0, 70.0],
                                 azimuth_deg=[0.0, 0.0, -60.0, 25.0],
                                 grain_materials=(OLIVINE, QUARTZ, CALCITE),
                                 material_index=jnp.array([0, 0, 1, 2]), thickness_um=30.0,
                                 orientation=r)
    assert section.biaxial
    img = _spectrum(section)
    plates = [tsjax.Plate(OLIVINE, 30.0, orientation=R_A),
              tsjax.Plate(OLIVINE, 30.0, orientation=R_B),
              tsjax.Plate(QUARTZ, 30.0, 40.0, -60.0), tsjax.Plate(CALCITE, 30.0, 70.0, 25.0)]
    quarters = [np.s_[:2, :4], np.s_[:2, 4:], np.s_[2:, :4], np.s_[2:, 4:]]
    for plate, q in zip(plates, quarters, strict=True):
        want = _spectrum(plate)
        np.testing.assert_allclose(img[q], want[q], atol=1e-10)
    assert np.ptp(img[:2, :4].mean((0, 1))) > 0.05  # coloured, not dark: a real check
    # float32, as users render: the phases (k₀ d Δn up to ~60 rad for calcite) carry
    # float32's relative rounding, ~60 · 6e-8 ≈ 4e-6 in the transmittance; 2e-5 allows 5 ×
    np.testing.assert_allclose(_spectrum(section, dtype=jnp.float32), img, atol=2e-5)


def test_a_mixed_section_keeps_the_uniaxial_results_grain_for_grain():
    """The same quartz and calcite grains, in a section with and without an olivine
    grain beside them: the uniaxial grains' pixels agree to 1e-10, in conoscopy too."""
    labels, tilt, az = _quarters(), [30.0, 55.0, 80.0, 10.0], [10.0, -40.0, 120.0, 75.0]
    uni = tsjax.GrainSection(labels, 800.0, tilt, az, (QUARTZ, CALCITE),
                             jnp.array([0, 1, 0, 1]))
    r = np.stack([np.eye(3), np.eye(3), R_A, np.eye(3)])
    mixed = tsjax.GrainSection(labels, 800.0, tilt, az, (QUARTZ, CALCITE, OLIVINE),
                               jnp.array([0, 1, 2, 1]), orientation=r)
    a, b = _spectrum(uni), _spectrum(mixed)
    keep = np.asarray(labels) != 2
    np.testing.assert_allclose(b[keep], a[keep], atol=1e-10)
    assert np.max(np.abs(b[~keep] - a[~keep])) > 1e-3  # the olivine grain does differ
    # conoscopy: the figure of the grain under the conoscope, a uniaxial one (calcite,
    # bottom right) and the olivine grain (bottom left), whose figure is its plate's
    for point, plate in (((600.0, 100.0), None),
                         ((200.0, 100.0), tsjax.Plate(OLIVINE, 30.0, orientation=R_A))):
        want = _spectrum(uni if plate is None else plate, "conoscopic", point=point)
        np.testing.assert_allclose(_spectrum(mixed, "conoscopic", point=point), want,
                                   atol=1e-10)


def test_bad_orientations_and_materials_raise_naming_the_argument():
    labels = _quarters()
    args = (labels, 800.0, [0.0] * 4, [0.0] * 4, (OLIVINE, QUARTZ), jnp.array([0, 1, 0, 1]))
    with pytest.raises(ValueError, match="orientation must be a \\(4, 3, 3\\)"):
        tsjax.GrainSection(*args)
    bad = np.stack([np.eye(3)] * 4)
    bad[2] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(ValueError, match="orientation\\[2\\].*proper rotation"):
        tsjax.GrainSection(*args, orientation=bad)
    with pytest.raises(ValueError, match="orientation is for sections with a BiaxialMaterial"):
        tsjax.GrainSection(labels, 800.0, [0.0] * 4, [0.0] * 4, (QUARTZ,),
                           orientation=np.stack([np.eye(3)] * 4))
    with pytest.raises(ValueError, match="grain_materials"):
        tsjax.GrainSection(labels, 800.0, [0.0] * 4, [0.0] * 4, (tsjax.IsotropicMaterial(1.5),))
    key = jax.random.key(0)
    with pytest.raises(ValueError, match="fractions must be 2"):
        tsjax.voronoi_section([QUARTZ, OLIVINE], 5, 100.0, key, (8, 8), fractions=[1.0])
    with pytest.raises(ValueError, match="fractions is for several"):
        tsjax.voronoi_section(QUARTZ, 5, 100.0, key, (8, 8), fractions=[1.0])
    with pytest.raises(ValueError, match="orientation is for biaxial"):
        tsjax.voronoi_section(QUARTZ, 5, 100.0, key, (8, 8), orientation=np.eye(3)[None])


def test_voronoi_section_of_mixed_phases():
    """Phases drawn with the fractions asked for; biaxial grains' orientations uniform
    over the rotations (proper, orthonormal, and their mean the zero matrix, as Haar
    measure's); a one-mineral section is the same as before."""
    key = jax.random.key(3)
    sec = tsjax.voronoi_section([QUARTZ, OLIVINE], 2000, 1000.0, key, (16, 16),
                                fractions=[0.75, 0.25])
    share = float(np.mean(np.asarray(sec.material_index) == 0))
    assert abs(share - 0.75) < 3 * np.sqrt(0.75 * 0.25 / 2000), share
    r = np.asarray(sec.orientation, float)
    np.testing.assert_allclose(np.einsum("gji,gjk->gik", r, r), np.broadcast_to(np.eye(3),
                               r.shape), atol=1e-5)
    assert np.all(np.linalg.det(r) > 0)
    assert np.max(np.abs(r.mean(0))) < 4 / np.sqrt(2000), r.mean(0)
    one = tsjax.voronoi_section(QUARTZ, 7, 100.0, key, (8, 8))
    assert one.orientation is None and one.material_index is None and not one.biaxial
    dunite = tsjax.voronoi_section(OLIVINE, 7, 100.0, key, (8, 8))
    np.testing.assert_array_equal(dunite.labels, one.labels)  # the same grains
    assert dunite.orientation.shape == (7, 3, 3)


def test_biaxial_wedge_fringes_follow_the_normal_incidence_closed_form():
    """A biaxial wedge between crossed polars (lossless faces): T(x) = sin²2ψ ·
    sin²(π δ d(x) / λ), with δ and the vibration directions from the 2 × 2 impermeability
    of the indicatrix section normal to z (numpy's eigh: independent of the tracer's
    modes), d(x) = x tan α; its dark fringes are λ / (δ tan α) apart."""
    r = np.asarray(euler_rotation(0.7, 0.4, 0.2))
    n = np.array([1.56, 1.59, 1.60])
    alpha, width, w, lam, pol = 10.0, 800.0, 800, 589.3, 10.0
    wedge = tsjax.Wedge(tsjax.BiaxialMaterial(*n), alpha, orientation=r)
    scope = tsjax.Microscope(wedge, field_of_view_um=width, model="projection",
                             polarizer_deg=pol, analyzer_deg=pol + 90.0)
    t = np.asarray(tsjax.render(scope, shape=(1, w), sampler=tsjax.Quadrature(1),
                                wavelengths_nm=[lam], dtype=jnp.float64).spectrum[0, :, 0])
    eta = (r @ np.diag(1 / n**2) @ r.T)[:2, :2]
    u, vec = np.linalg.eigh(eta)
    delta = 1 / np.sqrt(u[0]) - 1 / np.sqrt(u[1])
    psi = np.deg2rad(pol) - np.arctan2(vec[1, 0], vec[0, 0])
    x = (np.arange(w) + 0.5) * width / w
    d_nm = 1e3 * x * np.tan(np.deg2rad(alpha))
    np.testing.assert_allclose(t, np.sin(2 * psi) ** 2 * np.sin(np.pi * delta * d_nm / lam)
                               ** 2, atol=1e-10)
    assert 4 < width / (lam * 1e-3 / (delta * np.tan(np.deg2rad(alpha)))) < 20  # fringes seen
    with pytest.raises(ValueError, match="orientation is for a BiaxialMaterial"):
        tsjax.Wedge(QUARTZ, alpha, orientation=r)
    with pytest.raises(ValueError, match="orientation must be orthonormal"):
        tsjax.Wedge(tsjax.BiaxialMaterial(*n), alpha, orientation=2 * r)


def test_mixed_section_gradients_match_finite_differences():
    """The mixed section's image is differentiable in the thickness and in an olivine
    grain's orientation (its Euler angles): reverse mode against central differences, x64,
    and finite where a uniaxial grain switches frames (the where on n_e ≥ n_o)."""
    labels = _quarters()

    def mean_spectrum(params):
        d, phi = params[0], params[1]
        r = jnp.stack([euler_rotation(phi, 1.1, -0.3), jnp.eye(3), jnp.eye(3), jnp.eye(3)])
        section = tsjax.GrainSection(labels, 800.0, [0.0, 30.0, 55.0, 80.0],
                                     [0.0, 10.0, -40.0, 120.0], (OLIVINE, QUARTZ, CALCITE),
                                     jnp.array([0, 1, 2, 1]), thickness_um=d, orientation=r)
        scope = tsjax.Microscope(section, field_of_view_um=800.0)
        return jnp.mean(tsjax.render(scope, **KW).spectrum)

    p = jnp.asarray([30.0, 0.4])
    g = jax.grad(mean_spectrum)(p)
    h = np.array([1e-4, 1e-6])
    fd = [(mean_spectrum(p + h[i] * jnp.eye(2)[i]) - mean_spectrum(p - h[i] * jnp.eye(2)[i]))
          / (2 * h[i]) for i in range(2)]
    assert np.all(np.isfinite(np.asarray(g)))
    np.testing.assert_allclose(np.asarray(g), np.asarray(fd), rtol=1e-5, atol=1e-9)
    assert abs(float(g[1])) > 1e-4  # the orientation does move the image
