"""What every command shares: the parser class, the parameter options and how they
become a ParamSet, output-file checks, test data from the command line."""
from __future__ import annotations

import argparse
import copy
import json
import math
import sys
from pathlib import Path

from ..errors import SheetsimError
from ..outputs import FIGURE_SUFFIXES, WORKBOOK_SUFFIXES, check_output, write_table, wrote
from ..params import DEFAULT_RAMP, DEFAULT_VEHICLE, load_params, parse_set
from .options import CFC, MARK, CfcOrWord, Number

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class Parser(argparse.ArgumentParser):
    def error(self, message):          # argparse's own errors: one line, exit 2
        if MARK in message:              # a declared range (cli/options.py) says it all
            self.exit(EXIT_BAD_INPUT, f"sheetsim: error: {message.split(MARK, 1)[1]}\n")
        self.exit(EXIT_BAD_INPUT, f"sheetsim: error: {message} (see {self.prog} --help)\n")

    def add_argument(self, *names, **kw):
        kind = kw.get("type")
        if isinstance(kind, Number):     # each option its own copy, named for its messages
            kind = kw["type"] = copy.copy(kind)
            kind.option = max((n for n in names if n.startswith("-")), key=len, default=kw.get("metavar", "value"))
        return super().add_argument(*names, **kw)

    def parse_known_args(self, args=None, namespace=None):
        ns, rest = super().parse_known_args(args, namespace)
        for check in getattr(self, "_checks", ()):
            check(self, ns)
        return ns, rest

    def add_test_data_args(self, required: bool = False, model_filter: bool = True):
        """--test-data and the lab options that go with it (see add_test_data_args)."""
        add_test_data_args(self, required, model_filter)


def add_params_args(p, params_file=True):
    p.add_argument("--vehicle", default=None, help=f"vehicle template (default {DEFAULT_VEHICLE})")
    p.add_argument("--ramp", default=None, help=f"ramp template (default {DEFAULT_RAMP})")
    if params_file:
        p.add_argument("--params", type=Path, metavar="FILE",
                       help="parameter set from a TOML file (complete, see 'params --toml', or partial: "
                            "vehicle = \"midsize\" plus what differs) or a sheetsim workbook")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter (repeatable); ramp_side takes left/right")


def params_from(args, workbook=None):
    """Parameters from a workbook, --params FILE, or the templates; then --set on top.
    With a TOML file, --vehicle/--ramp replace the base the file names (a tuned file's
    values carried onto another vehicle)."""
    sets = [parse_set(s) for s in args.sets]
    source = workbook or getattr(args, "params", None)
    vehicle, ramp = getattr(args, "vehicle", None), getattr(args, "ramp", None)
    if source is None:
        return load_params(vehicle or DEFAULT_VEHICLE, ramp or DEFAULT_RAMP, sets)
    ps = load_param_file(source, vehicle, ramp)
    for name, value in sets:
        ps.set(name, value)
    return ps.validate()


def fit_from(args):
    """The [fit] block of a tuned --params file (None for templates, workbooks, plain files)."""
    from ..params.fit import read_fit

    path = getattr(args, "params", None)
    if path is None or path.suffix.lower() != ".toml":
        return None
    return read_fit(path)


def load_param_file(path: Path, vehicle: str | None = None, ramp: str | None = None):
    from ..params.files import load_toml_params
    from ..workbook.reader import read_params

    if path.suffix.lower() == ".toml":
        return load_toml_params(path, vehicle, ramp)
    if path.suffix.lower() in (".xlsx", ".xlsm"):
        if vehicle or ramp:
            raise SheetsimError(f"{path}: a workbook holds all its parameters; give it or --vehicle/--ramp, not both")
        progress(f"reading {path}")
        return read_params(path)
    raise SheetsimError(f"{path}: expected a .toml parameter file or a .xlsx sheetsim workbook")


