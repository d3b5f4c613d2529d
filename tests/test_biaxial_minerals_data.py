"""The biaxial mineral data and the composition series: every entry sourced and complete,
ranges holding the typical values, signs and 2V consistent with the indices, groups
spanning their members, and the series functions following the handbooks."""

import math

import jax
import numpy as np
import pytest

import tsjax
from tsjax.data import BIAXIAL_MINERALS, BiaxialEntry
from tsjax.data.biaxial_minerals import ALIASES, SERIES, two_v_z_deg

REQUIRED = (
    # named by the issue
    "olivine", "forsterite", "fayalite", "plagioclase", "albite", "oligoclase", "andesine",
    "labradorite", "bytownite", "anorthite", "orthopyroxene", "enstatite", "ferrosilite",
    "hypersthene", "diopside", "hedenbergite", "augite", "pigeonite", "hornblende",
    "muscovite", "biotite", "phlogopite", "lepidolite", "paragonite", "k-feldspar",
    "orthoclase", "sanidine", "microcline", "gypsum", "aragonite", "topaz", "kyanite",
    "sillimanite", "andalusite", "epidote", "staurolite", "cordierite",
    # the common ones of thin sections
    "aegirine", "aegirine-augite", "jadeite", "omphacite", "spodumene", "wollastonite",
    "rhodonite", "tremolite", "actinolite", "glaucophane", "riebeckite", "arfvedsonite",
    "kaersutite", "cummingtonite", "anthophyllite", "gedrite", "chlorite", "clinochlore",
    "chamosite", "talc", "pyrophyllite", "serpentine", "antigorite", "chrysotile",
    "lizardite", "kaolinite", "anhydrite", "barite", "celestine", "clinozoisite", "zoisite",
    "allanite", "piemontite", "titanite", "monazite", "chloritoid", "prehnite",
    "pumpellyite", "lawsonite", "sapphirine", "axinite", "datolite", "heulandite",
    "natrolite", "stilbite", "lazulite",
    # the first three
    "muscovite", "gypsum", "olivine_fo90",
)
STRONGLY_COLOURED = ("biotite", "hornblende", "glaucophane", "riebeckite", "aegirine",
                     "piemontite", "staurolite", "chloritoid", "allanite", "hypersthene")
SYSTEMS = ("orthorhombic", "monoclinic", "triclinic", "trigonal", "monoclinic or triclinic",
           "monoclinic or trigonal")
# indices quoted to three or four decimals
SLACK_N = 1e-4
# the acute 2V from the typical indices against the handbook's: the typical n_β was chosen
# consistent with the handbook 2V wherever its third decimal was uncertain, so a few
# degrees suffice (2V moves ~5° for 0.001 in n_β at low birefringence)
SLACK_2V = 3.0


def _two_v(e):
    return two_v_z_deg(*e.indices_at_d())


def test_at_least_sixty_three_entries_and_the_required_ones():
    assert len(BIAXIAL_MINERALS) >= 63
    missing = set(REQUIRED) - set(BIAXIAL_MINERALS)
    assert not missing, missing
    assert tsjax.biaxial_minerals() == sorted(BIAXIAL_MINERALS)
    # the uniaxial list is unchanged and disjoint
    assert tsjax.minerals() == sorted(tsjax.data.MINERALS)
    assert not set(BIAXIAL_MINERALS) & set(tsjax.data.MINERALS)


