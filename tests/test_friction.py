"""Tyre friction (friction_on, docs/model.md §10): a regularised Coulomb law whose answer
converges as dt falls and hardly depends on its regularisation, unlike the one-step grip
law it replaced (issue 31)."""
from __future__ import annotations

import pytest

import sheetsim
from sheetsim.errors import ParamError
from sheetsim.params import load_params

VEHICLES = ("convertible", "midsize", "suv")


def _roll_at_contact(vehicle, **values):
    ps = load_params(vehicle).with_values(friction_on=1.0, tyre_limit="stiff", t_end=2.5, **values)
    return sheetsim.summarize(sheetsim.simulate(ps))["roll_at_contact_deg"]


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_roll_at_contact_converges_in_dt_with_friction(vehicle):
    coarse, fine = _roll_at_contact(vehicle, dt=0.001), _roll_at_contact(vehicle, dt=0.000125)
    assert coarse is not None and fine is not None
    assert abs(coarse - fine) <= 3.0


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_halving_the_regularisation_moves_roll_at_contact_by_under_a_degree(vehicle):
    base = load_params(vehicle)["tyre_v_eps"]
    wide = _roll_at_contact(vehicle, dt=0.00025, tyre_v_eps=base)
    narrow = _roll_at_contact(vehicle, dt=0.00025, tyre_v_eps=base / 2)
    assert abs(wide - narrow) <= 1.0


def test_the_grip_law_is_refused_naming_its_successor(convertible):
    for name in ("grip_on", "mu_grip"):
        with pytest.raises(ParamError, match=f"'{name}' no longer exists.*(friction_on|mu_tyre)"):
            convertible.with_values(**{name: 1.0})


def test_a_timestep_too_coarse_for_the_friction_slope_is_refused_naming_it(convertible):
    with pytest.raises(ParamError, match=r"mu_tyre\*mass\*g/tyre_v_eps.*needs dt < 0\.000566"):
        convertible.with_values(friction_on=1.0, tyre_v_eps=0.02)
    convertible.with_values(friction_on=0.0, tyre_v_eps=0.02)       # off, it does not matter
    convertible.with_values(friction_on=1.0, tyre_v_eps=0.02, dt=0.0005)
