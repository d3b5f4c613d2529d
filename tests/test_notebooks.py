"""Every notebook in notebooks/ runs top to bottom without an error.

Each notebook is executed in its own directory by a fresh ``python3`` kernel on this
interpreter, so it sees the installed tsjax but not the strict JAX settings of
conftest.py. The saved notebooks carry no outputs; nothing is written back.
"""

import sys
from pathlib import Path

import nbformat
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient
from traitlets import default

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


class ThisInterpretersKernel(AsyncKernelManager):
    """With no kernel directories to search, "python3" is ipykernel's built-in kernel,
    which runs sys.executable: no `ipykernel install` is needed, and no kernelspec
    installed for another Python can shadow it."""

    @default("kernel_spec_manager")
    def _builtin_specs_only(self):
        return KernelSpecManager(kernel_dirs=[])


def test_the_kernel_is_this_interpreter():
    argv = ThisInterpretersKernel(kernel_name="python3").kernel_spec.argv
    assert argv[:3] == [sys.executable, "-m", "ipykernel_launcher"], argv


def _run(path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")  # the kernel inherits the environment
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", kernel_manager_class=ThisInterpretersKernel,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()  # raises CellExecutionError, with the traceback, if any cell fails


def _notebook_class(path):
    def test_runs_top_to_bottom(self, monkeypatch):
        _run(path, monkeypatch)

    return type(f"Test_{path.stem}", (), {
        "__doc__": f"{path.name} runs top to bottom.", "test_runs_top_to_bottom":
        test_runs_top_to_bottom})


# One class per notebook: pytest-xdist's `loadscope` hands each class to a worker of its
# own, so that the notebooks (20-90 s each) spread over the workers instead of queuing on
# one.
for _path in NOTEBOOKS:
    _cls = _notebook_class(_path)
    globals()[_cls.__name__] = _cls
del _path, _cls
