"""The ``tsjax`` command line, run as a user runs it: ``python -m tsjax …`` in a fresh
process (which inherits the environment, so it shares the persistent compilation cache;
it runs without the suite's x64 and strict promotion). Small images throughout; the fit
targets are rendered here with `tsjax.render` and saved as PNGs. Bad arguments must give
one line on stderr, exit status 2 and no traceback — checked in subprocesses for the
cases a user meets first, and in-process (`tsjax.cli._main.main`) for the rest."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap

import jax
import matplotlib.image
import numpy as np
import pytest
import tifffile

import tsjax
from tsjax.cli._main import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(
    [ROOT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]),
    MPLBACKEND="Agg")
TIMEOUT_S = 600


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "tsjax", *map(str, args)], cwd=cwd,
                          env=ENV, capture_output=True, text=True, timeout=TIMEOUT_S)


def ok(r):
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    return r


def refused(r, *words):
    """Exit status 2, one line ``tsjax: error: …`` on stderr naming ``words``."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("tsjax: error: "), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def png(path):
    a = matplotlib.image.imread(path)
    assert a.ndim == 3 and a.shape[-1] in (3, 4), a.shape
    return a


# --------------------------------------------------------------------------------------
# help and cold start


COMMANDS = (["render"], ["chart"], ["michel-levy"], ["demo"], ["fit"], ["fit", "conoscopic"],
            ["fit", "orthoscopic"], ["identify"], ["map"])

HELP_PROBE = textwrap.dedent("""
    import contextlib, io, json, sys, types
    # the tsjax package without its __init__ (which imports the physics, hence JAX): only
    # the command-line modules are loaded, so this checks that they import nothing heavy
    pkg = types.ModuleType("tsjax")
    pkg.__path__ = [sys.argv[1]]
    sys.modules["tsjax"] = pkg
    from tsjax.cli import _main as _cli
    out = {}
    for cmd in json.loads(sys.argv[2]):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            try:
                _cli.main(cmd + ["--help"])
            except SystemExit as e:
                assert e.code == 0, (cmd, e.code)
        out[" ".join(cmd)] = buf.getvalue()
    # fitting's own commands come from fitting.cli: the package is imported, its fits
    # are not
    heavy = sorted(m for m in sys.modules if m in ("jax", "numpy", "matplotlib", "colour")
                   or m.startswith("fitting.") and not m.startswith("fitting.cli"))
    print(json.dumps(dict(help=out, heavy=heavy)))
""")


def test_every_command_has_help_with_an_example_and_imports_nothing_heavy():
    r = ok(subprocess.run(
        [sys.executable, "-c", HELP_PROBE, os.path.join(ROOT, "tsjax"),
         json.dumps([[]] + [list(c) for c in COMMANDS])],
        env=ENV, capture_output=True, text=True, timeout=TIMEOUT_S))
    out = json.loads(r.stdout)
    assert out["heavy"] == [], out["heavy"]
    top = out["help"][""]
    for name in ("demo", "render", "chart", "fit", "identify", "TSJAX_NO_CACHE",
                 "TSJAX_CACHE_DIR"):
        assert name in top
    for cmd in COMMANDS:
        text = out["help"][" ".join(cmd)]
        assert "example" in text, cmd
        assert f"tsjax {cmd[0] if cmd[0] != 'michel-levy' else 'chart'}" in text, cmd
    assert "--spectrum" in out["help"]["render"] and "65535" in out["help"]["render"]
    assert "--no-cache" in out["help"]["render"]


def test_python_m_tsjax_help(tmp_path):
    r = ok(cli("--help", cwd=tmp_path))
    assert "render" in r.stdout and "identify" in r.stdout


# --------------------------------------------------------------------------------------
# render


