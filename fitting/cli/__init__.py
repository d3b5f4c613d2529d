"""fitting's commands on the ``tsjax`` command line, each module a ``register(subparsers)``
named by the ``tsjax.commands`` entry points in pyproject.toml (this ``__init__`` imports
nothing; nor do the modules at their top: ``--help`` loads no JAX).

- `_fit`: ``tsjax fit conoscopic``, ``tsjax fit orthoscopic`` and ``tsjax identify``;
- `_map`: ``tsjax map``.
"""
