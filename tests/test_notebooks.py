"""Execute every example notebook (notebooks/*.ipynb); any cell error fails the test. The
notebooks are committed with their outputs (notebooks/build_notebooks.py executes them):
the committed sources must be the builder's, and every cell that gives output in a fresh
run must have its output committed.

The kernel must run the interpreter pytest runs (``sys.executable``): an installed
``python3`` kernel spec usually says just ``python``, which on another PATH (a venv run as
``.venv/bin/python -m pytest`` without activation, say) may be a Python without sheetsim.
So the test writes its own ``python3`` kernel spec for ``sys.executable`` into a temporary
folder and starts the kernel from that. No user or system kernel spec is read or changed.
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import nbclient
import nbformat
import pytest
from ipykernel import kernelspec as ipykernel_spec
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL = "python3"


def test_there_are_notebooks():
    assert NOTEBOOKS, f"no notebooks in {NOTEBOOK_DIR}"


@pytest.fixture(scope="session")
def kernel_specs(tmp_path_factory):
    """A KernelSpecManager that knows only a python3 kernel for sys.executable."""
    kernels = tmp_path_factory.mktemp("kernels")
    ipykernel_spec.write_kernel_spec(path=str(kernels / KERNEL))
    ksm = KernelSpecManager(kernel_dirs=[str(kernels)], ensure_native_kernel=False)
    argv = ksm.get_kernel_spec(KERNEL).argv
    assert argv[0] == sys.executable, argv
    return ksm


def _builder():
    spec = importlib.util.spec_from_file_location("build_notebooks", NOTEBOOK_DIR / "build_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sources(nb):
    return [(c.cell_type, c.source) for c in nb.cells]


def test_the_committed_notebooks_are_the_builders():
    """The sources committed are build_notebooks.py's (a notebook edited by hand, or a builder
    edit not rebuilt, fails here: run python notebooks/build_notebooks.py)."""
    built = _builder().notebooks()
    assert sorted(built) == [p.name for p in NOTEBOOKS]
    for path in NOTEBOOKS:
        assert _sources(nbformat.read(path, as_version=4)) == _sources(built[path.name]), path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, kernel_specs, tmp_path):
    committed = nbformat.read(path, as_version=4)
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:                              # run afresh: the committed outputs set aside
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    # first (in memory only), prove that the kernel is this interpreter
    nb.cells.insert(0, nbformat.v4.new_code_cell(f"import sys\nassert sys.executable == {sys.executable!r}, sys.executable"))
    km = AsyncKernelManager(kernel_name=KERNEL, kernel_spec_manager=kernel_specs)
    client = nbclient.NotebookClient(nb, km=km, timeout=300, kernel_name=KERNEL,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()       # raises nbclient.exceptions.CellExecutionError on any cell error
    code_cells = [c for c in nb.cells[1:] if c.cell_type == "code"]
    assert code_cells, f"{path.name}: no code cells"
    assert any(c.outputs for c in code_cells), f"{path.name}: no cell produced output"
    errors = [o for c in code_cells for o in c.outputs if o.get("output_type") == "error"]
    assert not errors, errors
    # what is committed shows what a run shows: each cell that gives output has its output
    # committed, of the same kinds (a figure where a figure is drawn), and no error
    mine = [c for c in committed.cells if c.cell_type == "code"]
    assert len(mine) == len(code_cells)
    for k, (fresh, kept) in enumerate(zip(code_cells, mine)):
        kinds = {o.output_type for o in fresh.outputs} - {"stream"}
        assert bool(kept.outputs) == bool(fresh.outputs), f"{path.name} cell {k}: outputs not committed"
        assert kinds <= {o.output_type for o in kept.outputs}, f"{path.name} cell {k}: {kinds}"
        assert kept.execution_count is not None and not any(o.output_type == "error" for o in kept.outputs)
    # nothing is written next to the kernel's working folder that outlives the notebook
    assert not any(tmp_path.iterdir()), sorted(p.name for p in tmp_path.iterdir())
