"""Michel-Lévy interference colours and chart (tsjax.colour._michel_levy)."""

from __future__ import annotations

import colour
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.colour._cie import white_xyz, xyz_to_lab
from tsjax.colour._michel_levy import michel_levy, michel_levy_xyz, plot_michel_levy


@pytest.fixture(scope="module")
def quartz():
    return tsjax.mineral("quartz")


@jax.jit
def _tsjax_lab(xyz):
    # white as (1, 3): the suite runs with rank promotion raising, and xyz_to_lab's
    # default white is (3,). Jitted: eager, its dozen small ops would each compile.
    return xyz_to_lab(xyz, white=jnp.asarray(white_xyz()[None, :], dtype=xyz.dtype))


def _lab(xyz):
    """tsjax's CIELAB (N, 3) of XYZ (N, 3), relative to `white_xyz()`, as float64 numpy."""
    return np.asarray(_tsjax_lab(xyz), dtype=float)


def _chroma(xyz):
    """CIELAB chroma C*ab (N,) of XYZ (N, 3), by colour-science (float64)."""
    lab = colour.XYZ_to_Lab(np.asarray(xyz, dtype=float), colour.XYZ_to_xy(white_xyz()))
    return np.hypot(lab[:, 1], lab[:, 2])


def _reference_xyz(retardations_nm, polars="crossed"):
    """Independent float64 integration with colour-science at 0.125 nm over 380–780 nm.

    (0.125 nm rather than 0.1 nm: it is exact in binary, so colour sees a uniform grid.)
    """
    shape = colour.SpectralShape(380, 780, 0.125)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape)
    lam = shape.wavelengths
    out = []
    for g in retardations_nm:
        t = np.sin(np.pi * g / lam) ** 2
        if polars == "parallel":
            t = 1.0 - t
        sd = colour.SpectralDistribution(t, lam)
        # colour normalises to Y = 100 for T ≡ 1 under the illuminant: divide to get Y = 1.
        out.append(colour.sd_to_XYZ(sd, cmfs, d65, method="Integration") / 100.0)
    return np.asarray(out)


# --------------------------------------------------------------------------- accuracy


def test_reference_white_matches():
    ref = _reference_xyz([0.0], polars="parallel")[0]
    np.testing.assert_allclose(ref, white_xyz(), atol=2e-5)


def test_accuracy_against_colour_science():
    g = np.linspace(0.0, 4000.0, 81)
    ours = michel_levy_xyz(jnp.asarray(g, jnp.float32))  # float32 (the default without x64)
    assert ours.dtype == jnp.float32
    lab = _lab(ours)
    white = white_xyz()
    lab_ref = colour.XYZ_to_Lab(_reference_xyz(g), illuminant=colour.XYZ_to_xy(white))
    de = colour.delta_E(lab, lab_ref, method="CIE 2000")
    assert de.shape == (81,)
    assert np.max(de) < 0.5, (np.max(de), g[np.argmax(de)])  # the requirement
    # Measured ≈ 0.01; 10 nm bins would give ≈ 0.39, so this tighter bound is what
    # actually guards the 1 nm integration.
    assert np.max(de) < 0.05, (np.max(de), g[np.argmax(de)])


def test_accuracy_parallel():
    g = np.array([0.0, 275.0, 550.0, 1300.0, 3100.0])
    ours = michel_levy_xyz(g.astype(np.float32), polars="parallel")
    assert ours.dtype == jnp.float32
    lab = _lab(ours)
    lab_ref = colour.XYZ_to_Lab(
        _reference_xyz(g, "parallel"), illuminant=colour.XYZ_to_xy(white_xyz())
    )
    assert np.max(colour.delta_E(lab, lab_ref, method="CIE 2000")) < 0.5


# ------------------------------------------------------------------ shapes and colours


def test_shapes_and_range():
    assert michel_levy(550.0).shape == (1, 3)
    assert michel_levy_xyz(550).shape == (1, 3)  # integer scalar accepted
    assert michel_levy(jnp.asarray(100.0)).shape == (1, 3)
    rgb = michel_levy(np.linspace(0, 3000, 31))
    assert rgb.shape == (31, 3)
    assert np.all((np.asarray(rgb) >= 0) & (np.asarray(rgb) <= 1))
    assert michel_levy([100.0, 200.0]).shape == (2, 3)


