"""Tune L_T, Kp and Kd at 0.7 m/s with Optuna, on common random numbers.

Every trial runs the same seeds (seed k gives every trial the same GPS noise, gyro drift
and hardpan roughness), so two trials differ by their gains, not by their luck: the
comparison the sweep engine makes between cells. Each trial is one cell of a
`paddysim.sweep` (its seeds in parallel, the GIL released); the objective is the mean
cross-track error RMS over the seeds, the paper's metric. At the end the best gains and
the paper's (L_T = 1.0 m, Kp = Kd = 0.5) are run on held-out seeds.

    pip install ./python optuna
    python python/examples/tune_optuna.py --trials 40 --seeds 4

Optuna is this example's dependency, not the package's.
"""

import argparse
import math
import statistics

import optuna

import paddysim

PAPER = {"lt_m": 1.0, "kp": 0.5, "kd": 0.5}


def mean_xte_rms(gains, seeds, first_seed, threads):
    """Mean XTE RMS (m) over `seeds` seeds from `first_seed` of paper-row-0.7 with `gains`;
    infinite when a run gave no samples (the machine never followed its row)."""
    spec = {
        "base": "paper-row-0.7",
        "set": {f"controller.guidance.{k}": v for k, v in gains.items()},
        "seeds": seeds,
        "first_seed": first_seed,
    }
    records = paddysim.sweep(spec, threads=threads, progress=False)
    rms = [r["summary"]["metrics"]["xte_gps"]["rms_m"] for r in records]
    if any(v is None for v in rms):
        return math.inf, rms
    return statistics.fmean(rms), rms


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--seeds", type=int, default=4, help="seeds per trial (common to all)")
    ap.add_argument("--held-out", type=int, default=8, help="seeds for the final check")
    ap.add_argument("--threads", type=int, default=None, help="default: all cores")
    ap.add_argument("--sampler-seed", type=int, default=0)
    args = ap.parse_args()

    def objective(trial):
        gains = {
            "lt_m": trial.suggest_float("lt_m", 0.4, 2.5),
            "kp": trial.suggest_float("kp", 0.05, 1.5),
            "kd": trial.suggest_float("kd", 0.0, 1.5),
        }
        value, _ = mean_xte_rms(gains, args.seeds, 1, args.threads)
        return value

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        direction="minimize", sampler=optuna.samplers.TPESampler(seed=args.sampler_seed)
    )
    study.enqueue_trial(PAPER)  # the paper's gains are trial 0: the one to beat
    study.optimize(objective, n_trials=args.trials, show_progress_bar=False)

    best = study.best_params
    print(f"best of {args.trials} trials on seeds 1..{args.seeds}: "
          + ", ".join(f"{k} = {v:.3f}" for k, v in best.items())
          + f": mean XTE RMS {study.best_value * 100:.2f} cm "
          f"(the paper's gains: {study.trials[0].value * 100:.2f} cm)")

    # Held out: seeds the search never saw, the same for both.
    first = 1000
    for label, gains in (("paper", PAPER), ("tuned", best)):
        value, rms = mean_xte_rms(gains, args.held_out, first, args.threads)
        spread = statistics.stdev(rms) if len(rms) > 1 and math.isfinite(value) else float("nan")
        print(f"held-out seeds {first}..{first + args.held_out - 1}, {label}: "
              f"mean XTE RMS {value * 100:.2f} cm (sd {spread * 100:.2f} cm)")


if __name__ == "__main__":
    main()
