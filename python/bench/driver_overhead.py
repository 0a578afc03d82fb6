"""The overhead of a Python driver (issue 17): control ticks per second with a trivial
callable as the machine's controller against the real controller (``driver=None``).

    python python/bench/driver_overhead.py [--scenario paper-row-0.7] [--repeats 7]

Each variant runs ``Simulation(scenario, seed).run()`` to its end, ``--repeats`` times,
interleaved so that a change in the machine's load hits all alike:
- controller: ``driver=None`` on the scenario, the real controller (EKF, guidance, servo),
  the GIL released;
- rust rig: ``driver=None`` on the scenario with ``run.driver`` an open-loop rig holding
  the wheel straight: the machine's servo on a constant target, in Rust, no controller;
- python: the same scenario with ``driver=trivial``, a callable returning a constant
  target (the machine's servo holds it, as the rig's does): the same machine, the same
  servo, plus buffering the events, building the dict, calling Python at every tick and
  reading its answer.
The python driver's overhead is its time per tick less the rust rig's. A benchmark, not a
test: exit 0 whatever the figures.
"""

import argparse
import json
import statistics
import time

import paddysim

TARGET = {"steer_target_rad": 0.0}


def trivial(ev):
    """The trivial driver: a constant target, the events unread."""
    return TARGET


def timed(scenario, seed, driver):
    sim = paddysim.Simulation(scenario, seed=seed, driver=driver)
    t0 = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - t0
    counts = json.loads(sim.finish().summary_json)["counts"]
    return wall, counts["controller_ticks"], counts["physics_steps"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-row-0.7")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rig = paddysim.scenario(args.scenario)
    rig["run"]["driver"] = {"kind": "open_loop", "steer": {"kind": "constant", "deg": 0.0}}
    variants = {
        "controller": (args.scenario, None),
        "rust rig": (rig, None),
        "python": (rig, trivial),
    }
    rows = {name: [] for name in variants}
    for k in range(args.repeats):
        for name, (scenario, driver) in variants.items():
            rows[name].append(timed(scenario, 1 + k, driver))
    us_tick = {}
    for name, runs in rows.items():
        ticks_s = statistics.median(t / w for w, t, _ in runs)
        steps_s = statistics.median(s / w for w, _, s in runs)
        us_tick[name] = statistics.median(w / t * 1e6 for w, t, _ in runs)
        print(
            f"{name:10s} {ticks_s:8.0f} ticks/s {steps_s:9.0f} physics steps/s "
            f"({us_tick[name]:6.1f} us a tick; median of {len(runs)} runs of "
            f"{runs[0][1]} ticks)"
        )
    extra = us_tick["python"] - us_tick["rust rig"]
    print(
        f"a trivial Python driver costs {extra:.1f} us a tick over the same rig in Rust "
        f"({extra / us_tick['rust rig'] * 100:+.1f} %)"
    )


if __name__ == "__main__":
    main()
