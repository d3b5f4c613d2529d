"""Minerals, dispersion formulas and uniaxial materials: handbook values, physical
behaviour of the dispersion, gradients and argument checks."""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import FD_RTOL, cast

import tsjax

NA_D_NM = 589.3

REQUIRED = (
    "quartz", "calcite", "corundum", "rutile", "beryl", "apatite", "tourmaline", "zircon",
    "nepheline", "dolomite", "magnesite", "siderite", "ice",
)
POSITIVE = ("quartz", "zircon", "ice")
NEGATIVE = (
    "calcite", "dolomite", "beryl", "apatite", "tourmaline", "nepheline", "magnesite",
    "siderite",
)
# Minerals whose entries carry a dispersion formula (not a constant at 589.3 nm).
DISPERSIVE = ("quartz", "calcite", "corundum", "rutile")


@eqx.filter_jit
def _evaluate(formula, wavelength_nm):
    return formula(wavelength_nm)


def ev(formula, wavelength_nm):
    """``formula(wavelength_nm)`` compiled as one program (eager JAX compiles every small
    op separately, which dominates the run time of these tests)."""
    return _evaluate(formula, jnp.asarray(wavelength_nm))


def bir(material, wavelength_nm):
    return ev(material.birefringence, wavelength_nm)


VIS_NM = np.linspace(400.0, 700.0, 61)


@functools.cache
def table(name):
    """(n_o, n_e) of mineral ``name`` at 589.3 nm and on VIS_NM, as numpy arrays."""
    m = tsjax.mineral(name)
    lam = np.concatenate([[NA_D_NM], VIS_NM])
    return np.asarray(ev(m.n_o, lam)), np.asarray(ev(m.n_e, lam))


def at_d(name):
    n_o, n_e = table(name)
    return float(n_o[0]), float(n_e[0])


# ------------------------------------------------------------------------------------------
# Look-up


def test_minerals_lists_the_required_ones_sorted():
    names = tsjax.minerals()
    assert names == sorted(names)
    missing = set(REQUIRED) - set(names)
    assert not missing, f"missing minerals: {missing}"


@pytest.mark.parametrize("spelling", ["quartz", "Quartz", "QUARTZ", " qUaRtZ "])
def test_mineral_is_case_insensitive(spelling):
    m = tsjax.mineral(spelling)
    assert isinstance(m, tsjax.UniaxialMaterial)
    assert m.name == "quartz"
    np.testing.assert_array_equal(ev(m.n_o, NA_D_NM), table("quartz")[0][0])
    np.testing.assert_array_equal(ev(m.n_e, NA_D_NM), table("quartz")[1][0])


@pytest.mark.parametrize("name", REQUIRED)
def test_mineral_metadata(name):
    m = tsjax.mineral(name)
    assert isinstance(m, tsjax.UniaxialMaterial)
    assert m.name == name
    assert isinstance(m.source, str) and m.source.strip()
    assert m.source != "user-supplied"
    lo, hi = m.valid_range_nm
    assert 0 < lo <= hi < np.inf
    assert lo <= NA_D_NM <= hi  # every entry is valid at the sodium D line
    n_o, n_e = at_d(name)
    assert 1.2 < n_o < 3.2 and 1.2 < n_e < 3.2


def test_distinct_minerals_have_distinct_indices():
    pairs = {at_d(n) for n in REQUIRED}
    assert len(pairs) == len(REQUIRED)


# ------------------------------------------------------------------------------------------
# Handbook values at the sodium D line (589.3 nm), independent of the library's data.
#
# quartz:   n_o 1.5443, n_e 1.5534 (CRC Handbook of Chemistry and Physics, "Index of
#           refraction of selected birefringent crystals"; Deer, Howie & Zussman)
# calcite:  n_o 1.6584, n_e 1.4864 (CRC Handbook, same table)
# sapphire: n_o 1.7681, n_e 1.7600 (Malitson & Dodge, JOSA 62, 1405 (1972), measured)
# rutile:   n_o 2.613,  n_e 2.909  (DeVore, JOSA 41, 416 (1951); CRC Handbook)

