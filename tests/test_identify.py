"""Naming the mineral (`fitting.identify`): the likelihood against brute-force Monte Carlo,
the database's own minerals recognised from synthetic grains, isotropic and high-order
evidence, the optic sign, the no-good-match test, fit results as evidence, bad inputs."""

import json
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

import fitting
from fitting.identification._identify import bayes_classifier
from fitting.identification._likelihood import _apparent, entry
from tsjax.data import BIAXIAL_MINERALS, MINERALS

SPECIES = tuple(n for table in (MINERALS, BIAXIAL_MINERALS) for n, e in table.items()
                if not e.members)
ANISOTROPIC = tuple(n for n in SPECIES if entry(n).optic_class == "uniaxial")
ISOTROPIC = tuple(n for n in SPECIES if entry(n).optic_class == "isotropic")
# every species whose retardation at 30 µm can pass 2500 nm by a wide margin (δ ≥ 0.1)
HIGH_BIREFRINGENCE = ("calcite", "dolomite", "magnesite", "siderite", "rhodochrosite",
                      "rutile", "cassiterite", "xenotime", "aragonite", "strontianite",
                      "witherite", "cerussite", "titanite", "brookite")


def _grains(name, n, rng, noise=0.02, thickness_um=30.0):
    """Retardations of ``n`` grains of ``name`` at random orientations (cos t uniform),
    with relative noise, as Evidence."""
    n_o, n_e = MINERALS[name].indices_at_d()
    g = 1e3 * thickness_um * _apparent(n_o, n_e, rng.uniform(size=n))
    g = np.abs(g * (1 + noise * rng.standard_normal(n)))
    return [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=noise * x + 1.0) for x in g]


def _confusable(name, tol):
    """Other species whose (widened) birefringence range comes within ``tol`` (relative) of
    this one's typical birefringence, with a compatible sign."""
    e = MINERALS[name]
    n_o, n_e = e.indices_at_d()
    d = abs(n_e - n_o)
    out = []
    for other in SPECIES:
        o = entry(other)
        if o.optic_class == "isotropic":
            continue
        if other == name or not (o.sign == e.sign or o.sign_varies or e.sign_varies):
            continue
        lo, hi = o.birefringence_bounds()
        if lo - 5e-4 <= d * (1 + tol) and hi + 5e-4 >= d * (1 - tol):
            out.append(other)
    return out


# ------------------------------------------------------------------------------------------
# The likelihood


@pytest.mark.parametrize(("name", "gamma", "sigma"), [
    ("quartz", 200.0, 5.0), ("quartz", 268.0, 3.0), ("calcite", 5100.0, 50.0),
    ("tourmaline", 500.0, 10.0), ("leucite", 5.0, 2.0), ("nepheline", 100.0, 0.0),
])
def test_likelihood_matches_brute_force_monte_carlo(name, gamma, sigma):
    """The grid likelihood against sampling orientation (cos t uniform), composition
    (uniform across the widened range, n_o with it) and thickness N(30, 3) directly."""
    rng = np.random.default_rng(0)
    e = MINERALS[name]
    lo, hi = e.birefringence_bounds()
    lo, hi = max(lo - 5e-4, 0.0), hi + 5e-4
    (a, b) = e.index_ranges()["n_o"]
    n = 1_000_000
    c = rng.uniform(size=n)
    n_o = a + c * (b - a)
    n_e = n_o + (1 if e.sign == "+" else -1) * (lo + c * (hi - lo))
    g = 1e3 * rng.normal(30.0, 3.0, n) * _apparent(n_o, n_e, rng.uniform(size=n))
    s = math.hypot(sigma, 1.0)
    mc = np.mean(np.exp(-0.5 * ((gamma - g) / s) ** 2)) / (s * math.sqrt(2 * math.pi))
    r = fitting.identify(fitting.Evidence(retardation_nm=gamma, retardation_sigma_nm=sigma),
                         minerals=[name])
    assert math.exp(r.log_likelihood[name]) == pytest.approx(mc, rel=0.02)


