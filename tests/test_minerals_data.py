"""The mineral data module: every entry sourced, ranges holding the typical values, signs
consistent with the indices, isotropic entries black between crossed polars."""

import warnings

import numpy as np
import pytest

import tsjax
from tsjax.data import MINERALS, MineralEntry
from tsjax.data.minerals import OPTIC_CLASSES

REQUIRED = (
    "quartz", "calcite", "dolomite", "magnesite", "siderite", "rhodochrosite", "apatite",
    "beryl", "tourmaline", "schorl", "elbaite", "dravite", "zircon", "rutile", "anatase",
    "cassiterite", "corundum", "nepheline", "kalsilite", "scapolite", "marialite",
    "meionite", "vesuvianite", "melilite", "gehlenite", "akermanite", "brucite",
    "chabazite", "alunite", "ice", "leucite", "garnet", "almandine", "pyrope", "grossular",
    "spessartine", "andradite", "spinel", "fluorite", "halite", "sylvite", "analcime",
    "periclase", "sodalite", "volcanic glass",
)
ISOTROPIC = tuple(n for n, e in MINERALS.items() if e.optic_class == "isotropic")
# a little slack for values quoted to three decimals
SLACK = 1e-4


def test_at_least_forty_entries_and_the_required_ones():
    assert len(MINERALS) >= 40
    missing = set(REQUIRED) - set(MINERALS)
    assert not missing, missing
    required_isotropic = set(REQUIRED[REQUIRED.index("garnet"):])
    assert required_isotropic <= set(ISOTROPIC), required_isotropic - set(ISOTROPIC)
    assert MINERALS["leucite"].optic_class == "uniaxial"  # nearly isotropic, δ ≤ 0.001


@pytest.mark.parametrize("name", sorted(MINERALS))
def test_entry_is_complete_and_consistent(name):
    e = MINERALS[name]
    assert isinstance(e, MineralEntry)
    assert isinstance(e.source, str) and len(e.source.strip()) > 10, name
    assert e.optic_class in OPTIC_CLASSES
    assert e.system and isinstance(e.colour, str) and e.colour
    n_o, n_e = e.indices_at_d()
    assert 1.2 < n_o < 3.2 and 1.2 < n_e < 3.2
    ranges = e.index_ranges()
    assert set(ranges) == {"n_o", "n_e"}
    for key, n in (("n_o", n_o), ("n_e", n_e)):
        lo, hi = ranges[key]
        assert lo <= hi and lo - SLACK <= n <= hi + SLACK, (name, key, n, (lo, hi))
    b_lo, b_hi = e.birefringence_bounds()
    assert 0 <= b_lo <= b_hi
    assert b_lo - SLACK <= abs(n_e - n_o) <= b_hi + SLACK, (name, abs(n_e - n_o), b_lo, b_hi)
    if e.optic_class == "isotropic":
        assert e.sign is None and n_o == n_e and (b_lo, b_hi) == (0.0, 0.0)
        assert e.n_o_range == e.n_e_range
    else:
        assert e.sign == ("+" if n_e > n_o else "-"), (name, e.sign, n_o, n_e)
    for member in e.members:
        m = MINERALS[member]
        assert m.optic_class == e.optic_class and not m.members
        for key in ("n_o", "n_e"):
            (glo, ghi), (mlo, mhi) = ranges[key], m.index_ranges()[key]
            assert glo - SLACK <= mlo and mhi <= ghi + SLACK, (name, member, key)


def test_existing_typical_values_unchanged():
    """The values the forward model's tests and examples were written against."""
    constants = {
        "beryl": (1.581, 1.575), "apatite": (1.633, 1.630), "tourmaline": (1.655, 1.630),
        "zircon": (1.925, 1.985), "nepheline": (1.537, 1.533), "dolomite": (1.679, 1.500),
        "magnesite": (1.700, 1.509), "siderite": (1.875, 1.633), "ice": (1.3090, 1.3104),
    }
    for name, (n_o, n_e) in constants.items():
        e = MINERALS[name]
        assert (e.n_o, e.n_e) == (n_o, n_e), name
        assert e.valid_range_nm == (589.3, 589.3)
    for name in ("quartz", "calcite", "corundum", "rutile"):
        assert callable(MINERALS[name].n_o) and callable(MINERALS[name].n_e)


@pytest.mark.parametrize("name", sorted(MINERALS))
def test_mineral_returns_a_uniaxial_material_with_the_data(name):
    m = tsjax.mineral(name)
    e = MINERALS[name]
    assert isinstance(m, tsjax.UniaxialMaterial)
    assert m.name == name and m.source == e.source and m.valid_range_nm == e.valid_range_nm
    if not callable(e.n_o):
        assert e.valid_range_nm == (589.3, 589.3)


def test_isotropic_minerals_are_black_between_crossed_polars():
    assert len(ISOTROPIC) >= 10
    with warnings.catch_warnings():
        # constant-index entries may warn that they carry no dispersion
        warnings.simplefilter("ignore")
        for name in ISOTROPIC:
            plate = tsjax.Plate(tsjax.mineral(name), 30.0, 90.0, 45.0)
            img = tsjax.render(tsjax.Microscope(plate), shape=(1, 1), sampler="quadrature")
            y = float(np.asarray(img.xyz)[..., 1].max())
            # zero up to float32's rounding, of either sign (the crossed intensity is a sum
            # of cosine terms: -3e-10 seen with XLA's optimisations off)
            assert abs(y) < 1e-6, (name, y)


@pytest.mark.parametrize("bad", ["unobtainium", "", "garnets", 3])
def test_bad_names_raise_naming_the_argument(bad):
    with pytest.raises(ValueError, match="name"):
        tsjax.mineral(bad)


def test_names_are_lowercase_and_lookup_is_case_insensitive():
    for name in MINERALS:
        assert name == name.strip().lower()
    assert tsjax.mineral("  Volcanic Glass ").name == "volcanic glass"
    assert tsjax.minerals() == sorted(MINERALS)
