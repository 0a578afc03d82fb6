"""Scenarios: the built-ins, a scenario as a dict, validation with the CLI's messages."""

import copy
import json

import pytest

import paddysim


def test_the_builtins_are_the_clis(cli):
    listed = [line.split()[0] for line in cli("scenarios").stdout.splitlines() if line.strip()]
    assert paddysim.scenarios() == listed
    assert "paper-row-0.7" in listed


def test_a_scenario_is_the_clis_in_full(cli):
    for name in paddysim.scenarios():
        shown = json.loads(cli("scenarios", "show", name).stdout)
        assert paddysim.scenario(name) == shown, name


def test_validate_returns_the_scenario_in_full():
    s = paddysim.scenario("paper-row-0.7")
    assert paddysim.validate(s) == s
    filled = paddysim.validate({"name": "tiny", "run": {"speed_mps": 0.5}})
    assert filled["run"]["speed_mps"] == 0.5
    assert filled["controller"] == paddysim.validate({})["controller"]


@pytest.mark.parametrize(
    "edit, path, value",
    [
        (lambda s: s["terrain"]["ditches"][0].update(depth_m=-0.2), "terrain.ditches[0].depth_m", "-0.2"),
        (lambda s: s["run"].update(speed_mps=-1), "run.speed_mps", "-1"),
        (lambda s: s["controller"]["guidance"].update(kp=-1.0), None, None),
        (lambda s: s["run"].update(sped_mps=1.0), "run.sped_mps", None),
    ],
    ids=["ditch-depth", "speed", "gain", "unknown-field"],
)
def test_errors_name_the_field_and_value_with_the_clis_message(cli, tmp_path, edit, path, value):
    s = paddysim.scenario("paddy-field")
    edit(s)
    with pytest.raises(paddysim.ScenarioError) as e:
        paddysim.validate(s)
    err = e.value
    assert isinstance(err, ValueError) and isinstance(err, paddysim.PaddysimError)
    if path is not None:
        assert (err.path, err.value) == (path, value)
    assert err.reason and str(err).endswith(err.reason)
    # The CLI says the same of the same scenario in a file, after the file's name.
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(s))
    p = cli("run", f, "--out", tmp_path / "out", "--no-figures", check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == f"error: scenario {f}: {err}"
    # And run() of that file, or of the dict, raises it too.
    with pytest.raises(paddysim.ScenarioError) as from_file:
        paddysim.run(f)
    assert str(from_file.value) == f"{f}: {err}"
    with pytest.raises(paddysim.ScenarioError) as from_dict:
        paddysim.run(s, log=False)
    assert str(from_dict.value) == str(err)


def test_a_gain_out_of_range_names_the_controllers_field():
    s = paddysim.scenario("paper-row-0.7")
    s["controller"]["guidance"]["kp"] = -1.0
    with pytest.raises(paddysim.ScenarioError, match=r"guidance\.kp = -1"):
        paddysim.validate(s)


def test_an_unknown_name_lists_the_builtins_as_the_cli_does(cli, tmp_path):
    with pytest.raises(paddysim.ScenarioError) as e:
        paddysim.run("paper-row-07")
    assert "built-ins: paper-row-0.3" in str(e.value)
    p = cli("run", "paper-row-07", "--out", tmp_path, check=False)
    assert p.stderr.strip() == f"error: {e.value}"
    with pytest.raises(paddysim.ScenarioError):
        paddysim.scenario("paper-row-07")


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError):
        paddysim.validate(["not", "a", "dict"])
    with pytest.raises(TypeError):
        paddysim.run(42)
    with pytest.raises(ValueError):
        paddysim.run("paper-row-0.7", seed=-1)
    with pytest.raises(TypeError):
        paddysim.validate({"run": {"speed_mps": object()}})


def test_the_scenario_dict_is_a_copy():
    a = paddysim.scenario("paper-row-0.7")
    b = copy.deepcopy(a)
    a["run"]["speed_mps"] = 0.1
    assert paddysim.scenario("paper-row-0.7") == b
