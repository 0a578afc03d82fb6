"""Careless inputs from Python: a seed that is not a whole number, a sweep file with text
after its JSON value or cut short, a driver that calls back into its own Simulation."""

import json

import numpy as np
import pytest

import paddysim


@pytest.mark.parametrize("seed", [1.5, 2.0, np.float64(3.0), "1"])
def test_a_seed_that_is_no_integer_is_refused_naming_seed(seed):
    """Caught: ``seed=1.5`` ran seed 1 (``int()`` truncated it)."""
    with pytest.raises(TypeError, match="seed"):
        paddysim.run("paper-row-0.7", seed=seed, log=False)
    with pytest.raises(TypeError, match="seed"):
        paddysim.Simulation("paper-row-0.7", seed=seed)


def test_a_numpy_integer_seed_is_taken():
    sim = paddysim.Simulation("paper-row-0.7", seed=np.uint64(2**64 - 1))
    assert sim.seed == 2**64 - 1


def test_a_driver_calling_into_its_own_simulation_gets_a_clear_error():
    """Caught: PyO3's bare "Already borrowed" came out of ``step``."""
    sim = None

    def nosy(ev):
        sim.state  # noqa: B018 (the call back into the Simulation is the point)
        return {"steer_target_rad": 0.0}

    sim = paddysim.Simulation("paper-row-0.7", seed=1, driver=nosy)
    with pytest.raises(RuntimeError, match="a driver callback cannot call into its own Simulation"):
        sim.step(1000)
    # Between steps the state reads as ever.
    assert sim.state["t_s"] == sim.time_s


SWEEP = {
    "base": "paper-row-0.7",
    "set": {"run.duration_s": 2.0},
    "axes": [{"path": "controller.guidance.kp", "values": [0.5]}],
    "seeds": 1,
}


@pytest.mark.parametrize(
    "tail, line",
    [("\n{}\n", 2), ("\ngarbage\n", 2), ("\n\n<<<<<<< HEAD\n", 3)],
    ids=["second-object", "garbage", "conflict-marker"],
)
def test_text_after_a_sweep_files_value_is_refused_naming_file_and_line(cli, tmp_path, tail, line):
    """Caught: what followed the closing brace was ignored."""
    f = tmp_path / "s.json"
    f.write_text(json.dumps(SWEEP) + tail)
    with pytest.raises(paddysim.SweepError) as e:
        paddysim.sweep(f, progress=False)
    assert str(f) in str(e.value) and f"text after the JSON value at line {line} " in str(e.value)
    p = cli("sweep", f, "--out", tmp_path / "out", "--no-figures", check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == f"error: {e.value}"


def test_a_sweep_file_cut_short_says_it_ends_early(tmp_path):
    """Caught: a file cut short was reported at the path "?"."""
    f = tmp_path / "s.json"
    f.write_text(json.dumps(SWEEP, indent=1)[:40])
    with pytest.raises(paddysim.SweepError) as e:
        paddysim.sweep(f, progress=False)
    assert "the file ends early, at line " in str(e.value)
    assert "?" not in str(e.value)
