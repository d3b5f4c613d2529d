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
from fitting.identification._likelihood import _apparent
from tsjax.data import MINERALS

SPECIES = tuple(n for n, e in MINERALS.items() if not e.members)
ANISOTROPIC = tuple(n for n in SPECIES if MINERALS[n].optic_class == "uniaxial")
ISOTROPIC = tuple(n for n in SPECIES if MINERALS[n].optic_class == "isotropic")
HIGH_BIREFRINGENCE = ("calcite", "dolomite", "magnesite", "siderite", "rhodochrosite",
                      "rutile", "cassiterite", "xenotime")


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
    for other in ANISOTROPIC:
        o = MINERALS[other]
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
    assert distinct >= 3
    assert distinct_first == distinct
    assert passed >= 0.9 * len(ANISOTROPIC), (passed, len(ANISOTROPIC))


def test_isotropic_grains_rank_isotropic_minerals_on_top():
    rng = np.random.default_rng(2)
    ev = [fitting.Evidence(retardation_nm=abs(x), retardation_sigma_nm=3.0)
          for x in rng.normal(0.0, 3.0, 6)]
    r = fitting.identify(*ev)
    top = [n for n, _ in r.ranking[:len(ISOTROPIC)]]
    assert set(top) == set(ISOTROPIC)
    assert sum(p for n, p in r.ranking if n in ISOTROPIC) > 0.99
    assert not r.no_good_match
    # and a clearly birefringent grain rules them out
    r = fitting.identify(*ev, fitting.Evidence(retardation_nm=250.0, retardation_sigma_nm=5.0))
    assert MINERALS[r.best].optic_class == "uniaxial"


def test_high_order_white_ranks_carbonates_and_rutile_first():
    ev = [fitting.Evidence(lower_bound_nm=2500.0, retardation_sigma_nm=100.0)] * 5
    r = fitting.identify(*ev)
    assert {n for n, _ in r.ranking[:8]} == set(HIGH_BIREFRINGENCE)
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
    assert MINERALS[minus.best].sign == "-"
    assert plus.probability("quartz") > 20 * minus.probability("quartz")
    assert minus.probability("corundum") > 20 * plus.probability("corundum")
    ev = [fitting.Evidence(retardation_nm=x, retardation_sigma_nm=3.0)
          for x in (30.0, 70.0, 100.0, 115.0, 120.0)]
    minus, plus = fitting.identify(*ev, sign="-"), fitting.identify(*ev, sign="+")
    assert minus.best == "nepheline"
    assert plus.best not in ("nepheline", "kalsilite")
    assert MINERALS[plus.best].sign_varies
    # a sign on the evidence itself counts the same as the argument
    signed = [fitting.Evidence(retardation_nm=e.retardation_nm,
                               retardation_sigma_nm=e.retardation_sigma_nm, sign="-")
              for e in ev[:1]] + ev[1:]
    assert fitting.identify(*signed).ranking == minus.ranking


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
