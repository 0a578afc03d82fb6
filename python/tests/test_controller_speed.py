"""The ground-speed law from Python (issue 30): `Controller.speed()` is `None` with the law
off, and with it on, over a recorded pass, the law's state at each tick: the share of the
set speed it commands within `[min_fraction, 1]`, its demand and its phase."""

import pathlib

import pytest

LOG = pathlib.Path(__file__).resolve().parents[2] / "examples" / "logs" / "straight-row.log"


def drive(ctl, until_s=30.0):
    """Feed the log's sensor lines to `ctl` and tick it at 5 Hz; the speed states seen."""
    states, next_tick = [], 0.2
    for line in LOG.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        t, kind, rest = line.split(" ", 2)
        t = float(t)
        if t > until_s:
            break
        while next_tick <= t:
            ctl.tick(next_tick)
            states.append(ctl.speed())
            next_tick = round(next_tick + 0.2, 9)
        if kind == "NMEA":
            try:
                ctl.on_nmea(t, (rest + "\r\n").encode())
            except ValueError:
                pass
        elif kind == "ATT":
            ctl.on_attitude(t, *map(float, rest.split()))
        elif kind == "POT":
            ctl.on_potentiometer(t, int(rest))
    return states


def test_the_speed_laws_state_reaches_python():
    paddysim = pytest.importorskip("paddysim", exc_type=ImportError)
    config = paddysim.scenario("paper-row-0.7")["controller"]
    off = paddysim.Controller(config)
    assert all(s is None for s in drive(off, until_s=5.0))
    on = paddysim.Controller({**config, "speed": {**config["speed"], "enabled": True}})
    states = [s for s in drive(on) if s is not None]
    assert states, "the law ticked once there was an estimate"
    low = config["speed"]["min_fraction"]
    for s in states:
        assert set(s) == {"fraction", "demand", "severity", "slip", "phase"}
        assert low - 1e-12 <= s["fraction"] <= 1.0
        assert s["phase"] in {"steady", "slowing", "holding", "recovering"}
        assert s["demand"] == pytest.approx(1.0 - s["severity"] * (1.0 - low))
    with pytest.raises(ValueError, match="pulses = -1"):
        on.on_wheel_speed(40.0, -1)
    on.on_wheel_speed(40.0, 130)
