"""Execute every example notebook (notebooks/*.ipynb); any cell error fails the test.

The kernel must run the interpreter pytest runs (``sys.executable``): an installed
``python3`` kernel spec usually says just ``python``, which on another PATH (a venv run as
``.venv/bin/python -m pytest`` without activation, say) may be a Python without sheetsim.
So the test writes its own ``python3`` kernel spec for ``sys.executable`` into a temporary
folder and starts the kernel from that. No user or system kernel spec is read or changed.
"""
from __future__ import annotations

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


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, kernel_specs, tmp_path):
    nb = nbformat.read(path, as_version=4)
    # what is committed is the source only: outputs are made here
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{path.name}: committed with outputs"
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
    # nothing is written next to the kernel's working folder that outlives the notebook
    assert not any(tmp_path.iterdir()), sorted(p.name for p in tmp_path.iterdir())
