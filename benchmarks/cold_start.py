"""A fresh process's first render, without and with JAX's persistent compilation cache, and
the ``tsjax`` command's cold start (prints figures; not a test).

    python benchmarks/cold_start.py [--repeats 2] [--only library|cli]

Library: each case runs ``python -c`` in a new process that imports tsjax and renders the
default 128 × 128 conoscopic figure of a 30 µm calcite section (the default Monte Carlo
sampler: 1.05·10⁷ rays), then renders it again; it reports the import, the first render
(tracing, compiling or loading from the cache, and running) and the second render
(running only). Then the same for what a fit compiles: ``jax.jit(jax.jacfwd(...))`` of a
64 × 64 conoscopic render (``Quadrature(1, 2)``, 20 bins) in its linear RGB with respect to
thickness, birefringence and tilt. Three settings:

- ``no cache``: ``TSJAX_NO_CACHE=1``;
- ``cold cache``: an empty cache directory (``TSJAX_CACHE_DIR``), which the run fills;
- ``warm cache``: the same directory, now holding the compiled programs.

Command line: the wall time of fresh processes as a user starts them —
``python -c "import jax"``, ``import tsjax``, ``import fitting``, ``tsjax --help`` (the
best of ``--repeats`` runs each), and ``tsjax render --mode conoscopic --size 128x128``
(which writes a PNG) with no cache, a cold and a warm cache. For the warm render it then
shows where the time goes: ``python -X importtime``'s cumulative import time of the big
packages, and the render's own time as the command prints it.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import jax, jax.numpy as jnp, tsjax
t1 = time.perf_counter()
if sys.argv[1] == "figure":
    scope = tsjax.Microscope(tsjax.Plate(tsjax.mineral("calcite"), 30.0), mode="conoscopic",
                             na=0.85)
    f = lambda: tsjax.render(scope, shape=(128, 128)).srgb
else:
    def rgb(p):
        m = tsjax.UniaxialMaterial(n_o=1.658, n_e=1.658 + p[1])
        scope = tsjax.Microscope(tsjax.Plate(m, p[0], p[2], 30.0), mode="conoscopic", na=0.85)
        return tsjax.render(scope, (64, 64), sampler=tsjax.Quadrature(1, 2),
                            wavelength_bins=20).linear_rgb
    jac = jax.jit(jax.jacfwd(rgb))
    f = lambda: jac(jnp.array([30.0, -0.17, 20.0]))
jax.block_until_ready(f())
t2 = time.perf_counter()
jax.block_until_ready(f())
t3 = time.perf_counter()
print(json.dumps(dict(import_s=t1 - t0, first_s=t2 - t1, second_s=t3 - t2,
                      cache=jax.config.jax_compilation_cache_dir)))
"""

RENDER = ["-m", "tsjax", "render", "--mode", "conoscopic", "--size", "128x128"]
PACKAGES = ("jax", "tsjax", "colour", "matplotlib", "scipy", "fitting", "optimistix", "PIL")


def run(env, case):
    r = subprocess.run([sys.executable, "-c", CHILD, case], env=env, capture_output=True,
                       text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return json.loads(r.stdout.strip().splitlines()[-1])


def cache_size_mb(cache):
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(cache)
               for f in fs) / 1e6


def library(args, base):
    titles = {"figure": "render the 128 × 128 conoscopic figure",
              "jacfwd": "jit(jacfwd) of a 64 × 64 conoscopic render, Quadrature(1, 2)"}
    for case, title in titles.items():
        print(f"fresh process: import tsjax, {title}, twice")
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache:
                settings = (("no cache", dict(base, TSJAX_NO_CACHE="1")),
                            ("cold cache", dict(base, TSJAX_CACHE_DIR=cache)),
                            ("warm cache", dict(base, TSJAX_CACHE_DIR=cache)))
                for name, env in settings:
                    r = run(env, case)
                    print(f"  {name:11s} import {r['import_s']:5.2f} s   first call "
                          f"{r['first_s']:5.2f} s   second {r['second_s']:5.2f} s   "
                          f"(cache {cache_size_mb(cache):.1f} MB)", flush=True)


