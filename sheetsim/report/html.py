"""The run report: one self-contained HTML file (figures inline as data URIs, styles
inline, nothing fetched), rendered by Jinja2 (autoescape on) from templates/report.html.j2.

Sections: the run (vehicle, ramp, date), headline results and where the paper's model
stops, extensions switched on, the paper's figure set with the rear cross-section and the
rear-view animation, the test comparison (with test data), uncertainty (with ``uq``),
every parameter, table and derived value, and provenance (versions and the SHA-256 of
every input file).  The same inputs (the date included) give the same bytes.
"""
from __future__ import annotations

import base64
import datetime as _dt
import hashlib
import math
import os
import platform
from pathlib import Path

from .._version import __version__
from ..engine import derived_values, simulate, summarize
from ..errors import SheetsimError
from ..model.labels import fmt
from ..outputs import atomic_write, check_output
from ..params import PARAM_BY_NAME, PARAMS, TABLE_BY_NAME, available
from ..params.templates import template_dir
from ..studies.budget import Z95, budget, budget_text, fit_sampled
from ..workbook.layout import SCHEMA_VERSION
from . import figures
from .animate import Animation, filmstrip
from .comparison import comparison_section
from .figures import png_uri
from .uq import band_channels, describe_dist, joint_members

GIF_LIMIT = 1_500_000          # bytes: above it the report shows the filmstrip only
REPORT_ANIMATION = {"fps": 10.0, "slowmo": 2.0, "dpi": 64}
SWITCHES = ("aero_on", "arch_on", "arm_on", "friction_on", "yaw_on", "slide_on")
# summary items only an extension computes: with it off they are never reached
EXTENSION_ITEMS = {"slide_on": ("rest_time_s", "rest_x_m", "rest_y_m", "final_roll_deg", "sliding_distance_m"),
                   "damper_tables_on": ("damper_table_left_time_s", "damper_speed_beyond_table_m_s")}


def report_date(date: str | None = None) -> str:
    """``date`` (YYYY-MM-DD) checked, else SOURCE_DATE_EPOCH's day, else today (UTC)."""
    if date is not None:
        try:
            return _dt.date.fromisoformat(date).isoformat()
        except ValueError:
            raise SheetsimError(f"--date {date!r}: expected a date as YYYY-MM-DD") from None
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch:
        try:
            return _dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc).date().isoformat()
        except ValueError:
            raise SheetsimError(f"SOURCE_DATE_EPOCH={epoch!r}: expected whole seconds since 1970") from None
    return _dt.datetime.now(_dt.timezone.utc).date().isoformat()


def sha256(path) -> str:
    """The file's SHA-256; of a folder (an ISO-MME test), over its files in path order, each
    its relative path, a NUL, then its bytes."""
    path = Path(path)
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for file in files:
        if path.is_dir():
            h.update(file.relative_to(path).as_posix().encode() + b"\0")
        with open(file, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


def template_files(params) -> list[tuple[str, Path]]:
    """The bundled template files a parameter set was built on (those that exist)."""
    base = template_dir()
    out = [("simulation defaults", base / "simulation.toml")]
    if params.vehicle:
        out.append(("vehicle template", base / "vehicles" / f"{params.vehicle}.toml"))
    if params.ramp:
        out.append(("ramp template", base / "ramps" / f"{params.ramp}.toml"))
    return [(role, p) for role, p in out if p.is_file()]


def build_report(params, *, test=None, uq=None, date: str | None = None, files=(), options=(),
                 animation: bool = True, fit=None, window=None) -> str:
    """The report's HTML text.  ``test``: measurements (sheetsim.compare); ``uq``: a
    UQResults (sheetsim.report.uq); ``files``: (role, path) of every input file;
    ``options``: the run options to show (e.g. ``["--set speed_kmh=75"]``); ``fit``: a
    tuned file's ``[fit]`` block (the calibration part of the error budget); ``window``: the
    test comparison's (sheetsim.compare.window; default while the model applies)."""
    frame = simulate(params)
    model = frame.attrs["model"]
    summary = summarize(frame)
    units = {item.key: item.unit for item in model.summary}
    ctx = {
        "title": f"sheetsim report: {params.vehicle or 'custom vehicle'} on {params.ramp or 'custom ramp'}",
        "date": report_date(date), "params": params, "vehicle": params.vehicle or "custom",
        "ramp": params.ramp or "custom", "descriptions": _descriptions(params), "options": list(options),
        "summary": _summary_rows(model, summary, params), "validity": validity(summary, params),
        "budget": _budget_rows(params, uq, fit, units),
        "valid_until": summary["model_valid_until_s"], "extensions": extensions_on(params),
        "parameters": parameter_rows(params), "tables": table_rows(params, model),
        "derived": _derived_rows(model, derived_values(params, model)),
        "figure_set": figures.figure_set(frame, summary, test),
        "animation": _animation(frame, params, summary) if animation else None,
        "test": comparison_section(frame, test, window) if test is not None else None,
        "uq": _uq_section(uq, frame, summary, params, units) if uq is not None else None,
        "provenance": {"sheetsim": __version__, "schema": SCHEMA_VERSION, "python": platform.python_version(),
                       "libraries": _versions(), "files": [_file_row(role, p) for role, p in files]},
    }
    return _render(ctx)


def _render(ctx) -> str:
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("sheetsim.report", "templates"), autoescape=True,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True)
    env.filters["num"] = num
    env.filters["budget"] = budget_text          # the command line's digits (cli/budget.py)
    env.filters["exact"] = exact
    return env.get_template("report.html.j2").render(**ctx)


