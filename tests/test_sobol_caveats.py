"""Sobol' indices that cannot be trusted get one warning naming the sample count to use;
a well-resolved study gets none (issue 33 part C, item 8)."""
from __future__ import annotations

import numpy as np
import pytest
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample
from SALib.test_functions import Ishigami

from sheetsim.cli import main
from sheetsim.studies.sobol_caveats import WIDTH, samples_needed, sobol_caveat, sobol_problems


def _ishigami(samples: int, seed: int = 0) -> dict:
    """SALib's own analysis of its Ishigami test function, as {output: {factor: indices}}."""
    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-np.pi, np.pi]] * 3}
    x = sobol_sample.sample(problem, samples, calc_second_order=False, seed=seed)
    s = sobol_analyze.analyze(problem, Ishigami.evaluate(x), calc_second_order=False,
                              seed=np.random.default_rng(seed))
    return {"y": {n: {k: float(s[k][i]) for k in ("S1", "S1_conf", "ST", "ST_conf")}
                  for i, n in enumerate(problem["names"])}}


def test_ishigami_at_1024_is_resolved_and_at_64_is_not():
    assert sobol_caveat(_ishigami(1024), 1024) is None
    text = sobol_caveat(_ishigami(64), 64)
    assert text.startswith("Sobol indices not resolved at 64 samples (")
    assert text.endswith(f"): use --samples {samples_needed(_ishigami(64), 64)} or more")
    assert text.count("\n") == 0


def _one(s1, c1, st, ct):
    return {"roll_at_contact_deg": {"I_roll": {"S1": s1, "S1_conf": c1, "ST": st, "ST_conf": ct},
                                    "mass": {"S1": 0.5, "S1_conf": 0.01, "ST": 0.55, "ST_conf": 0.01}}}


@pytest.mark.parametrize("case, words", [
    ((0.30, 0.02, 0.15, 0.02), "roll_at_contact_deg: I_roll S1 0.300 > ST 0.150 beyond their intervals"),
    ((-0.10, 0.03, 0.05, 0.02), "roll_at_contact_deg: I_roll S1 -0.100 < 0 beyond its interval"),
    ((0.20, 0.15, 0.30, 0.02), "roll_at_contact_deg: I_roll S1 interval +-0.150, wider than +-0.1"),
])
def test_each_kind_of_problem_is_named(case, words):
    assert sobol_problems(_one(*case)) == [words]
    assert words in sobol_caveat(_one(*case), 256)


def test_within_their_intervals_is_no_problem():
    # S1 above ST, and S1 below 0, but each within the intervals: noise the intervals show
    assert sobol_caveat(_one(0.20, 0.05, 0.17, 0.04), 256) is None
    assert sobol_caveat(_one(-0.02, 0.05, 0.01, 0.02), 256) is None
    assert sobol_caveat(_one(0.2, WIDTH, 0.3, WIDTH), 256) is None          # at the width: resolved


def test_the_count_named_is_a_power_of_two_that_narrows_the_widest_interval():
    assert samples_needed(_one(0.3, 0.4, 0.4, 0.02), 64) == 2048             # 64 x (0.4 / 0.08)^2 = 1600
    assert samples_needed(_one(0.3, 0.02, 0.15, 0.02), 64) == 256            # at least 4 x N
    many = {"y": {f"p{k}": {"S1": 0.1, "S1_conf": 0.2 + k / 100, "ST": 0.2, "ST_conf": 0.01} for k in range(6)}}
    text = sobol_caveat(many, 128)
    assert "y: p5 S1 interval +-0.250" in text and "; and 3 more): use --samples" in text
    brief = sobol_caveat(many, 128, detail=False)          # a figure's note: no code names
    assert brief == f"Sobol indices not resolved at 128 samples (6 problems: the command's warning names them): " \
                    f"use --samples {samples_needed(many, 128)} or more"


@pytest.fixture(scope="module")
def readme_inputs(tmp_path_factory):
    """The README's uncertain inputs (uq --init over the convertible)."""
    u = tmp_path_factory.mktemp("sobol") / "U.toml"
    assert main(["uq", "--init", "-o", str(u)]) == 0
    return u


def test_the_readmes_study_warns_once_naming_the_count(readme_inputs, capsys, tmp_path):
    plot = tmp_path / "sobol.png"
    assert main(["sensitivity", "--method", "sobol", "--uncertain", str(readme_inputs), "--samples", "64",
                 "--workers", "1", "--plot", str(plot)]) == 0
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1, err
    assert "Sobol indices not resolved at 64 samples (" in warnings[0]
    assert warnings[0].endswith("): use --samples 512 or more")
    assert plot.exists()


def test_the_readmes_study_resolved_gets_no_warning(readme_inputs, capsys):
    """At 512 samples (17 s on 2 processes; the widest interval +-0.058, +-0.038 at 1024):
    as well resolved as the acceptance's 8192 samples for the warning, at a suite's cost."""
    assert main(["sensitivity", "--method", "sobol", "--uncertain", str(readme_inputs), "--samples", "512",
                 "--workers", "2", "--json"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_the_figure_of_an_unresolved_study_says_so():
    import matplotlib.pyplot as plt

    from sheetsim.report.plots_uq import plot_indices

    unresolved = _one(0.30, 0.02, 0.15, 0.02)
    fig = plot_indices(unresolved, "sobol", sobol_caveat(unresolved, 64, detail=False))
    note = " ".join(fig._supxlabel.get_text().split())               # wrapped to the figure's width
    assert note.startswith("Not to be trusted: Sobol indices not resolved at 64 samples")
    assert note.endswith("use --samples 256 or more")
    assert "I_roll" not in note                                      # the note in words, the CLI names them
    plt.close(fig)
    fig = plot_indices(_one(0.2, 0.05, 0.3, 0.05), "sobol")
    assert fig._supxlabel is None
    plt.close(fig)
