"""Global sensitivity: Sobol' indices and Morris screening through SALib, on an analytic
function with known indices and on the model."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from SALib.sample import morris as morris_sample
from SALib.sample import sobol as sobol_sample

import sheetsim
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.studies.global_sensitivity import ISHIGAMI_INDICES, analyse, ishigami, model_evaluator
from sheetsim.studies import marginals
from sheetsim.studies.uncertain import Uncertain, columns_of, load_uncertain, transform


def _uniform(name, lo, hi):
    return Uncertain(name, "uniform", {"low": lo, "high": hi}, marginal=marginals.uniform(lo, hi))


def test_ishigami_indices_match_their_known_values():
    entries = [_uniform(n, -math.pi, math.pi) for n in ("x1", "x2", "x3")]
    got = analyse(entries, ishigami, 2048, seed=2)["y"]
    for k, name in enumerate(("x1", "x2", "x3")):
        for index in ("S1", "ST"):
            want = ISHIGAMI_INDICES[index][k]
            conf = got[name][f"{index}_conf"]
            # a fixed tolerance, not one made of the code's own interval (at N = 2048 the
            # estimates land within 0.001 here); the interval itself neither collapsed nor
            # inflated, and it covers the known value
            assert abs(got[name][index] - want) < 0.02, (name, index, got[name][index])
            assert 0.005 < conf < 0.08, (name, index, conf)
            assert abs(got[name][index] - want) <= conf, (name, index)
    # Morris ranks x2 and x1 above x3 by mu* on this function's scale
    screen = analyse(entries, ishigami, 64, method="morris", seed=2)["y"]
    assert screen["x3"]["mu_star"] < screen["x2"]["mu_star"] and screen["x2"]["sigma"] > 0


def test_a_parameter_without_effect_gets_indices_whose_intervals_include_zero(tmp_path):
    ps = sheetsim.load_params("convertible", sets={"t_end": 0.3})
    path = tmp_path / "U.toml"
    path.write_text("[uncertain]\nI_roll = { pct = 15 }\nk_t_f = { pct = 30 }\nair_density = { pct = 10 }\n")
    entries = load_uncertain(path, ps)               # air_density acts only with aero_on = 1 (off here)
    got = analyse(entries, model_evaluator(ps, ("roll_at_exit_deg",), workers=1), 32, seed=1)["roll_at_exit_deg"]
    air = got["air_density"]
    assert abs(air["S1"]) <= air["S1_conf"] + 1e-12 and abs(air["ST"]) <= air["ST_conf"] + 1e-12
    assert air["ST"] == 0.0                          # exactly: the output never changes with it
    assert got["I_roll"]["ST"] - got["I_roll"]["ST_conf"] > 0.05


def _single_runs(ps, entries, u):
    """roll_at_exit_deg of each unit-cube row, mapped through the entries, one simulate each."""
    values = transform(entries, u)
    return np.array([sheetsim.summarize(sheetsim.simulate(ps.with_values(**{n: float(values[n][i]) for n in values})))
                     ["roll_at_exit_deg"] for i in range(len(u))])


def test_sensitivity_command_json_values(tmp_path, capsys):
    path = tmp_path / "U.toml"
    path.write_text("[uncertain]\nI_roll = { pct = 15 }\nk_t_f = { pct = 30 }\n")
    base = ["sensitivity", "--uncertain", str(path), "--set", "t_end=0.3", "--output", "roll_at_exit_deg",
            "--workers", "1", "--json"]
    assert main(base + ["--method", "sobol", "--samples", "8"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got) == {"roll_at_exit_deg"} and set(got["roll_at_exit_deg"]) == {"I_roll", "k_t_f"}
    assert set(got["roll_at_exit_deg"]["I_roll"]) == {"S1", "S1_conf", "ST", "ST_conf"}
    # the values: Saltelli's and Jansen's estimators by hand on single runs of SALib's sample
    ps = sheetsim.load_params("convertible", sets={"t_end": 0.3})
    entries = load_uncertain(path, ps)
    names = columns_of(entries)
    problem = {"num_vars": 2, "names": names, "bounds": [[0.0, 1.0]] * 2}
    y = _single_runs(ps, entries, sobol_sample.sample(problem, 8, calc_second_order=False, scramble=True, seed=0))
    y = (y - y.mean()) / y.std()                   # centred and scaled first, as SALib does
    A, B = y[0::4], y[3::4]
    var = np.var(np.r_[A, B])
    for j, name in enumerate(names):
        AB = y[1 + j::4]
        assert got["roll_at_exit_deg"][name]["S1"] == pytest.approx(np.mean(B * (AB - A)) / var, rel=1e-6)
        assert got["roll_at_exit_deg"][name]["ST"] == pytest.approx(0.5 * np.mean((A - AB) ** 2) / var, rel=1e-6)
        assert 0 < got["roll_at_exit_deg"][name]["ST_conf"] < 1
    # --scheduler: the same samples run on a Dask cluster (local, threads) give the same indices,
    # and the same bootstrap intervals (with seed 0 they came from numpy's global RNG, other each run)
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None, host="127.0.0.1",
                      protocol="tcp") as cluster:
        remote = [a for a in base if a not in ("--workers", "1")] + ["--scheduler", cluster.scheduler_address]
        assert main(remote + ["--method", "sobol", "--samples", "8"]) == 0
    assert json.loads(capsys.readouterr().out) == got
    assert main(base + ["--method", "morris", "--samples", "4"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got["roll_at_exit_deg"]["k_t_f"]) == {"mu_star", "mu_star_conf", "sigma"}
    # mu* by hand: the mean |elementary effect| along each trajectory (4 trajectories, 3 points each)
    u = np.clip(morris_sample.sample(problem, 4, num_levels=4, seed=0), 1e-9, 1 - 1e-9)
    y = _single_runs(ps, entries, u)
    effects = {n: [] for n in names}
    for k in range(4):
        for step in range(2):
            a, b = 3 * k + step, 3 * k + step + 1
            (j,) = np.flatnonzero(u[b] != u[a])
            effects[names[j]].append((y[b] - y[a]) / (u[b, j] - u[a, j]))
    for name in names:       # (SALib divides by the nominal step, 2/3: the clip moved the ends by 1e-9)
        assert got["roll_at_exit_deg"][name]["mu_star"] == pytest.approx(np.mean(np.abs(effects[name])), rel=1e-7)
        assert got["roll_at_exit_deg"][name]["sigma"] == pytest.approx(np.std(effects[name], ddof=1), rel=1e-7)
    assert main(base + ["--method", "sobol", "--samples", "12"]) == 2
    assert "need a power of 2" in capsys.readouterr().err
    assert main(["sensitivity", "--method", "sobol"]) == 2
    assert "needs --uncertain" in capsys.readouterr().err
    assert main(base[:-1] + ["--method", "sobol", "--output", "rol_at_exit"]) == 2
    assert "unknown output 'rol_at_exit'" in capsys.readouterr().err


def test_a_missing_event_is_an_error_not_a_dropped_sample():
    entries = [_uniform("a", 0, 1), _uniform("b", 0, 1)]
    with pytest.raises(SheetsimError, match="y: 1 of 8 runs have no value"):
        analyse(entries, lambda rows: {"y": [math.nan] + [r["a"] for r in rows[1:]]}, 2, seed=0)


@pytest.mark.parametrize("method", ["sobol", "morris"])
def test_outputs_analysed_in_two_processes_give_the_same_indices(method):
    """Each output's bootstrap has its own seeded generator: analysing two outputs at a
    time (Sobol': in threads; Morris: an output a process), or one output in SALib's
    parallel mode, changes nothing, to the last digit."""
    entries = [_uniform(n, -math.pi, math.pi) for n in ("x1", "x2", "x3")]

    def two(rows):
        y = ishigami(rows)["y"]
        return {"y": y, "y2": y * y, "y3": np.abs(y)}

    one = analyse(entries, two, 256, method=method, seed=4, workers=1)
    both = analyse(entries, two, 256, method=method, seed=4, workers=2)
    assert one == both and set(one) == {"y", "y2", "y3"}
    assert one["y"] != one["y2"]
    alone = analyse(entries, lambda rows: {"y": two(rows)["y"]}, 256, method=method, seed=4, workers=2)
    assert alone["y"] == one["y"]


@pytest.mark.parametrize("groups", [None, ["a", "b", "b", "c", "a"]], ids=["factors", "groups"])
def test_the_saltelli_design_is_salibs_to_the_bit(groups):
    from SALib.sample import sobol as sobol_sample

    from sheetsim.studies.global_sensitivity import saltelli

    problem = {"num_vars": 5, "names": list("vwxyz"), "bounds": [[0.0, 1.0]] * 5}
    if groups:
        problem["groups"] = groups
    for n, seed in ((2, 0), (64, 1), (1024, 7)):
        ours = saltelli(groups, 5, n, seed)
        theirs = sobol_sample.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
        assert ours.shape == theirs.shape == (n * ((3 if groups else 5) + 2), 5)
        assert np.array_equal(ours, theirs), (n, seed)
