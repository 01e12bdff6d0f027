"""Parameter files (TOML): the bundled templates, complete sets written by
``sheetsim params --toml``, and partial files that name a base and list what differs
(reading and applying a file's entries is ``params.toml``).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import ParamError
from .paramset import ParamSet
from .schema import PARAMS, TABLES
from .spreads import correlation_toml, live_groups, read_correlations
from .templates import DEFAULT_RAMP, DEFAULT_VEHICLE, available, check_name, is_template, template_params
from .toml import apply_file, line_of, read_toml

__all__ = ["apply_file", "line_of", "load_params", "load_toml_params", "read_toml", "to_toml"]


def load_params(vehicle=DEFAULT_VEHICLE, ramp: str | None = None, sets=None) -> ParamSet:
    """The parameter set of a bundled vehicle on a ramp (``ramp`` None: adac), or of a
    parameter file when ``vehicle`` is a path or a name ending in .toml (``load_toml_params``:
    a file ``sheetsim params --toml`` wrote, or one naming a base and what differs), with
    ``sets`` (name -> value) applied."""
    if isinstance(vehicle, os.PathLike) or (isinstance(vehicle, str) and vehicle.lower().endswith(".toml")):
        ps = load_toml_params(vehicle, ramp=ramp)
    else:
        ps = template_params(vehicle, ramp or DEFAULT_RAMP)
    for name, value in (sets.items() if isinstance(sets, dict) else (sets or [])):
        ps.set(name, value, origin="--set")
    return ps.validate()


def load_toml_params(path, vehicle: str | None = None, ramp: str | None = None) -> ParamSet:
    """The parameter set a TOML file describes.  A file that names a bundled base
    (``vehicle``, ``ramp``; or the arguments, which win) is applied on top of those
    templates, so it need list only what differs; otherwise it must be complete."""
    path = Path(path)
    if not path.exists():
        raise ParamError(f"{path}: no such file")
    data = read_toml(path)
    text = path.read_text(encoding="utf-8")
    named = {}
    for key in ("vehicle", "ramp"):
        value = data.get(key)
        if value is not None and not isinstance(value, str):
            raise ParamError(f"{key} ({path}:{line_of(text, key)}): expected a template name in quotes, "
                             f"e.g. {key} = \"{'midsize' if key == 'vehicle' else 'adac'}\"")
        if value is not None:            # a name, never a path to any TOML on disk
            check_name("vehicles" if key == "vehicle" else "ramps", value, f"{key} ({path}:{line_of(text, key)})")
        named[key] = value
    base_vehicle = vehicle or named["vehicle"]
    base_ramp = ramp or named["ramp"] or DEFAULT_RAMP
    if vehicle or ramp:                    # asked for on the command line: must be bundled
        ps = template_params(base_vehicle or DEFAULT_VEHICLE, base_ramp, "--vehicle/--ramp")
    elif base_vehicle and is_template("vehicles", base_vehicle) and is_template("ramps", base_ramp):
        ps = template_params(base_vehicle, base_ramp, f"{path}:{line_of(text, 'vehicle')}")
    else:                                  # not a bundled base: the file must be complete
        ps = ParamSet(values={}, tables={}, vehicle=str(base_vehicle or path.stem), ramp=str(named["ramp"] or ""))
    apply_file(ps, path, label=str(path), data=data)
    read_correlations(ps, data, text, str(path))
    missing = [p.name for p in PARAMS if p.name not in ps.values] + [t.name for t in TABLES if t.name not in ps.tables]
    if missing:
        bundled = ", ".join(available("vehicles"))
        why = (f"its base ({base_vehicle} on {base_ramp}) is not bundled (vehicles: {bundled})" if base_vehicle
               else "it names no base")
        raise ParamError(f"{path}: {why}, so it must give every parameter; missing {', '.join(missing[:6])}"
                         f"{' and %d more' % (len(missing) - 6) if len(missing) > 6 else ''}. To list only what "
                         f"differs, name a base: vehicle = \"midsize\", ramp = \"adac\"")
    return ps.validate()


def to_toml(ps: ParamSet) -> str:
    """A template-shaped TOML of the whole parameter set, notes kept as sources."""

    def q(text: str) -> str:
        return json.dumps(text, ensure_ascii=False)     # a JSON string is a TOML basic string

    lines = [f"# sheetsim parameter set: {ps.vehicle} on {ps.ramp}. Edit the values, then",
             "#   sheetsim run --params THIS.toml    or    sheetsim workbook --params THIS.toml -o OUT.xlsx",
             "# (a file may also list only what differs from its base vehicle and ramp)",
             f"vehicle = {q(ps.vehicle)}", f"ramp = {q(ps.ramp)}", "", "[params]"]
    for spec in PARAMS:
        note = ps.notes.get(spec.name, "")
        estimate = note.startswith("Estimate: ")
        source = note[len("Estimate: "):] if estimate else note
        extra = ", estimate = true" if estimate else ""
        if spec.name in ps.spreads:
            extra += f", log_sd = {ps.spreads[spec.name]!r}"
        lines.append(f"{spec.name} = {{ value = {ps.values[spec.name]!r}{extra}, source = {q(source)} }}"
                     f"   # {spec.unit}")
    for table in TABLES:
        note = ps.notes.get(table.name, "")
        estimate = note.startswith("Estimate: ")
        lines += ["", f"[tables.{table.name}]", f"# {', '.join(f'{f} ({u})' for f, u in zip(table.fields, table.units))}"]
        for f in table.fields:
            lines.append(f"{f} = [{', '.join(repr(float(v)) for v in ps.tables[table.name][f])}]")
        if estimate:
            lines.append("estimate = true")
        lines.append(f"source = {q(note[len('Estimate: '):] if estimate else note)}")
    if ps.correlated:
        for group, c in live_groups(ps).items():
            lines += [""] + correlation_toml(group, c["names"], c["correlation"], c["source"])
    return "\n".join(lines) + "\n"