def test_known_colours():
    g = [0.0, 100.0, 250.0, 280.0, 300.0, 400.0, 550.0, 650.0]
    black, grey, w250, w280, w300, yellow, red, blue = np.asarray(michel_levy(g))
    assert np.all(black < 1e-3)
    # First-order (lavender) grey at ~100 nm: neither dark nor white, bluish.
    assert np.all((grey > 0.3) & (grey < 0.8)) and grey[2] > grey[0]
    # First-order white at ~250–300 nm.
    assert np.all(np.stack([w250, w280, w300]) > 0.5)
    # First-order yellow at ~400 nm: red the largest channel, blue the smallest.
    assert yellow[0] > yellow[1] > yellow[2]
    # First-order red / sensitive tint at ~550 nm: green is the smallest channel.
    assert red[0] > red[1] and red[2] > red[1] and red[1] < 0.1
    # Second-order blue at ~650 nm: blue the largest channel, red the smallest.
    assert blue[2] > blue[1] > blue[0]
    # Parallel polars: white without retardation; the complement of the sensitive tint
    # (~550 nm) is green.
    white, green = np.asarray(michel_levy([0.0, 550.0], polars="parallel"))
    assert np.all(white > 0.99)
    assert green[1] > green[0] and green[1] > green[2]


def test_high_orders_wash_out_to_white():
    # Past ~4 orders the colours become pale "high-order white": Lab chroma is small.
    assert np.max(_chroma(michel_levy_xyz(np.linspace(6000.0, 8000.0, 21)))) < 15.0
    assert np.min(_chroma(michel_levy_xyz([550.0, 650.0]))) > 30.0


def test_crossed_plus_parallel_is_white(quartz):
    g = np.linspace(0.0, 5000.0, 37)
    for dispersion in (None, quartz):
        total = michel_levy_xyz(g, "crossed", dispersion) + michel_levy_xyz(
            g, "parallel", dispersion
        )
        np.testing.assert_allclose(np.asarray(total), np.broadcast_to(white_xyz(), (37, 3)),
                                   atol=1e-5)


# ----------------------------------------------------------------------- dispersion


def test_dispersion(quartz):
    plain = np.asarray(michel_levy(1500.0))
    disp = np.asarray(michel_levy(1500.0, dispersion=quartz))
    diff = np.max(np.abs(plain - disp))
    assert 1e-3 < diff < 0.25
    np.testing.assert_array_equal(
        np.asarray(michel_levy(0.0, dispersion=quartz)), np.asarray(michel_levy(0.0))
    )
    # At the reference wavelength Γ(λ) = Γ, so a monochromatic-like check: the ratio used
    # is Δn(λ)/Δn(589.3), i.e. a dispersion-free material gives the plain colours exactly.
    flat = tsjax.UniaxialMaterial(n_o=1.544, n_e=1.553)
    np.testing.assert_allclose(
        np.asarray(michel_levy_xyz([300.0, 1500.0], dispersion=flat)),
        np.asarray(michel_levy_xyz([300.0, 1500.0])), atol=1e-6,
    )


def test_dispersion_sign_does_not_matter():
    pos = tsjax.UniaxialMaterial(n_o=1.5, n_e=1.6)
    neg = tsjax.UniaxialMaterial(n_o=1.6, n_e=1.5)
    np.testing.assert_allclose(
        np.asarray(michel_levy_xyz(900.0, dispersion=pos)),
        np.asarray(michel_levy_xyz(900.0, dispersion=neg)), atol=1e-6,
    )


# ------------------------------------------------------------------------- gradients


GRAD_POINTS = (0.0, 550.0, 3000.0)


def test_gradient_finite_float32(quartz):
    g = jnp.asarray(GRAD_POINTS, jnp.float32)
    # Each row depends only on its own Γ, so the gradient of the total is dXYZ_i/dΓ_i.
    for dispersion in (None, quartz):
        d = jax.jit(jax.grad(lambda g, dispersion=dispersion: jnp.sum(
            michel_levy_xyz(g, dispersion=dispersion)
        )))(g)
        assert d.dtype == jnp.float32
        assert np.all(np.isfinite(np.asarray(d)))
        assert float(d[0]) == 0.0  # at Γ = 0 the crossed colour is stationary (sin²)
        assert np.all(np.abs(np.asarray(d[1:])) > 1e-5)
    # sRGB too (through the gamut clip and the transfer function), and per channel.
    jac = jax.jit(jax.jacobian(lambda g: michel_levy(g)[:, 0]))(g)
    assert np.all(np.isfinite(np.asarray(jac)))