HANDBOOK = [
    ("quartz", "n_o", 1.5443, 3e-4),
    ("quartz", "n_e", 1.5534, 3e-4),
    ("calcite", "n_o", 1.6584, 3e-4),
    ("calcite", "n_e", 1.4864, 3e-4),
    ("corundum", "n_o", 1.7681, 5e-4),
    ("corundum", "n_e", 1.7600, 5e-4),
    ("rutile", "n_o", 2.613, 3e-3),
    ("rutile", "n_e", 2.909, 3e-3),
]


@pytest.mark.parametrize(("name", "ray", "expected", "tol"), HANDBOOK)
def test_handbook_indices_at_sodium_d(name, ray, expected, tol):
    n = at_d(name)[ray == "n_e"]
    assert abs(n - expected) <= tol, f"{name} {ray}(589.3 nm) = {n:.5f}, handbook {expected}"


def _malitson_dodge(b, c_um, lam_um):
    """n² − 1 = Σ B_i λ²/(λ² − C_i²), typed out from the paper, independently of tsjax."""
    lam2 = np.asarray(lam_um)[:, None] ** 2
    return np.sqrt(1 + (np.asarray(b) * lam2 / (lam2 - np.asarray(c_um) ** 2)).sum(-1))


LAM_VIS_UM = np.array([0.4, 0.5, 0.5893, 0.7])


def test_corundum_ordinary_index_against_malitson_dodge_formula():
    ref = _malitson_dodge((1.4313493, 0.65054713, 5.3414021), (0.0726631, 0.1193242, 18.028251),
                          LAM_VIS_UM)
    got = ev(tsjax.mineral("corundum").n_o, LAM_VIS_UM * 1e3)
    np.testing.assert_allclose(got, ref, rtol=1e-7)


def test_corundum_extraordinary_index_against_malitson_dodge_formula():
    ref = _malitson_dodge((1.5039759, 0.55069141, 6.5927379), (0.0740288, 0.1216529, 20.072248),
                          LAM_VIS_UM)
    got = ev(tsjax.mineral("corundum").n_e, LAM_VIS_UM * 1e3)
    np.testing.assert_allclose(got, ref, rtol=1e-7)


@pytest.mark.parametrize("name", POSITIVE)
def test_optically_positive(name):
    n_o, n_e = at_d(name)
    assert n_e > n_o


@pytest.mark.parametrize("name", NEGATIVE)
def test_optically_negative(name):
    n_o, n_e = at_d(name)
    assert n_e < n_o
    # and the material's own birefringence agrees with the indices
    assert float(bir(tsjax.mineral(name), NA_D_NM)) == pytest.approx(n_e - n_o, abs=1e-15)


# ------------------------------------------------------------------------------------------
# Dispersion over the visible


@pytest.mark.parametrize("name", DISPERSIVE)
def test_normal_dispersion_over_the_visible(name):
    for n in table(name):
        n = n[1:]
        assert n.shape == VIS_NM.shape and np.all(np.isfinite(n))
        assert np.all(np.diff(n) < 0), f"{name}: n does not decrease with λ"
        # and the curve bends the right way (dn/dλ → 0 towards the red)
        assert np.all(np.diff(n, 2) > 0)


def test_dispersive_entries_are_formulas_not_constants():
    for name in DISPERSIVE:
        n_o = table(name)[0][1:]
        assert n_o[0] - n_o[-1] > 5e-3, name


def test_quartz_birefringence_decreases_towards_red():
    q = tsjax.mineral("quartz")
    d400, d700 = (float(x) for x in bir(q, [400.0, 700.0]))
    assert d400 > d700 > 0
    # about 0.0095 → 0.0089 (Ghosh 1999): a real but small change
    assert 0.0085 < d700 < d400 < 0.0100


