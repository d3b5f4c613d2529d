"""The ``tsjax`` command: the parser, the shared options and the error handling.

Each command lives in a module with a ``register(subparsers)`` function that adds its
parser(s) and sets ``run=`` (a function of the parsed arguments returning an exit code).
tsjax's own commands (render, chart, demo) are in `_COMMAND_MODULES`; other packages
bring theirs through entry points in the ``tsjax.commands`` group, each named after a
command and pointing at the ``register`` that adds it::

    [project.entry-points."tsjax.commands"]
    mycommand = "mypackage._cli:register"

A plug-in's module is imported only when its command is run or every command is listed
(``tsjax --help``, a mistyped command). It builds its parser from `tsjax.internal`'s
helpers (the argument types, the shared options, `CLIError`).

Nothing here or in the command modules imports JAX (or NumPy, matplotlib, tsjax's
physics) at module level: ``tsjax --help`` and ``tsjax <command> --help`` only build
parsers; each ``run`` imports what it needs.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import threading
import time

PROG = "tsjax"

# tsjax's own command modules, listed first by --help; then the plug-ins' commands, in
# the order of their entry points' names
_COMMAND_MODULES = ("._commands",)
COMMANDS_GROUP = "tsjax.commands"

CACHE_HELP = """\
compilation cache: tsjax keeps JAX's persistent compilation cache in
~/.cache/tsjax/jax/<cpu> ($XDG_CACHE_HOME/tsjax/jax/<cpu>, or $TSJAX_CACHE_DIR), and
colour-science's tables beside it, so a new process reuses what an earlier one computed:
`tsjax render --mode conoscopic --size 128x128` takes about 2.7 s with a warm cache
against 5 s without (2 cores). The command caches every program it compiles. Turn it off
with TSJAX_NO_CACHE=1 or --no-cache; a directory set for JAX itself
(JAX_COMPILATION_CACHE_DIR) is kept. The folder grows; delete it to reclaim the space."""

DESCRIPTION = """\
tsjax: the petrographic polarising microscope, simulated (and fitted) in JAX.

Render what the microscope shows (orthoscopic interference colours, conoscopic
interference figures, a wedge), draw the Michel-Levy chart, fit micrographs (an
interference figure, a grain at several stage angles) and name the likely mineral.
Units: wavelengths in nm, thicknesses in um, angles in degrees."""

EPILOG = f"""\
examples:
  tsjax demo                                   # conoscopic figures to demo.png
  tsjax render --mode conoscopic --mineral calcite --thickness-um 30 --tilt-deg 12
  tsjax chart --minerals quartz,calcite,zircon --output chart.png
  tsjax fit conoscopic figure.png --mineral calcite --report fit.json --plot fit.png
  tsjax identify --report fit.json --top 5
  tsjax map p0.png p22.png p45.png p67.png --polarizer 0 22.5 45 67.5 --output map.png

`tsjax <command> --help` describes each command.

{CACHE_HELP}"""


class CLIError(Exception):
    """A bad argument found while running a command: printed on one line, exit 2."""


def indices_material(args):
    """The material of ``--n-o``/``--n-e`` (constant indices), or None where they are not
    given; CLIError where only one is, with ``--mineral`` too, or below 1."""
    if (args.n_o is None) != (args.n_e is None):
        raise CLIError("--n-o and --n-e go together")
    if args.n_o is None:
        return None
    if args.mineral is not None:
        raise CLIError("give --mineral or --n-o/--n-e, not both")
    for flag, v in (("--n-o", args.n_o), ("--n-e", args.n_e)):
        if v < 1:
            raise CLIError(f"{flag} must be >= 1, got {v:g}")
    import tsjax

    return tsjax.UniaxialMaterial(n_o=args.n_o, n_e=args.n_e,
                                  name=f"n_o={args.n_o:g}, n_e={args.n_e:g}")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the epilogs' examples as written and adds "(default: …)" where a default is
    worth stating (not None, False or a suppressed one)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if ("%(default)" not in text and d is not None and d is not False
                and d != argparse.SUPPRESS and action.option_strings and action.nargs != 0):
            text += " (default: %(default)s)"
        return text


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (``tsjax: error: …``),
    exit status 2, without the usage block."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        hint = f" (see '{self.prog} --help')"
        fail(message + hint)


def fail(message: str, status: int = 2):
    """Print ``tsjax: error: <message>`` as one line on stderr and exit."""
    line = " ".join(str(message).split())
    sys.stderr.write(f"{PROG}: error: {line}\n")
    sys.stderr.flush()
    raise SystemExit(status)


# ------------------------------------------------------------------------------------------
# Argument types: each raises ArgumentTypeError, which argparse reports on one line


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return v


def nonnegative_float(text: str) -> float:
    v = finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def positive_float(text: str) -> float:
    v = finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def positive_int(text: str) -> int:
    try:
        v = int(float(text)) if "e" in text.lower() else int(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") \
            from None
    if v < 1 or ("e" in text.lower() and float(text) != v):
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def nonnegative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def names_list(text: str) -> list[str]:
    """A comma-separated list of names (``quartz,calcite``)."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {text!r}")
    return names


