"""The ``tsjax`` command (also ``python -m tsjax``); ``tsjax demo`` renders a picture with
no arguments.

    tsjax demo [--output demo.png] [--rays 20000000]
    tsjax render [--mode orthoscopic|conoscopic|wedge] [--mineral calcite] ...
    tsjax chart [--minerals quartz,calcite] [--output michel_levy.png]   (alias michel-levy)
    tsjax fit conoscopic IMAGE ... | tsjax fit orthoscopic IMAGES... --stage ...
    tsjax identify [--report fit.json] [--retardation-nm 550] ...

``tsjax --help`` and ``tsjax <command> --help`` tell the rest (`tsjax.cli._main`).
"""

from __future__ import annotations

from .cli._main import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
