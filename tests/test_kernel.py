"""The batch kernel: every variant's summary in one compiled call equals its single run,
bit for bit, including runs it ends early once the summary is settled."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.engine.batch import _row
from sheetsim.errors import SheetsimError
from sheetsim.engine import as_summary, kernel_summaries


def _single(ps, rows):
    return pd.DataFrame([_row(sheetsim.summarize(sheetsim.simulate(ps.with_values(**r)))) for r in rows])


def _variants(ps, n, seed):
    rng = np.random.default_rng(seed)
    return [{"speed_kmh": float(rng.uniform(60, 95)), "I_pitch": float(ps["I_pitch"] * rng.uniform(0.8, 1.2)),
             "k_t_f": float(ps["k_t_f"] * rng.uniform(0.5, 1.5)), "c_t_f": float(ps["c_t_f"] * rng.uniform(0.5, 1.5))}
            for _ in range(n)]


@pytest.mark.parametrize("vehicle, sets", [("convertible", {}), ("midsize", {}), ("suv", {}),
                                           ("convertible", {"slide_on": 1, "t_end": 3.0}),
                                           ("convertible", {"t_end": 0.5}),
                                           ("suv", {"aero_on": 1, "grip_on": 1, "arch_on": 1})])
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
    b = kernel_summaries(convertible, rows, engine="numba")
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
    # an enormous initial roll rate: the values overflow within a few rows
    table = kernel_summaries(convertible, [{"initial_roll_rate": 1e306}, {}], on_invalid="refuse")
    assert table["refused"].tolist() == [1, 0]
    assert "the run broke down (a non-finite value at row" in table.loc[0, "refused_reason"]