def test_posterior_is_normalised_and_fast():
    rng = np.random.default_rng(1)
    ev = _grains("quartz", 10, rng)
    fitting.identify(*ev)  # warm the per-mineral grids
    t = time.perf_counter()
    r = fitting.identify(*ev, sign="+")
    elapsed = time.perf_counter() - t
    p = np.array([q for _, q in r.ranking])
    assert len(r.ranking) == len(SPECIES) and np.all(p >= 0)
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(p) <= 0)
    assert elapsed < 0.25  # ~30 ms here for ten grains and the whole database


# ------------------------------------------------------------------------------------------
# Recognising the database's own minerals


@pytest.mark.parametrize(("thickness_um", "tol", "seed"), [(None, 0.3, 0), (30.0, 0.1, 1)])
def test_synthetic_grains_are_recognised(thickness_um, tol, seed):
    """Twelve grains at random orientations, 2 % noise, the mineral's sign; the thickness
    30 µm, unknown (30 ± 3 assumed, so minerals within ±30 % can swap) or given (±10 %).
    A mineral no other comes near must come first; one with one or two near neighbours in
    the top 3; one with more, within 1 + their number. Random orientations occasionally
    hide the largest retardation, so 90 % must pass, and every clean case."""
    rng = np.random.default_rng(seed)
    passed, distinct_first, distinct = 0, 0, 0
    for name in ANISOTROPIC:
        r = fitting.identify(*_grains(name, 12, rng), sign=MINERALS[name].sign,
                             thickness_um=thickness_um)
        rank = [n for n, _ in r.ranking].index(name) + 1
        near = _confusable(name, tol)
        limit = 1 if not near else (3 if len(near) <= 2 else 1 + len(near))
        passed += rank <= limit
        if not near:
            distinct += 1
            distinct_first += rank == 1
        assert not r.no_good_match, name
    assert distinct >= 1  # with the biaxial minerals, most have neighbours
    assert distinct_first == distinct
    assert passed >= 0.9 * len(ANISOTROPIC), (passed, len(ANISOTROPIC))


def test_isotropic_grains_rank_isotropic_minerals_on_top():
    rng = np.random.default_rng(2)
    ev = [fitting.Evidence(retardation_nm=abs(x), retardation_sigma_nm=3.0)
          for x in rng.normal(0.0, 3.0, 6)]
    r = fitting.identify(*ev)
    # every isotropic mineral ranks above every mineral whose birefringence cannot fall
    # below 0.003 (10 nm at 30 µm, 3 σ)
    names = [n for n, _ in r.ranking]
    clear = [names.index(n) for n in SPECIES if entry(n).birefringence_bounds()[0] > 3e-3]
    assert max(names.index(n) for n in ISOTROPIC) < min(clear)
    assert sum(p for n, p in r.ranking if n in ISOTROPIC) > 0.9
    assert not r.no_good_match
    # and a clearly birefringent grain rules them out
    r = fitting.identify(*ev, fitting.Evidence(retardation_nm=250.0, retardation_sigma_nm=5.0))
    assert entry(r.best).optic_class in ("uniaxial", "biaxial")


def test_high_order_white_ranks_carbonates_and_rutile_first():
    ev = [fitting.Evidence(lower_bound_nm=2500.0, retardation_sigma_nm=100.0)] * 5
    r = fitting.identify(*ev)
    top = {n for n, _ in r.ranking[:len(HIGH_BIREFRINGENCE)]}
    assert top == set(HIGH_BIREFRINGENCE), top ^ set(HIGH_BIREFRINGENCE)
    assert sum(p for n, p in r.ranking if n in HIGH_BIREFRINGENCE) > 0.99
    # a high-order fit result reads as the same bound
    fit = SimpleNamespace(params={"retardation_nm": 2500.0},
                          uncertainty={"retardation_nm": 100.0}, kind="orthoscopic",
                          high_order=True, sign=None)
    r2 = fitting.identify(*[fit] * 5)
    assert r2.ranking[0][0] == r.ranking[0][0]
    assert r2.log_likelihood["calcite"] == pytest.approx(r.log_likelihood["calcite"])