def test_gradient_matches_finite_difference_float64(quartz):
    h = 1e-3
    with jax.enable_x64(True):
        g = jnp.asarray(GRAD_POINTS, jnp.float64)
        for dispersion in (None, quartz):
            rows = jax.jit(lambda g, dispersion=dispersion: jnp.sum(
                michel_levy_xyz(g, dispersion=dispersion), axis=-1
            ))
            assert rows(g).dtype == jnp.float64
            d = np.asarray(jax.jit(jax.grad(lambda g, rows=rows: jnp.sum(rows(g))))(g))
            # Central differences away from 0; one-sided at Γ = 0 (Γ < 0 is invalid),
            # where the slope is exactly 0 and the forward difference is O(h).
            lo = jnp.maximum(g - h, 0.0)
            fd = np.asarray((rows(g + h) - rows(lo)) / (g + h - lo))
            assert d[0] == 0.0 and abs(fd[0]) < 1e-5
            assert np.all(np.abs(d[1:]) > 1e-5)  # real, nonzero slopes
            np.testing.assert_allclose(d[1:], fd[1:], rtol=1e-5, atol=1e-9)


def test_jit_and_vmap():
    f = jax.jit(michel_levy_xyz, static_argnames="polars")
    np.testing.assert_allclose(
        np.asarray(f(jnp.asarray([0.0, 550.0]), polars="parallel")),
        np.asarray(michel_levy_xyz([0.0, 550.0], polars="parallel")), atol=1e-6,
    )
    v = jax.vmap(lambda g: michel_levy(g)[0])(jnp.asarray([100.0, 550.0]))
    np.testing.assert_allclose(np.asarray(v), np.asarray(michel_levy([100.0, 550.0])),
                               atol=1e-6)


# ---------------------------------------------------------------------------- errors


def test_errors():
    with pytest.raises(ValueError, match="polars"):
        michel_levy(100.0, polars="diagonal")
    with pytest.raises(ValueError, match="polars"):
        michel_levy_xyz(100.0, polars=None)
    with pytest.raises(ValueError, match="retardation_nm"):
        michel_levy(float("nan"))
    with pytest.raises(ValueError, match="retardation_nm"):
        michel_levy([100.0, np.inf])
    with pytest.raises(ValueError, match="retardation_nm"):
        michel_levy(-1.0)
    with pytest.raises(ValueError, match="retardation_nm"):
        michel_levy_xyz(jnp.asarray([10.0, -5.0]))
    with pytest.raises(ValueError, match="retardation_nm"):
        michel_levy(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="dispersion"):
        michel_levy(100.0, dispersion=object())
    with pytest.raises(ValueError, match="dispersion"):
        michel_levy(100.0, dispersion=tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5))
    with pytest.raises(ValueError, match="polars"):
        plot_michel_levy(polars="diagonal")
    with pytest.raises(ValueError, match="birefringences"):
        plot_michel_levy(birefringences=(0.01, -0.02))


# ----------------------------------------------------------------------------- chart


def test_chart(tmp_path):
    from matplotlib.figure import Figure

    fig = plot_michel_levy()
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert len(ax.images) >= 1
    img = ax.images[0]
    assert tuple(img.get_extent()) == (0.0, 1800.0, 0.0, 50.0)
    assert ax.get_xlim() == (0.0, 1800.0) and ax.get_ylim() == (0.0, 50.0)
    # The background colour under x lines up with michel_levy(x).
    arr = np.asarray(img.get_array())
    n_cols = arr.shape[1]
    col = int(550.0 / 1800.0 * n_cols)
    x_centre = (col + 0.5) * 1800.0 / n_cols
    np.testing.assert_allclose(arr[0, col], np.asarray(michel_levy(x_centre))[0], atol=1e-6)
    lines = [ln for ln in ax.lines if ln.get_gid() == "birefringence"]
    assert len(lines) == 6
    # Each line is Γ = Δn·d·1000 from the origin.
    for dn, ln in zip((0.009, 0.018, 0.03, 0.06, 0.1, 0.172), lines, strict=True):
        x, y = ln.get_data()
        assert x[0] == 0 and y[0] == 0
        np.testing.assert_allclose(x[-1], dn * y[-1] * 1000.0)
    texts = [t.get_text() for t in ax.texts]
    for name in ("1st order", "2nd order", "3rd order", "0.009", "0.172"):
        assert name in texts, (name, texts)
    assert any("sensitive tint" in t for t in texts)
    assert ax.get_title() == "Michel-Lévy chart (D65, crossed polars)"
    assert "nm" in ax.get_xlabel() and "µm" in ax.get_ylabel()
    out = tmp_path / "chart.png"
    fig.savefig(out, dpi=60)
    assert out.stat().st_size > 1000


def test_chart_into_given_axes(quartz):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    got = plot_michel_levy(
        max_retardation_nm=900.0, max_thickness_um=30.0, birefringences=(0.01, 0.05),
        ax=ax, polars="parallel", dispersion=quartz,
    )
    assert got is fig
    assert len([ln for ln in ax.lines if ln.get_gid() == "birefringence"]) == 2
    assert "parallel polars" in ax.get_title()
