"""Wall time of one plain run from Python against the CLI (issue 17: within 5 %).

    python python/bench/run_vs_cli.py [--cli target/release/paddysim] [--repeats 7]

Times, interleaved so that a change in the machine's load hits both alike:
- cli: `paddysim run paper-row-0.7 --json --no-figures --out DIR` as a process (it writes
  scenario.json, log.csv and summary.json);
- python: `paddysim.run("paper-row-0.7")` in this process (log=True: the log as numpy);
- python process: `python -c "import paddysim; paddysim.run(...)"`, interpreter start and
  import included, the whole command against the whole command.
Prints the medians and minima and the ratios to the CLI; a benchmark, not a test (exit 0
whatever the figures, unless --check is given: then 1 when python is over 5 % slower).
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import paddysim

REPO = pathlib.Path(__file__).resolve().parents[2]


def default_cli():
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return os.environ.get("PADDYSIM_CLI", str(target / "release" / "paddysim"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", default=default_cli(), help="the paddysim binary (a release build)")
    ap.add_argument("--scenario", default="paper-row-0.7")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--check", action="store_true", help="exit 1 when python is > 5 %% slower")
    args = ap.parse_args()

    out = tempfile.mkdtemp(prefix="paddysim-bench-")
    cli_cmd = [args.cli, "run", args.scenario, "--json", "--no-figures", "--out", out]
    py_cmd = [sys.executable, "-c",
              f"import paddysim; paddysim.run({args.scenario!r})"]
    times = {"cli": [], "python": [], "python process": []}
    # One of each first, untimed: page cache, CPU frequency.
    subprocess.run(cli_cmd, check=True, capture_output=True)
    paddysim.run(args.scenario)
    for _ in range(args.repeats):
        t = time.perf_counter()
        subprocess.run(cli_cmd, check=True, capture_output=True)
        times["cli"].append(time.perf_counter() - t)
        t = time.perf_counter()
        paddysim.run(args.scenario)
        times["python"].append(time.perf_counter() - t)
        t = time.perf_counter()
        subprocess.run(py_cmd, check=True, capture_output=True)
        times["python process"].append(time.perf_counter() - t)

    base = statistics.median(times["cli"])
    print(f"{args.scenario}, {args.repeats} repeats, interleaved; cli = {args.cli}")
    print(f"{'':16} {'median s':>9} {'min s':>8} {'median / cli':>13}")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:16} {med:9.3f} {min(ts):8.3f} {med / base:13.3f}")
    ratio = statistics.median(times["python"]) / base
    verdict = "within" if ratio <= 1.05 else "NOT within"
    print(f"paddysim.run / CLI = {ratio:.3f}: {verdict} 5 %")
    if args.check and ratio > 1.05:
        sys.exit(1)


if __name__ == "__main__":
    main()