def test_optic_sign_separates_minerals_of_like_birefringence():
    """Quartz (+) against corundum, marialite, beryl (−) at δ ≈ 0.009; nepheline (−)
    against sign-varying chabazite and vesuvianite at δ ≈ 0.004."""
    ev = [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=5.0)
          for x in (80.0, 150.0, 230.0, 262.0, 270.0)]
    plus, minus, none = (fitting.identify(*ev, sign=s) for s in ("+", "-", None))
    assert plus.best == "quartz" and none.best == "quartz"
    assert entry(minus.best).sign == "-"
    assert plus.probability("quartz") > 20 * minus.probability("quartz")
    assert minus.probability("corundum") > 20 * plus.probability("corundum")
    ev = [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=3.0)
          for x in (30.0, 70.0, 100.0, 115.0, 120.0)]
    minus, plus = fitting.identify(*ev, sign="-"), fitting.identify(*ev, sign="+")
    assert minus.best == "nepheline"
    assert plus.best not in ("nepheline", "kalsilite")
    assert plus.probability("nepheline") < 0.05 * plus.probability(plus.best)
    # a sign on the evidence itself counts the same as the argument
    signed = [fitting.Evidence(retardation_nm=e.retardation_nm,
                               retardation_sigma_nm=e.retardation_sigma_nm, sign="-")
              for e in ev[:1]] + ev[1:]
    assert fitting.identify(*signed).ranking == minus.ranking


def test_pleochroism_tells_biotite_from_muscovite():
    """Micas of like birefringence: seen pleochroic, biotite (strong) outranks muscovite
    (none) many times over; seen not, the other way round. The classes follow the data's
    words."""
    from fitting.identification._likelihood import PLEOCHROIC_P, pleochroism_class

    ev = [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=20.0)
          for x in (900.0, 1300.0, 1450.0)]
    seen, unseen, none = (fitting.identify(*ev, pleochroic=v) for v in (True, False, None))
    ratio = lambda r: r.probability("biotite") / r.probability("muscovite")
    assert ratio(seen) > 20 * ratio(none) and ratio(none) > 5 * ratio(unseen)
    assert seen.probability("biotite") > seen.probability("muscovite")
    assert unseen.probability("muscovite") > unseen.probability("biotite")
    for name, cls in (("biotite", "strong"), ("muscovite", "none"), ("hornblende", "moderate"),
                      ("quartz", "none"), ("tourmaline", "strong"), ("beryl", "variable"),
                      ("enstatite", "variable"), ("rutile", "weak")):
        assert pleochroism_class(entry(name).pleochroism) == cls, name
    assert PLEOCHROIC_P["none"] < PLEOCHROIC_P["variable"] < PLEOCHROIC_P["strong"]
    with pytest.raises(ValueError, match="pleochroic"):
        fitting.identify(*ev, pleochroic="yes")


# ------------------------------------------------------------------------------------------
# No good match, exact evidence


def test_no_good_match_for_impossible_birefringence():
    r = fitting.identify(fitting.Evidence(birefringence=0.5, birefringence_sigma=0.01),
                         sign="+")
    assert r.no_good_match and r.p_value < 1e-3 and r.best == "rutile"
    assert "rutile" in r.mismatch and "no good match" in r.table()
    good = fitting.identify(fitting.Evidence(birefringence=0.0091, birefringence_sigma=3e-4),
                            sign="+")
    assert not good.no_good_match and good.best == "quartz" and good.mismatch == ""
    # a measured sign that contradicts every candidate
    r = fitting.identify(fitting.Evidence(retardation_nm=5000.0, retardation_sigma_nm=50.0),
                         sign="+", minerals=["calcite", "dolomite"])
    assert r.no_good_match and "sign" in r.mismatch