def test_render_conoscopic_png_and_npz_with_a_progress_bar(tmp_path):
    r = ok(cli("render", "--mode", "conoscopic", "--size", "24x24", "--rays", 24 * 24 * 40 * 4,
               "--tilt-deg", 10, "--output", "a.png", "--spectrum", "a.npz", "--progress",
               "--seed", 3, cwd=tmp_path))
    assert "wrote a.png, a.npz" in r.stdout and "conoscopic" in r.stdout
    assert "tsjax.render" in r.stderr  # the tqdm bar, asked for
    rgb = png(tmp_path / "a.png")
    assert rgb.shape[:2] == (24, 24)
    assert np.all(rgb[0, 0, :3] == 0)  # outside the aperture: black
    with np.load(tmp_path / "a.npz") as d:
        assert d["spectrum"].shape == (24, 24, 40) and d["spectrum"].dtype == np.float32
        assert d["wavelengths_nm"].shape == (40,) and d["bin_edges_nm"].shape == (41,)
        np.testing.assert_allclose(d["bin_edges_nm"][[0, -1]], [380.0, 780.0])
        assert d["srgb"].shape == (24, 24, 3)
        meta = json.loads(str(d["metadata"]))
    assert meta["mode"] == "conoscopic" and meta["material"] == "calcite"
    assert meta["tilt_deg"] == 10.0 and meta["seed"] == 3 and meta["na"] == 0.85
    assert meta["n_rays"] == 24 * 24 * 40 * 4 and meta["image_shape"] == [24, 24]


def test_render_orthoscopic_tiff_is_the_spectrum_times_65535(tmp_path):
    args = dict(mineral="quartz", thickness_um=30.0, tilt_deg=90.0, azimuth_deg=45.0,
                stage_deg=20.0, accessory="gypsum")
    r = ok(cli("render", "--mineral", "quartz", "--thickness-um", 30, "--stage-deg", 20,
               "--accessory", "gypsum", "--sampler", "quadrature", "--size", "12", "16",
               "--scale", 2, "--output", "q.png", "--spectrum", "q.tif", cwd=tmp_path))
    assert "12×16 orthoscopic" in r.stdout
    assert png(tmp_path / "q.png").shape[:2] == (24, 32)
    with tifffile.TiffFile(tmp_path / "q.tif") as tif:
        data = tif.asarray()
        meta = tif.shaped_metadata[0]
    assert data.dtype == np.uint16 and data.shape == (40, 12, 16)
    assert meta["scale"] == 65535 and len(meta["wavelengths_nm"]) == 40
    assert meta["accessory"] == "gypsum" and meta["stage_deg"] == 20.0
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral(args["mineral"]), args["thickness_um"],
                                         args["tilt_deg"], args["azimuth_deg"]),
                             stage_deg=args["stage_deg"], accessory=args["accessory"])
    img = tsjax.render(scope, (12, 16), sampler="quadrature")
    expected = np.moveaxis(np.asarray(img.spectrum, float), -1, 0)
    np.testing.assert_allclose(data / 65535.0, expected, atol=2 / 65535)
    np.testing.assert_allclose(meta["wavelengths_nm"], np.asarray(img.wavelengths_nm),
                               atol=1e-4)


def test_render_a_coloured_mineral_in_plane_polarised_light(tmp_path):
    r = ok(cli("render", "--mineral", "schorl", "--absorbing", "--analyzer-deg", "out",
               "--azimuth-deg", 90, "--sampler", "quadrature", "--size", "8", "8",
               "--output", "s.png", "--spectrum", "s.npz", cwd=tmp_path))
    assert "schorl (absorbing)" in r.stdout and "analyser out" in r.stdout
    rgb = png(tmp_path / "s.png")[..., :3].astype(float)
    assert np.all(rgb[..., 1] > rgb[..., 0] + 0.1) and np.all(rgb[..., 2] > rgb[..., 0] + 0.1)
    with np.load(tmp_path / "s.npz") as d:
        meta = json.loads(str(d["metadata"]))
    assert meta["absorbing"] is True and meta["analyzer_deg"] is None


