"""The batch kernel: every variant's summary in one compiled call equals its single run,
bit for bit, including runs it ends early once the summary is settled."""
from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.engine.batch import _row
from sheetsim.errors import SheetsimError, SimulationError
from sheetsim.engine import as_summary, kernel_summaries


def _single(ps, rows):
    """Single runs' summaries as a table; an event no run reached is NaN, as in a batch."""
    table = pd.DataFrame([_row(sheetsim.summarize(sheetsim.simulate(ps.with_values(**r)))) for r in rows])
    unreached = [k for k in table if table[k].isna().all()]
    return table.astype({k: float for k in unreached})


def _variants(ps, n, seed):
    rng = np.random.default_rng(seed)
    return [{"speed_kmh": float(rng.uniform(60, 95)), "I_pitch": float(ps["I_pitch"] * rng.uniform(0.8, 1.2)),
             "k_t_f": float(ps["k_t_f"] * rng.uniform(0.5, 1.5)), "c_t_f": float(ps["c_t_f"] * rng.uniform(0.5, 1.5))}
            for _ in range(n)]


@pytest.mark.parametrize("vehicle, sets", [("convertible", {}), ("midsize", {}), ("suv", {}),
                                           ("convertible", {"slide_on": 1, "t_end": 3.0}),
                                           ("convertible", {"t_end": 0.5}),
                                           ("suv", {"aero_on": 1, "friction_on": 1, "arch_on": 1})])
def test_kernel_summaries_equal_single_runs(vehicle, sets):
    ps = sheetsim.load_params(vehicle, sets=sets)
    rows = _variants(ps, 12, seed=len(vehicle) + len(sets))
    got = sheetsim.simulate_batch(rows, ps).summaries.reset_index(drop=True)
    want = pd.concat([pd.DataFrame(rows), _single(ps, rows)], axis=1)
    pd.testing.assert_frame_equal(got, want, check_exact=True)


def test_every_summary_item_of_an_early_ended_run_equals_the_full_run(convertible):
    rows = _variants(convertible, 8, seed=3)
    table = kernel_summaries(convertible, rows)
    model = sheetsim.simulate(convertible).attrs["model"]
    assert model.summary_final_when_zero == "model_valid"
    for row, got in zip(rows, table.to_dict("records")):
        want = sheetsim.summarize(sheetsim.simulate(convertible.with_values(**row)))
        assert as_summary(got, model) == want
        assert want["ground_contact_time_s"] is not None        # these runs did end early


def test_python_and_numba_kernels_are_bit_identical(convertible):
    rows = _variants(convertible, 3, seed=5)
    a = kernel_summaries(convertible, rows, engine="python")
    b = kernel_summaries(convertible, rows, engine="compiled")
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_invalid_variants_are_refused_with_their_reason_or_raise(convertible):
    rows = [{"speed_kmh": 75.0}, {"dt": 0.02}, {"k_s_f": -1.0}, {"speed_kmh": 80.0}]
    table = kernel_summaries(convertible, rows, on_invalid="refuse")
    assert table["refused"].tolist() == [0, 1, 1, 0]
    assert "beyond explicit stability" in table.loc[1, "refused_reason"] and "(variant 1)" in table.loc[1, "refused_reason"]
    assert "k_s_f = -1" in table.loc[2, "refused_reason"]
    assert table.loc[1, "roll_at_contact_deg"] != table.loc[1, "roll_at_contact_deg"]          # NaN
    assert not math.isnan(table.loc[3, "roll_at_contact_deg"])
    with pytest.raises(SheetsimError, match=r"k_s_f = -1 \(variant 2\)"):
        kernel_summaries(convertible, [rows[0], {"speed_kmh": 70.0}, rows[2]])
    with pytest.raises(SheetsimError, match="unknown parameter 'spead_kmh'"):
        sheetsim.simulate_batch([{"spead_kmh": 1.0}], convertible)


def test_a_run_that_breaks_down_is_refused_naming_the_row(convertible):
    # a near-rigid arch contact with 1 cm of clearance: the values overflow on the ramp
    tight = {"arch_on": 1, "k_arch": 1e10, "arch_clearance_f": 0.01, "arch_clearance_r": 0.01, "speed_kmh": 95}
    table = kernel_summaries(convertible, [tight, {}], on_invalid="refuse")
    assert table["refused"].tolist() == [1, 0]
    # the run alone's words (docs/model.md §5.9): the column, the time and the row
    reason = table.loc[0, "refused_reason"]
    assert re.fullmatch(r"variant 0: column \w+ is not finite at t = [\d.]+ s \(row \d+\), while the model applies; "
                        r"check the parameters \(dt, stiffnesses\)", reason), reason
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationError) as alone:
            sheetsim.simulate(convertible.with_values(**tight), engine=engine)
        assert str(alone.value) == reason[len("variant 0: "):]