def test_exact_evidence_gives_finite_posteriors():
    """The Bayes classifier that knows the true retardations: σ = 0 (1 nm floor), and
    evidence no mineral can give, without NaN."""
    n_o, n_e = MINERALS["quartz"].indices_at_d()
    true = 30e3 * _apparent(n_o, n_e, np.array([0.05, 0.3, 0.6, 0.9]))
    r = bayes_classifier(true, 30.0, sign="+")
    p = np.array([q for _, q in r.ranking])
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0)
    assert r.best == "quartz" and not r.no_good_match
    for ev in ([1e6, 3.0], [0.0, 0.0], [1e-9]):
        r = bayes_classifier(ev, 30.0)
        assert all(math.isfinite(q) for _, q in r.ranking)
        assert all(math.isfinite(v) for v in r.log_likelihood.values())
    assert bayes_classifier([1e6], 30.0).best == "rutile"
    assert bayes_classifier([1e6], 30.0).no_good_match
    assert MINERALS[bayes_classifier([0.0, 0.0, 0.0], 30.0).best].optic_class == "isotropic"


def test_other_measurements():
    # a birefringence·thickness product from a figure of an unknown material, 30 ± 3 µm
    r = fitting.identify(fitting.Evidence(birefringence_thickness_nm=5160.0,
                                          birefringence_thickness_sigma_nm=50.0), sign="-")
    assert r.best in ("calcite", "dolomite") and not r.no_good_match
    # a retardation at a known tilt: 90° gives the full birefringence
    r = fitting.identify(fitting.Evidence(retardation_nm=1800.0, retardation_sigma_nm=20.0,
                                          tilt_deg=90.0, tilt_sigma_deg=2.0),
                         thickness_um=30.0, sign="+")
    assert r.best == "zircon"
    # the mean index separates fluorite from garnet among isotropic grains
    ev = [fitting.Evidence(retardation_nm=0.0, retardation_sigma_nm=2.0)] * 3
    r = fitting.identify(*ev, fitting.Evidence(n_mean=1.434, n_mean_sigma=0.003))
    assert r.best == "fluorite"
    r = fitting.identify(*ev, fitting.Evidence(n_mean=1.83, n_mean_sigma=0.005))
    assert r.best == "almandine"


# ------------------------------------------------------------------------------------------
# Fit results, dicts, the result object


def test_fit_results_and_dicts_as_evidence():
    ortho = SimpleNamespace(params={"retardation_nm": 270.0, "thickness_um": 30.0,
                                    "tilt_deg": 80.0},
                            uncertainty={"retardation_nm": 5.0, "thickness_um": 0.0},
                            kind="orthoscopic", sign="+", high_order=False,
                            fitted=("tilt_deg",))
    r = fitting.identify(ortho)
    assert r.evidence[0].retardation_nm == 270.0 and r.evidence[0].thickness_um == 30.0
    assert r.evidence[0].tilt_deg is None  # an orthoscopic tilt assumes a material
    assert r.thickness.endswith("from the evidence")
    assert r.best == "quartz"
    cono = SimpleNamespace(params={"birefringence": 0.172, "birefringence_thickness_nm":
                                   5160.0, "retardation_nm": 4000.0, "n_mean": 1.57,
                                   "tilt_deg": 30.0},
                           uncertainty={"birefringence": 0.004, "n_mean": None,
                                        "retardation_nm": 30.0},
                           kind="conoscopic", sign="-")
    r = fitting.identify(cono)
    ev = r.evidence[0]
    assert ev.birefringence == 0.172 and ev.birefringence_thickness_nm is None
    assert ev.retardation_nm is None and ev.n_mean == 1.57
    assert r.best == "calcite"
    assumed = SimpleNamespace(params={"birefringence": 0.172, "retardation_nm": 3000.0},
                              uncertainty={"birefringence": 0.0, "retardation_nm": 0.0},
                              kind="conoscopic", sign=None)
    with pytest.raises(ValueError, match=r"evidence\[0\].*no usable"):
        fitting.identify(assumed)  # everything held fixed: nothing was measured
    d = fitting.identify({"retardation_nm": 270.0, "retardation_sigma_nm": 5.0, "sign": "+"})
    assert d.ranking == fitting.identify(fitting.Evidence(
        retardation_nm=270.0, retardation_sigma_nm=5.0), sign="+").ranking


