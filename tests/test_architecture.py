"""The architecture written down (pyproject's import-linter contracts, docs/architecture.md)
and kept: every arrow points down, no module circle, local imports only in the face, each name
imported from the one module that defines it (no module only re-exports another, and the
removed re-export paths stay gone); the start-up's libraries: test_startup.py."""
import ast
import importlib
import json
import re
import shutil
import subprocess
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


# modules that only re-exported another, and the lab's moved names: each name has one home
REMOVED = ("sheetsim.batch", "sheetsim.evaluator", "sheetsim.plots", "sheetsim.plots_uq", "sheetsim.summaries",
           "sheetsim.testdata", "sheetsim.verify", "sheetsim.studies.tune_fit", "sheetsim.studies.tune_output",
           "sheetsim.studies.tune_problem", "sheetsim.studies.tune_stats", "sheetsim.compare.testcsv")
REMOVED_NAMES = {"sheetsim.lab": {"load_test", "prepare"},          # now in sheetsim.compare
                 "sheetsim.compare": {"load_test_data", "parse_frame"},   # now in sheetsim.lab (the reader table)
                 "sheetsim.lab.load": {"read_test", "source_kind"}}      # now sheetsim.lab.readers
# where code that imports sheetsim lives (lint-imports sees sheetsim/ alone, and it refuses a
# forbidden contract on a module that does not exist, so this test looks itself)
SOURCES = ("sheetsim", "tests", "notebooks", "benchmarks", "examples", "docs")


def test_removed_import_paths_do_not_import():
    for name in REMOVED:
        try:
            importlib.import_module(name)
        except ModuleNotFoundError as exc:
            assert exc.name == name, exc
        else:
            raise AssertionError(f"{name} still imports")
    for module, names in REMOVED_NAMES.items():
        assert not any(hasattr(importlib.import_module(module), n) for n in names)


def _module_of(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _code(path: Path):
    """(where, Python source) of a file: a module, a notebook's code cells, a text's import lines."""
    if path.suffix == ".py":
        yield str(path.relative_to(ROOT)), path.read_text()
    elif path.suffix == ".ipynb":
        for i, cell in enumerate(json.loads(path.read_text())["cells"]):
            if cell["cell_type"] == "code":
                lines = "".join(cell["source"]).splitlines()
                yield f"{path.relative_to(ROOT)} cell {i}", "\n".join(x for x in lines if not x.lstrip().startswith(("%", "!")))
    else:
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if re.match(r"\s*(from|import)\s+sheetsim\b", line):
                yield f"{path.relative_to(ROOT)}:{i}", line.strip()


def _removed_imports(path: Path, sources) -> list[str]:
    """The imports of removed paths in ``sources`` ((where, code), ...) of ``path``, whose
    place in the package resolves the relative ones."""
    package = _module_of(path) if path.is_relative_to(PACKAGE) else ""
    if package and path.name != "__init__.py":
        package = package.rpartition(".")[0]
    found = []
    for where, source in sources:
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = package.rsplit(".", node.level - 1)[0] if node.level else ""
                module = ".".join(filter(None, (base, node.module)))
                names = [module] + [f"{module}.{a.name}" for a in node.names]
                if any(a.name in REMOVED_NAMES.get(module, ()) for a in node.names):
                    found.append(f"{where}: {module} {[a.name for a in node.names]}")
            else:
                continue
            found += [f"{where}: {n}" for n in names if any(n == r or n.startswith(r + ".") for r in REMOVED)]
    return found


def test_nothing_imports_the_removed_paths():
    files = [p for folder in SOURCES for p in sorted((ROOT / folder).rglob("*"))
             if p.suffix in (".py", ".ipynb", ".md") and ".ipynb_checkpoints" not in p.parts]
    files.append(ROOT / "README.md")
    assert len(files) > 100
    assert [hit for p in files for hit in _removed_imports(p, _code(p))] == []
    # and the check finds them, absolute and relative
    probe = PACKAGE / "report" / "_probe.py"      # never written: only its name places the imports
    code = ("from .. import batch\nfrom ..studies.tune_fit import fit\nimport sheetsim.plots\n"
            "from sheetsim.lab import load_test\nfrom .plots import plot_run\n")
    found = [hit.split(": ", 1)[1] for hit in _removed_imports(probe, [("probe", code)])]
    assert found == ["sheetsim.batch", "sheetsim.studies.tune_fit", "sheetsim.studies.tune_fit.fit",
                     "sheetsim.plots", "sheetsim.lab ['load_test']"]


def test_the_imports_outside_the_package_and_tests_import():
    # every import of sheetsim in the notebooks' code cells, the benchmarks, the examples and the
    # docs' code (README too) names a module that imports and names that it holds
    files = [p for folder in ("notebooks", "benchmarks", "examples", "docs") for p in sorted((ROOT / folder).rglob("*"))
             if p.suffix in (".py", ".ipynb", ".md") and ".ipynb_checkpoints" not in p.parts] + [ROOT / "README.md"]
    missing, seen = [], 0
    for path in files:
        for where, source in _code(path):
            for node in ast.walk(ast.parse(source)):
                if isinstance(node, ast.Import):
                    wanted = [(a.name, None) for a in node.names if a.name.split(".")[0] == "sheetsim"]
                elif isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").split(".")[0] == "sheetsim":
                    wanted = [(node.module, a.name) for a in node.names]
                else:
                    continue
                for module, name in wanted:
                    seen += 1
                    try:
                        held = importlib.import_module(module)
                        if name not in (None, "*") and not hasattr(held, name):
                            importlib.import_module(f"{module}.{name}")
                    except ImportError as exc:
                        missing.append(f"{where}: {module} {name or ''}: {exc}")
    assert seen > 50
    assert missing == []


def _only_re_exports(source: str) -> bool:
    """Whether a module's body (past its docstring) is imports and ``__all__`` alone, at least
    one import: its names live in another module and it only hands them on."""
    body = ast.parse(source).body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]

    def trivial(node) -> bool:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            return True
        if isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            return all(isinstance(t, ast.Name) and t.id == "__all__" for t in targets)
        if isinstance(node, ast.Try):           # try: from .a import x / except ImportError: ...
            return all(map(trivial, node.body + node.orelse + node.finalbody +
                           [n for h in node.handlers for n in h.body]))
        return isinstance(node, ast.Pass)

    return any(isinstance(n, (ast.Import, ast.ImportFrom, ast.Try)) for n in body) and all(map(trivial, body))


