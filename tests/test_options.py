"""One rule for every numeric option (cli/options.py): each has a declared range, and any
value outside it (NaN and inf always are) is one line naming the option, its value and the
range, exit 2, before any work, whatever the command."""
from __future__ import annotations

import contextlib
import io
import math
from unittest import mock

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sheetsim.cli import build_parser, main
from sheetsim.cli.options import Number, address_problem, max_samples


def _commands(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield from _commands(sub, (*prefix, name))
    if prefix:
        yield prefix, parser


PARSER = build_parser()
COMMANDS = list(_commands(PARSER))
NUMERIC = [(cmd, a.option_strings[-1], a.type) for cmd, p in COMMANDS for a in p._actions
           if isinstance(a.type, Number)]


def test_every_numeric_option_declares_a_range():
    plain = [(" ".join(cmd), a.option_strings) for cmd, p in COMMANDS for a in p._actions if a.type in (int, float)]
    assert plain == []
    seen = {(" ".join(cmd), opt) for cmd, opt, _ in NUMERIC}
    for must in [("run", "--cfc"), ("run", "--cfc-model"), ("run", "--t0"), ("uq", "--seed"), ("uq", "--samples"),
                 ("uq", "--band-samples"), ("uq", "--speed-for-roll"), ("tune", "--f-scale"), ("animate", "--fps"),
                 ("sensitivity", "--samples"), ("verify", "--rtol"), ("explain", "--depth")]:
        assert must in seen
    assert len(NUMERIC) >= 40


def _outside(kind: Number):
    """Texts of values the option must refuse."""
    lo, hi = kind.bounds()
    cases = ["nan", "inf", "-inf", "NaN", "1e309", "ten"]
    if lo is not None:
        cases += [repr(lo if kind.lo_open else lo - 1), repr(lo - 1e6), repr(-1e300) if lo > -1e300 else "nan"]
    if hi is not None:
        cases += [repr(hi if kind.hi_open else hi + 1), repr(hi * 10 + 1e6), "1099511627776000000"]
    if kind.integer:
        cases += ["1.5", "1e3"]
    return st.sampled_from(cases)


@st.composite
def refused(draw):
    cmd, opt, kind = draw(st.sampled_from(NUMERIC))
    return cmd, opt, draw(_outside(kind))


def _main(argv):
    """main(argv) in this process, on one parser built once (building it takes 50 ms)."""
    out, err = io.StringIO(), io.StringIO()
    with mock.patch("sheetsim.cli.build_parser", lambda *a, **k: PARSER), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out, err.getvalue()


@settings(derandomize=True, max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(refused())
def test_out_of_range_values_are_one_line_exit_2(case):
    cmd, opt, text = case
    code, out, err = _main([*cmd, f"{opt}={text}"])
    assert code == 2, (cmd, opt, text, err)
    assert err.startswith(f"sheetsim: error: {opt} {text}: expected ") and err.count("\n") == 1, err
    assert "Traceback" not in err and out.getvalue() == ""


@pytest.mark.parametrize("cmd, opt", [(cmd, opt) for cmd, opt, _ in NUMERIC])
def test_nan_is_refused_by_every_numeric_option(cmd, opt):
    code, out, err = _main([*cmd, opt, "nan"])
    assert code == 2 and err == f"sheetsim: error: {opt} nan: expected {dict((o, k) for c, o, k in NUMERIC if c == cmd)[opt].range_text()}\n"


@settings(derandomize=True, max_examples=100, deadline=None)
@given(st.sampled_from(NUMERIC), st.floats(0, 1))
def test_values_inside_the_range_parse_to_themselves(option, u):
    _, _, kind = option
    lo, hi = kind.bounds()
    lo = -1e6 if lo is None else lo
    hi = 1e6 if hi is None else hi
    v = lo + u * (hi - lo)
    if kind.integer:
        v = min(max(math.ceil(lo), round(v)), math.floor(hi))
    if not kind.inside(v):                 # an open end drawn exactly
        v = (lo + hi) / 2 if not kind.integer else math.ceil((lo + hi) / 2)
    assert kind(str(v)) == v


def test_the_messages_name_option_value_and_range(capsys):
    assert main(["uq", "--samples", "1099511627776"]) == 2
    err = capsys.readouterr().err
    assert f"--samples 1099511627776: expected a whole number from 2 to {max_samples()}" in err
    assert "GB of memory here" in err
    assert main(["run", "--test-data", "x", "--cfc-model", "1e-9"]) == 2
    assert "--cfc-model 1e-9: expected a number from 1 to 10000" in capsys.readouterr().err
    assert main(["run", "--test-data", "x", "--cfc-model", "none", "--cfc", "60", "--t0=-1e9"]) == 2
    assert capsys.readouterr().err == "sheetsim: error: --t0 -1e9: expected a number from -3600 to 3600 (test time in seconds)\n"
    assert main(["uq", "--seed", "-1"]) == 2
    assert capsys.readouterr().err == "sheetsim: error: --seed -1: expected a whole number from 0 to 4294967295\n"


ADDRESSES = ["tcp://127.0.0.1:8786", "127.0.0.1:8786", "tls://sched.example.org:8786", "ucx://10.0.0.5:13337",
             "ws://host:80", "inproc://10.0.0.1/4242/1", "tcp://[::1]:8786", "not a url", "http://127.0.0.1:1",
             "tcp://127.0.0.1", "tcp://:8786", "tcp://host:99999", "tcp://host:port", "", "host", "ftp://x:1"]


def _dask_accepts(address: str) -> bool:
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    try:
        scheme, loc = parse_address(address, strict=False)
        get_backend(scheme)
        if scheme != "inproc":
            host, port = parse_host_port(loc)
            return bool(host) and 0 < int(port) < 65536
        return bool(loc)
    except (ValueError, TypeError):
        return False


@pytest.mark.parametrize("address", ADDRESSES)
def test_scheduler_addresses_as_dask_takes_them(address, capsys):
    assert (address_problem(address) is None) == _dask_accepts(address)
    if address_problem(address) is not None:
        assert main(["uq", "--scheduler", address]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"sheetsim: error: --scheduler {address!r}: not a Dask scheduler address; ")
        assert err.count("\n") == 1


def test_the_scheduler_variable_is_checked_too(tmp_path, monkeypatch, capsys):
    u = tmp_path / "u.toml"
    u.write_text("[uncertain]\nmass = { pct = 5 }\n")
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "http://127.0.0.1:1")
    assert main(["uq", "--uncertain", str(u), "--samples", "4"]) == 2
    assert "DASK_SCHEDULER_ADDRESS 'http://127.0.0.1:1': not a Dask scheduler address" in capsys.readouterr().err


def test_the_cli_doc_lists_every_numeric_option():
    from pathlib import Path

    doc = (Path(__file__).resolve().parent.parent / "docs" / "cli.md").read_text()
    for _, opt, _ in NUMERIC:
        assert f"`{opt}`" in doc, opt
