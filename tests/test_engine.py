"""The engine choice: single runs answer at once, the compiled engine (LLVM IR
since issue 18) is compiled only where it pays, and both engines give the same numbers."""
from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.model.labels import event_times
from sheetsim import engine
from sheetsim.errors import SheetsimError
from sheetsim.model import model_of

from helpers import console_script


def _env(cache, **extra):
    env = {k: v for k, v in os.environ.items() if k != "SHEETSIM_ENGINE"}
    env.update(SHEETSIM_CACHE=str(cache), PATH=os.defpath, **extra)
    return env


def test_single_run_on_an_empty_cache_equals_the_compiled_engine_bit_for_bit(tmp_path):
    cache = tmp_path / "cache"
    proc = subprocess.run([console_script(), "run", "--json", "--vehicle", "suv"], capture_output=True, text=True,
                          env=_env(cache), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""                                   # no compile, no notice
    assert not list(cache.glob("*.o"))                         # and nothing compiled behind the user's back
    ps = sheetsim.load_params("suv")
    want = sheetsim.summarize(sheetsim.simulate(ps, engine="compiled"))
    # the CLI prints event times read at a row to dt's decimals (issue 21): the same rounding here
    row_events = ps["step_events"] == 0 or (ps["step_events"] == 2 and ps["tyre_limit"] == 0)
    want = event_times(want, model_of(ps), ps["dt"], row_events)
    got = json.loads(proc.stdout)
    # the timestep parts (runs at dt/2, dt/4) came from the Python kernel: nothing compiled above
    assert got.pop("timestep")["roll_at_contact_deg"]["value"] == want["roll_at_contact_deg"]
    assert got == json.loads(json.dumps({k: v for k, v in want.items() if not k.startswith("stop_time_")}))
    frame_py = sheetsim.simulate(ps, engine="python").to_numpy()
    assert np.array_equal(frame_py, sheetsim.simulate(ps, engine="compiled").to_numpy())


def _fresh_loops(ps):
    """The model's loops without anything this process already compiled or timed."""
    return dataclasses.replace(engine.loops_for(model_of(ps)), compiled=None, python_seconds=0.0, python_rows_run=0,
                               compiled_here=[])


def test_auto_takes_python_for_few_runs_and_compiles_where_it_pays(convertible, tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))        # nothing cached here
    monkeypatch.delenv("SHEETSIM_ENGINE", raising=False)
    loops = _fresh_loops(convertible)
    # the default estimate, 4 s (an LLVM compile; numba's took 45): 22 runs of 0.18 s pay
    assert engine.compile_estimate() == engine.COMPILE_SECONDS == 4.0
    assert loops.rows("auto", runs=1, rows=1501) is loops.python
    assert loops.rows("auto", runs=20, rows=1501) is loops.python        # 20 x 0.18 s < the compile
    assert loops._worth_compiling(30, 1501)                              # 30 x 0.18 s > the compile
    (tmp_path / "compile_seconds").write_text("300.0\n")                 # a slow machine's compile
    assert not loops._worth_compiling(1000, 1501)
    assert loops._worth_compiling(10000, 1501)