def wall(argv, env, cwd, extra=()):
    """``(seconds, completed process)`` of ``python argv`` in a fresh process; the child's
    CPU time (user + system, all threads) is ``r.cpu_s``: on a loaded machine it tells
    the work apart from the waiting."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, *extra, *argv], env=env, cwd=cwd, capture_output=True,
                       text=True)
    seconds = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    r.cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{r.stderr}")
    return seconds, r


def import_times(stderr):
    """Cumulative import seconds of each of ``PACKAGES`` from ``-X importtime``: the sum
    over its outermost imports (tsjax and fitting load their modules on first use, so a
    package's time is its ``__init__`` plus the submodules loaded later)."""
    rows = []
    for line in stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \|( *)(\S+)$", line)
        if m:
            rows.append((len(m.group(2)), m.group(3).split(".")[0], int(m.group(1)) / 1e6))
    out, stack = {}, []  # -X importtime lists a module after what it imported: go back
    for depth, package, seconds in reversed(rows):
        while stack and stack[-1][0] >= depth:
            stack.pop()
        if package in PACKAGES and all(p != package for _, p in stack):
            out[package] = out.get(package, 0.0) + seconds
        stack.append((depth, package))
    order = [package for _, package, _ in rows]
    return dict(sorted(out.items(), key=lambda kv: order.index(kv[0])))


def cli(args, base):
    with tempfile.TemporaryDirectory() as work:
        print("fresh process: imports and tsjax --help (best of "
              f"{args.repeats}, wall time)")
        for label, argv in (("python -c 'import jax'", ["-c", "import jax"]),
                            ("python -c 'import tsjax'", ["-c", "import tsjax"]),
                            ("python -c 'import fitting'", ["-c", "import fitting"]),
                            ("tsjax --help", ["-m", "tsjax", "--help"]),
                            ("tsjax render --help", ["-m", "tsjax", "render", "--help"])):
            best = min((wall(argv, base, work) for _ in range(args.repeats)),
                       key=lambda t: t[0])
            print(f"  {label:28s} {best[0]:5.2f} s   (CPU {best[1].cpu_s:5.2f} s)",
                  flush=True)

        print("fresh process: tsjax render --mode conoscopic --size 128x128 (writes a PNG; "
              "wall time, and the render's own time as printed)")
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache:
                settings = (("no cache", dict(base, TSJAX_NO_CACHE="1")),
                            ("cold cache", dict(base, TSJAX_CACHE_DIR=cache)),
                            ("warm cache", dict(base, TSJAX_CACHE_DIR=cache)),
                            ("warm cache", dict(base, TSJAX_CACHE_DIR=cache)))
                for name, env in settings:
                    seconds, r = wall(RENDER, env, work)
                    inner = re.search(r"in ([\d.]+) s", r.stdout)
                    print(f"  {name:11s} {seconds:5.2f} s   (CPU {r.cpu_s:5.2f} s; render "
                          f"{inner.group(1)} s; cache {cache_size_mb(cache):.1f} MB)",
                          flush=True)
                # where a warm run's time goes
                seconds, r = wall(RENDER, dict(base, TSJAX_CACHE_DIR=cache), work,
                                  extra=("-X", "importtime"))
        times = import_times(r.stderr)
        inner = float(re.search(r"in ([\d.]+) s", r.stdout).group(1))
        parts = "   ".join(f"{k} {v:.2f}" for k, v in times.items())
        print(f"  a warm run under -X importtime ({seconds:.2f} s): imports (cumulative, s, "
              f"in the order imported): {parts}; render {inner:.2f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--only", choices=("library", "cli"))
    args = parser.parse_args()
    base = {k: v for k, v in os.environ.items()
            if k not in ("TSJAX_NO_CACHE", "TSJAX_CACHE_DIR", "JAX_COMPILATION_CACHE_DIR",
                         "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS")}
    base["MPLBACKEND"] = "Agg"
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} (figures are wall "
          "times; on a loaded machine they stretch)"
          + ("; PYTHONDONTWRITEBYTECODE is set: tsjax's own modules are compiled from "
             "source at every import" if os.environ.get("PYTHONDONTWRITEBYTECODE") else ""))
    if args.only in (None, "library"):
        library(args, base)
    if args.only in (None, "cli"):
        cli(args, base)


if __name__ == "__main__":
    main()
