"""The model as data: build-time checks, column metadata, and the two evaluator engines."""
from __future__ import annotations

import numpy as np
import pytest

import sheetsim
from sheetsim.model import model_of
from sheetsim.expr import Col, ExprError, Param
from sheetsim.model import STEPS
from sheetsim.model.columns import ModelBuilder
from sheetsim.params import PARAMS


def test_same_row_cycle_is_an_error_naming_the_cycle():
    m = ModelBuilder()
    m.col("a", Col("c") + 1, "-", "")
    m.col("b", Col("a") * 2, "-", "")
    m.col("c", Col("b") - Param("dt"), "-", "")
    with pytest.raises(ExprError, match=r"same-row cycle: a -> c -> b -> a"):
        m.build()


def test_previous_row_reference_needs_a_first_row_value():
    m = ModelBuilder()
    m.col("x", Col("x", 1) + 1, "-", "")
    with pytest.raises(ExprError, match="x reads the previous row"):
        m.build()


def test_previous_row_references_do_not_constrain_order():
    m = ModelBuilder()
    m.state("x", 0, Col("v", 1), "m", "")
    m.state("v", 1, Col("v", 1) - Col("x"), "m/s", "")
    model = m.build()
    assert [model.columns[i].name for i in model.order] == ["x", "v"]


def test_unknown_column_reference_is_an_error():
    m = ModelBuilder()
    m.col("a", Col("nope") + 1, "-", "")
    with pytest.raises(ExprError, match="unknown column"):
        m.build()


def test_every_column_has_unit_description_and_a_paper_step(convertible):
    model = model_of(convertible)
    names = model.column_names()
    assert len(names) == len(set(names))
    assert names[0] == "t"
    for c in model.columns:
        assert c.unit and c.description and c.step in STEPS
    steps = [c.step for c in model.columns]
    assert steps == sorted(steps)              # the groups run left to right, steps 1..7
    assert set(steps) == set(STEPS)


def test_model_uses_only_declared_parameters(convertible):
    model = model_of(convertible)
    known = {p.name for p in PARAMS} | {d.name for d in model.derived}
    assert model.params_used() <= known


def test_python_and_compiled_engines_are_bit_identical(convertible):
    a = sheetsim.simulate(convertible, engine="python")
    b = sheetsim.simulate(convertible, engine="compiled")
    assert np.array_equal(a.to_numpy(), b.to_numpy())


def test_simulate_accepts_overrides_dict_and_template_names():
    a = sheetsim.simulate({"speed_kmh": 70.0}, vehicle="suv")
    b = sheetsim.simulate(sheetsim.load_params("suv", sets={"speed_kmh": 70.0}))
    assert np.array_equal(a.to_numpy(), b.to_numpy())
    assert a.vx.iloc[0] == pytest.approx(70 / 3.6)


def test_rear_point_table_size_sets_the_columns(convertible):
    ps = convertible.copy()
    ps.tables["rear_points"] = {"x": [-2.3, -2.3], "y": [0.8, -0.8], "z": [0.4, 0.4]}
    df = sheetsim.simulate(ps.validate(), engine="python")     # a new structure: skip the compile
    assert "rear_z_2" in df.columns and "rear_z_3" not in df.columns


# -- where the paper's model stops ------------------------------------------------------

def test_model_valid_up_to_and_including_the_contact_row_then_zero(convertible):
    """slide_on off (the paper configuration): nothing holds the body up after first ground
    contact, so every later row is beyond the model; the contact row itself is valid."""
    df = sheetsim.simulate(convertible)
    s = sheetsim.summarize(df)
    contact = int(np.flatnonzero(df.ground_contact.to_numpy() == 1)[0])
    valid = df.model_valid.to_numpy()
    assert contact + 1 < len(df)
    assert (valid[:contact + 1] == 1).all() and (valid[contact + 1:] == 0).all()
    assert df.t.iloc[contact] == s["ground_contact_time_s"] == s["model_valid_until_s"]
    assert df.roll_deg.iloc[contact] == s["roll_at_contact_deg"]        # the headline is read in a valid row
    assert df.rear_min_z[valid == 0].min() < -0.5                         # what it hides: the body in the floor


def test_model_valid_throughout_with_the_sliding_phase_on(convertible):
    df = sheetsim.simulate(convertible.with_values(slide_on=1.0))
    s = sheetsim.summarize(df)
    # the first contact is the one without the sliding phase (it begins there), to the row;
    # its angles to round-off: with an extension on, the force sums add left and right first
    # (mirror-exact, docs/model.md §10), which rounds in the last bits otherwise
    plain = sheetsim.summarize(sheetsim.simulate(convertible))
    assert s["ground_contact_time_s"] == plain["ground_contact_time_s"] is not None
    for key in ("roll_at_contact_deg", "pitch_at_contact_deg"):
        assert s[key] == pytest.approx(plain[key], rel=1e-12, abs=1e-12), key
    assert (df.model_valid == 1).all()
    assert s["model_valid_until_s"] == df.t.iloc[-1]


def test_model_valid_throughout_a_run_that_never_touches_the_ground(convertible):
    df = sheetsim.simulate(convertible.with_values(t_end=0.5))
    s = sheetsim.summarize(df)
    assert s["ground_contact_time_s"] is None
    assert (df.model_valid == 1).all()
    assert s["model_valid_until_s"] == df.t.iloc[-1] == 0.5


def test_the_model_travels_with_a_frame_uncopied(convertible):
    """pandas deep-copies DataFrame.attrs on every column access; the model is shared, not
    copied (a copy of the expression trees took ~80 ms a column and broke loop caching)."""
    import copy

    frame = sheetsim.simulate(convertible)
    model = frame.attrs["model"]
    assert frame["roll_deg"].attrs["model"] is model and frame[["t", "x"]].attrs["model"] is model
    assert copy.deepcopy(model) is model