def test_result_table_and_dict():
    rng = np.random.default_rng(3)
    r = fitting.identify(*_grains("calcite", 6, rng), sign="-",
                         minerals=["Calcite", "dolomite", "quartz", "calcite"])
    assert [n for n, _ in r.ranking][0] == "calcite" and len(r.ranking) == 3
    text = str(r)
    assert "calcite" in text and "0.1715-0.1725" in text and text == r.table()
    d = r.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["ranking"][0][0] == "calcite" and d["no_good_match"] is False
    assert r.probability("quartz") < 1e-6 and r.probability("garnet") == 0.0
    assert "30 ± 3" in r.thickness
    iso = fitting.identify(fitting.Evidence(retardation_nm=0.0), minerals=["garnet"])
    assert "garnet" in iso.table() and "iso" in iso.table()


# ------------------------------------------------------------------------------------------
# Bad inputs


def test_bad_inputs_raise_naming_the_argument():
    ok = fitting.Evidence(retardation_nm=100.0)
    with pytest.raises(ValueError, match="evidence"):
        fitting.identify()
    with pytest.raises(ValueError, match="minerals.*unobtainium"):
        fitting.identify(ok, minerals=["quartz", "unobtainium"])
    with pytest.raises(ValueError, match="minerals"):
        fitting.identify(ok, minerals=[])
    with pytest.raises(ValueError, match="sign"):
        fitting.identify(ok, sign="positive")
    with pytest.raises(ValueError, match="thickness_um"):
        fitting.identify(ok, thickness_um=-30.0)
    with pytest.raises(ValueError, match="thickness_um"):
        fitting.identify(ok, thickness_um=(30.0, float("nan")))
    with pytest.raises(ValueError, match="retardation_nm"):
        fitting.Evidence(retardation_nm=-1.0)
    with pytest.raises(ValueError, match="retardation_sigma_nm"):
        fitting.Evidence(retardation_nm=1.0, retardation_sigma_nm=float("nan"))
    with pytest.raises(ValueError, match="birefringence"):
        fitting.Evidence(birefringence=float("inf"))
    with pytest.raises(ValueError, match="n_mean"):
        fitting.Evidence(n_mean=0.0)
    with pytest.raises(ValueError, match="sign"):
        fitting.Evidence(retardation_nm=1.0, sign="x")
    with pytest.raises(ValueError, match="no measurement"):
        fitting.Evidence()
    with pytest.raises(ValueError, match="one or the other"):
        fitting.Evidence(retardation_nm=1.0, lower_bound_nm=2.0)
    with pytest.raises(ValueError, match=r"evidence\[1\].*unknown keys"):
        fitting.identify(ok, {"retardation": 3.0})
    with pytest.raises(ValueError, match=r"evidence\[0\].*retardation_nm"):
        fitting.identify({"retardation_nm": -3.0})
    with pytest.raises(ValueError, match=r"evidence\[0\].*retardation_nm"):
        fitting.identify(SimpleNamespace(params={"retardation_nm": float("nan")},
                                         uncertainty={}, kind="orthoscopic"))
    with pytest.raises(ValueError, match=r"evidence\[0\]"):
        fitting.identify(42)


# ------------------------------------------------------------------------------------------
# Biaxial minerals and the 2V