def test_the_batch_refuses_exactly_the_variants_a_single_run_refuses(convertible):
    """The batch checks every variant in one numpy pass (params.checks); a variant must be
    refused there exactly when ``with_values`` refuses it alone: 400 random variants at and
    around the limits (each rule, the wheels' shares, explicit stability with the tables
    and the rim, the timestep), words, strings, bools and an int beyond any double."""
    rng = np.random.default_rng(11)
    scaled = ["mass", "a_cg", "I_roll", "I_pitch", "dt", "t_end", "k_t_f", "k_e_r", "c_t_f", "c_n_r", "k_tyre_f",
              "k_rim_r", "m_wheel_f", "m_wheel_r", "track_f", "speed_kmh", "arb_factor_r"]
    factors = [-1.0, 0.0, 0.05, 0.3, 0.9, 1.0, 1.1, 3.0, 8.0, 30.0, math.nan, math.inf]
    special = {"ramp_side": [1, -1, 0, "left", "right", True, 2.0], "spring_tables_on": [0, 1, 0.5],
               "damper_tables_on": [0.0, 1.0], "tyre_limit": [0, 1], "speed_kmh": ["82.5", "fast", 10 ** 400]}
    rows = []
    for _ in range(400):
        row = {}
        for name in rng.choice(scaled + list(special), size=rng.integers(1, 4), replace=False):
            if name in special and (name not in scaled or rng.random() < 0.3):
                row[name] = special[name][rng.integers(len(special[name]))]
            else:
                row[name] = float(convertible[name] * factors[rng.integers(len(factors))])
        rows.append(row)
    alone = []
    for row in rows:
        try:
            convertible.with_values(**row)
            alone.append(False)
        except SheetsimError:
            alone.append(True)
    table = kernel_summaries(convertible, rows, on_invalid="refuse")
    broke = table["refused_reason"].str.contains("the run broke down")
    batch = (table["refused"].astype(bool) & ~broke).tolist()
    assert batch == alone
    assert 0.3 < np.mean(alone) < 0.8                   # both kinds, in numbers
    # and a variant that ran is its single run's summary (a word or a string as its number)
    model = sheetsim.simulate(convertible).attrs["model"]
    ran = [i for i, bad in enumerate(alone) if not bad]
    worded = [i for i in ran if any(isinstance(v, str) for v in rows[i].values())]
    for i in (ran[:3] + worded[:2]):
        want = sheetsim.summarize(sheetsim.simulate(convertible.with_values(**rows[i])))
        assert as_summary(table.loc[i].to_dict(), model) == want, rows[i]
    assert worded


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_kernel_series_are_the_single_runs_rows_until_the_summary_is_settled(convertible, engine):
    """The batch kernel keeping columns row by row: each variant's rows equal its single
    run's to the bit up to the row where model_valid falls to 0 (included), NaN after."""
    from sheetsim.engine import kernel_series

    rows = _variants(convertible, 6, seed=8)
    record = ["roll_deg", "pitch_rate_deg", "model_valid"]
    O = kernel_series(convertible, rows, record, engine=engine)
    assert O.shape == (6, sheetsim.engine.n_rows(convertible), 3)
    for row, got in zip(rows, O):
        frame = sheetsim.simulate(convertible.with_values(**row))
        last = int(np.flatnonzero(frame["model_valid"].to_numpy() == 0)[0])       # the run's settling row
        want = frame[record].to_numpy()[:last + 1]
        assert got[:last + 1].tobytes() == want.tobytes()
        assert np.isnan(got[last + 1:]).all() and last + 1 < len(frame)
    with pytest.raises(SheetsimError, match="unknown Simulation column 'rol_deg'"):
        kernel_series(convertible, rows, ["rol_deg"])
    if engine == "compiled":               # the compiled code writes O blind: its shape is checked first
        loops = sheetsim.engine.loops_of(convertible)
        kernel = loops.kernel("compiled", record=tuple(record))
        PM = np.array([[convertible[n] for n in loops.input_names]])
        R, S, status = np.array([10]), np.empty((1, len(loops.model.summary))), np.zeros(1, dtype=np.int64)
        T = tuple(np.asarray(convertible.tables[t][f], dtype=float) for t, f in loops.tables)
        with pytest.raises(ValueError, match="keeps 3 columns row by row; O is missing"):
            kernel(PM, R, T, S, status)
        with pytest.raises(ValueError, match="and 3 columns"):
            kernel(PM, R, T, S, status, np.empty((1, 10, 2)))