@pytest.mark.parametrize("name", sorted(BIAXIAL_MINERALS))
def test_entry_is_complete_and_consistent(name):
    e = BIAXIAL_MINERALS[name]
    assert isinstance(e, BiaxialEntry)
    assert name == name.strip().lower()
    assert isinstance(e.source, str) and len(e.source.strip()) > 10, name
    assert e.optic_class == "biaxial" and e.system in SYSTEMS, (name, e.system)
    assert isinstance(e.colour, str) and e.colour.strip(), name
    assert e.pleochroism.strip() and e.dispersion.strip() and e.extinction.strip(), name
    assert e.valid_range_nm == (589.3, 589.3)
    assert e.sign in ("+", "-") and e.two_v_about == ("z" if e.sign == "+" else "x")
    a, b, g = e.indices_at_d()
    assert 1.3 < a <= b <= g < 3.0, (name, a, b, g)
    ranges = e.index_ranges()
    assert set(ranges) == {"n_alpha", "n_beta", "n_gamma"}
    for key, n in zip(("n_alpha", "n_beta", "n_gamma"), (a, b, g), strict=True):
        lo, hi = ranges[key]
        assert lo <= hi and lo - SLACK_N <= n <= hi + SLACK_N, (name, key, n, (lo, hi))
    # the ranges are ordered as the indices are
    assert ranges["n_alpha"][0] <= ranges["n_beta"][0] <= ranges["n_gamma"][0], name
    assert ranges["n_alpha"][1] <= ranges["n_beta"][1] <= ranges["n_gamma"][1], name
    b_lo, b_hi = e.birefringence_bounds()
    assert 0 <= b_lo <= b_hi
    assert b_lo - SLACK_N <= g - a <= b_hi + SLACK_N, (name, g - a, b_lo, b_hi)
    # and lies within the corners of the index ranges
    corner_lo = max(0.0, ranges["n_gamma"][0] - ranges["n_alpha"][1])
    corner_hi = ranges["n_gamma"][1] - ranges["n_alpha"][0]
    assert corner_lo - 1e-3 <= b_lo and b_hi <= corner_hi + 1e-3, (name, b_lo, b_hi)


@pytest.mark.parametrize("name", sorted(BIAXIAL_MINERALS))
def test_sign_and_two_v_follow_from_the_typical_indices(name):
    e = BIAXIAL_MINERALS[name]
    m = tsjax.biaxial_mineral(name)
    # the sign the typical indices imply is the entry's (its typical sign where it varies)
    assert m.optic_sign == e.sign, (name, m.optic_sign, e.sign)
    tz = float(m.two_v_deg())
    assert abs(tz - _two_v(e)) < 1e-6  # the plain-Python relation agrees with JAX's
    acute = float(m.acute_two_v_deg())
    lo, hi = e.two_v_handbook_deg
    assert 0.0 <= lo <= hi <= 90.0, name
    assert lo - SLACK_2V <= acute <= hi + SLACK_2V, (name, acute, (lo, hi))
    z_lo, z_hi = e.two_v_z_bounds()
    assert 0.0 <= z_lo <= z_hi <= 180.0
    assert z_lo - SLACK_2V <= tz <= z_hi + SLACK_2V, (name, tz, (z_lo, z_hi))
    if e.sign_varies:
        # the 2V_z range straddles 90° (through 2V = 90°, or through 0° as in chlorite)
        assert z_lo < 90.0 < z_hi, (name, z_lo, z_hi)
    else:
        # 2V_z stays on the sign's side of 90°, and agrees with the acute range
        assert (z_hi <= 90.0) if e.sign == "+" else (z_lo >= 90.0), (name, z_lo, z_hi)
        acute_range = (z_lo, z_hi) if e.sign == "+" else (180.0 - z_hi, 180.0 - z_lo)
        assert acute_range[0] >= lo - SLACK_2V and acute_range[1] <= hi + SLACK_2V, name


def test_strongly_coloured_minerals_give_pleochroism_per_vibration_direction():
    for name in STRONGLY_COLOURED:
        p = BIAXIAL_MINERALS[name].pleochroism
        assert all(axis in p for axis in ("X", "Y", "Z")), (name, p)
        assert BIAXIAL_MINERALS[name].colour != "colourless", name