def test_render_a_biaxial_mineral_by_its_euler_angles(tmp_path):
    """Biotite with Y along the polariser (X the normal): its dark brown Y vibration."""
    r = ok(cli("render", "--mineral", "biotite", "--absorbing", "--analyzer-deg", "out",
               "--euler-deg", 0, 90, 90, "--sampler", "quadrature", "--size", "8", "8",
               "--output", "b.png", "--spectrum", "b.npz", cwd=tmp_path))
    assert "biotite (absorbing) 30 µm, Euler (0°, 90°, 90°)" in r.stdout
    rgb = png(tmp_path / "b.png")[..., :3].astype(float)
    assert np.all(rgb[..., 0] > rgb[..., 1] + 0.1) and np.all(rgb[..., 1] > rgb[..., 2])
    with np.load(tmp_path / "b.npz") as d:
        meta = json.loads(str(d["metadata"]))
    assert meta["euler_deg"] == [0.0, 90.0, 90.0] and "tilt_deg" not in meta


MODULES_PROBE = textwrap.dedent("""
    import runpy, sys
    sys.argv = ["tsjax"] + sys.argv[1:]
    try:
        runpy.run_module("tsjax", run_name="__main__", alter_sys=True)
    except SystemExit as e:
        code = e.code
    else:
        code = 0
    sys.stderr.write("imported: " + " ".join(m for m in ("colour", "scipy", "fitting")
                                            if m in sys.modules) + "\\n")
    sys.exit(code)
""")