class TestDataArg:
    """The value of --test-data: the path, carrying the lab options given with it (so every
    command's ``test_data_from(args.test_data, ps)`` gets them). str() is the path."""

    def __init__(self, path, channels=None, cfc=None, standard="J211", cfc_model=None, t0=None, t0_from=None,
                 model_filter=True):
        self.path = Path(path)
        self.options = {"channels": channels, "cfc": cfc, "standard": standard, "cfc_model": cfc_model,
                        "t0": t0, "t0_from": t0_from}
        self.model_filter = model_filter

    def __str__(self):
        return str(self.path)

    @property
    def name(self) -> str:
        return self.path.name

    def __fspath__(self):
        return str(self.path)

    def __repr__(self):
        return f"TestDataArg({str(self.path)!r}, {self.options!r})"


_LAB_OPTIONS = {"lab_channels": "channels", "lab_cfc": "cfc", "lab_cfc_standard": "standard",
                "lab_cfc_model": "cfc_model", "lab_t0": "t0", "lab_t0_from": "t0_from"}


class _TestDataAction(argparse.Action):
    """Stores its option and rebuilds ``test_data`` from --test-data and the lab options."""

    def __call__(self, parser, ns, values, option_string=None):
        if self.dest == "test_data":
            ns._test_data_path = values
        else:
            setattr(ns, self.dest, values)
        path = getattr(ns, "_test_data_path", None)
        if path is not None:
            ns.test_data = TestDataArg(path, model_filter=getattr(ns, "_test_data_model_filter", True),
                                       **{key: getattr(ns, dest, None) for dest, key in _LAB_OPTIONS.items()
                                          if getattr(ns, dest, None) is not None})


def _check_test_data(parser, ns):
    if getattr(ns, "test_data", None) is None:
        given = [f"--{dest[4:].replace('_', '-')}" for dest in _LAB_OPTIONS if getattr(ns, dest, None) is not None]
        if given:
            parser.error(f"{given[0]} goes with --test-data")
    elif not ns.test_data.model_filter and ns.test_data.options.get("cfc_model") is not None:
        parser.error("--cfc-model: this command compares the model unfiltered (sheetsim.studies.tune); "
                     "filter the test only (--cfc)")
    for dest in ("_test_data_path", "_test_data_model_filter"):
        if hasattr(ns, dest):
            delattr(ns, dest)


def add_test_data_args(p, required: bool = False, model_filter: bool = True):
    """--test-data PATH and the options that turn a lab test into model columns: --channels,
    --cfc, --cfc-standard, --cfc-model, --t0, --t0-from. ``model_filter`` False: the command
    cannot filter the model's outputs, so --cfc-model is refused."""
    p.add_argument("--test-data", type=Path, required=required, metavar="TEST", action=_TestDataAction,
                   help="measurements: a CSV (t plus Simulation columns, or t plus channel codes or names; "
                        "';', tab and decimal commas read), an ISO-MME test (folder, .mme, .zip, or any channel "
                        "file or .chn of it), an NHTSA test (EV5 zip, folder or .EV5; UDS-1992 files), a TDMS or MDF "
                        "file (see docs/lab.md)")
    p.add_argument("--channels", dest="lab_channels", type=Path, metavar="MAP.toml", action=_TestDataAction,
                   help="channel code or pattern -> model column mapping (scale, offset, sign, unit); "
                        "in front of the built-in mapping")
    p.add_argument("--cfc", dest="lab_cfc", type=Number(**CFC), metavar="CFC", action=_TestDataAction,
                   help="CFC filter the test's channels to this class (e.g. 60) before comparison: unfiltered "
                        "ones and ones of a higher class (a lower class is left as is, with a warning)")
    p.add_argument("--cfc-standard", dest="lab_cfc_standard", choices=("J211", "ISO6487"), action=_TestDataAction,
                   help="the CFC definition: SAE J211-1 (2.0775 x CFC, default) or ISO 6487 (25/12 x CFC)")
    p.add_argument("--cfc-model", dest="lab_cfc_model", metavar="CFC", action=_TestDataAction,
                   type=CfcOrWord(("same", "none"), **CFC),
                   help="filter the model's outputs by this class before comparing (on the model's own time "
                        "step): the test's --cfc (or a CSV's '# cfc = N' line) by default; none compares "
                        "them unfiltered")
    p.add_argument("--t0", dest="lab_t0", type=Number(-3600, 3600, why="test time in seconds"), metavar="SECONDS", action=_TestDataAction,
                   help="test time at which the front ramp-side wheel reaches the ramp toe (model t = 0)")
    p.add_argument("--t0-from", dest="lab_t0_from", metavar="CODE:LEVEL", action=_TestDataAction,
                   help="time zero at the first crossing of LEVEL on a channel (code or mapped column), "
                        "e.g. 10ZERO000000EV00:2.5")
    p.set_defaults(test_data=None, _test_data_model_filter=model_filter)
    p._checks = [*getattr(p, "_checks", ()), _check_test_data]


