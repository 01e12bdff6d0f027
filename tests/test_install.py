"""A regular install: the wheel, in a fresh virtual environment, run from outside the
repository, with nothing of the developer's machine on PATH and an empty loop cache."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import sheetsim

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_lists_every_package_folder():
    declared = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    on_disk = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "sheetsim").rglob("__init__.py")}
    assert on_disk | {"sheetsim.templates"} == declared


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """sheetsim's wheel built from this checkout and installed into a new venv."""
    base = tmp_path_factory.mktemp("install")
    wheels = base / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(wheels), str(ROOT)],
                   check=True, capture_output=True, text=True, cwd=base)
    wheel = next(wheels.glob("sheetsim-*.whl"))
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True)
    proc = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", str(wheel)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    outside = base / "elsewhere"
    outside.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SHEETSIM_", "PYTHON", "VIRTUAL_ENV"))}
    env.update(PATH=os.defpath, SHEETSIM_CACHE=str(base / "empty-cache"))
    return venv, outside, env


def _run(installed, *args):
    venv, outside, env = installed
    return subprocess.run([str(venv / "bin" / "sheetsim"), *args], capture_output=True, text=True, cwd=outside,
                          env=env, timeout=600)


def test_installed_package_comes_from_the_venv_with_its_templates(installed):
    venv, outside, env = installed
    proc = subprocess.run([str(venv / "bin" / "python"), "-c",
                           "import sheetsim, sheetsim.params.templates as t; print(sheetsim.__file__); "
                           "print(t.template_dir())"], capture_output=True, text=True, cwd=outside, env=env)
    module, templates = proc.stdout.split()
    assert Path(module).is_relative_to(venv) and Path(templates).is_relative_to(venv)
    assert (Path(templates) / "vehicles" / "suv.toml").is_file()


def test_installed_templates_lists_the_bundled_vehicles_and_ramps(installed):
    proc = _run(installed, "templates")
    assert proc.returncode == 0, proc.stderr
    for name in ("convertible", "midsize", "suv", "adac"):
        assert f"  {name} " in proc.stdout


def test_the_wheel_carries_the_measured_fleet_and_its_provenance(installed):
    proc = _run(installed, "fleet", "mustang", "--json")
    assert proc.returncode == 0, proc.stderr
    assert [r["vehicle"] for r in json.loads(proc.stdout)] == ["Ford Mustang GL", "Ford Mustang GT"]
    venv, outside, env = installed
    found = subprocess.run([str(venv / "bin" / "python"), "-c", "import sheetsim.params.fleet as f; print(f.DATA)"],
                           capture_output=True, text=True, cwd=outside, env=env, check=True).stdout.strip()
    assert Path(found).is_relative_to(venv) and (Path(found).parent / "README.md").is_file()


def test_installed_run_json_matches_this_checkout(installed):
    proc = _run(installed, "run", "--json", "--vehicle", "midsize")
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    want = sheetsim.summarize(sheetsim.simulate(sheetsim.load_params("midsize")))
    assert got["roll_at_contact_deg"] == want["roll_at_contact_deg"]
    assert got["ground_contact_time_s"] == want["ground_contact_time_s"]
    assert "compiling" not in proc.stderr          # a single run on an empty cache does not compile


def test_installed_workbook_writes_and_refuses_to_overwrite(installed):
    venv, outside, env = installed
    proc = _run(installed, "workbook", "-o", "book.xlsx")
    assert proc.returncode == 0, proc.stderr
    assert (outside / "book.xlsx").stat().st_size > 100_000
    again = _run(installed, "workbook", "-o", "book.xlsx")
    assert again.returncode == 2 and "--force" in again.stderr and "Traceback" not in again.stderr