def floats_list(text: str) -> list[float]:
    """A comma-separated list of numbers (``0.009,0.018``)."""
    return [finite_float(t) for t in text.split(",") if t.strip()]


def image_size(values) -> tuple[int, int]:
    """``HxW``, ``H W`` or ``N`` (square) → (H, W)."""
    parts = [p for v in values for p in v.lower().replace("×", "x").split("x")]
    try:
        dims = [int(p) for p in parts]
    except ValueError:
        raise CLIError(f"--size: expected HxW (e.g. 128x128) or H W, got "
                       f"{' '.join(values)!r}") from None
    if len(dims) == 1:
        dims = dims * 2
    if len(dims) != 2 or min(dims) < 1:
        raise CLIError(f"--size: expected two positive integers HxW, got {' '.join(values)!r}")
    return dims[0], dims[1]


def existing_file(path: str, what: str) -> str:
    """``path`` if it is a readable file, else a CLIError naming ``what``."""
    if not os.path.exists(path):
        raise CLIError(f"{what} {path!r}: no such file")
    if os.path.isdir(path):
        raise CLIError(f"{what} {path!r}: is a directory, not a file")
    if not os.access(path, os.R_OK):
        raise CLIError(f"{what} {path!r}: not readable")
    return path


def writable_path(path: str, what: str) -> str:
    """``path`` if its folder exists (the file is written later)."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise CLIError(f"{what} {path!r}: no such directory {folder!r}")
    if os.path.isdir(path):
        raise CLIError(f"{what} {path!r}: is a directory")
    return path


# ------------------------------------------------------------------------------------------
# Options shared by the commands


def add_cache_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("compilation cache", "see 'tsjax --help'")
    g.add_argument("--no-cache", action="store_true",
                   help="do not use JAX's persistent compilation cache (as TSJAX_NO_CACHE=1)")
    g.add_argument("--cache-dir", metavar="DIR",
                   help="the compilation cache's folder (as TSJAX_CACHE_DIR; default "
                        "~/.cache/tsjax/jax/<cpu>)")


def add_progress_options(parser: argparse.ArgumentParser) -> None:
    p = parser.add_mutually_exclusive_group()
    p.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="show progress bars on stderr (default: when stderr is a terminal)")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="never show progress bars")


def show_progress(args) -> bool:
    if args.progress is not None:
        return args.progress
    return sys.stderr.isatty()


def apply_cache_options(args) -> None:
    """Set up the compilation cache as asked, before anything compiles. The environment
    variables act when tsjax is first used (its names load lazily, after this); where JAX
    is imported already, its settings are changed directly."""
    if getattr(args, "cache_dir", None) is not None and args.no_cache:
        raise CLIError("--cache-dir and --no-cache exclude each other")
    if getattr(args, "no_cache", False):
        os.environ["TSJAX_NO_CACHE"] = "1"
        if "jax" in sys.modules:
            import jax

            jax.config.update("jax_enable_compilation_cache", False)
    else:
        if getattr(args, "cache_dir", None) is not None:
            os.environ["TSJAX_CACHE_DIR"] = args.cache_dir
            import tsjax

            tsjax.enable_compilation_cache(args.cache_dir)
        _cache_small_programs()


def _cache_small_programs() -> None:
    """Keep every compiled program in the persistent cache, however quickly it compiled
    (unless the user chose a threshold: JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS).

    A command is one fresh process: the dozens of small programs a render runs besides the
    ray loop (the scene's checks and the colour conversions, run op by op, each its own
    program) compile in 10-100 ms each, under the library's 0.5 s threshold, and so would
    be compiled again by every run — about 1.5 s of a warm 128 x 128 conoscopic render
    (benchmarks/cold_start.py). Read from the cache they cost a few ms each."""
    if "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" in os.environ:
        return
    if "jax" not in sys.modules:  # JAX not imported yet: it reads the variable
        os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
        return
    import jax

    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as _version

    try:
        return _version("tsjax")
    except PackageNotFoundError:
        return "unknown"


class Phases:
    """A progress bar over the phases of a command that really happen (reading, solving,
    writing): the current phase's name and the time elapsed, refreshed twice a second
    while a long phase runs. Disabled: does nothing."""

    def __init__(self, phases, desc: str, enabled: bool):
        self.phases = list(phases)
        self.enabled = enabled
        self.bar = None
        self.desc = desc
        self._stop = threading.Event()
        self._thread = None

    def __enter__(self):
        if self.enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=len(self.phases), desc=self.desc, unit="phase",
                            bar_format="{desc} |{bar:10}| {n_fmt}/{total_fmt} phases, "
                                       "{elapsed}", leave=False, file=sys.stderr)
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        return self

    def _tick(self):
        while not self._stop.wait(0.5):
            self.bar.refresh()

    def start(self, name: str) -> None:
        if self.bar is not None:
            self.bar.set_description_str(f"{self.desc}: {name}", refresh=True)

    def done(self) -> None:
        if self.bar is not None:
            self.bar.update(1)

    def __exit__(self, *exc):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self.bar is not None:
            self.bar.close()
        return False


# ------------------------------------------------------------------------------------------
# The parser and the entry point


class _Version(argparse.Action):
    """``--version``, looked up only when asked (importlib.metadata is not free)."""

    def __call__(self, parser, namespace, values, option_string=None):
        parser.exit(message=f"{PROG} {version()}\n")


def command_line(args) -> str:
    """The command as typed, quoted for a shell (for reports and metadata)."""
    import shlex

    return shlex.join([PROG, *args.argv])


def _plugin_entries():
    """(command, "module:function") of every ``tsjax.commands`` entry point, sorted by
    command. Run from a source checkout, the checkout's own pyproject.toml gives tsjax's
    entries in place of the installed metadata's: an editable install records them when
    it is installed, and they go stale when a command's module moves (or predate the
    group). Other distributions' entries come from their metadata."""
    from importlib.metadata import entry_points

    checkout = _checkout_entries()
    found = {(ep.name, ep.value) for ep in entry_points(group=COMMANDS_GROUP)
             if not (checkout and _distribution(ep) == PROG)}
    return sorted(found | set(checkout))