def _wave_normal_indices(n, k):
    """(n_fast, n_slow) of unit wave normals ``k`` (..., 3) in the indicatrix frame, from
    the Fresnel equation in wave-normal form, a quadratic in u = 1/n²:
    Σ_i k_i² Π_{j≠i} (u − a_j) = 0, a_j = 1/n_j² (independent of the likelihood's
    section eigenvalues)."""
    a = 1.0 / np.asarray(n, float) ** 2
    k2 = k * k
    b = -(k2[..., 0] * (a[1] + a[2]) + k2[..., 1] * (a[0] + a[2]) + k2[..., 2] * (a[0] + a[1]))
    c = k2[..., 0] * a[1] * a[2] + k2[..., 1] * a[0] * a[2] + k2[..., 2] * a[0] * a[1]
    disc = np.sqrt(np.maximum(b * b - 4 * c, 0.0))
    return 1 / np.sqrt((-b + disc) / 2), 1 / np.sqrt((-b - disc) / 2)


def _random_normals(rng, n):
    k = rng.standard_normal((n, 3))
    return k / np.linalg.norm(k, axis=-1, keepdims=True)


def test_biaxial_section_birefringence_against_the_fresnel_quadratic_and_uniaxial_limit():
    from fitting.identification._likelihood import _biaxial_apparent
    rng = np.random.default_rng(5)
    k = _random_normals(rng, 500)
    n = np.array([1.52, 1.56, 1.58])
    fast, slow = _wave_normal_indices(n, k)
    got = _biaxial_apparent(*(np.array([v]) for v in n), k)[0]
    np.testing.assert_allclose(got, slow - fast, rtol=1e-9, atol=1e-13)
    # n_α = n_β: uniaxial positive, axis Z; n_β = n_γ: negative, axis X
    got = _biaxial_apparent(np.array([1.544]), np.array([1.544]), np.array([1.553]), k)[0]
    np.testing.assert_allclose(got, _apparent(1.544, 1.553, k[:, 2]), atol=1e-13)
    got = _biaxial_apparent(np.array([1.486]), np.array([1.658]), np.array([1.658]), k)[0]
    np.testing.assert_allclose(got, _apparent(1.658, 1.486, k[:, 0]), atol=1e-13)


@pytest.mark.parametrize(("name", "gamma", "sigma"), [
    ("augite", 450.0, 8.0), ("muscovite", 900.0, 20.0), ("albite", 150.0, 4.0),
])
def test_biaxial_likelihood_matches_brute_force_monte_carlo(name, gamma, sigma):
    """Sampling wave normals uniformly on the sphere (the Fresnel quadratic), compositions
    (n_α, n_β across their ranges, n_γ = n_α + δ, δ across the widened range) and the
    thickness N(30, 3) directly, against the likelihood's 32 quantiles × 12 nodes."""
    rng = np.random.default_rng(0)
    e = BIAXIAL_MINERALS[name]
    lo, hi = e.birefringence_bounds()
    lo, hi = max(lo - 5e-4, 1e-6), hi + 5e-4
    r = e.index_ranges()
    m = 400_000
    c = rng.uniform(size=m)
    n_a = r["n_alpha"][0] + c * (r["n_alpha"][1] - r["n_alpha"][0])
    n_g = n_a + lo + c * (hi - lo)
    n_b = np.clip(r["n_beta"][0] + c * (r["n_beta"][1] - r["n_beta"][0]), n_a, n_g)
    fast, slow = _wave_normal_indices(np.stack([n_a, n_b, n_g]), _random_normals(rng, m))
    g = 1e3 * rng.normal(30.0, 3.0, m) * (slow - fast)
    s = math.hypot(sigma, 1.0)
    mc = np.mean(np.exp(-0.5 * ((gamma - g) / s) ** 2)) / (s * math.sqrt(2 * math.pi))
    got = fitting.identify(fitting.Evidence(retardation_nm=gamma, retardation_sigma_nm=sigma),
                           minerals=[name])
    assert math.exp(got.log_likelihood[name]) == pytest.approx(mc, rel=0.03)


