"""The public surface: exports, the `fitting` layer's independence, the lazy start-up,
scene objects as pytrees, and the data module's metadata."""

import inspect
import json
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tsjax
from tsjax.data import MINERALS, MineralEntry

REPO = Path(__file__).resolve().parents[1]


def test_all_names_resolve():
    assert len(tsjax.__all__) == len(set(tsjax.__all__)), "duplicates in __all__"
    missing = [n for n in tsjax.__all__ if not hasattr(tsjax, n)]
    assert not missing
    for name in tsjax.__all__:
        obj = getattr(tsjax, name)
        assert obj is not None, name
        if callable(obj) and not isinstance(obj, types.ModuleType):
            assert inspect.getdoc(obj), f"tsjax.{name} has no docstring"


def test_public_functions_and_classes_are_exported():
    """Every public class or function defined in a tsjax module and re-exported at the top
    level is listed in __all__ (nothing reachable at `tsjax.X` is accidentally private)."""
    names = {n: getattr(tsjax, n) for n in dir(tsjax)}  # the lazy names loaded too
    public = {
        n for n, v in names.items()
        if not n.startswith("_") and (inspect.isclass(v) or inspect.isfunction(v))
        and getattr(v, "__module__", "").startswith("tsjax")
    }
    assert public <= set(tsjax.__all__), public - set(tsjax.__all__)


def test_fitting_imports_documented_without_stubs():
    import fitting

    assert inspect.getdoc(fitting)
    assert "tsjax" in fitting.__doc__
    stubs = []
    for name in fitting.__all__:
        obj = getattr(fitting, name)
        if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        try:
            src = inspect.getsource(obj)
        except (OSError, TypeError):
            continue
        body = textwrap.dedent(src)
        if "NotImplementedError" in body or body.rstrip().endswith(("...", "pass")):
            stubs.append(name)
    assert not stubs, f"fitting exports stubs: {stubs}"
    for name in getattr(fitting, "__all__", ()):
        assert hasattr(fitting, name), name


def _fresh_python(code):
    return subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120,
    )