def _distribution(ep):
    """The name of the distribution that declares the entry point ``ep`` (or None)."""
    dist = getattr(ep, "dist", None)
    name = getattr(dist, "name", None) if dist is not None else None
    return name.lower().replace("_", "-") if isinstance(name, str) else None


def _checkout_entries():
    """The ``tsjax.commands`` table of the pyproject.toml beside this package, if it is
    tsjax's (a source checkout), else nothing."""
    here = os.path.dirname(os.path.abspath(__file__))  # <checkout>/tsjax/cli
    path = os.path.join(os.path.dirname(os.path.dirname(here)), "pyproject.toml")
    try:
        import tomllib

        with open(path, "rb") as f:
            project = tomllib.load(f).get("project", {})
    except (ImportError, OSError, ValueError):  # Python 3.10, no checkout, unreadable
        return []
    if project.get("name") != PROG:
        return []
    table = project.get("entry-points", {}).get(COMMANDS_GROUP, {})
    return [(name, value) for name, value in table.items() if isinstance(value, str)]


def _load_register(value):
    """The function an entry point's ``module:function`` names, or None (with a warning
    on stderr) where it cannot be loaded: one broken plug-in leaves the other commands."""
    module, _, attr = value.partition(":")
    try:
        obj = importlib.import_module(module.strip())
        for part in attr.strip().split(".") if attr.strip() else ("register",):
            obj = getattr(obj, part)
        return obj
    except Exception as e:  # noqa: BLE001 - a plug-in's failure is reported, not raised
        sys.stderr.write(f"{PROG}: warning: the commands of {value!r} could not be "
                         f"loaded: {' '.join(str(e).split()) or type(e).__name__}\n")
        return None


def build_parser(command=None) -> Parser:
    """The parser of tsjax's own commands and, unless ``command`` is one of them, of the
    plug-ins' (only the plug-in that brings ``command``, where one does)."""
    parser = Parser(prog=PROG, description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="show the installed version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=Parser)
    for name in _COMMAND_MODULES:
        importlib.import_module(name, __package__).register(sub)
    if command in sub.choices:
        return parser
    entries = _plugin_entries()
    if any(name == command for name, _ in entries):
        entries = [(name, value) for name, value in entries if name == command]
    done = set()
    for _, value in entries:  # one module may bring several commands: registered once
        if value not in done:
            done.add(value)
            register = _load_register(value)
            if register is not None:
                register(sub)
    return parser


def _command(argv):
    """The command named in ``argv`` (its first word that is not an option), or None."""
    return next((a for a in argv if not a.startswith("-")), None)


def _one_line_warnings():
    """Warnings (a material used outside its data's range, …) as one line each."""
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        (file or sys.stderr).write(f"{PROG}: warning: {text} ({category.__name__})\n")

    warnings.showwarning = show


def main(argv=None) -> int:
    """Run the ``tsjax`` command line; returns the exit status (0 on success, 2 for a bad
    argument, 130 when interrupted)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command(argv))
    args = parser.parse_args(argv)
    args.argv = argv
    _one_line_warnings()
    try:
        status = args.run(args)
    except CLIError as e:
        fail(str(e))
    except BrokenPipeError:
        # the reader of stdout went away (`tsjax identify … | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ValueError, OSError) as e:
        # the library's ValueErrors name the argument; files that cannot be read or
        # written are OSErrors
        fail(str(e) or type(e).__name__)
    except KeyboardInterrupt:
        fail("interrupted", 130)
    return int(status or 0)


def elapsed(t0: float) -> str:
    return f"{time.perf_counter() - t0:.1f} s"
