"""Fabric plots and statistics (`fitting.fabric._plot`, `fitting.fabric._statistics`):
trend and plunge, the colour look-up, the map and pole-figure plots, the orientation
tensor and Woodcock's shape."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from fitting.fabric import _plot, _statistics

# the fabric's two modules under one name
fb = SimpleNamespace(**{**vars(_statistics), **vars(_plot)})

mplstereonet = fb._mplstereonet()  # registers the projection, without its import warning

ATOL = 1e-12  # float64 closed forms


def _uniform_axes(n, seed):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _cluster(n, seed, mean=(0.3, 0.4, -0.866), spread=0.15):
    m = np.asarray(mean) / np.linalg.norm(mean)
    v = m + spread * np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _great_circle(n, normal):
    normal = np.asarray(normal, dtype=np.float64) / np.linalg.norm(normal)
    u = np.cross(normal, [0.0, 0.0, 1.0] if abs(normal[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    a = 2 * np.pi * np.arange(n) / n
    return np.cos(a)[:, None] * u + np.sin(a)[:, None] * w


# ------------------------------------------------------------------ trend and plunge

SQ = math.sqrt(0.5)
KNOWN = [  # vector, trend, plunge
    ((1.0, 0.0, 0.0), 90.0, 0.0),  # x: east
    ((-1.0, 0.0, 0.0), 90.0, 0.0),  # the same line
    ((0.0, 1.0, 0.0), 0.0, 0.0),  # y: north
    ((0.0, -1.0, 0.0), 0.0, 0.0),
    ((0.0, 0.0, 1.0), 0.0, 90.0),  # vertical, either end
    ((0.0, 0.0, -1.0), 0.0, 90.0),
    ((0.0, 0.0, -7.0), 0.0, 90.0),  # any length
    ((math.cos(math.radians(30)) * SQ, math.cos(math.radians(30)) * SQ, -0.5), 45.0, 30.0),
    ((-math.cos(math.radians(30)) * SQ, -math.cos(math.radians(30)) * SQ, 0.5), 45.0, 30.0),
    ((-1.0, -1.0, -math.sqrt(2.0)), 225.0, 45.0),  # SW, plunging 45
    ((1.0, -1.0, 0.0), 135.0, 0.0),
    ((-1.0, 1.0, 0.0), 135.0, 0.0),
]


@pytest.mark.parametrize("v, trend, plunge", KNOWN)
def test_trend_plunge_known(v, trend, plunge):
    t, p = fb.trend_plunge(np.array(v))
    assert float(t) == pytest.approx(trend, abs=1e-9)
    assert float(p) == pytest.approx(plunge, abs=1e-9)


def test_trend_plunge_shapes_and_round_trip():
    c = _uniform_axes(600, 0).reshape(20, 30, 3)
    t, p = fb.trend_plunge(c)
    assert t.shape == p.shape == (20, 30)
    assert np.all((t >= 0) & (t < 360)) and np.all((p >= 0) & (p <= 90))
    back = fb.c_axis_from_trend_plunge(t, p)
    lower = np.where(c[..., 2:] > 0, -c, c)
    np.testing.assert_allclose(back, lower, atol=ATOL)
    t2, p2 = fb.trend_plunge(back)
    np.testing.assert_allclose(t2, t, atol=1e-9)
    np.testing.assert_allclose(p2, p, atol=1e-9)
    # sign invariance
    t3, p3 = fb.trend_plunge(-c)
    np.testing.assert_allclose(t3, t, atol=1e-9)
    np.testing.assert_allclose(p3, p, atol=1e-9)


def test_jax_and_float32_input():
    import jax.numpy as jnp

    c = jnp.asarray(fb.c_axis_from_trend_plunge(45.0, 30.0), dtype=jnp.float32)
    t, p = fb.trend_plunge(c)
    assert float(t) == pytest.approx(45.0, abs=1e-4) and float(p) == pytest.approx(30.0, abs=1e-4)
    f = fb.orientation_tensor(jnp.stack([c, -c]))
    np.testing.assert_allclose(f.eigenvalues, [1, 0, 0], atol=1e-6)


def test_from_trend_plunge_known_and_horizontal_lines():
    np.testing.assert_allclose(fb.c_axis_from_trend_plunge(90.0, 0.0), [1, 0, 0], atol=ATOL)
    np.testing.assert_allclose(fb.c_axis_from_trend_plunge(0.0, 90.0), [0, 0, -1], atol=ATOL)
    np.testing.assert_allclose(fb.c_axis_from_trend_plunge(180.0, 30.0),
                               [0, -math.cos(math.radians(30)), -0.5], atol=ATOL)
    # horizontal axes: trend t and t + 180 are one line, given back with trend in [0, 180)
    t, p = fb.trend_plunge(fb.c_axis_from_trend_plunge([10.0, 190.0, 359.0], 0.0))
    np.testing.assert_allclose(t, [10.0, 10.0, 179.0], atol=1e-9)
    np.testing.assert_allclose(p, 0.0, atol=1e-12)
    # and so are the two ends of a nearly horizontal axis, whichever side of z = 0
    a = np.array([0.6, -0.8, 1e-14])
    np.testing.assert_array_equal(np.stack(fb.trend_plunge(a)), np.stack(fb.trend_plunge(-a)))


# ----------------------------------------------------------------------------- colour


def test_colours_range_shape_and_limits():
    c = _uniform_axes(500, 1).reshape(5, 100, 3)
    for scheme in ("axial", "directional"):
        rgb = fb.c_axis_colours(c, scheme=scheme)
        assert rgb.shape == (5, 100, 3)
        assert np.all((rgb >= 0) & (rgb <= 1))
    # vertical: white; horizontal: fully saturated
    np.testing.assert_allclose(fb.c_axis_colours(np.array([0.0, 0, 1])), [1, 1, 1], atol=ATOL)
    for v in ([1.0, 0, 0], [0.6, 0.8, 0.0], [-0.6, 0.8, 0.0]):
        rgb = fb.c_axis_colours(np.array(v))
        assert rgb.max() == pytest.approx(1.0) and rgb.min() == pytest.approx(0.0, abs=1e-12)
    # reference hues: N-S red and E-W cyan in the axial look-up, east green-yellow in the
    # directional one (hue 90°)
    np.testing.assert_allclose(fb.c_axis_colours(np.array([0.0, 1, 0])), [1, 0, 0], atol=ATOL)
    np.testing.assert_allclose(fb.c_axis_colours(np.array([1.0, 0, 0])), [0, 1, 1], atol=ATOL)
    np.testing.assert_allclose(fb.c_axis_colours(np.array([1.0, 0, 0]), scheme="directional"),
                               [0.5, 1, 0], atol=ATOL)


def test_colours_axial_symmetry_and_unresolved_dip():
    c = fb.c_axis_from_trend_plunge(np.linspace(0, 359, 60), np.linspace(0, 85, 60))
    mirror = fb.c_axis_from_trend_plunge(np.linspace(0, 359, 60) + 180, np.linspace(0, 85, 60))
    axial = fb.c_axis_colours(c)
    np.testing.assert_allclose(fb.c_axis_colours(-c), axial, atol=ATOL)  # a line
    np.testing.assert_allclose(fb.c_axis_colours(mirror), axial, atol=1e-9)  # dip-blind
    np.testing.assert_allclose(fb.c_axis_colours(c, np.zeros(60, bool)), axial, atol=ATOL)
    # directional: a resolved axis and its mirror differ (except horizontal ones, which
    # are the same line), an unresolved one is grey, not the colour of either candidate
    d = fb.c_axis_colours(c, scheme="directional")
    dm = fb.c_axis_colours(mirror, scheme="directional")
    plunge = np.linspace(0, 85, 60)
    mid = (plunge > 5) & (plunge < 70)  # near the vertical every colour is near white
    assert np.all(np.abs(d - dm).max(axis=-1)[mid] > 0.1)
    np.testing.assert_allclose(d[0], dm[0], atol=1e-9)  # plunge 0: the same line
    un = np.arange(60) % 2 == 0
    du = fb.c_axis_colours(c, ~un, scheme="directional")
    np.testing.assert_allclose(du[un], 0.5)
    np.testing.assert_allclose(du[~un], d[~un])
    # horizontal axes: both ends, either side of z = 0, one colour in both schemes
    h = np.array([[0.6, 0.8, 0.0], [-0.6, -0.8, 0.0], [0.6, 0.8, 1e-13], [-0.6, -0.8, 1e-13]])
    for scheme in ("axial", "directional"):
        rgb = fb.c_axis_colours(h, scheme=scheme)
        np.testing.assert_allclose(rgb, np.broadcast_to(rgb[0], rgb.shape), atol=ATOL)


def test_colours_continuous_across_the_section_plane():
    # the axial look-up has no jump where an axis passes through the horizontal
    eps = 1e-4
    c = np.array([[0.6, 0.8, -eps], [0.6, 0.8, eps]])
    rgb = fb.c_axis_colours(c)
    assert np.abs(rgb[0] - rgb[1]).max() < 1e-3


def test_legend_disk_orientation():
    img = fb._legend_image(n=101, scheme="directional")
    assert img.shape == (101, 101, 4)
    s = np.linspace(-1, 1, 101)
    # origin "lower": row index is Y (north up), column is X (east right)
    for X, Y in [(0.0, 0.7), (0.7, 0.0), (-0.5, -0.5), (0.3, -0.6)]:
        i, j = np.argmin(np.abs(s - Y)), np.argmin(np.abs(s - X))
        c = fb._inverse_lambert(np.array([s[j], s[i]]))
        np.testing.assert_allclose(img[i, j, :3], fb.c_axis_colours(c, scheme="directional"))
        np.testing.assert_allclose(fb._lambert(c), [s[j], s[i]], atol=ATOL)
    t, _ = fb.trend_plunge(fb._inverse_lambert(np.array([0.0, 0.7])))
    assert float(t) == pytest.approx(0.0)  # up is north
    t, _ = fb.trend_plunge(fb._inverse_lambert(np.array([0.7, 0.0])))
    assert float(t) == pytest.approx(90.0)  # right is east
    assert img[0, 0, 3] == 0 and img[50, 50, 3] == 1  # outside the disk transparent


# ----------------------------------------------------------------------------- plots


def test_plot_c_axis_map_runs():
    c = _uniform_axes(12 * 16, 2).reshape(12, 16, 3)
    c[0, 0] = np.nan  # outside the mask: not read
    mask = np.ones((12, 16), bool)
    mask[0, 0] = False
    fig = fb.plot_c_axis_map(c, mask=mask, dip_resolved=np.ones((12, 16), bool),
                             extent_um=(0, 32, 0, 24), title="map")
    assert isinstance(fig, Figure)
    image = fig.axes[0].get_images()[0].get_array()
    np.testing.assert_array_equal(image[0, 0], [0, 0, 0, 1])  # masked: black
    np.testing.assert_allclose(image[3, 4, :3], fb.c_axis_colours(c[3, 4]))
    assert len(fig.axes) == 2  # map and legend
    fig.savefig(__import__("io").BytesIO(), format="png", dpi=40)
    # on a given axes, with the legend as an inset
    fig2 = Figure()
    ax = fig2.add_subplot()
    assert fb.plot_c_axis_map(c, mask=mask, ax=ax, scheme="directional") is fig2
    assert fb.plot_c_axis_map(c[1:], legend=False).axes.__len__() == 1


def _net(fig):
    """The stereonet of a figure (mplstereonet adds a hidden polar axes beside it)."""
    (ax,) = [a for a in fig.axes if isinstance(a, mplstereonet.StereonetAxes)]
    return ax


def _points(ax):
    return [ln for ln in ax.get_lines() if ln.get_marker() == "o"]


def _axes_xy(ax, line):
    xy = np.column_stack(line.get_data())
    return 2 * (ax.transAxes.inverted().transform(ax.transData.transform(xy)) - 0.5)


def test_pole_figure_puts_axes_where_they_belong():
    # known axes: east plunging 30, north-east plunging 45, vertical, south-west 60
    c = np.array([[math.cos(math.radians(30)), 0.0, -0.5],
                  fb.c_axis_from_trend_plunge(45.0, 45.0),
                  [0.0, 0.0, 1.0],
                  fb.c_axis_from_trend_plunge(225.0, 60.0)])
    fig = fb.plot_pole_figure(c, contours=False)
    assert isinstance(fig, Figure)
    ax = _net(fig)
    (line,) = _points(ax)
    got = _axes_xy(ax, line)
    want = fb._lambert(fb._lower_hemisphere(c / np.linalg.norm(c, axis=-1, keepdims=True)))
    np.testing.assert_allclose(got, want, atol=1e-9)
    np.testing.assert_allclose(got[0], [math.sqrt(0.5), 0.0], atol=1e-9)  # east is right
    assert got[1, 0] > 0 and got[1, 1] > 0  # north-east: up and right
    # an unresolved axis is drawn at both candidates
    fig = fb.plot_pole_figure(c[:1], dip_resolved=np.array([False]), contours=False)
    ax = _net(fig)
    (line,) = _points(ax)
    np.testing.assert_allclose(_axes_xy(ax, line), [[math.sqrt(0.5), 0], [-math.sqrt(0.5), 0]],
                               atol=1e-9)


def test_pole_figure_contours_weights_and_density_units():
    c = _cluster(150, 3)
    w = np.random.default_rng(3).uniform(0.5, 2.0, 150)
    w_copy = w.copy()
    fig = Figure()
    ax = fig.add_subplot(projection="equal_area_stereonet")
    assert fb.plot_pole_figure(c, weights=w, ax=ax, title="t") is fig
    np.testing.assert_array_equal(w, w_copy)  # not scaled in place by mplstereonet
    assert any(a.get_label() == "<colorbar>" for a in fig.axes)
    fig.savefig(__import__("io").BytesIO(), format="png", dpi=40)
    # multiples of uniform density: the area mean over the hemisphere is 1 for any
    # sample (up to the grid and the values below ~0.1 reported as 0); a cluster peaks
    for sample in (_uniform_axes(400, 4), c):
        t, p = fb.trend_plunge(sample)
        lon, lat, mud = fb._density_mud(p, t, np.ones(len(sample)))
        mean = np.sum(mud * np.cos(lat)) / np.sum(np.cos(lat))
        assert mean == pytest.approx(1.0, abs=0.05)
    assert mud.max() > 5.0
    t, p = fb.trend_plunge(_uniform_axes(400, 4))
    _, _, mud = fb._density_mud(p, t, np.ones(400))
    assert np.percentile(mud, 90) < 2.0


# ------------------------------------------------------------------ orientation tensor


def test_point_maximum():
    axis = fb.c_axis_from_trend_plunge(120.0, 35.0)
    c = np.tile(axis, (50, 1)) * np.where(np.arange(50) % 3 == 0, -1.0, 2.0)[:, None]
    f = fb.orientation_tensor(c)
    np.testing.assert_allclose(f.eigenvalues, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(f.eigenvectors[0], axis, atol=1e-9)
    assert f.trend_deg[0] == pytest.approx(120.0) and f.plunge_deg[0] == pytest.approx(35.0)
    assert f.woodcock_k == math.inf and f.strength_c == math.inf
    assert f.shape == "cluster"
    assert "cluster" in str(f) and "S1=1.000" in str(f)


def test_great_circle_girdle():
    normal = fb.c_axis_from_trend_plunge(70.0, 20.0)
    f = fb.orientation_tensor(_great_circle(360, normal))
    np.testing.assert_allclose(f.eigenvalues, [0.5, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(f.eigenvectors[2], normal, atol=1e-9)  # pole to the girdle
    assert f.woodcock_k == 0.0 and f.strength_c == math.inf
    assert f.shape == "girdle"


def test_uniform_sample():
    n = 3000
    f = fb.orientation_tensor(_uniform_axes(n, 5))
    # each eigenvalue of a uniform sample: 1/3 within a few sampling errors (~0.006)
    np.testing.assert_allclose(f.eigenvalues, 1 / 3, atol=0.03)
    assert f.eigenvalues.sum() == pytest.approx(1.0)
    assert np.all(np.diff(f.eigenvalues) <= 0)
    assert f.strength_c < 0.2 and math.isfinite(f.woodcock_k)
    assert f.shape == "uniform" and f.uniformity_p > 0.05
    assert f.n == n and f.n_effective == pytest.approx(n)


def test_woodcock_of_noisy_cluster_and_girdle():
    f = fb.orientation_tensor(_cluster(300, 6))
    assert f.woodcock_k > 1 and f.strength_c > 1 and f.shape == "cluster"
    g = _great_circle(300, [0.2, 0.1, 1.0]) + 0.05 * np.random.default_rng(6).normal(
        size=(300, 3))
    f = fb.orientation_tensor(g)
    assert f.woodcock_k < 1 and f.strength_c > 1 and f.shape == "girdle"
    # the closed forms
    k, c = fb._woodcock(np.array([0.6, 0.3, 0.1]))
    assert k == pytest.approx(math.log(2) / math.log(3)) and c == pytest.approx(math.log(6))
    assert fb._woodcock(np.array([1 / 3, 1 / 3, 1 / 3])) == (1.0, 0.0)  # 0/0: 1, not NaN


def test_sign_invariance_and_weights():
    c = _cluster(40, 7, spread=0.5)
    flip = np.where(np.random.default_rng(7).random(40) < 0.5, -1.0, 1.0)[:, None]
    f, g = fb.orientation_tensor(c), fb.orientation_tensor(c * flip * 3.0)
    np.testing.assert_allclose(g.tensor, f.tensor, atol=ATOL)
    np.testing.assert_allclose(g.eigenvectors, f.eigenvectors, atol=1e-9)
    # integer weights = repeated axes; zero weight = left out; only ratios matter
    w = np.arange(40) % 3
    rep = fb.orientation_tensor(np.repeat(c, w, axis=0))
    fw = fb.orientation_tensor(c, w)
    np.testing.assert_allclose(fw.tensor, rep.tensor, atol=ATOL)
    np.testing.assert_allclose(fb.orientation_tensor(c, 7.5 * w).tensor, fw.tensor, atol=ATOL)
    assert fw.n == 40 and fw.n_effective == pytest.approx(w.sum() ** 2 / (w**2).sum())
    np.testing.assert_allclose(np.trace(fw.tensor), 1.0)
    with pytest.raises(ValueError):
        fw.eigenvalues[0] = 0.0  # read-only


def test_bingham_p_value():
    scipy_stats = pytest.importorskip("scipy.stats")
    for x in (0.0, 0.5, 3.0, 11.07, 20.0, 60.0):
        assert fb._chi2_5_sf(x) == pytest.approx(scipy_stats.chi2.sf(x, 5), rel=1e-10, abs=1e-300)


# ------------------------------------------------------------------------- bad inputs


@pytest.mark.parametrize("bad, word", [
    (np.zeros((4, 2)), "c_axis"),
    (np.array([[1.0, 0, 0], [np.nan, 0, 0]]), "c_axis"),
    (np.array([[1.0, 0, 0], [0.0, 0, 0]]), "c_axis"),
    (np.zeros((0, 3)), "c_axis"),
    (np.ones((2, 2, 3)), "c_axis"),
])
def test_orientation_tensor_bad_axes(bad, word):
    with pytest.raises(ValueError, match=word):
        fb.orientation_tensor(bad)


@pytest.mark.parametrize("w", [np.ones(3), -np.ones(4), np.zeros(4),
                               np.array([1.0, np.nan, 1, 1]), np.ones((4, 1))])
def test_bad_weights(w):
    c = _uniform_axes(4, 8)
    with pytest.raises(ValueError, match="weights"):
        fb.orientation_tensor(c, w)
    with pytest.raises(ValueError, match="weights"):
        fb.plot_pole_figure(c, weights=w, contours=False)


def test_bad_inputs_elsewhere():
    c = _uniform_axes(6, 9)
    with pytest.raises(ValueError, match="c_axis"):
        fb.trend_plunge(np.ones(4))
    with pytest.raises(ValueError, match="c_axis"):
        fb.c_axis_colours(np.array([0.0, 0, 0]))
    with pytest.raises(ValueError, match="dip_resolved"):
        fb.c_axis_colours(c, np.ones(5, bool))
    with pytest.raises(ValueError, match="dip_resolved"):
        fb.c_axis_colours(c, np.ones(6))  # not boolean
    with pytest.raises(ValueError, match="scheme"):
        fb.c_axis_colours(c, scheme="rainbow")
    with pytest.raises(ValueError, match="plunge_deg"):
        fb.c_axis_from_trend_plunge(0.0, 95.0)
    with pytest.raises(ValueError, match="trend_deg"):
        fb.c_axis_from_trend_plunge(np.nan, 5.0)
    with pytest.raises(ValueError, match="broadcast"):
        fb.c_axis_from_trend_plunge(np.zeros(3), np.zeros(2))
    m = c.reshape(2, 3, 3)
    with pytest.raises(ValueError, match="c_axis"):
        fb.plot_c_axis_map(c)
    with pytest.raises(ValueError, match="c_axis"):
        fb.plot_c_axis_map(np.where(np.arange(6).reshape(2, 3, 1) == 1, np.nan, m))
    with pytest.raises(ValueError, match="mask"):
        fb.plot_c_axis_map(m, mask=np.ones((3, 2), bool))
    with pytest.raises(ValueError, match="mask"):
        fb.plot_c_axis_map(m, mask=np.ones((2, 3)))
    with pytest.raises(ValueError, match="extent_um"):
        fb.plot_c_axis_map(m, extent_um=(0, 1, 2))
    with pytest.raises(ValueError, match="ax"):
        fb.plot_c_axis_map(m, ax="axes")
    with pytest.raises(ValueError, match="ax"):
        fb.plot_pole_figure(c, ax=Figure().add_subplot())  # not a stereonet
    with pytest.raises(ValueError, match="c_axis"):
        fb.plot_pole_figure(m)
    with pytest.raises(ValueError, match="sigma"):
        fb.plot_pole_figure(c, sigma=0.0)
