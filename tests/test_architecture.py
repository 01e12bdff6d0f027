"""The architecture written down (pyproject's import-linter contracts, docs/architecture.md)
and kept: every arrow points down, no module circle, local imports only in the face, the old
import paths still answer for one release, and the start-up loads no heavy library."""
import ast
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import grimp

from helpers import console_script

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sheetsim"
FACE = {"sheetsim/__init__.py"}                    # and everything under sheetsim/cli/


def _lint(cwd: Path, extra_path: Path | None = None):
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(extra_path or cwd), "HOME": str(cwd)}
    return subprocess.run([console_script("lint-imports"), "--config", str(cwd / "pyproject.toml"), "--no-cache"],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_the_import_contracts_are_kept():
    done = _lint(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "4 kept, 0 broken" in done.stdout


def test_an_arrow_pointing_up_breaks_the_contracts(tmp_path):
    # the same tree with one upward import (the lab reading the engine): the tool must say so
    shutil.copytree(PACKAGE, tmp_path / "sheetsim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    units = tmp_path / "sheetsim" / "lab" / "units.py"
    units.write_text(units.read_text() + "\n\ndef _up():\n    from ..engine import simulate\n    return simulate\n")
    done = _lint(tmp_path)
    assert done.returncode != 0
    assert "Layers, from the face down BROKEN" in done.stdout
    assert "The lab readers know no model, engine or workbook BROKEN" in done.stdout
    assert "sheetsim.lab.units -> sheetsim.engine" in done.stdout


def _cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for start in sorted(graph.modules):
        if start in index:
            continue
        work = [(start, iter(sorted(graph.find_modules_directly_imported_by(start))))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on.add(start)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.find_modules_directly_imported_by(w)))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_import_graph_has_no_cycle_function_imports_included():
    graph = grimp.build_graph("sheetsim", cache_dir=None)
    assert len(graph.modules) > 100
    assert _cycles(graph) == []
    # and the check finds one where there is one
    graph.add_import(importer="sheetsim.expr.nodes", imported="sheetsim.engine.run")
    assert any("sheetsim.expr.nodes" in c for c in _cycles(graph))


def test_local_imports_of_sheetsim_modules_only_in_the_face():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel in FACE or rel.startswith("sheetsim/cli/"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for inner in ast.walk(node):
                    if isinstance(inner, ast.ImportFrom) and (inner.level or (inner.module or "").startswith("sheetsim")):
                        found.append(f"{rel}:{inner.lineno}")
                    elif isinstance(inner, ast.Import) and any(a.name.startswith("sheetsim") for a in inner.names):
                        found.append(f"{rel}:{inner.lineno}")
    assert found == []


def test_rooms_stay_small():
    long = {p.relative_to(ROOT).as_posix(): n for p in PACKAGE.rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 420}
    assert long == {}


def test_old_import_paths_answer_for_one_release():
    import sheetsim
    import sheetsim.batch
    import sheetsim.compare
    import sheetsim.engine
    import sheetsim.evaluator
    import sheetsim.lab
    import sheetsim.model
    import sheetsim.plots
    import sheetsim.report.plots
    import sheetsim.studies.tune
    import sheetsim.studies.tune_output
    import sheetsim.studies.tune_problem
    import sheetsim.summaries
    import sheetsim.testdata
    import sheetsim.verify
    import sheetsim.workbook.verify

    assert sheetsim.batch.simulate_batch is sheetsim.engine.simulate_batch is sheetsim.simulate_batch
    assert sheetsim.evaluator.simulate is sheetsim.engine.simulate is sheetsim.simulate
    assert sheetsim.evaluator.model_of is sheetsim.model.model_of
    assert sheetsim.summaries.kernel_summaries is sheetsim.engine.kernel_summaries
    assert sheetsim.testdata.errors is sheetsim.compare.errors
    assert sheetsim.verify.agrees is sheetsim.workbook.verify.agrees
    assert sheetsim.plots.plot_run is sheetsim.report.plots.plot_run
    # (sheetsim.studies.tune is the function, as before; the subpackage is in sys.modules)
    tune = sys.modules["sheetsim.studies.tune"]
    assert sheetsim.studies.tune_output.tuned_toml is sys.modules["sheetsim.studies.tune.output"].tuned_toml
    assert sheetsim.studies.tune_problem.Problem is sys.modules["sheetsim.studies.tune.problem"].Problem
    assert tune.tune is sheetsim.studies.tune
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = sheetsim.lab.load_test
    assert old is sheetsim.compare.load_test
    assert any(issubclass(w.category, DeprecationWarning) and "sheetsim.compare" in str(w.message) for w in caught)


def test_start_up_loads_no_heavy_library():
    # what `sheetsim --help` and a single `sheetsim run` import before they run anything
    code = ("import sys, sheetsim, sheetsim.cli, sheetsim.cli.run, sheetsim.cli.common\n"
            "print(','.join(m for m in ('numba', 'scipy', 'matplotlib', 'SALib', 'jinja2', 'openpyxl', 'dask',"
            " 'nptdms', 'asammdf')"
            " if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ""
