"""The ``tsjax`` command line (``tsjax``, ``python -m tsjax``; the entry point is
`tsjax.__main__.main`).

- `_main`: the parser, the argument types and options shared by every command (which
  `tsjax.internal` offers to other packages' commands), the loading of the plug-ins'
  commands (the ``tsjax.commands`` entry points) and the error handling;
- `_commands`: tsjax's own commands, ``render``, ``chart`` and ``demo``.

Nothing here imports JAX at module level, so that ``tsjax --help`` answers at once.
"""