def test_calcite_birefringence_magnitude():
    c = tsjax.mineral("calcite")
    assert -0.180 < float(bir(c, NA_D_NM)) < -0.165


# ------------------------------------------------------------------------------------------
# UniaxialMaterial and the formulas


@pytest.mark.parametrize("shape", [(), (5,), (2, 3), (4, 1, 2)])
def test_constants_broadcast_to_wavelength_shape(shape):
    m = tsjax.UniaxialMaterial(n_o=1.5, n_e=1.6)
    lam = jnp.full(shape, 550.0)
    n_o, n_e = ev(m.n_o, lam), ev(m.n_e, lam)
    assert n_o.shape == shape and n_e.shape == shape
    np.testing.assert_array_equal(n_o, np.full(shape, 1.5))
    np.testing.assert_array_equal(n_e, np.full(shape, 1.6))
    np.testing.assert_allclose(bir(m, lam), np.full(shape, 0.1), rtol=1e-14)


def test_constant_adopts_the_wavelength_dtype():
    m = tsjax.UniaxialMaterial(n_o=1.5, n_e=1.6)
    assert m.n_o(jnp.ones(3, jnp.float32)).dtype == jnp.float32  # eager
    assert ev(m.n_o, jnp.ones(3, jnp.float32)).dtype == jnp.float32
    assert ev(m.n_o, jnp.ones(3, jnp.float64)).dtype == jnp.float64


def test_formulas_in_float32_after_cast():
    """A float32 scene (what `render` uses): cast the material, the index stays float32."""
    q = cast(tsjax.mineral("quartz"), jnp.float32)
    lam = jnp.linspace(400.0, 700.0, 7, dtype=jnp.float32)
    n = ev(q.n_o, lam)
    assert n.dtype == jnp.float32
    np.testing.assert_allclose(n, ev(tsjax.mineral("quartz").n_o, lam.astype(jnp.float64)),
                               rtol=1e-6)


def test_callable_indices():
    m = tsjax.UniaxialMaterial(n_o=lambda lam: 1.5 + 1e3 / lam**2, n_e=lambda lam: 1.7 - lam * 0)
    lam = np.array([450.0, 600.0])
    np.testing.assert_allclose(ev(m.n_o, lam), 1.5 + 1e3 / lam**2, rtol=1e-14)
    np.testing.assert_allclose(bir(m, lam), 0.2 - 1e3 / lam**2,
                               rtol=1e-12)


LAM_NM = np.array([420.0, 589.3, 690.0])


def test_sellmeier_against_hand_formula():
    a, b, c = 1.2, np.array([1.0, 0.8]), np.array([0.01, 90.0])
    s = tsjax.Sellmeier(a=a, b=tuple(b), c=tuple(c))
    lam = LAM_NM * 1e-3
    ref = np.sqrt(a + (b * lam[:, None] ** 2 / (lam[:, None] ** 2 - c)).sum(-1))
    np.testing.assert_allclose(ev(s, LAM_NM), ref, rtol=1e-13)


def test_inverse_pole_against_hand_formula():
    a, b, c = 5.913, np.array([0.2441]), np.array([0.0803])
    f = tsjax.InversePole(a=a, b=tuple(b), c=tuple(c))
    lam = LAM_NM * 1e-3
    ref = np.sqrt(a + (b / (lam[:, None] ** 2 - c)).sum(-1))
    np.testing.assert_allclose(ev(f, LAM_NM), ref, rtol=1e-13)


def test_cauchy_two_terms_is_a_plus_b_over_lambda_squared():
    A, B = 1.5046, 0.00420
    f = tsjax.Cauchy((A, B))
    lam_um = LAM_NM * 1e-3
    np.testing.assert_allclose(ev(f, LAM_NM), A + B / lam_um**2, rtol=1e-14)