def _biaxial_grains(name, n, rng, noise=0.02):
    e = BIAXIAL_MINERALS[name]
    fast, slow = _wave_normal_indices(e.indices_at_d(), _random_normals(rng, n))
    g = np.abs(30e3 * (slow - fast) * (1 + noise * rng.standard_normal(n)))
    return [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=noise * x + 1.0) for x in g]


def test_two_v_and_sign_name_biaxial_minerals_and_tell_quartz_from_feldspar():
    """Twelve grains of a biaxial mineral with its sign and a 2V read to ±3°: the mineral
    in the top 3 for most of the rock-formers (10 of these 12 here; amphiboles and
    cordierite have neighbours of like birefringence, sign and 2V); and quartz's
    retardations, which the plagioclases, gypsum and the melilites give as well, rise to
    the uniaxial minerals' top once the figure says 2V = 0, and fall below 10⁻³ at 80°."""
    rng = np.random.default_rng(7)
    names = ("augite", "gypsum", "aragonite", "topaz", "kyanite", "sillimanite",
             "andalusite", "epidote", "staurolite", "cordierite", "muscovite", "hornblende")
    hits = 0
    for name in names:
        e = BIAXIAL_MINERALS[name]
        v = float(np.mean(e.two_v_handbook_deg))
        r = fitting.identify(*_biaxial_grains(name, 12, rng), sign=e.sign, two_v_deg=(v, 3.0))
        hits += name in [n for n, _ in r.ranking[:3]]
        assert not r.no_good_match, name
    assert hits >= 0.75 * len(names), hits
    ev = _grains("quartz", 8, rng)
    plain = fitting.identify(*ev, sign="+")
    uniaxial = fitting.identify(*ev, sign="+", two_v_deg=(0.0, 2.0))
    wide = fitting.identify(*ev, sign="+", two_v_deg=(80.0, 3.0))
    assert "quartz" in [n for n, _ in uniaxial.ranking[:2]]
    biaxial = lambda r: sum(p for n, p in r.ranking if entry(n).optic_class == "biaxial")
    assert biaxial(plain) > 0.5 and biaxial(uniaxial) < 0.1, (biaxial(plain),
                                                              biaxial(uniaxial))
    assert uniaxial.probability("quartz") > 4 * plain.probability("quartz")
    assert entry(wide.best).optic_class == "biaxial" and wide.probability("quartz") < 1e-3
    # the 2V as an item's own evidence counts as the argument does
    own = [fitting.Evidence(retardation_nm=ev[0].retardation_nm,
                            retardation_sigma_nm=ev[0].retardation_sigma_nm,
                            two_v_deg=0.0, two_v_sigma_deg=2.0)] + ev[1:]
    assert fitting.identify(*own, sign="+").ranking == uniaxial.ranking
    assert "2V" in uniaxial.table() and "biaxial" not in uniaxial.table()


def test_two_v_inputs_and_an_isotropic_mineral_with_a_figure():
    with pytest.raises(ValueError, match="two_v_deg"):
        fitting.Evidence(two_v_deg=95.0)
    with pytest.raises(ValueError, match="two_v_deg"):
        fitting.identify(fitting.Evidence(retardation_nm=10.0), two_v_deg=-3.0)
    with pytest.raises(ValueError, match="two_v_deg"):
        fitting.identify(fitting.Evidence(retardation_nm=10.0), two_v_deg=(40.0, float("nan")))
    r = fitting.identify(fitting.Evidence(retardation_nm=1.0, retardation_sigma_nm=1.0),
                         two_v_deg=40.0, minerals=["fluorite", "halite"])
    assert r.no_good_match and "2V" in r.mismatch
    with pytest.raises(ValueError, match="minerals: unknown mineral"):
        fitting.identify(fitting.Evidence(retardation_nm=10.0), minerals=["unobtainium"])
    # biaxial names (and their aliases) are candidates
    r = fitting.identify(fitting.Evidence(retardation_nm=300.0), minerals=["quartz", "sphene"])
    assert {n for n, _ in r.ranking} == {"quartz", "titanite"}