def test_render_wedge_is_black_at_its_thin_edge_and_a_warm_render_skips_colour(tmp_path):
    args = ["render", "--mode", "wedge", "--mineral", "quartz", "--wedge-angle-deg", "10",
            "--size", "8x64", "--sampler", "quadrature", "--output", "w.png"]
    # a cache of this test's own, on whatever the suite's environment says of caching
    env = {k: v for k, v in ENV.items() if k not in ("TSJAX_NO_CACHE", "TSJAX_CACHE_DIR")}
    env["TSJAX_CACHE_DIR"] = str(tmp_path / "cache")
    ok(subprocess.run([sys.executable, "-m", "tsjax", *args], cwd=tmp_path, env=env,
                      capture_output=True, text=True, timeout=TIMEOUT_S))
    rgb = png(tmp_path / "w.png")[..., :3]
    assert rgb.shape[:2] == (8, 64)
    assert rgb[:, 0].mean() < 0.1 < rgb[:, -1].mean()  # d = 0 at the left edge
    # the second run finds colour-science's tables stored beside the compilation cache
    # (tsjax.colour._cie) and need not import it (about a second of a fresh process)
    r = ok(subprocess.run([sys.executable, "-c", MODULES_PROBE, *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S))
    assert r.stderr.strip().splitlines()[-1] == "imported:", r.stderr


# --------------------------------------------------------------------------------------
# chart


@pytest.fixture
def in_process(tmp_path, monkeypatch):
    """Run `main` in this process, in ``tmp_path``, leaving the process's JAX cache
    settings as they are (the command line would cache every program)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS",
                       str(jax.config.jax_persistent_cache_min_compile_time_secs))
    monkeypatch.setenv("TSJAX_NO_CACHE", os.environ.get("TSJAX_NO_CACHE", ""))
    return tmp_path


def test_chart_with_minerals(tmp_path):
    r = ok(cli("chart", "--minerals", "quartz,calcite,augite", "--max-retardation-nm", 1200,
               "--dpi", 40, "--output", "c.png", cwd=tmp_path))
    assert "quartz 0.0091" in r.stdout and "calcite 0.172" in r.stdout
    a = tsjax.biaxial_mineral("augite")  # a biaxial mineral's line: n_γ − n_α
    assert f"augite {float(a.n_gamma(589.3) - a.n_alpha(589.3)):.4f}" in r.stdout
    assert png(tmp_path / "c.png").shape[:2] == (260, 440)  # 11 × 6.5 in at 40 dpi


def test_michel_levy_is_an_alias_of_chart(in_process, capsys):
    assert main(["michel-levy", "--dpi", "30", "--output", "m.png"]) == 0
    assert png(in_process / "m.png").shape[:2] == (195, 330)
    assert "wrote m.png" in capsys.readouterr().out


# --------------------------------------------------------------------------------------
# fits and identification

CONOSCOPIC = dict(tilt_deg=10.0, azimuth_deg=30.0, thickness_um=30.0)
STAGES = (0.0, 22.5, 45.0, 67.5)
QUARTZ_GRAIN = dict(thickness_um=30.0, tilt_deg=60.0, azimuth_deg=20.0)


@pytest.fixture(scope="module")
def targets(tmp_path_factory):
    """A 48 × 48 Monte Carlo conoscopic figure of calcite, and a quartz grain at four
    stage angles crossed and with the gypsum plate (8 × 8 each), as PNG files."""
    folder = tmp_path_factory.mktemp("targets")
    c = CONOSCOPIC
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("calcite"), c["thickness_um"],
                                         c["tilt_deg"], c["azimuth_deg"]), mode="conoscopic")
    tsjax.render(scope, (48, 48), n_rays=48 * 48 * 40 * 32,
                 key=jax.random.key(1)).save(folder / "figure.png")
    g = QUARTZ_GRAIN
    crossed, plate = [], []
    for i, stage in enumerate(STAGES):
        for acc, names in ((None, crossed), ("gypsum", plate)):
            scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("quartz"), g["thickness_um"],
                                                 g["tilt_deg"], g["azimuth_deg"]),
                                     stage_deg=stage, accessory=acc, mounting=None)
            path = folder / f"{'p' if acc else 'x'}{i}.png"
            tsjax.render(scope, (8, 8), n_rays=8 * 8 * 40 * 64,
                         key=jax.random.key(10 + i)).save(path)
            names.append(path)
    return folder, crossed, plate


def test_fit_conoscopic_writes_report_and_plot(targets, tmp_path):
    folder, _, _ = targets
    r = ok(cli("fit", "conoscopic", folder / "figure.png", "--mineral", "calcite",
               "--wavelength-bins", 16, "--report", "fit.json", "--plot", "fit.png",
               cwd=tmp_path))
    assert "conoscopic fit" in r.stdout and "tilt_deg" in r.stdout
    report = json.loads((tmp_path / "fit.json").read_text())
    for key in ("kind", "params", "uncertainty", "fitted", "success", "message",
                "alternatives", "sign", "notes", "input"):
        assert key in report, key
    assert report["kind"] == "conoscopic" and report["success"], report["message"]
    p, s = report["params"], report["uncertainty"]
    assert abs(p["tilt_deg"] - CONOSCOPIC["tilt_deg"]) < 0.5
    assert abs(p["azimuth_deg"] - CONOSCOPIC["azimuth_deg"]) < 2.0
    assert abs(p["thickness_um"] / CONOSCOPIC["thickness_um"] - 1) < 0.03
    assert s["tilt_deg"] > 0
    assert report["input"]["mineral"] == "calcite"
    assert png(tmp_path / "fit.png").shape[:2] == (360, 1000)


def test_fit_conoscopic_takes_indices_for_a_crystal_not_in_the_list(targets, tmp_path):
    """--n-o/--n-e as render takes them (α-BBO, synthetic plates): calcite's indices at
    550 nm stand in for the mineral; the report carries them and the fit's quality."""
    folder, _, _ = targets
    cal = tsjax.mineral("calcite")
    n_o, n_e = float(cal.n_o(550.0)), float(cal.n_e(550.0))
    # the options of the fit above (the thickness free), so that the compiled programs are
    # shared: constant indices are tabulated like a mineral's
    r = ok(cli("fit", "conoscopic", folder / "figure.png", "--n-o", n_o, "--n-e", n_e,
               "--wavelength-bins", 16, "--report", "fit.json", "--plot", "fit.png",
               cwd=tmp_path))
    report = json.loads((tmp_path / "fit.json").read_text())
    assert report["input"]["n_o"] == pytest.approx(n_o)
    assert abs(report["params"]["tilt_deg"] - CONOSCOPIC["tilt_deg"]) < 1.0
    assert report["quality"]["verdict"] in ("good", "fair", "poor")
    assert 0 < report["quality"]["r2"] <= 1
    assert "quality" in r.stdout
    bad = cli("fit", "conoscopic", folder / "figure.png", "--n-o", n_o, cwd=tmp_path)
    assert bad.returncode == 2 and "--n-o and --n-e go together" in bad.stderr


def _retardation_nm(material, thickness_um, tilt_deg, wavelength_nm=550.0):
    n_o, n_e = float(material.n_o(wavelength_nm)), float(material.n_e(wavelength_nm))
    t = math.radians(tilt_deg)
    n_t = n_o * n_e / math.sqrt((n_e * math.cos(t)) ** 2 + (n_o * math.sin(t)) ** 2)
    return 1e3 * thickness_um * abs(n_t - n_o)


def test_fit_orthoscopic_then_identify_from_the_report(targets, tmp_path):
    _, crossed, plate = targets
    r = ok(cli("fit", "orthoscopic", *crossed, "--stage", *STAGES, "--plate-images", *plate,
               "--wavelength-bins", 40, "--report", "grain.json", "--plot", "grain.png",
               cwd=tmp_path))
    assert "orthoscopic fit" in r.stdout
    report = json.loads((tmp_path / "grain.json").read_text())
    assert report["kind"] == "orthoscopic" and report["success"], report["message"]
    g = QUARTZ_GRAIN
    expected = _retardation_nm(tsjax.mineral("quartz"), g["thickness_um"], g["tilt_deg"])
    assert abs(report["params"]["retardation_nm"] / expected - 1) < 0.02
    slow = report["params"]["slow_axis_deg"]
    assert abs((slow - g["azimuth_deg"] + 90) % 180 - 90) < 1.0
    assert report["input"]["accessory"] == [None] * 4 + ["gypsum"] * 4
    assert png(tmp_path / "grain.png").shape[:2] == (360, 1000)

    # one grain's retardation and the sign: quartz competes with plagioclase, gypsum, …;
    # the uniaxial figure's 2V = 0 tells them apart
    r = ok(cli("identify", "--report", "grain.json", "--thickness-um", 30, "--sign", "+",
               "--two-v-deg", 0, "--two-v-sigma-deg", 2, "--top", 5, "--json", "id.json",
               cwd=tmp_path))
    assert "2V" in r.stdout
    rows = [ln.split() for ln in r.stdout.splitlines() if ln.strip()[:1].isdigit()]
    assert len(rows) == 5 and "quartz" in [row[1] for row in rows]
    ident = json.loads((tmp_path / "id.json").read_text())
    assert {"ranking", "no_good_match", "evidence", "thickness"} <= set(ident)
    assert "quartz" in [name for name, _ in ident["ranking"][:5]]
    assert abs(sum(p for _, p in ident["ranking"]) - 1) < 1e-9


def test_map_of_a_stack_writes_the_map_poles_grains_and_fabric(tmp_path):
    """`tsjax map` on PNGs of a small section: polars turned, then two oblique beams."""
    section = tsjax.voronoi_section(tsjax.mineral("quartz"), 4, 320.0, jax.random.key(3),
                                    (32, 32), 30.0)
    pols = [0.0, 22.5, 45.0, 67.5, 22.5, 67.5]
    beams = [None] * 4 + [(0.15, 0.0), (0.0, 0.15)]
    names = []
    for i, (p, k) in enumerate(zip(pols, beams, strict=True)):
        kw = {} if k is None else {"illumination": k}
        scope = tsjax.Microscope(section, field_of_view_um=320.0, polarizer_deg=p,
                                 analyzer_deg=p + 90.0, **kw)
        tsjax.render(scope, shape=(32, 32), sampler=tsjax.Quadrature(1, 1)).save(
            tmp_path / f"s{i}.png")
        names.append(f"s{i}.png")
    r = ok(cli("map", *names, "--polarizer", *pols, "--illumination", "0,0", "0,0", "0,0",
               "0,0", "0.15,0", "0,0.15", "--mineral", "quartz", "--thickness-um", 30,
               "--pixel-um", 10, "--pole-figure", "poles.png", "--csv", "grains.csv",
               "--report", "map.json", "--background", cwd=tmp_path))
    assert "grains" in r.stdout
    png(tmp_path / "map.png")
    png(tmp_path / "poles.png")
    rows = (tmp_path / "grains.csv").read_text().splitlines()
    assert rows[0].startswith("grain,x_um,y_um,trend_deg,plunge_deg") and len(rows) >= 4
    report = json.loads((tmp_path / "map.json").read_text())
    assert math.isclose(sum(report["fabric"]["eigenvalues"]), 1.0, rel_tol=1e-6)
    assert report["n_grains"] == len(rows) - 1
    # the renders have neither stray light nor vignetting (8-bit files: a floor of ~0.002)
    assert max(abs(b) for b in report["background"]) < 0.01, report["background"]
    assert abs(report["vignetting"]) < 0.05, report["vignetting"]
    assert report["believed_fraction"] > 0.5 and report["noise"] > 0
    refused(cli("map", *names, "--illumination", "0,0", "fast", cwd=tmp_path),
            "--illumination")


def test_identify_from_values_on_the_command_line(tmp_path):
    r = ok(cli("identify", "--birefringence", 0.172, "--birefringence-sigma", 0.002,
               "--sign", "-", "--top", 3, cwd=tmp_path))
    rows = [ln.split() for ln in r.stdout.splitlines() if ln.strip()[:1].isdigit()]
    assert [row[1] for row in rows][0] == "calcite" and len(rows) == 3


# --------------------------------------------------------------------------------------
# bad arguments, as a user meets them (subprocesses)


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bad")
    rng = np.random.default_rng(0)
    matplotlib.image.imsave(folder / "noise.png", rng.uniform(size=(16, 16, 3)))
    matplotlib.image.imsave(folder / "small_mask.png", np.ones((8, 8)), cmap="gray")
    tifffile.imwrite(folder / "stack.tif", rng.integers(0, 255, (3, 16, 16, 3), np.uint8),
                     photometric="rgb")
    (folder / "broken.png").write_bytes(b"not a png")
    return folder


@pytest.mark.parametrize("args, words", [
    (["render", "--mineral", "unobtainium"], ["--mineral", "unobtainium", "quartz"]),
    (["render", "--thickness-um", "-5"], ["--thickness-um", ">= 0"]),
    (["render", "--tilt-deg", "nan"], ["--tilt-deg", "finite"]),
    (["fit", "conoscopic", "missing.png"], ["IMAGE", "missing.png", "no such file"]),
    (["fit", "conoscopic", "{bad}/noise.png", "--mask", "{bad}/small_mask.png"],
     ["--mask", "shape (8, 8)", "(16, 16)"]),
    (["fit", "conoscopic", "{bad}/stack.tif"], ["IMAGE", "multi-page"]),
    (["fit", "conoscopic", "{bad}/broken.png"], ["IMAGE", "broken.png"]),
])
def test_bad_arguments_give_one_line_and_exit_2(args, words, bad_files, tmp_path):
    args = [a.format(bad=bad_files) for a in args]
    refused(cli(*args, cwd=tmp_path), *words)


# --------------------------------------------------------------------------------------
# bad arguments, in-process (the same main(); no render runs)


@pytest.mark.parametrize("args, words", [
    (["render", "--size", "0x8"], ["--size"]),
    (["render", "--size", "8x8x8"], ["--size"]),
    (["render", "--size", "big"], ["--size"]),
    (["render", "--sampler", "quadrature", "--rays", "1000"], ["--rays", "quadrature"]),
    (["render", "--rays", "0"], ["--rays"]),
    (["render", "--rays", "1.5"], ["--rays"]),
    (["render", "--mode", "sideways"], ["--mode"]),
    (["render", "--accessory", "gypsum", "--insertion", "0.3"], ["--insertion"]),
    (["render", "--n-o", "1.5"], ["--n-o", "--n-e"]),
    (["render", "--n-o", "1.5", "--n-e", "0.5"], ["--n-e", ">= 1"]),
    (["render", "--mineral", "quartz", "--n-o", "1.5", "--n-e", "1.6"], ["--mineral"]),
    (["render", "--wedge-angle-deg", "3"], ["--wedge-angle-deg", "wedge"]),
    (["render", "--mineral", "calcite", "--handedness", "right"],
     ["--handedness", "calcite", "not optically active"]),
    (["render", "--n-o", "1.5", "--n-e", "1.6", "--handedness", "left"],
     ["--handedness", "--n-o"]),
    (["render", "--handedness", "up"], ["--handedness"]),
    (["render", "--mineral", "calcite", "--absorbing"], ["--absorbing", "calcite"]),
    (["render", "--analyzer-deg", "sideways"], ["--analyzer-deg", "'out'"]),
    (["render", "--mineral", "biotite", "--tilt-deg", "30"], ["--tilt-deg", "--euler-deg"]),
    (["render", "--mineral", "quartz", "--euler-deg", "0", "0", "0"], ["--euler-deg"]),
    (["render", "--mineral", "biotite", "--handedness", "left"], ["--handedness", "biaxial"]),
    (["render", "--spectrum", "out.jpg"], ["--spectrum", ".npz"]),
    (["render", "--output", "no/such/dir/x.png"], ["--output", "no such directory"]),
    (["render", "--no-cache", "--cache-dir", "x"], ["--cache-dir", "--no-cache"]),
    (["render", "--stage-deg", "inf"], ["--stage-deg", "finite"]),
    (["chart", "--minerals", "quartz,kryptonite"], ["--minerals", "kryptonite"]),
    (["chart", "--minerals", "fluorite"], ["fluorite", "isotropic"]),
    (["chart", "--dispersion", "kryptonite"], ["--dispersion"]),
    (["chart", "--max-thickness-um", "-1"], ["--max-thickness-um"]),
    (["chart", "--birefringences", "0.01,-0.02"], ["--birefringences"]),
    (["fit"], ["KIND"]),
    (["fit", "orthoscopic", "a.png", "b.png", "--stage", "0"], ["--stage", "one angle"]),
    (["fit", "orthoscopic", "a.png", "b.png"], ["--stage"]),
    (["fit", "orthoscopic", "a.png", "b.png", "--stage", "0", "nan"], ["--stage", "finite"]),
    (["fit", "orthoscopic", "a.png", "b.png", "--stage", "0", "45", "--accessory", "none",
      "gypsum", "none"], ["--accessory"]),
    (["fit", "conoscopic", "x.png", "--fix", "tilt_deg=3"], ["tilt_deg", "azimuth_deg"]),
    (["fit", "conoscopic", "x.png", "--fix", "colour=3"], ["--fix"]),
    (["fit", "conoscopic", "x.png", "--crystal", "triclinic"], ["--crystal"]),
    (["fit", "conoscopic", "x.png", "--crystal", "auto", "--mineral", "quartz"],
     ["--crystal auto", "--mineral"]),
    (["identify"], ["--report"]),
    (["identify", "--pleochroic", "yes"], ["--pleochroic", "measurement"]),
    (["identify", "--pleochroic", "maybe"], ["--pleochroic"]),
    (["identify", "--report", "nothing.json"], ["--report", "no such file"]),
    (["identify", "--retardation-nm", "-3"], ["--retardation-nm"]),
    (["identify", "--birefringence", "0.01", "--minerals", "kryptonite"], ["kryptonite"]),
    (["identify", "--thickness-sigma-um", "2", "--birefringence", "0.01"],
     ["--thickness-um"]),
    (["identify", "--two-e-sigma-deg", "1"], ["--two-e-sigma-deg", "--two-e-deg"]),
    (["identify", "--two-e-deg", "200"], ["--two-e-deg", "180"]),
    ([], ["COMMAND"]),
    (["paint"], ["paint"]),
])
def test_bad_arguments_in_process(args, words, capsys, in_process):
    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tsjax: error: "), captured.err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_a_fit_report_that_is_not_one_is_refused(in_process, capsys):
    tmp_path = in_process
    (tmp_path / "not_json.json").write_text("{")
    (tmp_path / "other.json").write_text('{"ranking": []}')
    for name, words in (("not_json.json", "not JSON"), ("other.json", "not a tsjax fit")):
        with pytest.raises(SystemExit) as e:
            main(["identify", "--report", name])
        assert e.value.code == 2
        assert words in capsys.readouterr().err