def test_data_from(path, params, *, quiet: bool = False, **options):
    """Measurements named on the command line, on the model's columns and time base: a CSV of
    Simulation columns, a CSV of lab channels or an ISO-MME test, with the lab options that
    came with --test-data (or given here). What was done is said on stderr (lab tests)."""
    import sys

    from ..compare import load_test
    from ..lab import describe

    if isinstance(path, TestDataArg):
        options = {**{k: v for k, v in path.options.items() if v is not None}, **options}
        path = path.path
    test = load_test(path, params, **options)
    if not quiet and not test.attrs.get("provenance"):
        for note in test.attrs.get("notes") or []:         # a Simulation CSV: how its dialect was read
            print(f"test data {path}: {note}", file=sys.stderr)
    if not quiet and test.attrs.get("provenance"):
        a = test.attrs
        print(f"test data {a['source']} ({a['kind']}): t0 = {a['t0']:.6g} s ({a['t0_how']}); "
              f"{len(test)} points on the model's time base", file=sys.stderr)
        for p in a["provenance"]:
            print(f"  {describe(p)}", file=sys.stderr)
        for note in a["notes"]:
            print(f"  {note}", file=sys.stderr)
        if a.get("cfc_model"):
            same = " as the test (--cfc-model none compares them unfiltered)" if a.get("cfc") == a["cfc_model"] else ""
            print(f"  model outputs filtered CFC {a['cfc_model']:g} ({a['cfc_standard']}) for the comparison{same}",
                  file=sys.stderr)
        elif a.get("cfc"):
            print("  model outputs compared unfiltered (--cfc-model none), the test filtered CFC "
                  f"{a['cfc']:g}", file=sys.stderr)
    return test


# the suffixes an output option takes, where every command's is the same
OUTPUT_SUFFIXES = {"plot": FIGURE_SUFFIXES, "workbook": WORKBOOK_SUFFIXES}


def outputs_free(args, *names, suffixes=None):
    """Refuse, before any work, an output file that exists (unless --force), whose folder is
    missing or unwritable, or whose suffix is not what the option writes."""
    for n in names:
        path = getattr(args, n, None)
        if path is not None:
            check_output(path, args.force, suffixes or OUTPUT_SUFFIXES.get(n))


def json_text(obj, **kw) -> str:
    """JSON that a strict parser accepts: a non-finite number (inf, NaN) is printed as null,
    and the object says which ones were (``non_finite``), never Infinity or NaN."""
    notes = []

    def clean(v, path):
        if isinstance(v, float) and not math.isfinite(v):
            notes.append(f"{path or 'value'} was {v}")
            return None
        if isinstance(v, dict):
            return {k: clean(x, f"{path}.{k}" if path else str(k)) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x, f"{path}[{i}]") for i, x in enumerate(v)]
        return v

    out = clean(obj, "")
    if notes and isinstance(out, dict):
        out["non_finite"] = "null here stands for a value that is not a finite number: " + "; ".join(notes)
    return json.dumps(out, allow_nan=False, **kw)


def write_csv(path, table, force, detail: str = ""):
    """A study's table as CSV (numbers as the shortest text that reads back exactly), named on
    stderr; nothing when no path was given."""
    if path is None:
        return
    wrote(write_table(path, table), detail)


def progress(message: str) -> None:
    """A line on stderr, on a terminal only, before a step that can take more than 2 s
    (reading or recalculating a workbook, a report), so a wait is never silent."""
    if sys.stderr.isatty():
        print(f"sheetsim: {message} ...", file=sys.stderr, flush=True)