@pytest.mark.parametrize("name", sorted(n for n, e in BIAXIAL_MINERALS.items() if e.members))
def test_groups_span_their_members(name):
    e = BIAXIAL_MINERALS[name]
    g_ranges = e.index_ranges()
    g_b = e.birefringence_bounds()
    g_z = e.two_v_z_bounds()
    assert len(e.members) >= 2
    for member in e.members:
        m = BIAXIAL_MINERALS[member]
        assert not m.members and m.system in e.system, (name, member)
        for key, (mlo, mhi) in m.index_ranges().items():
            glo, ghi = g_ranges[key]
            assert glo - SLACK_N <= mlo and mhi <= ghi + SLACK_N, (name, member, key)
        m_b = m.birefringence_bounds()
        assert g_b[0] - SLACK_N <= m_b[0] and m_b[1] <= g_b[1] + SLACK_N, (name, member)
        m_z = m.two_v_z_bounds()
        assert g_z[0] - SLACK_2V <= m_z[0] and m_z[1] <= g_z[1] + SLACK_2V, (name, member)


def test_the_first_three_entries_are_unchanged():
    """The values the forward model's tests were written against."""
    first = {
        "muscovite": (1.560, 1.594, 1.599, "monoclinic", "-", (30.0, 47.0)),
        "gypsum": (1.5205, 1.5226, 1.5296, "monoclinic", "+", (58.0, 58.0)),
        "olivine_fo90": (1.655, 1.672, 1.690, "orthorhombic", "+", (85.0, 90.0)),
    }
    for name, (a, b, g, system, sign, two_v) in first.items():
        e = BIAXIAL_MINERALS[name]
        assert (e.n_alpha, e.n_beta, e.n_gamma, e.system, e.sign) == (a, b, g, system, sign)
        assert e.two_v_handbook_deg == two_v and e.valid_range_nm == (589.3, 589.3)
    # the positional form older code uses still builds an entry
    e = BiaxialEntry(1.5, 1.6, 1.7, "src", (589.3, 589.3), "monoclinic", "-", (80.0, 90.0),
                     note="n")
    assert e.note == "n" and e.optic_class == "biaxial" and e.members == ()
    assert e.index_ranges()["n_beta"] == (1.6, 1.6)
    assert e.birefringence_bounds() == pytest.approx((0.2, 0.2))
    assert e.two_v_z_bounds() == (90.0, 100.0)


@pytest.mark.parametrize("name", sorted(BIAXIAL_MINERALS))
def test_biaxial_mineral_returns_the_data(name):
    m = tsjax.biaxial_mineral(f"  {name.upper()} ")
    e = BIAXIAL_MINERALS[name]
    assert isinstance(m, tsjax.BiaxialMaterial)
    assert m.name == name and m.source == e.source and m.valid_range_nm == e.valid_range_nm
    got = [float(n) for n in m.indices(589.3)]
    assert got == [e.n_alpha, e.n_beta, e.n_gamma]


def test_aliases_and_bad_names():
    for alias, name in ALIASES.items():
        assert name in BIAXIAL_MINERALS and alias not in BIAXIAL_MINERALS
        assert tsjax.biaxial_mineral(alias).name == name
    assert tsjax.biaxial_mineral("Sphene").name == "titanite"
    for bad in ("unobtainium", "", "quartz", 3, None):
        with pytest.raises(ValueError, match="name"):
            tsjax.biaxial_mineral(bad)


# ------------------------------------------------------------------------------------------
# the composition series

SERIES_FUNCTIONS = {"olivine": (tsjax.olivine, "fo"), "plagioclase": (tsjax.plagioclase, "an"),
                    "orthopyroxene": (tsjax.orthopyroxene, "en")}


def _indices(m):
    return np.array([float(n) for n in m.indices(589.3)])


