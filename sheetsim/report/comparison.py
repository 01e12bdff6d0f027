"""The report's test comparison: the errors per channel, where each measured column came from
in words (a row per column: the lab channel, its file, the unit and sign taken, the filter,
the resampling), the test's own settings, and the overlay and residual figure.

The residuals are the comparison's own: the model filtered as --cfc-model asks
(``compare.model_values``), over the window compared (``compare.window``: by default the
rows where the model applies), so the RMS over a residual panel's unshaded part is the RMS
in the table.
"""
from __future__ import annotations

from ..compare import compared, errors
from .plots import error_parts
from . import figures


def comparison_section(frame, test, window=None) -> dict:
    model = frame.attrs["model"]
    errs = errors(frame, test, window)
    rows, applied = compared(frame, test, window)
    t_test = test["t"].to_numpy()
    attrs = test.attrs
    figure, drawn = figures.comparison(frame, test, errs, rows, applied)
    channels = []
    for ch, e in errs.items():
        unit = model.column(ch).unit
        (rms, shown), (peak, _) = error_parts(e["rms"], unit), error_parts(e["peak"], unit)
        channels.append({"name": ch, "unit": shown, "rms": e["rms"], "peak": e["peak"], "rms_text": rms,
                         "peak_text": peak})
    return {"channels": channels,
            "span": (float(t_test[0]), float(t_test[-1])), "rows": int(len(test)),
            "window": applied.to_json(), "window_text": applied.words(), "window_default": window is None,
            "figure": figure, "residual_rms": drawn, "settings": settings(attrs),
            "columns": column_rows(attrs.get("provenance")),
            "filter": _filter_text(attrs), "t0": _t0_text(attrs)}


def _filter_text(attrs) -> str | None:
    cfc, model_cfc = attrs.get("cfc"), attrs.get("cfc_model")
    if cfc is None and model_cfc is None and attrs.get("kind") is None:
        return None
    test = f"CFC {cfc:g} ({attrs.get('cfc_standard', 'J211')})" if cfc else "as delivered (not filtered by sheetsim)"
    model = f"the model filtered alike, CFC {model_cfc:g}" if model_cfc else "the model unfiltered"
    return f"test {test}; {model}"


def _t0_text(attrs) -> str | None:
    t0 = attrs.get("t0")
    if t0 is None:
        return None
    how = attrs.get("t0_how")
    return f"test time {t0:g} s is model t = 0" + (f" ({how})" if how else "")


def settings(attrs) -> list[tuple[str, str]]:
    """The test's own facts in words: what it is, where it came from, what was left out."""
    out = []
    if attrs.get("source"):
        out.append(("Source", str(attrs["source"])))
    if attrs.get("kind"):
        out.append(("Format", str(attrs["kind"])))
    for note in attrs.get("notes") or ():
        out.append(("Note", str(note)))
    return out


def column_rows(provenance) -> list[dict]:
    """One row per measured model column, every field in words (never a Python repr)."""
    if not isinstance(provenance, list):
        return []
    rows = []
    for p in provenance:
        if not isinstance(p, dict):
            continue
        unit_from, unit = p.get("unit_from"), p.get("unit")
        factor = p.get("factor")
        conversion = (f"{unit} (as delivered)" if unit_from == unit
                      else f"{unit_from} to {unit}" + (f" (x {factor:.6g})" if isinstance(factor, float) else ""))
        sign = p.get("sign")
        sign_text = ("kept" if sign == 1 else "reversed" if sign == -1 else str(sign)) if sign is not None else ""
        if p.get("sign_reason"):
            sign_text += f" ({p['sign_reason']})"
        extra = []
        if p.get("scale") not in (None, 1, 1.0):
            extra.append(f"scale {p['scale']:g}")
        if p.get("offset") not in (None, 0, 0.0):
            extra.append(f"offset {p['offset']:g} {unit}")
        if p.get("note"):
            extra.append(str(p["note"]))
        samples, dt = p.get("samples"), p.get("dt")
        recorded = (f"{samples} samples every {dt * 1000:g} ms from {p.get('t_first', 0):g} s"
                    if isinstance(samples, int) and isinstance(dt, float) else "")
        rows.append({"column": p.get("column", ""),
                     "channel": " ".join(x for x in (p.get("code", ""), f"({p['name']})" if p.get("name") else "") if x),
                     "file": p.get("file", ""), "mapping": p.get("mapping", ""), "units": conversion or "",
                     "sign": sign_text, "filter": p.get("filter", ""), "recorded": recorded,
                     "resampled": p.get("resampled", ""), "extra": "; ".join(extra)})
    return rows
