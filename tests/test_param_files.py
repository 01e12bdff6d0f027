"""Parameter files: partial files on a named base, complete files, and their errors."""
from __future__ import annotations

import json

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.errors import ParamError
from sheetsim.params import load_params
from sheetsim.params.files import load_toml_params


def _write(tmp_path, text, name="mine.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _json(args, capsys):
    """A run's summary as JSON, less what a file's run says of its template (a --set run says none)."""
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    out.pop("differs_from_template", None)
    return out


def test_partial_file_equals_sets_on_the_template_bit_for_bit(tmp_path, capsys):
    path = _write(tmp_path, 'vehicle = "midsize"\nramp = "adac"\n\n[params]\nmass = 1412\n'
                            'I_pitch = { value = 2600.0, source = "our tilt-table test 2026-03" }\n')
    ps = load_toml_params(path)
    want = load_params("midsize", sets={"mass": 1412, "I_pitch": 2600.0})
    assert ps.values == want.values and ps.tables == want.tables
    a, b = sheetsim.simulate(ps), sheetsim.simulate(want)
    assert np.array_equal(a.to_numpy(), b.to_numpy())
    assert ps.notes["I_pitch"] == "our tilt-table test 2026-03"
    assert ps.notes["mass"].startswith(f"from {path}:5")
    assert ps.notes["k_s_f"] == want.notes["k_s_f"]          # the rest keeps the template's sources
    got = _json(["run", "--json", "--params", str(path)], capsys)
    assert got == _json(["run", "--json", "--vehicle", "midsize", "--set", "mass=1412", "--set", "I_pitch=2600"],
                        capsys)


def test_values_at_the_top_level_and_the_default_ramp(tmp_path):
    path = _write(tmp_path, 'vehicle = "suv"\nspeed_kmh = 75\n')
    ps = load_toml_params(path)
    assert ps.values == load_params("suv", "adac", {"speed_kmh": 75}).values
    assert (ps.vehicle, ps.ramp) == ("suv", "adac")


def test_a_partial_table_replaces_only_that_table(tmp_path):
    path = _write(tmp_path, 'vehicle = "convertible"\n\n[tables.ramp_profile]\n'
                            'distance = [0.0, 3.0, 6.5]\nheight = [0.0, 0.4, 1.25]\nsource = "our own ramp"\n')
    ps = load_toml_params(path)
    base = load_params("convertible")
    assert ps.tables["ramp_profile"] == {"distance": [0.0, 3.0, 6.5], "height": [0.0, 0.4, 1.25]}
    for name in ("rear_points", "body_points", "aero"):
        assert ps.tables[name] == base.tables[name]
    assert ps.values == base.values
    frame = sheetsim.simulate(ps)
    # a 3-row ramp runs the same model as the 4-row one: the lip moved to 6.5 m
    assert frame.attrs["model"] is sheetsim.simulate(base).attrs["model"]
    exit_row = frame[frame.exited == 1].iloc[0]
    assert exit_row.ramp_front_x > 6.5 and frame.iloc[exit_row.name - 1].ramp_front_x <= 6.5


def test_a_misspelt_name_names_file_and_line(tmp_path, capsys):
    path = _write(tmp_path, 'vehicle = "midsize"\n\n[params]\nmass = 1412\nI_ptich = 2600\n')
    with pytest.raises(ParamError, match=rf"unknown parameter 'I_ptich'; did you mean I_pitch\? \({path}:5\)"):
        load_toml_params(path)
    assert main(["run", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sheetsim: error: unknown parameter 'I_ptich'") and f"{path}:5" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("text, expected", [
    ('vehicle = "midsize"\nmas = 1412\n', r"unknown parameter 'mas'; did you mean mass\? \(.*mine.toml:2\)"),
    ('vehicle = "midsize"\n[params]\nmass = "heavy"\n', r"mass = 'heavy' \(.*mine.toml:3\): expected a number"),
    ('vehicle = "midsize"\n[params]\nmass = { source = "x" }\n', r"mass \(.*mine.toml:3\): expected a number or"),
    ('vehicle = "midsize"\n[tables.ramp_profile]\ndistance = [0.0, 6.0]\n',
     r"table ramp_profile \(.*mine.toml:2\): missing height"),
    ('vehicle = "midsize"\n[tables.ramp_profile]\ndistance = [0.0, 6.0]\nheight = [0, 1]\nheigth = [0, 1]\n',
     r"unknown field of table ramp_profile 'heigth'; did you mean height\? \(.*mine.toml:2\)"),
    ('vehicle = "minivan"\nmass = 1412\n', r"its base \(minivan on adac\) is not bundled .* missing speed_kmh"),
    ('mass = 1412\n', r"it names no base, so it must give every parameter; missing speed_kmh, .* vehicle = \"midsize\""),
    ('vehicle = 3\n', r"vehicle \(.*mine.toml:1\): expected a template name in quotes"),
    ('vehicle = "midsize"\n[params]\nk_s_f = -5\n', r"k_s_f = -5 \(.*mine.toml:3\): expected a number greater than 0"),
])
def test_bad_files_are_one_line_errors(tmp_path, capsys, text, expected):
    path = _write(tmp_path, text)
    with pytest.raises(ParamError, match=expected):
        load_toml_params(path)
    assert main(["run", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_the_command_line_base_replaces_the_files(tmp_path, capsys):
    """A tuned file's values carried onto another vehicle, as the paper predicted."""
    path = _write(tmp_path, 'vehicle = "convertible"\n[params]\nc_t_f = 9000\nk_t_f = 1.5e6\n')
    got = _json(["run", "--json", "--params", str(path), "--vehicle", "suv"], capsys)
    want = _json(["run", "--json", "--vehicle", "suv", "--set", "c_t_f=9000", "--set", "k_t_f=1.5e6"], capsys)
    assert got == want
    assert main(["run", "--params", str(path), "--vehicle", "minivan"]) == 2
    assert "unknown vehicle 'minivan'" in capsys.readouterr().err


def test_a_complete_file_still_works_on_its_own(tmp_path, capsys):
    assert main(["params", "--vehicle", "suv", "--toml"]) == 0
    text = capsys.readouterr().out.replace('vehicle = "suv"', 'vehicle = "my_suv"')
    path = _write(tmp_path, text)
    ps = load_toml_params(path)
    assert ps.vehicle == "my_suv" and ps.values == load_params("suv").values


def test_load_params_reads_a_parameter_file_given_as_a_path(tmp_path, monkeypatch):
    """``load_params`` takes a file as the command line's --params does: a Path or a name
    ending in .toml, its sets applied on top; a missing file is named."""
    path = _write(tmp_path, 'vehicle = "midsize"\nramp = "adac"\nmass = { value = 1400 }\n')
    want = load_toml_params(path)
    assert load_params(path).values == want.values and want["mass"] == 1400.0
    monkeypatch.chdir(tmp_path)
    assert load_params(path.name).values == want.values
    assert load_params(path, sets={"speed_kmh": 75}).values == want.with_values(speed_kmh=75).values
    assert load_params("midsize").values == load_params("midsize", "adac").values == load_params(
        "midsize", ramp=None).values
    with pytest.raises(ParamError, match="nosuch.toml: no such file"):
        load_params("nosuch.toml")