@pytest.mark.parametrize("series", sorted(SERIES))
def test_series_tables_are_consistent(series):
    s = SERIES[series]
    x = np.asarray(s.composition)
    assert x[0] == 0.0 and x[-1] == 100.0 and np.all(np.diff(x) > 0)
    cols = [np.asarray(c) for c in (s.n_alpha, s.n_beta, s.n_gamma, s.two_v_z_deg)]
    assert all(len(c) == len(x) for c in cols)
    a, b, g, tz = cols
    assert np.all(a <= b) and np.all(b <= g)
    # each index falls with the Mg (olivine, orthopyroxene) or rises with the Ca content
    for c in (a, b, g):
        assert np.all(np.diff(c) > 0) if series == "plagioclase" else np.all(np.diff(c) < 0)
    # n_β follows the tabulated 2V_z curve, row by row
    for row in zip(a, b, g, tz, strict=True):
        assert abs(two_v_z_deg(*row[:3]) - row[3]) < 1.0, (series, row)
    assert s.source.strip() and s.note.strip() and s.variable == SERIES_FUNCTIONS[series][1]


def test_olivine_end_members_and_sign_change():
    np.testing.assert_allclose(_indices(tsjax.olivine(100)), [1.635, 1.651, 1.670], atol=1e-12)
    np.testing.assert_allclose(_indices(tsjax.olivine(0.0)), [1.827, 1.869, 1.879], atol=1e-12)
    for name, fo in (("forsterite", 100), ("fayalite", 0)):
        e = BIAXIAL_MINERALS[name]
        np.testing.assert_allclose(_indices(tsjax.olivine(fo)), e.indices_at_d(), atol=1e-12)
    # the handbooks: forsterite 2V_z 82°, fayalite 2V_x 47°
    assert abs(float(tsjax.olivine(100).two_v_deg()) - 82.0) < 5.0
    assert abs(float(tsjax.olivine(0).acute_two_v_deg()) - 47.0) < 5.0
    fo = np.linspace(0.0, 100.0, 101)
    idx = np.array([_indices(tsjax.olivine(float(f))) for f in fo])
    assert np.all(np.diff(idx, axis=0) < 0)  # every index falls with Fo, monotonically
    tz = np.array([float(tsjax.olivine(float(f)).two_v_deg()) for f in fo])
    assert np.all(np.diff(tz) < 0)
    # positive above ~Fo85, negative below; Fo90 agrees with the existing entry
    assert [tsjax.olivine(f).optic_sign for f in (100, 95, 90, 80, 50, 0)] == list("+++---")
    change = fo[np.argmax(tz < 90.0)]
    assert 80.0 <= change <= 90.0, change
    np.testing.assert_allclose(_indices(tsjax.olivine(90)),
                               BIAXIAL_MINERALS["olivine_fo90"].indices_at_d(), atol=2e-3)


def test_plagioclase_end_members_indices_and_signs():
    """Albite 1.527/1.531/1.538, An30 ≈ 1.543/1.547/1.551, An50 ≈ 1.554/1.558/1.562,
    anorthite 1.577/1.585/1.590 (DHZ, Nesse), and the alternating sign."""
    for an, want in ((0, (1.527, 1.531, 1.538)), (30, (1.543, 1.547, 1.551)),
                     (50, (1.554, 1.558, 1.562)), (100, (1.577, 1.585, 1.590))):
        np.testing.assert_allclose(_indices(tsjax.plagioclase(an)), want, atol=1.0e-3)
    an = np.linspace(0.0, 100.0, 201)
    idx = np.array([_indices(tsjax.plagioclase(float(x))) for x in an])
    assert np.all(np.diff(idx, axis=0) > 0)  # every index rises with An
    # the handbooks' signs: albite +, oligoclase −, andesine ±, labradorite +,
    # bytownite −, anorthite −
    signs = {5: "+", 20: "-", 25: "-", 33: "-", 45: "+", 60: "+", 65: "+", 85: "-", 95: "-",
             100: "-"}
    for x, sign in signs.items():
        assert tsjax.plagioclase(x).optic_sign == sign, (x, sign)
    for name in ("albite", "oligoclase", "labradorite", "bytownite", "anorthite"):
        e = BIAXIAL_MINERALS[name]
        lo, hi = (float(v) for v in e.composition.replace("An", "").split("–"))
        mid = tsjax.plagioclase(0.5 * (lo + hi))
        assert mid.optic_sign == e.sign, name
        assert not e.sign_varies or name in ("oligoclase", "bytownite"), name
    assert BIAXIAL_MINERALS["andesine"].sign_varies
    # the acute 2V stays large (≥ 75°) across the series, as the handbooks show
    acute = np.array([float(tsjax.plagioclase(float(x)).acute_two_v_deg()) for x in an])
    assert acute.min() >= 75.0 and acute.max() <= 90.0


