"""Bundled templates: TOML files in ``templates/`` (simulation defaults, vehicles, ramps),
shipped inside the package as ``sheetsim.templates``.

Each scalar entry is ``name = { value = ..., source = "...", estimate = true|false }`` so
every number carries where it came from; tables are ``[tables.NAME]`` with one array per
field (the file format is read by ``sheetsim.params.files``).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from ..errors import ParamError
from .toml import apply_file, read_toml
from .paramset import ParamSet, unknown_message
from .schema import PARAMS

DEFAULT_VEHICLE = "convertible"
DEFAULT_RAMP = "adac"


def template_dir() -> Path:
    """The templates folder: ``SHEETSIM_TEMPLATES`` if set; the checkout's ``templates/``
    when sheetsim runs from a source tree; else the copy shipped inside the package
    (``sheetsim.templates``, found through importlib.resources)."""
    env = os.environ.get("SHEETSIM_TEMPLATES")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[2]
    # a source tree is recognised by its pyproject.toml: site-packages never has one, so an
    # unrelated top-level "templates" folder there is never taken for ours
    if (checkout / "pyproject.toml").is_file() and (checkout / "templates" / "simulation.toml").is_file():
        return checkout / "templates"
    return _packaged_templates()


def _packaged_templates() -> Path:
    from importlib import resources

    try:
        folder = resources.files("sheetsim.templates")
    except ModuleNotFoundError:
        raise ParamError("the bundled templates are missing (sheetsim.templates is not installed); "
                         "reinstall sheetsim or set SHEETSIM_TEMPLATES to a templates folder") from None
    # a folder without __init__.py is a namespace package (a MultiplexedPath); a file in it
    # is a plain path on any file-system install
    path = Path(str(folder.joinpath("simulation.toml"))).parent
    if not (path / "simulation.toml").is_file():
        raise ParamError(f"the bundled templates are missing ({path} has no simulation.toml); "
                         "reinstall sheetsim or set SHEETSIM_TEMPLATES to a templates folder")
    return path


def available(kind: str) -> dict[str, str]:
    """name -> description of the bundled templates of a kind ('vehicles' or 'ramps')."""
    out = {}
    for path in sorted((template_dir() / kind).glob("*.toml")):
        data = read_toml(path)
        out[path.stem] = data.get("description", "")
    return out


def template_params(vehicle: str, ramp: str, where: str = "") -> ParamSet:
    """The bundled templates' values for a vehicle on a ramp, not yet validated (a file
    may still complete or change them).  ``where`` names who asked, for an unknown name."""
    ps = ParamSet(values={}, tables={}, vehicle=vehicle, ramp=ramp)
    apply_file(ps, template_dir() / "simulation.toml")
    apply_file(ps, _find("vehicles", vehicle, where))
    apply_file(ps, _find("ramps", ramp, where))
    return ps


def parse_set(text: str) -> tuple[str, str]:
    """``NAME=VALUE`` from the command line."""
    if "=" not in text:
        raise ParamError(f"--set {text!r}: expected NAME=VALUE, e.g. --set speed_kmh=70")
    name, value = (part.strip() for part in text.split("=", 1))
    if not name:
        raise ParamError(f"--set {text!r}: the parameter name is empty")
    if not value:
        raise ParamError(f"--set {text!r}: the value of {name} is empty")
    return name, value


def is_template(kind: str, name: str) -> bool:
    return (template_dir() / kind / f"{check_name(kind, name)}.toml").is_file()


# a template is named, never found by path: "../../x" or "/some/dir/suvcopy" would load
# any TOML on disk as if it were bundled (a file of one's own is --params FILE)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


def check_name(kind: str, name: str, where: str = "") -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        at = f"{where}: " if where else ""
        raise ParamError(f"{at}{kind[:-1]} {str(name)[:80]!r} is not a template name (letters, digits, - and _, "
                         f"e.g. {DEFAULT_VEHICLE if kind == 'vehicles' else DEFAULT_RAMP}); a file of your own "
                         "is --params FILE")
    return name


def _find(kind: str, name: str, where: str = "") -> Path:
    path = template_dir() / kind / f"{check_name(kind, name, where)}.toml"
    if not path.exists():
        known = available(kind)
        at = f"{where}: " if where else ""
        raise ParamError(at + unknown_message(kind[:-1], name, known) + f" (bundled: {', '.join(known)})")
    return path




def template_differences(ps: ParamSet) -> list[dict] | None:
    """What ``ps`` changes of the template it names (vehicle on ramp): each scalar whose value
    differs, ``{"name", "value", "template", "unit", "origin"}``, and each table that differs
    (``value`` and ``template`` None); None when it names no bundled template."""
    try:
        base = template_params(ps.vehicle, ps.ramp)
    except ParamError:
        return None
    out = []
    for spec in PARAMS:
        have, want = ps.values.get(spec.name), base.values.get(spec.name)
        if have is not None and want is not None and float(have) != float(want):
            out.append({"name": spec.name, "value": float(have), "template": float(want), "unit": spec.unit,
                        "origin": ps.origin.get(spec.name, "")})
    for name, fields in ps.tables.items():
        if name in base.tables and any(list(map(float, fields[f])) != list(map(float, base.tables[name].get(f, [])))
                                       for f in fields):
            out.append({"name": name, "value": None, "template": None, "unit": "table",
                        "origin": ps.origin.get(name, "")})
    return out
