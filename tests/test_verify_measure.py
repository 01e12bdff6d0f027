"""The agreement measure cannot miss: a NaN or an infinity on either side is a difference,
never a pass (``nan > tol`` is False, so a filter on ``worst > tol`` would let it through)."""
import math

import pandas as pd

from sheetsim.workbook.verify import RTOL, agrees, compare_frames, compare_summary


def _sheet(frame: pd.DataFrame, column: str, values) -> list[list]:
    rows = [list(frame.columns), ["-"] * len(frame.columns)]
    for i in range(len(frame)):
        rows.append([float(values[i]) if c == column else float(frame[c].iloc[i]) for c in frame.columns])
    return rows


def test_equal_values_agree_and_a_small_difference_is_measured():
    frame = pd.DataFrame({"t": [0.0, 0.001, 0.002], "x": [1.0, 2.0, 3.0]})
    assert agrees(compare_frames(_sheet(frame, "x", [1.0, 2.0, 3.0]), frame))
    diffs = compare_frames(_sheet(frame, "x", [1.0, 2.0, 3.0 * (1 + 1e-6)]), frame)
    assert not agrees(diffs) and abs(diffs[1].worst - 1e-6) < 1e-12


def test_a_nan_or_infinity_on_either_side_never_agrees():
    frame = pd.DataFrame({"t": [0.0, 0.001, 0.002], "x": [1.0, 2.0, 3.0]})
    for bad in (math.nan, math.inf, -math.inf):
        sheet = compare_frames(_sheet(frame, "x", [1.0, bad, 3.0]), frame)
        assert not agrees(sheet) and sheet[1].worst == math.inf and sheet[1].row == 1 and sheet[1].problem
        evaluator = frame.copy()
        evaluator.loc[1, "x"] = bad
        mine = compare_frames(_sheet(frame, "x", [1.0, 2.0, 3.0]), evaluator)
        assert not agrees(mine) and not any(d.worst <= RTOL for d in mine if d.name == "x")
    assert not agrees(compare_summary([["roll_at_contact_deg", math.nan]], {"roll_at_contact_deg": 193.85}))


def test_not_reached_in_words_is_the_evaluators_none():
    """The Summary sheet says "not reached" where the evaluator has None: they agree; a
    number against None, or "not reached" against a number, never does."""
    assert agrees(compare_summary([["rest_time_s", "not reached"]], {"rest_time_s": None}))
    assert not agrees(compare_summary([["rest_time_s", 1.25]], {"rest_time_s": None}))
    assert not agrees(compare_summary([["rest_time_s", "not reached"]], {"rest_time_s": 1.25}))
    assert not agrees(compare_summary([["rest_time_s", "not rechead"]], {"rest_time_s": None}))