def test_cauchy_three_terms():
    A, B, C = 1.7, 0.01, 2e-4
    f = tsjax.Cauchy((A, B, C))
    lam_um = LAM_NM * 1e-3
    np.testing.assert_allclose(ev(f, LAM_NM), A + B / lam_um**2 + C / lam_um**4,
                               rtol=1e-14)


def test_constant_formula():
    f = tsjax.Constant(1.544)
    out = ev(f, LAM_NM)
    assert out.shape == LAM_NM.shape
    np.testing.assert_array_equal(out, np.full(3, 1.544))


def test_formulas_accept_python_scalars_and_keep_shape():
    """Called eagerly, as a user would: a Python float gives a 0-d index, an array its
    own shape."""
    quartz = tsjax.mineral("quartz").n_o
    n = quartz(550.0)
    assert jnp.shape(n) == () and n.dtype == jnp.float64
    assert float(quartz(550)) == float(n)  # an int wavelength too
    for f in (tsjax.mineral("rutile").n_e, tsjax.Cauchy((1.5, 0.004)), quartz):
        out = ev(f, jnp.full((2, 3), 550.0))
        assert out.shape == (2, 3)
        np.testing.assert_allclose(out, np.full((2, 3), float(ev(f, 550.0))), rtol=1e-15)


def test_material_of_formulas():
    n_o = tsjax.Cauchy((1.5, 0.004))
    n_e = tsjax.Sellmeier(a=1.0, b=(1.3,), c=(0.01,))
    m = tsjax.UniaxialMaterial(n_o=n_o, n_e=n_e, name="x", source="test", valid_range_nm=(1, 2))
    assert m.n_o is n_o and m.n_e is n_e
    np.testing.assert_allclose(bir(m, 550.0), ev(n_e, 550.0) - ev(n_o, 550.0), rtol=1e-15)


# ------------------------------------------------------------------------------------------
# Gradients


def _perturbed(formula, field, i, delta):
    """``formula`` with coefficient ``field[i]`` moved by ``delta`` (``i`` ignored for a
    scalar coefficient)."""
    old = np.asarray(getattr(formula, field), dtype=float)
    new = old.copy()
    if new.ndim:
        new[i] += delta
    else:
        new = new + delta
    return eqx.tree_at(lambda f: getattr(f, field), formula, jnp.asarray(new))


def test_grad_wrt_sellmeier_coefficients_matches_finite_differences():
    s0 = tsjax.mineral("quartz").n_e
    g = eqx.filter_jit(jax.grad(lambda s: s(550.0)))(s0)
    for field in ("a", "b", "c"):
        gf = np.atleast_1d(np.asarray(getattr(g, field)))
        assert np.all(np.isfinite(gf)), field
        base = np.atleast_1d(np.asarray(getattr(s0, field), dtype=float))
        for i in range(base.size):
            h = 1e-6 * max(1.0, abs(base[i]))
            up = float(ev(_perturbed(s0, field, i, h), 550.0))
            down = float(ev(_perturbed(s0, field, i, -h), 550.0))
            np.testing.assert_allclose(gf[i], (up - down) / (2 * h), rtol=FD_RTOL, atol=1e-10,
                                       err_msg=f"{field}[{i}]")
    # the signs are physical: a stronger or a redder UV pole raises n
    assert float(g.b[0]) > 0 and float(g.c[0]) > 0


def test_grad_through_traced_birefringence_is_one():
    d = jax.grad(lambda dn: tsjax.UniaxialMaterial(n_o=1.5, n_e=1.5 + dn).birefringence(550.0))
    assert float(d(0.01)) == pytest.approx(1.0, abs=1e-14)
    assert float(jax.jit(d)(0.2)) == pytest.approx(1.0, abs=1e-14)


def test_grad_wrt_wavelength_matches_finite_difference():
    f = tsjax.mineral("calcite").n_o
    g = float(jax.jit(jax.grad(f))(550.0))
    up, down = (float(x) for x in ev(f, [550.0 + 1e-3, 550.0 - 1e-3]))
    fd = (up - down) / 2e-3
    assert g < 0
    np.testing.assert_allclose(g, fd, rtol=1e-6)