def num(v, digits: int = 4) -> str:
    """A value for reading: ``digits`` significant figures (a whole number as it is, up to
    12 digits); a dash for None or NaN."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "\u2013"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    v = float(v)
    if v.is_integer() and abs(v) < 1e12:
        return str(int(v))
    return f"{v:.{digits}g}"


def exact(v) -> str:
    """The full value, for a data-value attribute (repr of the float; empty for None)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return repr(float(v)) if not isinstance(v, int) else str(v)


def _descriptions(params) -> dict:
    return {"vehicle": available("vehicles").get(params.vehicle, ""), "ramp": available("ramps").get(params.ramp, "")}


def _summary_rows(model, summary, params) -> dict:
    """The headline rows, each value to its unit's precision; the items of an extension that
    is off (the sliding phase's rest position, the damper tables' range) are not rows of
    "not reached" but named once, in ``off``."""
    off = {switch: keys for switch, keys in EXTENSION_ITEMS.items() if params[switch] <= 0}
    hidden = {k for keys in off.values() for k in keys}
    rows = [{"key": item.key, "value": summary[item.key], "unit": item.unit, "description": item.description,
             "text": fmt(summary[item.key], item.unit, with_unit=False)}
            for item in model.summary if item.key not in hidden]
    return {"rows": rows, "off": [{"switch": s, "names": list(keys)} for s, keys in off.items()]}


def _budget_rows(params, uq, fit, units) -> dict:
    """The headline values with their error budget: the timestep always (dt, dt/2, dt/4 in
    one batch-kernel call), the estimates with --uq, the calibration with a tuned file."""
    stats = {row["output"]: row for row in uq.spreads()} if uq is not None else None
    inputs = len(uq.params) if uq is not None else None
    in_estimates = uq is not None and fit_sampled(fit, uq.params)
    b = budget(params, uq_stats=stats, uq_inputs=inputs, fit=fit, fit_in_estimates=in_estimates)
    rows = [{"key": k, "unit": units[k], **e} for k, e in b.items()]
    return {"rows": rows, "estimates": uq is not None, "calibration": fit is not None, "in_estimates": in_estimates,
            "z": Z95}


def validity(summary, params) -> str:
    """Where the paper's model stops, in one sentence (as ``sheetsim run`` says it)."""
    if params["slide_on"] > 0:
        return ("The model applies throughout the run: the sliding phase (slide_on = 1) gives the ground forces "
                "after first ground contact.")
    if summary["ground_contact_time_s"] is None:
        return f"The model applies throughout the run: no ground contact by t_end = {params['t_end']:g} s."
    return (f"The paper's model applies until t = {summary['model_valid_until_s']:.3f} s, the first ground contact "
            "(model_valid = 0 after it): past it the model has no ground forces, so figures stop their lines there "
            "and shade the rest; --set slide_on=1 models the ground phase.")


def extensions_on(params) -> list[dict]:
    on = [n for n in SWITCHES if params[n] > 0]
    if params["rr_coefficient"] > 0:
        on.append("rr_coefficient")
    return [{"name": n, "value": params[n], "description": PARAM_BY_NAME[n].description} for n in on]


def parameter_rows(params) -> list[dict]:
    rows = []
    for spec in PARAMS:
        note = params.notes.get(spec.name, "")
        rows.append({"name": spec.name, "value": params[spec.name], "unit": spec.unit, "description": spec.description,
                     "source": note[len("Estimate:"):].strip() if note.startswith("Estimate:") else note,
                     "estimate": note.startswith("Estimate:"), "origin": params.where(spec.name)})
    return rows


def table_rows(params, model) -> list[dict]:
    out = []
    for name, fields in model.tables.items():
        spec = TABLE_BY_NAME[name]
        note = params.notes.get(name, "")
        columns = [params.tables[name][f] for f in fields]
        out.append({"name": name, "description": spec.description,
                    "header": [f"{f} ({u})" for f, u in zip(fields, spec.units)], "rows": list(zip(*columns)),
                    "source": note[len("Estimate:"):].strip() if note.startswith("Estimate:") else note,
                    "estimate": note.startswith("Estimate:"), "origin": params.where(name)})
    return out