def test_two_e_is_mallards_and_names_minerals_as_two_v_does():
    """A measured 2E in air counts against each mineral's range of 2 asin(n_β sin V) over
    its 2V and n_β ranges: for biaxial minerals whose optic axes leave into air, the
    2E of their typical indices lies in their own range (its full density), and a 2E
    15° past the range's widened edge counts strongly against them."""
    from fitting.identification._likelihood import (
        TWO_E_TOLERANCE_DEG,
        _cached_row,
        two_e_deg,
    )

    assert two_e_deg(40.0, 1.6) == pytest.approx(
        2 * math.degrees(math.asin(1.6 * math.sin(math.radians(20.0)))))
    assert two_e_deg(85.0, 1.65) == 180.0  # n_β sin V > 1: no 2E in air
    tried = 0
    for name in ("muscovite", "anthophyllite", "stilbite", "gypsum", "orthoclase"):
        e = BIAXIAL_MINERALS[name]
        v = float(np.mean(e.two_v_handbook_deg))
        two_e = two_e_deg(v, float(e.n_beta))
        if two_e >= 180.0:
            continue
        tried += 1
        row = _cached_row(name, id(entry(name)))
        assert row.two_e_lo <= two_e <= row.two_e_hi, (name, row.two_e_lo, two_e)
        width = row.two_e_hi - row.two_e_lo + 2 * TWO_E_TOLERANCE_DEG
        ll_in = fitting.identify(fitting.Evidence(two_e_deg=two_e, two_e_sigma_deg=1.0),
                                 minerals=[name]).log_likelihood[name]
        assert ll_in == pytest.approx(-math.log(width), abs=0.3), name  # inside: 1/width
        out = row.two_e_hi + TWO_E_TOLERANCE_DEG + 15.0
        out = out if out <= 180.0 else row.two_e_lo - TWO_E_TOLERANCE_DEG - 15.0
        ll_out = fitting.identify(fitting.Evidence(two_e_deg=out, two_e_sigma_deg=1.0),
                                  minerals=[name]).log_likelihood[name]
        assert ll_in - ll_out > 20, (name, ll_in, ll_out)
    assert tried >= 3
    # a 2E far outside a mineral's range counts against it
    res = fitting.identify(fitting.Evidence(two_e_deg=20.0, two_e_sigma_deg=1.0),
                           minerals=["muscovite", "quartz"])
    assert res.ranking[0][0] == "quartz" or res.log_likelihood["muscovite"] < -5


def test_a_biaxial_fit_of_an_unknown_material_gives_its_two_e_not_its_two_v():
    def fit(fitted):
        return SimpleNamespace(
            kind="conoscopic", params=dict(two_v_deg=40.0, two_e_deg=66.0, n_mean=1.6,
                                           birefringence_thickness_nm=900.0),
            uncertainty=dict(two_v_deg=5.0, two_e_deg=0.5, n_mean=0.2,
                             birefringence_thickness_nm=5.0),
            fitted=fitted, sign="-", high_order=False)

    ev = fitting.identify(fit(("n_mean", "two_v_deg"))).evidence[0]
    assert ev.two_e_deg == 66.0 and ev.two_v_deg is None
    ev = fitting.identify(fit(("two_v_deg",))).evidence[0]  # the mean index given
    assert ev.two_v_deg == 40.0 and ev.two_e_deg is None
    with pytest.raises(ValueError, match="two_e_deg"):
        fitting.Evidence(two_e_deg=200.0)
    with pytest.raises(ValueError, match="two_e_deg"):
        fitting.identify(fitting.Evidence(sign="+"), two_e_deg=(190.0, 1.0))