# ------------------------------------------------------------------------------------------
# Bad input


def test_unknown_mineral_names_argument_and_lists_known():
    with pytest.raises(ValueError) as info:
        tsjax.mineral("unobtainium")
    msg = str(info.value)
    assert "name" in msg and "unobtainium" in msg
    for known in ("quartz", "calcite", "zircon"):
        assert known in msg


@pytest.mark.parametrize("bad", [3, None, 3.5, b"quartz", ["quartz"]])
def test_non_string_mineral_name_raises(bad):
    with pytest.raises(ValueError, match="name"):
        tsjax.mineral(bad)


@pytest.mark.parametrize(
    ("kwargs", "arg"),
    [
        (dict(n_o=float("nan"), n_e=1.5), "n_o"),
        (dict(n_o=1.5, n_e=float("inf")), "n_e"),
        (dict(n_o=0.5, n_e=1.5), "n_o"),
        (dict(n_o=1.5, n_e=-2.0), "n_e"),
    ],
)
def test_bad_constant_indices_raise_naming_the_argument(kwargs, arg):
    with pytest.raises(ValueError, match=arg):
        tsjax.UniaxialMaterial(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "arg", "where"),
    [
        # a formula whose index falls below 1 at the blue end of the visible
        (dict(n_o=lambda lam: 1.2 - 1e-3 * (780.0 - lam), n_e=1.5), "n_o", "380 nm"),
        # a callable giving NaN beyond a pole inside the valid range
        (dict(n_o=1.5, n_e=lambda lam: jnp.sqrt(1.0 + 1.2 * lam**2 / (lam**2 - 500.0**2)),
              valid_range_nm=(400.0, 700.0)), "n_e", "400 nm"),
        # an absorption law that turns negative in the red (past 713 nm)
        (dict(n_o=1.6, n_e=1.5, kappa_o=lambda lam: 1e-3 - 3e-6 * (lam - 380.0),
              kappa_e=0.0), "kappa_o", "730 nm"),
        (dict(n_o=1.544, n_e=1.553, rotatory_power=lambda lam: jnp.inf * lam), "rotatory_power",
         "380 nm"),
    ],
)
def test_bad_index_laws_raise_naming_the_argument_and_wavelength(kwargs, arg, where):
    """Laws (formulas, callables) are checked as constants are, over the visible part of
    their valid range, and the error says where they fail."""
    with pytest.raises(ValueError, match=f"{arg} must be finite.* at {where}"):
        tsjax.UniaxialMaterial(**kwargs)


def test_index_laws_are_checked_on_their_valid_range_and_not_when_traced():
    # a pole outside the valid range is not the material's concern
    pole = lambda lam: jnp.sqrt(1.0 + 1.2 * lam**2 / (lam**2 - 350.0**2))
    m = tsjax.UniaxialMaterial(n_o=pole, n_e=1.6, valid_range_nm=(400.0, 1000.0))
    assert np.isfinite(float(m.n_o(550.0)))
    with pytest.raises(ValueError, match="kappa_beta"):
        tsjax.BiaxialMaterial(1.5, 1.55, 1.6, kappa_alpha=0.0, kappa_gamma=0.0,
                              kappa_beta=lambda lam: 5e-4 - 1e-6 * lam)
    # built inside a jit, a law's values are traced: nothing to check, nothing raised
    n = jax.jit(lambda a: tsjax.UniaxialMaterial(n_o=lambda lam: a + 0 * lam, n_e=1.6)
                .n_o(550.0))(0.5)
    assert float(n) == pytest.approx(0.5)


def test_isotropic_material_checks_its_index():
    assert float(tsjax.IsotropicMaterial(1.54).n(550.0)) == pytest.approx(1.54)
    with pytest.raises(ValueError, match="n"):
        tsjax.IsotropicMaterial(float("nan"))