def test_orthopyroxene_signs():
    np.testing.assert_allclose(_indices(tsjax.orthopyroxene(100)), [1.650, 1.6517, 1.658],
                               atol=1e-12)
    np.testing.assert_allclose(_indices(tsjax.orthopyroxene(0)), [1.768, 1.7729, 1.788],
                               atol=1e-12)
    assert [tsjax.orthopyroxene(x).optic_sign for x in (100, 95, 80, 50, 20, 5, 0)] == \
        list("++---++")
    assert abs(float(tsjax.orthopyroxene(50).acute_two_v_deg()) - 50.0) < 3.0
    en = np.linspace(0.0, 100.0, 101)
    idx = np.array([_indices(tsjax.orthopyroxene(float(x))) for x in en])
    assert np.all(np.diff(idx, axis=0) < 0)
    for name, en in (("enstatite", 90), ("hypersthene", 70), ("ferrosilite", 30)):
        e = BIAXIAL_MINERALS[name]
        np.testing.assert_allclose(_indices(tsjax.orthopyroxene(en)), e.indices_at_d(),
                                   atol=1e-4)


@pytest.mark.parametrize("series", sorted(SERIES_FUNCTIONS))
def test_series_functions_return_named_materials(series):
    fn, arg = SERIES_FUNCTIONS[series]
    m = fn(np.float64(42.5))
    assert isinstance(m, tsjax.BiaxialMaterial) and m.name.startswith(series)
    assert "42.5" in m.name and m.source.strip() and m.valid_range_nm == (589.3, 589.3)
    np.testing.assert_allclose(_indices(m), SERIES[series].at(42.5), atol=1e-12)
    assert _indices(fn(50)).tolist() == _indices(fn(50.0)).tolist()


@pytest.mark.parametrize("series", sorted(SERIES_FUNCTIONS))
def test_series_functions_are_differentiable(series):
    fn, _ = SERIES_FUNCTIONS[series]
    for x in (15.0, 55.0):
        d = jax.grad(lambda c: fn(c).n_beta(589.3))(x)
        eps = 1e-3
        fd = (float(fn(x + eps).n_beta(589.3)) - float(fn(x - eps).n_beta(589.3))) / (2 * eps)
        assert math.isfinite(float(d)) and abs(float(d) - fd) < 1e-9, (series, x, d, fd)
    # inside jit the checks are skipped and the value still comes through
    out = jax.jit(lambda c: fn(c).n_gamma(589.3))(30.0)
    assert abs(float(out) - float(fn(30.0).n_gamma(589.3))) < 1e-12


@pytest.mark.parametrize("series", sorted(SERIES_FUNCTIONS))
@pytest.mark.parametrize("bad", [-0.1, 100.5, float("nan"), float("inf"), "50", None, True,
                                 [10.0, 20.0], np.array([1.0, 2.0]), 3 + 1j])
def test_series_functions_reject_bad_input_naming_the_argument(series, bad):
    fn, arg = SERIES_FUNCTIONS[series]
    with pytest.raises(ValueError, match=rf"^{arg} "):
        fn(bad)