def test_no_module_only_re_exports_another():
    # a package's __init__ may hand on its modules' names, as the package's public API (its
    # __all__); any other module that only imports is a second path to names with a home
    found, lookups = [], []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel, source = path.relative_to(ROOT).as_posix(), path.read_text()
        tree = ast.parse(source)
        if path.name == "__init__.py":
            assert any(isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in n.targets)
                       for n in tree.body), f"{rel}: a package's names are its __all__"
        elif _only_re_exports(source):
            found.append(rel)
        # nor a name looked up at run time (a module __getattr__): the old lab lookup
        lookups += [f"{rel}:{n.lineno}" for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "__getattr__"]
    assert found == [] and lookups == []
    # and the check finds one: the old re-export modules, as they were
    assert _only_re_exports('"""Old path."""\nfrom .report.plots import *  # noqa: F401,F403\n')
    assert _only_re_exports('"""Old path."""\nfrom .engine import simulate\nfrom .model import model_of\n'
                            '__all__ = ["simulate", "model_of"]\n')
    assert not _only_re_exports('"""A module."""\nfrom .engine import simulate\n\n\ndef run(ps):\n'
                                '    return simulate(ps)\n')
    assert not _only_re_exports('"""Nothing yet."""\n')


# the lab's readers: each a row of sheetsim.lab.readers.READERS, and only that table calls them
READ_FUNCTIONS = ("read_isomme", "read_lab_csv", "read_tdms", "read_mdf", "read_ev5", "read_uds", "read_simulation_csv")


def test_every_reader_is_a_row_of_the_one_table():
    from sheetsim.lab.readers import READERS

    assert [r.kind for r in READERS] == ["ISO-MME", "EV5", "UDS-1992", "ISO-MME", "TDMS", "MDF", "Simulation CSV", "CSV"]
    assert all(r.refuses for r in READERS)
    calls = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.relative_to(ROOT).as_posix() == "sheetsim/lab/readers.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in READ_FUNCTIONS:
                calls.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert calls == []          # a test file is recognised once: sheetsim.lab.read_test