def test_tsjax_does_not_import_fitting():
    r = _fresh_python(
        "import tsjax, sys; "
        "bad = [m for m in sys.modules if m == 'fitting' or m.startswith('fitting.')]; "
        "assert not bad, bad; print('ok')"
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "ok"


def test_the_subprocess_check_can_detect_an_import():
    """The check above is not vacuous: importing fitting does show in sys.modules."""
    r = _fresh_python("import fitting, sys; assert 'fitting' in sys.modules; print('ok')")
    assert r.returncode == 0, r.stderr


# ------------------------------------------------------------------------------------------
# start-up: the packages load their names on first use


def test_lazy_names_are_the_public_names():
    import fitting

    for package in (tsjax, fitting):
        extra = {"data"} if package is tsjax else set()
        assert set(package.__all__) == set(package._LAZY) | extra, package.__name__
        assert set(package.__all__) <= set(dir(package))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        tsjax.nonexistent  # noqa: B018
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        fitting.nonexistent  # noqa: B018


def test_every_public_name_imports_from_a_fresh_process():
    code = textwrap.dedent("""
        import sys, tsjax, fitting
        assert "jax" not in sys.modules, "import tsjax, fitting loaded JAX"
        for package in (tsjax, fitting):
            for name in package.__all__:
                exec(f"from {package.__name__} import {name}")
        import tsjax.internal
        for name in tsjax.internal.__all__:
            exec(f"from tsjax.internal import {name}")
        print("ok")
    """)
    r = _fresh_python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "ok"


START_UP_PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    from tsjax.__main__ import main
    out = {}
    for argv in json.loads(sys.argv[1]):
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                main(argv)
            except SystemExit as e:
                code = e.code
        out[" ".join(argv)] = [code, err.getvalue(), "jax" in sys.modules]
    print(json.dumps(out))
""")


def test_help_and_argument_errors_do_not_import_jax():
    cases = [["--help"], ["fit", "--help"], ["fit", "conoscopic", "--help"], ["map", "--help"],
             ["render", "--help"], ["nonsense"], ["fit", "conoscopic"],
             ["render", "--rays", "-3"],
             ["fit", "orthoscopic", "a.png", "b.png", "--stage", "0", "45",
              "--accessory", "none", "none", "gypsum"]]
    r = subprocess.run([sys.executable, "-c", START_UP_PROBE, json.dumps(cases)], cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for argv in cases:
        code, err, jax_loaded = out[" ".join(argv)]
        assert not jax_loaded, (argv, "JAX imported")
        assert code == (0 if "--help" in argv else 2), (argv, code, err)
    assert "one value for all images or one per image (2), got 3" in out[
        " ".join(cases[-1])][1]


def _microscope(thickness=37.25):
    plate = tsjax.Plate(tsjax.mineral("quartz"), thickness, 30.0, 10.0)
    return tsjax.Microscope(plate, polarizer_deg=5.0, analyzer_deg=95.0)


@pytest.mark.parametrize(
    "obj",
    [
        tsjax.UniaxialMaterial(n_o=1.5, n_e=1.6),
        tsjax.IsotropicMaterial(1.5),
        tsjax.Constant(1.5),
        tsjax.Cauchy((1.5, 0.004)),
        tsjax.Sellmeier(a=1.0, b=(1.0,), c=(0.01,)),
        tsjax.InversePole(a=5.0, b=(0.2,), c=(0.08,)),
        tsjax.mineral("quartz"),
        tsjax.Plate(tsjax.mineral("calcite"), 30.0),
        _microscope(),
        tsjax.MonteCarlo(),
        tsjax.Quadrature(),
        tsjax.IntensityMap(),
        tsjax.PaperMap(),
    ],
    ids=lambda o: type(o).__name__,
)
def test_scene_objects_are_equinox_modules(obj):
    assert isinstance(obj, eqx.Module)
    leaves, treedef = jax.tree.flatten(obj)
    assert all(isinstance(x, jax.Array) for x in leaves), [type(x) for x in leaves]
    rebuilt = jax.tree.unflatten(treedef, leaves)
    assert type(rebuilt) is type(obj)
    assert jax.tree.structure(rebuilt) == treedef


def test_microscope_is_a_pytree_with_the_thickness_as_a_leaf():
    m = _microscope()
    leaves = jax.tree.leaves(m)
    assert any(x is m.specimen.thickness_um for x in leaves)
    # static metadata (names, modes) are not leaves
    assert not any(isinstance(x, str) for x in leaves)
    doubled = jax.tree.map(lambda x: x * 2, m)
    assert float(doubled.specimen.thickness_um) == pytest.approx(2 * 37.25)
    assert doubled.mode == m.mode and doubled.specimen.material.name == "quartz"


def test_microscope_passes_through_jit_and_grad():
    m = _microscope()
    f = jax.jit(lambda s: s.specimen.thickness_um * s.specimen.material.birefringence(550.0))
    assert float(f(m)) == pytest.approx(37.25 * float(m.specimen.material.birefringence(550.0)))
    g = jax.grad(lambda s: s.specimen.thickness_um ** 2)(m)
    assert isinstance(g, tsjax.Microscope)
    assert float(g.specimen.thickness_um) == pytest.approx(2 * 37.25)


def test_data_entries_have_sources_and_ranges():
    assert set(MINERALS) == set(tsjax.minerals())
    assert MINERALS, "no minerals"
    for name, entry in MINERALS.items():
        assert isinstance(entry, MineralEntry), name
        assert name == name.lower().strip(), name
        assert isinstance(entry.source, str) and entry.source.strip(), name
        rng = entry.valid_range_nm
        assert isinstance(rng, tuple) and len(rng) == 2, name
        lo, hi = rng
        assert np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi, (name, rng)
        m = tsjax.mineral(name)
        assert m.source == entry.source and m.valid_range_nm == rng
        # constant entries are values at one wavelength: their range says so
        if not callable(entry.n_o):
            assert lo == hi, (name, rng)


def test_dispersive_entries_cover_the_visible():
    for name, entry in MINERALS.items():
        if callable(entry.n_o):
            lo, hi = entry.valid_range_nm
            # rutile absorbs below ~430 nm; the others cover the whole 400–700 nm chart
            assert lo <= 430.0 and hi >= 700.0, (name, entry.valid_range_nm)
            n = eqx.filter_jit(lambda f, lam: f(lam))(entry.n_o, jnp.asarray([lo, hi]))
            assert np.all(np.isfinite(n)), name