def _derived_rows(model, values) -> list[dict]:
    return [{"name": d.name, "value": values[d.name], "unit": d.unit, "description": d.description}
            for d in model.derived]


def _animation(frame, params, summary) -> dict:
    anim = Animation(frame, params, "rear", summary=summary, **REPORT_ANIMATION)
    gif = anim.gif_bytes(colors=64)
    strip = png_uri(filmstrip(frame, params, summary), dpi=70)
    out = {"filmstrip": strip, "frames": anim.n_frames, "duration": anim.duration, **REPORT_ANIMATION,
           "gif": None, "gif_bytes": len(gif), "limit": GIF_LIMIT}
    if len(gif) <= GIF_LIMIT:
        out["gif"] = "data:image/gif;base64," + base64.b64encode(gif).decode("ascii")
    return out


def _uq_section(uq, frame, summary, params, units) -> dict:
    meta = uq.meta or {}
    warnings = list(uq.warnings)
    for key, ours in (("vehicle", params.vehicle), ("ramp", params.ramp)):
        if meta.get(key) and ours and meta[key] != ours:
            warnings.append(f"the uncertainty results are for {key} {meta[key]!r}; this report's run is {ours!r}")
    uncertain = []
    dists = meta.get("uncertain") or {}
    members = joint_members(dists)              # a joint entry's parameters, each described
    for name in uq.params:
        v = uq.samples[name].to_numpy(dtype=float)
        dist = describe_dist(dists[name]) if name in dists else members.get(name, "not given (no meta file)")
        uncertain.append({"name": name, "nominal": params[name], "min": float(min(v)), "max": float(max(v)),
                          "dist": dist, "unit": PARAM_BY_NAME[name].unit})
    channels = band_channels(uq.bands) if uq.bands is not None else []
    return {"file": uq.path.name, "samples": len(uq.samples), "refused": int(uq.samples["refused"].sum()),
            "reasons": uq.refused_reasons(), "spreads": uq.spreads(), "nominal": summary, "uncertain": uncertain,
            "units": units,
            "meta": {k: meta[k] for k in ("method", "seed", "vehicle", "ramp", "sheetsim_version") if k in meta},
            "histograms": figures.uq_histograms(uq, summary),
            "bands": figures.uq_bands(uq.bands, channels, frame) if channels else None,
            "band_channels": channels, "warnings": warnings}


def _versions() -> list[tuple[str, str]]:
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in ("numpy", "pandas", "matplotlib", "jinja2", "pillow"):
        try:
            out.append((name, version(name)))
        except PackageNotFoundError:
            out.append((name, "not installed"))
    return out


def _file_row(role: str, path) -> dict:
    path = Path(path)
    size = sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else path.stat().st_size
    return {"role": role, "name": _display(path), "sha256": sha256(path), "bytes": size}


def _display(path: Path) -> str:
    """A template by its place in the templates folder, any other file by its name."""
    try:
        return "templates/" + path.resolve().relative_to(template_dir().resolve()).as_posix()
    except ValueError:
        return path.name


def write_report(params, path, *, force: bool = False, pdf: bool = False, **kwargs) -> list[Path]:
    """Write the report (and with ``pdf`` the same beside it as .pdf) atomically; refuse
    to overwrite without ``force``.  Returns the paths written."""
    path = check_output(path, force, (".html", ".htm"))
    pdf_path = check_output(path.with_suffix(".pdf"), force) if pdf else None
    if pdf:
        _weasyprint()                        # refuse before the work when the extra is missing
    text = build_report(params, **kwargs)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    written = [path]
    if pdf_path is not None:
        atomic_write(pdf_path, lambda tmp: write_pdf(text, tmp))
        written.append(pdf_path)
    return written


def _weasyprint():
    try:
        import weasyprint
    except ImportError:
        raise SheetsimError("--pdf needs the optional extra: pip install sheetsim[pdf] (WeasyPrint)") from None
    return weasyprint


def write_pdf(html_text: str, target) -> None:
    """The report as PDF through WeasyPrint; only data: URIs may be read (every resource
    of the report is inline), anything else is an error, never a fetch."""
    weasyprint = _weasyprint()
    from weasyprint import urls

    if hasattr(urls, "URLFetcher"):                       # WeasyPrint 66 and later
        fetcher = urls.URLFetcher(allowed_protocols=("data",), fail_on_errors=True)
    else:
        def fetcher(url, *args, **kwargs):
            if not url.startswith("data:"):
                raise ValueError(f"the report fetches nothing, not {url}")
            return urls.default_url_fetcher(url, *args, **kwargs)
    weasyprint.HTML(string=html_text, url_fetcher=fetcher).write_pdf(target)
