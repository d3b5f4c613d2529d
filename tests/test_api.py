"""The public surface: exports, the layers (tsjax never names `fitting`; neither imports
another package's privates), the lazy start-up, scene objects as pytrees, and the data
module's metadata."""

import ast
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
# layers: tsjax never names fitting; nobody imports another package's privates


def _sources(*folders, suffix=".py"):
    for folder in folders:
        for path in sorted((REPO / folder).rglob(f"*{suffix}")):
            if "__pycache__" not in path.parts:
                yield path


def test_tsjax_never_names_fitting():
    """Not in code, not in a docstring: the forward model knows nothing of the layer above
    (whose commands reach the `tsjax` command line through entry points)."""
    files = [p for p in (REPO / "tsjax").rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"]
    assert any(p.name == "_main.py" for p in files)
    bad = [str(p.relative_to(REPO)) for p in files
           if "fitting" in p.read_text(encoding="utf-8", errors="replace").lower()]
    assert not bad, bad


def _imports(tree):
    """(module, name or None) of every import in ``tree``: ``import a.b`` → ("a.b", None),
    ``from a import b`` → ("a", "b"); relative imports are left out."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from ((alias.name, None) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            yield from ((node.module, alias.name) for alias in node.names)


def _private(module, name):
    parts = module.split(".")[1:] + ([name] if name else [])
    return any(p.startswith("_") and not p.startswith("__") for p in parts)


def test_fitting_imports_only_public_tsjax_names():
    """`fitting` uses tsjax's public names and `tsjax.internal`, never `tsjax._…`."""
    bad = []
    for path in _sources("fitting"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for module, name in _imports(tree):
            if module.split(".")[0] == "tsjax" and _private(module, name):
                bad.append(f"{path.relative_to(REPO)}: {module} {name or ''}")
        for node in ast.walk(tree):  # tsjax._colour.… reached as an attribute
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id == "tsjax" and node.attr.startswith("_")):
                bad.append(f"{path.relative_to(REPO)}:{node.lineno}: tsjax.{node.attr}")
    assert not bad, bad


def test_the_layer_checks_see_the_sub_packages():
    """The scans above walk every sub-package of `fitting` and `tsjax`; fitting's
    sub-packages' own ``__init__`` imports nothing (``import fitting.cli`` loads no fit)."""
    for package in ("fitting", "tsjax"):
        inits = [p for p in (REPO / package).rglob("__init__.py")
                 if "__pycache__" not in p.parts and p.parent != REPO / package]
        assert len(inits) >= 5, (package, inits)
        assert {p.parent for p in inits} <= {p.parent for p in _sources(package)}
        if package == "fitting":
            for init in inits:
                tree = ast.parse(init.read_text(encoding="utf-8"))
                assert not any(isinstance(n, ast.Import | ast.ImportFrom)
                               for n in tree.body), init


def test_one_lazy_loader():
    """tsjax, tsjax.internal and fitting load their names through one helper."""
    import fitting
    import tsjax.internal

    for package in (tsjax, tsjax.internal, fitting):
        assert package.__getattr__.__module__ == "tsjax._lazy", package.__name__
        assert package.__dir__.__module__ == "tsjax._lazy", package.__name__


def _private_uses(path, packages=("jax", "optimistix", "equinox")):
    """Imports of ``packages``' private modules or names in ``path``, and private
    attributes reached from them (``optx.RESULTS._index_to_message``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    aliases, bad = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in packages:
                    aliases[alias.asname or alias.name.split(".")[0]] = alias.name
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            if node.module.split(".")[0] in packages:
                for alias in node.names:
                    aliases.setdefault(alias.asname or alias.name, node.module)
    for module, name in _imports(tree):
        if module.split(".")[0] in packages and _private(module, name):
            bad.append(f"import {module} {name or ''}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            chain, v = [node.attr], node.value
            while isinstance(v, ast.Attribute):
                chain.append(v.attr)
                v = v.value
            if (isinstance(v, ast.Name) and v.id in aliases
                    and any(a.startswith("_") and not a.startswith("__") for a in chain)):
                bad.append(f"line {node.lineno}: {v.id}.{'.'.join(reversed(chain))}")
    return bad


def test_no_private_names_of_jax_optimistix_or_equinox():
    """Only their public names (``optx.RESULTS[result]``, ``jax.config``, the documented
    `jax.experimental.compilation_cache`), anywhere in the repository's code."""
    bad = {}
    for path in _sources("tsjax", "fitting", "tests", "benchmarks", "examples"):
        found = _private_uses(path)
        if found:
            bad[str(path.relative_to(REPO))] = sorted(set(found))
    assert not bad, bad


def test_the_private_name_checks_can_fail(tmp_path):
    """The scans above are not vacuous."""
    f = tmp_path / "bad.py"
    f.write_text("import optimistix as optx\nfrom jax._src import config\n"
                 "m = optx.RESULTS._index_to_message\n")
    assert len(_private_uses(f)) == 2
    assert _private("tsjax._colour", None) and _private("tsjax", "_colour")
    assert not _private("tsjax.internal", "bin_edges")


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


def test_a_plugin_command_loads_only_its_own_module():
    code = ("import sys; from tsjax.cli import _main as _cli; "
            "p = _cli.build_parser('identify'); "
            "print(p.parse_args(['identify', '--top', '3']).top); "
            "print(sorted(m for m in sys.modules if m.startswith('fitting.')))")
    r = _fresh_python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == ["3", "['fitting.cli', 'fitting.cli._fit']"], r.stdout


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
