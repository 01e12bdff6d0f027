"""Bundled templates: TOML files in ``templates/`` (simulation defaults, vehicles, ramps).

Each scalar entry is ``name = { value = ..., source = "...", estimate = true|false }`` so
every number carries where it came from; tables are ``[tables.NAME]`` with one array per
field.  A template file may only name canonical parameters.
"""
from __future__ import annotations

import json
import os
import re
import tomllib
from pathlib import Path

from ..errors import ParamError
from .paramset import ParamSet, unknown_message
from .schema import PARAM_BY_NAME, TABLE_BY_NAME

DEFAULT_VEHICLE = "convertible"
DEFAULT_RAMP = "adac"


def template_dir() -> Path:
    env = os.environ.get("SHEETSIM_TEMPLATES")
    return Path(env) if env else Path(__file__).resolve().parents[2] / "templates"


def available(kind: str) -> dict[str, str]:
    """name -> description of the bundled templates of a kind ('vehicles' or 'ramps')."""
    out = {}
    for path in sorted((template_dir() / kind).glob("*.toml")):
        data = _read(path)
        out[path.stem] = data.get("description", "")
    return out


def load_params(vehicle: str = DEFAULT_VEHICLE, ramp: str = DEFAULT_RAMP, sets=None) -> ParamSet:
    """The parameter set of a vehicle on a ramp, with ``sets`` (name -> value) applied."""
    ps = ParamSet(values={}, tables={}, vehicle=vehicle, ramp=ramp)
    _apply_file(ps, template_dir() / "simulation.toml")
    _apply_file(ps, _find("vehicles", vehicle))
    _apply_file(ps, _find("ramps", ramp))
    for name, value in (sets.items() if isinstance(sets, dict) else (sets or [])):
        ps.set(name, value, origin="--set")
    return ps.validate()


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


def _find(kind: str, name: str) -> Path:
    path = template_dir() / kind / f"{name}.toml"
    if not path.exists():
        known = available(kind)
        raise ParamError(unknown_message(kind[:-1], name, known) + f" (bundled: {', '.join(known)})")
    return path


def _read(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ParamError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise ParamError(f"{path}: cannot read: {exc.strerror}") from None


def _line_of(text: str, name: str) -> int:
    match = re.search(rf"^\s*{re.escape(name)}\s*=", text, re.M) or re.search(rf"^\s*\[tables\.{re.escape(name)}\]", text, re.M)
    return text.count("\n", 0, match.start()) + 1 if match else 0


def _apply_file(ps: ParamSet, path: Path):
    data = _read(path)
    text = path.read_text(encoding="utf-8")
    for name, entry in data.get("params", {}).items():
        where = f"{path.name}:{_line_of(text, name)}"
        if name not in PARAM_BY_NAME:
            raise ParamError(unknown_message("parameter", name, PARAM_BY_NAME) + f" ({where})")
        if not isinstance(entry, dict) or "value" not in entry:
            raise ParamError(f"{name} ({where}): expected {{ value = ..., source = \"...\" }}")
        ps.set(name, entry["value"], origin=where)
        ps.notes[name] = _note(entry)
    for name, entry in data.get("tables", {}).items():
        where = f"{path.name}:{_line_of(text, name)}"
        if name not in TABLE_BY_NAME:
            raise ParamError(unknown_message("table", name, TABLE_BY_NAME) + f" ({where})")
        fields = TABLE_BY_NAME[name].fields
        ps.tables[name] = {f: list(entry.get(f, [])) for f in fields}
        ps.notes[name] = _note(entry)
        ps.origin[name] = where


def _note(entry: dict) -> str:
    source = entry.get("source", "")
    return f"Estimate: {source}" if entry.get("estimate") else source


def load_toml_params(path) -> ParamSet:
    """A complete parameter set from one TOML file (what ``sheetsim params --toml`` writes)."""
    path = Path(path)
    if not path.exists():
        raise ParamError(f"{path}: no such file")
    data = _read(path)
    ps = ParamSet(values={}, tables={}, vehicle=str(data.get("vehicle", path.stem)), ramp=str(data.get("ramp", "")))
    _apply_file(ps, path)
    return ps.validate()


def to_toml(ps: ParamSet) -> str:
    """A template-shaped TOML of the whole parameter set, notes kept as sources."""
    from .schema import PARAMS as _PARAMS, TABLES as _TABLES

    def q(text: str) -> str:
        return json.dumps(text, ensure_ascii=False)     # a JSON string is a TOML basic string

    lines = [f"# sheetsim parameter set: {ps.vehicle} on {ps.ramp}. Edit the values, then",
             "#   sheetsim run --params THIS.toml    or    sheetsim workbook --params THIS.toml -o OUT.xlsx",
             f"vehicle = {q(ps.vehicle)}", f"ramp = {q(ps.ramp)}", "", "[params]"]
    for spec in _PARAMS:
        note = ps.notes.get(spec.name, "")
        estimate = note.startswith("Estimate: ")
        source = note[len("Estimate: "):] if estimate else note
        extra = ", estimate = true" if estimate else ""
        lines.append(f"{spec.name} = {{ value = {ps.values[spec.name]!r}{extra}, source = {q(source)} }}"
                     f"   # {spec.unit}")
    for table in _TABLES:
        note = ps.notes.get(table.name, "")
        estimate = note.startswith("Estimate: ")
        lines += ["", f"[tables.{table.name}]", f"# {', '.join(f'{f} ({u})' for f, u in zip(table.fields, table.units))}"]
        for f in table.fields:
            lines.append(f"{f} = [{', '.join(repr(float(v)) for v in ps.tables[table.name][f])}]")
        if estimate:
            lines.append("estimate = true")
        lines.append(f"source = {q(note[len('Estimate: '):] if estimate else note)}")
    return "\n".join(lines) + "\n"
