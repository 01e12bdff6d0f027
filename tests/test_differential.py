"""Every batch path answers what a run alone answers (docs/model.md §5.9): random variants
over the three vehicles and pairwise switch combinations, with extremes (near-rigid
contacts, speed 0, other timesteps, short runs) and the two cases issue 32 found, each run
alone with both engines and in batches on every path with both engines.  About 60 variants
here; `-m differential_ci` runs 500 (.ci/run does)."""
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from differential import check, variants


def test_every_batch_path_answers_what_the_run_alone_answers():
    report = check(variants(60, seed=32))
    assert report == [], "\n".join(report[:20])


@pytest.mark.differential_ci
def test_every_batch_path_answers_what_the_run_alone_answers_500():
    report = check(variants(500, seed=500), specialised_every=25)
    assert report == [], "\n".join(report[:20])


# friction and yaw (issue 31 part 4): each alone and both, on each template, with the
# interpolated events and the stiff tyre too, so every new column and item is on every path
FRICTION_YAW = [("convertible", {"friction_on": 1.0}), ("midsize", {"yaw_on": 1.0}),
                ("suv", {"friction_on": 1.0, "yaw_on": 1.0}),
                ("convertible", {"friction_on": 1.0, "yaw_on": 1.0, "tyre_limit": 1.0, "step_events": 1.0}),
                ("midsize", {"friction_on": 1.0, "yaw_on": 1.0, "speed_kmh": 70.0, "mu_tyre": 0.6}),
                ("suv", {"yaw_on": 1.0, "friction_on": 1.0, "ramp_side": -1.0, "I_yaw": 4000.0})]


def test_friction_and_yaw_give_the_same_bits_on_every_batch_path():
    report = check(FRICTION_YAW, specialised_every=1)
    assert report == [], "\n".join(report[:20])


def test_the_known_cases_are_what_the_definition_says():
    """The rear-exit case lands before its rear wheel leaves the ramp (not reached on every
    path); the arch case breaks down after the window (a summary, not a refusal); with 1 cm
    of arch clearance it breaks down inside the window (refused, with the column and row)."""
    cases = variants(3, seed=0)
    report = check(cases, specialised_every=1)
    assert report == [], "\n".join(report)
    from differential import alone
    rear = alone(*cases[0], "compiled")
    assert rear["refused"] == 0 and rear["rear_exit_time_s"] != rear["rear_exit_time_s"]
    assert rear["ground_contact_time_s"] == pytest.approx(0.335, abs=0.001)
    arch = alone(*cases[1], "compiled")
    assert arch["refused"] == 0 and arch["ground_contact_time_s"] == pytest.approx(1.149, abs=0.001)
    tight = alone(*cases[2], "python")
    assert tight["refused"] == 1
    assert "is not finite at t = " in tight["refused_reason"] and "while the model applies" in tight["refused_reason"]


# the model before issue 32: rear_exited went on rising after first ground contact, while the
# kernel stopped there (on model_valid alone); the differential check must see the difference
OLD_STOP = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    import dataclasses
    from sheetsim.expr import Col, walk
    from sheetsim.model.cache import model_for
    model = model_for(6, 12)                      # the mid-size's shape
    k = model.column_names().index("rear_exited")
    # If(model_valid > 0, rises, holds) -> rises, always (the old column)
    model.columns[k] = dataclasses.replace(model.columns[k], expr=model.columns[k].expr.args[1])
    assert not any(isinstance(n, Col) and n.name == "model_valid" for n in walk(model.columns[k].expr))
    from differential import check, variants
    report = check(variants(1, seed=0), specialised_every=1, engines=("python",))
    print("\\n".join(report))
    sys.exit(0 if any("rear_exit_time_s" in line for line in report) else 1)
""")


def test_the_check_catches_the_old_kernel_stop():
    tests = str(Path(__file__).parent)
    run = subprocess.run([sys.executable, "-c", OLD_STOP.format(tests=tests)], capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    assert "kernel/python: ['rear_exit_time_s: 0.342" in run.stdout