def test_python_time_spent_in_a_process_makes_compiling_pay(convertible, tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    monkeypatch.delenv("SHEETSIM_ENGINE", raising=False)
    loops = _fresh_loops(convertible)
    p_vec, t_arrays = sheetsim.engine.loop_inputs(convertible, loops.model)
    out = np.empty((51, len(loops.model.columns)))
    loops.run(loops.python, p_vec, t_arrays, out)
    assert loops.python_rows_run == 51 and loops.python_seconds > 0
    assert not loops._worth_compiling(1, 51)
    loops.python_seconds = engine.compile_estimate() + 1.0              # as after ~100 single runs
    assert loops._worth_compiling(1, 51)


def test_engine_names_are_checked(convertible, monkeypatch):
    with pytest.raises(SheetsimError, match="engine 'fast': expected one of auto, compiled, python"):
        sheetsim.simulate(convertible, engine="fast")
    monkeypatch.setenv("SHEETSIM_ENGINE", "python")
    assert engine.resolve("auto") == "python" and engine.resolve("compiled") == "compiled"
    monkeypatch.setenv("SHEETSIM_ENGINE", "compiled")
    assert engine.resolve("auto") == "compiled" and engine.resolve("python") == "python"
    monkeypatch.setenv("SHEETSIM_ENGINE", "turbo")
    with pytest.raises(SheetsimError, match="SHEETSIM_ENGINE='turbo'"):
        engine.resolve("auto")


def test_numba_is_the_compiled_engine_for_one_release_with_a_notice(convertible):
    """The old name works, says so, and gives the compiled engine's numbers."""
    with pytest.warns(DeprecationWarning, match="engine='numba' is the old name of engine='compiled'"):
        old = sheetsim.simulate(convertible, engine="numba")
    assert np.array_equal(old.to_numpy(), sheetsim.simulate(convertible, engine="compiled").to_numpy())
    run = subprocess.run([sys.executable, "-c", "import sheetsim.engine.choice as c; print(c.resolve('auto')); "
                          "print(c.resolve('auto'))"], capture_output=True, text=True,
                         env={**os.environ, "SHEETSIM_ENGINE": "numba"})
    assert run.returncode == 0 and run.stdout.split() == ["compiled", "compiled"]
    assert run.stderr.count("SHEETSIM_ENGINE=numba is the old name of SHEETSIM_ENGINE=compiled") == 1


BATCH_THEN_CHECK = """
import sys
import sheetsim
from sheetsim.engine import loops_of
from sheetsim.model import model_of
base = sheetsim.load_params().with_values(t_end=0.05)
result = sheetsim.simulate_batch([{"speed_kmh": 70 + i * 0.01} for i in range(int(sys.argv[2]))], base)
kernel = loops_of(base, varied=["speed_kmh"])._kernel
print(len(result.summaries), "compiled" if kernel["compiled"] is not None else "python")
"""


def test_a_batch_that_pays_compiles_once_with_a_notice_and_later_runs_load_it(tmp_path):
    cache = tmp_path / "cache"
    env = _env(cache)
    # 0.05 s runs: 51 rows each, so a 200-run batch does not pay and a 40000-run batch does
    small = subprocess.run([sys.executable, "-c", BATCH_THEN_CHECK, "batch", "200"], capture_output=True, text=True,
                           env=env)
    assert small.returncode == 0 and small.stderr == "" and not list(cache.glob("*.o"))
    assert small.stdout.split() == ["200", "python"]
    big = subprocess.run([sys.executable, "-c", BATCH_THEN_CHECK, "batch", "40000"], capture_output=True, text=True,
                         env=env)
    assert big.returncode == 0, big.stderr
    assert big.stdout.split() == ["40000", "compiled"]
    notices = [line for line in big.stderr.splitlines() if "compiling the batch kernel" in line]
    assert len(notices) == 1 and "about 4 s" in notices[0] and str(cache) in notices[0]
    assert [p.name.split("_")[0] for p in cache.glob("*.o")] == ["summaries"]
    assert 0.0 < float((cache / "compile_seconds").read_text()) < 30.0      # seconds, not numba's minute
    again = subprocess.run([sys.executable, "-c", BATCH_THEN_CHECK, "batch", "300"], capture_output=True, text=True,
                           env=env)
    assert again.returncode == 0 and again.stderr == ""
    assert again.stdout.split() == ["300", "compiled"]        # cached: the compiled kernel, no notice


# -- loops specialised on the switches ------------------------------------------------

SWITCH_SETS = [{}, {"tyre_limit": "stiff"}, {"slide_on": 1, "t_end": 2.0}, {"aero_on": 1, "arm_on": 1, "friction_on": 1},
               {"spring_tables_on": 1, "damper_tables_on": 1, "damper_extrapolate": "hold", "step_events": "fraction"},
               {"arch_on": 1, "rr_coefficient": 0.012, "ramp_side": "right"}]


@pytest.mark.parametrize("vehicle", ["convertible", "suv"])
@pytest.mark.parametrize("sets", SWITCH_SETS)
def test_a_loop_specialised_on_the_switches_computes_every_column_to_the_bit(vehicle, sets):
    ps = sheetsim.load_params(vehicle, sets=sets)
    model = model_of(ps)
    generic, special = engine.loops_for(model), engine.loops_of(ps)
    assert generic.switches == () and dict(special.switches)["tyre_limit"] == ps["tyre_limit"]
    assert len(special.source) < len(generic.source)                   # branches ruled out are gone
    p_vec, t_arrays = sheetsim.engine.loop_inputs(ps, model)
    rows = sheetsim.engine.n_rows(ps)
    want, got = (np.empty((rows, len(model.columns))) for _ in range(2))
    generic.python(p_vec, t_arrays, want)
    special.python(p_vec, t_arrays, got)
    assert np.array_equal(want, got)
    # the batch kernel: only the columns its summary rests on, the same summary
    kernel_g, kernel_s = generic.kernel("python"), special.kernel("python")
    assert len(special._kernel["source"]) < len(generic._kernel["source"])
    S = [np.empty((1, len(model.summary))) for _ in range(2)]
    for kernel, out in zip((kernel_g, kernel_s), S):
        inputs = p_vec[None, :len(generic.input_names)].copy()
        kernel(inputs, np.array([rows]), t_arrays, out, np.zeros(1, dtype=np.int64))
    assert np.array_equal(S[0], S[1], equal_nan=True)


LOOP_SHARE, KERNEL_SHARE = 0.9, 0.75       # the measured 0.88 and 0.72 (commit 7223b43), with a little room


def test_the_paper_configuration_leaves_less_code_and_varied_switches_stay_parameters():
    ps = sheetsim.load_params()
    generic, special = engine.loops_for(model_of(ps)), engine.loops_of(ps)
    generic.kernel("python"), special.kernel("python")
    # regression values: 0.88 and 0.72 of the generic source, measured when the loops were first
    # specialised (commit 7223b43); the kernel also leaves out the extensions' columns
    assert len(special.source) < LOOP_SHARE * len(generic.source)
    assert len(special._kernel["source"]) < KERNEL_SHARE * len(generic._kernel["source"])
    fixed = dict(special.switches)
    assert {"aero_on", "slide_on", "tyre_limit", "step_events", "step_fraction", "ramp_side"} <= set(fixed)
    assert "speed_kmh" not in fixed and "ramp_length" not in fixed        # no continuous input, no table
    kept = dict(engine.loops_of(ps, varied=["tyre_limit"]).switches)
    assert "tyre_limit" not in kept and "step_fraction" not in kept and kept["aero_on"] == 0.0
    # a batch that varies a switch runs its variants on a loop that keeps it
    table = sheetsim.simulate_batch([{"tyre_limit": 0}, {"tyre_limit": 1}], ps.with_values(t_end=1.2),
                                    engine="python", progress=False).summaries
    singles = [sheetsim.summarize(sheetsim.simulate(ps.with_values(t_end=1.2, tyre_limit=v)))["roll_at_contact_deg"]
               for v in (0, 1)]
    assert table["roll_at_contact_deg"].tolist() == singles


def test_a_comparison_of_inputs_alone_is_decided_and_what_only_its_other_side_needs_is_left_out():
    """rr_coefficient > 0 (rolling resistance on) is an outcome, not a value: one loop for every
    run without it, whose kernel leaves out what only an extension force adds to the body (tyre
    friction's directions); a batch varying it keeps it.  The hull points' ground friction and
    the arms enter the totals with their own switch only, so no other extension computes them."""
    ps = sheetsim.load_params("convertible")
    model = model_of(ps)
    fixed = dict(engine.switches_of(ps, model))
    assert fixed["(rr_coefficient > 0.0)"] == 0.0 and "rr_coefficient" not in fixed
    assert engine.switches_of(ps.with_values(rr_coefficient=0.01), model)[-1] == ("(rr_coefficient > 0.0)", 1.0)
    assert "(rr_coefficient > 0.0)" not in dict(engine.switches_of(ps, model, varied=["rr_coefficient"]))

    def core(**sets):
        return {model.columns[k].name for k in engine.loops_of(ps.with_values(**sets)).core}
    assert not {n for n in core() if n.startswith(("fric_", "bp_fx_", "bp_rx_", "arm_", "ext_fa_"))}
    rolling = core(rr_coefficient=0.01)
    assert "fric_lx_fl" in rolling and not {n for n in rolling if n.startswith(("bp_fx_", "bp_rx_", "arm_rx_"))}
    assert {"bp_fx_1", "bp_rx_1"} <= core(slide_on=1) and "arm_rx_fl" in core(arm_on=1)


def test_a_batch_takes_any_iterable_once_and_refuses_what_is_not_one():
    """A generator of ParamSets is read once (it was read twice: the second time empty, "the
    batch is empty"); None, a dict, a string or a number are refused naming what is expected."""
    base = sheetsim.load_params("convertible", sets={"t_end": 0.3})
    sets = [base.with_values(mass=m) for m in (1250.0, 1350.0)]
    want = sheetsim.simulate_batch(sets, progress=False).summaries
    got = sheetsim.simulate_batch((ps for ps in sets), progress=False).summaries
    assert got.equals(want) and len(got) == 2
    overrides = sheetsim.simulate_batch(({"mass": m} for m in (1250.0, 1350.0)), base, progress=False).summaries
    assert overrides["roll_at_exit_deg"].tolist() == want["roll_at_exit_deg"].tolist()
    for spec in (None, {"mass": 1300.0}, "mass=1300", 5, base):
        with pytest.raises(SheetsimError, match="the batch: expected a list of ParamSets or dicts of overrides"):
            sheetsim.simulate_batch(spec, base, progress=False)


def test_summarize_names_what_it_expects():
    run = sheetsim.simulate(sheetsim.load_params("convertible", sets={"t_end": 0.3}))
    assert sheetsim.summarize(run.copy()) == sheetsim.summarize(run)
    for frame, what in ((5, "int"), (run.to_numpy(), "ndarray"), (pd.DataFrame(run.to_dict("list")),
                                                                  "a DataFrame without it")):
        with pytest.raises(SheetsimError, match=f"summarize: expected the table sheetsim.simulate returns.*{what}"):
            sheetsim.summarize(frame)
