"""paddysim from Python: the deterministic rice-transplanter guidance simulator.

The work is done in Rust (the same code as the ``paddysim`` command, in the native module
``paddysim._paddysim``) with the GIL released, so other Python threads keep running::

    import paddysim
    paddysim.scenarios()                      # the built-in scenarios
    r = paddysim.run("paper-row-0.7", seed=1)
    r.summary["metrics"]["xte_gps"]["rms_m"]  # the paper's metric, m
    r.log["true_offset_m"]                    # numpy arrays, one per log.csv column

- :func:`scenarios`, :func:`scenario`, :func:`validate`: the scenario library and checks;
- :func:`run`: one run, a :class:`Run` (its summary is ``summary.json``, its log is
  ``log.csv`` as numpy arrays);
- :func:`sweep`: a sweep on the parallel engine (the records of ``results.jsonl``);
- :func:`table`: the paper's Table 1 (the records of ``paddysim table --json``);
- :func:`compare`: candidates paired against a reference on common random numbers (what
  ``paddysim compare`` writes to ``compare.json``);
- :class:`Simulation`: the closed loop stepped from Python, its true state read between
  steps, driven by the real controller or by a Python callable (a *driver*: pure pursuit,
  MPC, ...) that receives the same sensor events, against the same paddy and noise;
- :class:`Controller`: the real guidance controller on its own, fed sensor events and
  ticked from Python (``Controller(scenario["controller"])``; its methods return what a
  ``paddysim serve`` command carries).

The same seed gives the same bits as the CLI. Input errors raise :class:`ScenarioError`
or :class:`SweepError` (both ``ValueError``) with the CLI's message; anything else
:class:`PaddysimError`.
"""

import json
import operator
import os
import warnings

import numpy as np

from . import _paddysim as _native
from ._errors import PaddysimError, ScenarioError, SweepError

#: The guidance controller (``paddysim._paddysim.Controller``): ``Controller(config)``,
#: ``config`` a scenario's ``controller`` section (a dict or JSON text); ``on_nmea(t_s,
#: line)``, ``on_attitude(t_s, heading_rad, yaw_rate_radps, roll_rad, pitch_rad)``,
#: ``on_potentiometer(t_s, counts)`` (the stepper command) and ``tick(t_s)`` (the serve
#: protocol's ``stepper`` and ``status``); with the ground-speed law on,
#: ``on_wheel_speed(t_s, pulses)`` and ``speed()`` (the law's state at the last tick:
#: ``fraction`` of the set speed commanded, ``demand``, ``severity``, ``slip``, ``phase``;
#: ``None`` when it is off). A refused input raises ``ValueError``.
Controller = _native.Controller

__version__ = _native.__version__

#: The columns of ``log.csv`` (and of :attr:`Run.log`), in order.
LOG_COLUMNS = tuple(_native.log_column_names())

__all__ = [
    "Controller",
    "LOG_COLUMNS",
    "PaddysimError",
    "Run",
    "ScenarioError",
    "SweepError",
    "Comparison",
    "Simulation",
    "SweepResults",
    "TableRecords",
    "compare",
    "run",
    "scenario",
    "scenarios",
    "sweep",
    "table",
    "validate",
]

def _plain(o):
    """json.dumps' fallback: numpy scalars and arrays as Python numbers and lists."""
    if hasattr(o, "tolist"):
        return o.tolist()
    if hasattr(o, "item"):
        return o.item()
    raise TypeError(f"{type(o).__name__} is not JSON: give numbers, strings, lists and dicts")


def _to_json(d, what):
    if not isinstance(d, dict):
        raise TypeError(f"{what} must be a dict, not {type(d).__name__}")
    return json.dumps(d, default=_plain)


def _seed(seed):
    """A seed as the CLI takes it: a whole number in [0, 2**64) (an int or a numpy
    integer). A float is refused, not truncated: ``seed=1.5`` once ran seed 1."""
    if isinstance(seed, float):
        raise TypeError(f"seed = {seed!r}: must be an integer in [0, 2**64), not a float")
    try:
        seed = operator.index(seed) if not isinstance(seed, bool) else None
    except TypeError:
        seed = None
    if seed is None:
        raise TypeError("seed must be an integer in [0, 2**64)")
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed = {seed}: must be an integer in [0, 2**64)")
    return seed


def _threads(threads):
    """The CLI's rule for ``--threads``: at least 1, at most 4 per core (capped, with a
    warning); ``None`` is all cores."""
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, int):
        raise TypeError(f"threads must be an integer or None, not {type(threads).__name__}")
    if threads < 1:
        raise ValueError(f"threads = {threads}: must be at least 1 (None for all cores)")
    cores = os.cpu_count() or 1
    cap = 4 * cores
    if threads > cap:
        warnings.warn(
            f"threads = {threads} is more than 4 per core on {cores} cores: using {cap}",
            stacklevel=3,
        )
        return cap
    return threads


class _Progress:
    """``progress`` as given to :func:`sweep` and :func:`table`: a callable
    ``progress(done, total)``, ``False`` for none, or ``None``/``True`` for a tqdm bar when
    tqdm is installed (none otherwise)."""

    def __init__(self, progress, desc):
        self.bar = None
        self.desc = desc
        self.callback = None
        if progress is False:
            return
        if callable(progress):
            self.callback = progress
            return
        if progress is not None and progress is not True:
            raise TypeError("progress must be a callable (done, total), True, False or None")
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return
        self._tqdm = tqdm
        self.callback = self._update

    def _update(self, done, total):
        if self.bar is None:
            self.bar = self._tqdm(total=total, desc=self.desc, unit="run")
        self.bar.update(done - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def scenarios():
    """The names of the built-in scenarios, in library order (``paddysim scenarios``)."""
    return list(_native.scenario_names())


def scenario(name):
    """A built-in scenario (or a scenario file) in full, as a dict to edit and pass to
    :func:`run` (``paddysim scenarios show NAME``). Raises :class:`ScenarioError` for an
    unknown name or an invalid file."""
    return json.loads(_native.load_scenario(os.fspath(name)))


def validate(scenario):
    """Check a scenario dict as a scenario file is checked: the JSON must have the
    scenario's shape (an unknown field is an error) and every value must be in range.
    Raises :class:`ScenarioError` with the field's path and value and the CLI's message,
    such as ``run.speed_mps = -1: must be a number in [0.01, 3]``. Returns the scenario in
    full (the defaults filled in) as a dict."""
    return json.loads(_native.validate(_to_json(scenario, "scenario")))


class Run:
    """One run's results.

    - ``summary``: the summary as a dict, equal to the ``summary.json`` that
      ``paddysim run`` writes for the same scenario and seed (every number the same
      float);
    - ``summary_json``: that file's text exactly, less its final newline;
    - ``log``: the log as a dict of numpy arrays, one per ``log.csv`` column in its order
      (:data:`LOG_COLUMNS`): float64 with NaN where ``log.csv`` has an empty cell, ``pass``
      int64, ``mode`` str. The numbers are the simulator's own, not rounded as
      ``log.csv`` prints them. ``None`` when run with ``log=False``;
    - ``scenario``: the scenario in full, as a dict; ``seed``: the seed.
    """

    __slots__ = ("summary", "summary_json", "log", "scenario", "seed")

    def __init__(self, scenario, seed, summary_json, log):
        self.scenario = scenario
        self.seed = seed
        self.summary_json = summary_json
        self.summary = json.loads(summary_json)
        self.log = log

    def to_pandas(self):
        """The log as a pandas DataFrame, one row per controller tick (needs pandas, which
        paddysim does not depend on)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Run.to_pandas() needs pandas: pip install pandas") from e
        if self.log is None:
            raise ValueError("this run kept no log: run it with log=True")
        return pd.DataFrame(self.log, columns=list(self.log))

    def __repr__(self):
        m = self.summary["metrics"]["xte_gps"]
        rms = "none" if m["rms_m"] is None else f"{m['rms_m'] * 100:.2f} cm"
        return (
            f"<paddysim.Run {self.summary['scenario']} seed {self.seed}: "
            f"{self.summary['sim_time_s']:.1f} s, XTE RMS {rms}>"
        )


def _scenario_arg(scenario):
    """A scenario argument as the native functions take it: (text, is_json)."""
    if isinstance(scenario, dict):
        return _to_json(scenario, "scenario"), True
    if isinstance(scenario, (str, os.PathLike)):
        return os.fspath(scenario), False
    raise TypeError(f"scenario must be a name, a path or a dict, not {type(scenario).__name__}")


def _log_arrays(columns):
    if columns is not None:
        columns["mode"] = np.asarray(columns["mode"], dtype=str)
    return columns


def run(scenario, seed=1, log=True):
    """Run a scenario (a built-in name, a scenario file, or a dict such as
    :func:`scenario` returns) with a seed; the GIL is released while it runs.

    Returns a :class:`Run`. The same scenario and seed give the same bits as
    ``paddysim run SCENARIO --seed SEED``. With ``log=False`` no log is kept (a little
    faster). Raises :class:`ScenarioError` for a scenario that is not valid."""
    seed = _seed(seed)
    text, is_json = _scenario_arg(scenario)
    scenario_json, summary_json, columns = _native.run(text, is_json, seed, bool(log))
    return Run(json.loads(scenario_json), seed, summary_json, _log_arrays(columns))


class Simulation:
    """The closed loop, stepped from Python: the world, its sensors, a driver and the
    steering actuator advance one physics step per :meth:`step`; read :attr:`state`
    between steps and take the run's results with :meth:`finish`.

    ``Simulation(scenario, seed=1, driver=None, log=False)``: ``scenario`` as for
    :func:`run`. With ``driver=None`` the machine is driven as the scenario says (the real
    controller, or its open-loop rig): ``Simulation(s, seed).run()`` then ``finish()`` gives
    the same :class:`Run` as ``run(s, seed)``, bit for bit, and the GIL is released while it
    steps. ``log=True`` keeps the log (every control tick) for :meth:`finish`.

    **A Python driver.** ``driver`` a callable makes it the machine's controller, in place of
    the real one, with the same sensors, paddy and noise (the same seed gives the same GPS
    errors and the same soil). At each control tick (5 Hz, the controller's instants) it is
    called once with the events since the last tick, the ones the real controller receives::

        {"t_s": t,                                        # the tick's time, s
         "nmea": [(arrival_s, b"$GPGGA,...*hh\\r\\n"), ...],  # GGA sentences as received
         "attitude": [(t_s, heading_rad, yaw_rate_radps, roll_rad, pitch_rad), ...],
         "pot": [(t_s, counts), ...]}                     # front-wheel potentiometer, ADC

    (headings clockwise from the sensor's own zero; field geometry is in
    ``scenario["controller"]["field"]``, the potentiometer's scale in
    ``scenario["controller"]["servo"]``), and returns either

    - ``{"steer_target_rad": x}``: the front-wheel angle to drive to (positive right); the
      machine's own steering servo drives the stepper there from the potentiometer, as it
      does for the real controller; or
    - ``{"steer_rate_radps": w}``: a front-wheel angle rate, turned into a stepper rate
      (``controller.servo.steps_per_wheel_rad``, limited to its ``max_rate_hz``) held until
      the next tick (the log's ``steer_target_rad`` is then the potentiometer's angle).

    Until the first tick the stepper rests. A return value of another shape raises
    ``TypeError`` or :class:`PaddysimError` naming the key and the value; an exception in the
    driver stops the simulation and comes out of :meth:`step` (later steps raise
    :class:`PaddysimError`). The GIL is held while a Python driver runs. A driver has no
    mode or pass, so the summary's metrics are taken along the first row (past its first
    ``run.metrics.skip_row_start_m``, up to the row's end) and the log's ``mode`` is empty;
    the log's ``true_offset_m`` (from the first pass's line) or :attr:`state` give the rest;
    nor does it finish a plan, so the run goes on to
    ``run.duration_s`` (stop stepping when you like: :meth:`finish` takes the run so far).
    The drive train is the scenario's speed program (``run.speed_mps`` after its ramp).
    """

    __slots__ = ("_sim", "scenario", "seed", "driver")

    def __init__(self, scenario, seed=1, driver=None, log=False):
        seed = _seed(seed)
        if driver is not None and not callable(driver):
            raise TypeError(f"driver must be a callable or None, not {type(driver).__name__}")
        text, is_json = _scenario_arg(scenario)
        self._sim = _native.Simulation(text, is_json, seed, driver, bool(log))
        self.scenario = json.loads(self._sim.scenario_json)
        self.seed = seed
        self.driver = driver

    def step(self, n=1):
        """Advance up to ``n`` physics steps (fewer when the run ends): the number done."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"n = {n!r}: must be a whole number >= 0")
        return self._sim.step(n)

    def run(self):
        """Step to the end of the run: the number of steps done."""
        return self._sim.run()

    @property
    def done(self):
        """Whether the run is over: its duration reached, its plan finished (when the
        scenario stops then), stopped by the divergence guard, or finished."""
        return self._sim.done

    @property
    def time_s(self):
        """Simulated time, s."""
        return self._sim.time_s

    @property
    def state(self):
        """The true state now, as a dict: ``t_s``; the reference point (the ground point
        under a level antenna) ``x_m``, ``y_m`` in the field frame; ``heading_rad``
        (clockwise from +y), ``roll_rad``, ``pitch_rad``, ``speed_mps`` (ground speed),
        ``yaw_rate_radps``, ``wheel_angle_rad`` (front wheel), ``tow_n`` (the pull at the
        hitch); ``wheels``: front, rear left, rear right, each ``sinkage_m``, ``normal_n``,
        ``long_n`` (traction less rolling resistance), ``lat_n``, ``resistance_n``
        (rolling resistance), ``slip``, ``slip_angle_rad``."""
        return self._sim.state

    def finish(self):
        """End the run (at its end, or before it) and return its :class:`Run`: the
        summary as ``summary.json`` holds it, the log when made with ``log=True``. The
        simulation can do nothing more afterwards."""
        summary_json, columns = self._sim.finish()
        return Run(self.scenario, self.seed, summary_json, _log_arrays(columns))

    def __repr__(self):
        who = "the scenario's driver" if self.driver is None else repr(self.driver)
        return f"<paddysim.Simulation {self.scenario['name']} seed {self.seed}, {who}>"


class SweepResults(list):
    """The results of a sweep: a list of records, one per job in job order, each
    ``{"job", "cell", "seed", "summary"}``, equal to the lines of the ``results.jsonl``
    that ``paddysim sweep`` writes for the same sweep.

    - ``jsonl``: that file's text exactly;
    - ``cells``: the per-cell statistics over the seeds, as the sweep's ``summary.json``
      holds them (a list of dicts).
    """

    def __init__(self, jsonl, cells_json):
        super().__init__(json.loads(line) for line in jsonl.splitlines())
        self.jsonl = jsonl
        self.cells = json.loads(cells_json)

    def to_pandas(self):
        """The records as a flat pandas DataFrame (``summary.metrics.xte_gps.rms_m``, …);
        needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("to_pandas() needs pandas: pip install pandas") from e
        return pd.json_normalize(list(self))


def _spec_text(spec, kind):
    """A sweep's or compare file's text, the directory its scenario files are relative to
    (the file's, or the working directory for a dict) and its path (``None`` for a dict)."""
    if isinstance(spec, dict):
        return _to_json(spec, "spec"), ".", None
    if isinstance(spec, (str, os.PathLike)):
        source = os.fspath(spec)
        try:
            with open(source, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise SweepError(f"cannot read {kind} file {source}: {e}") from e
        return text, os.path.dirname(source) or ".", source
    raise TypeError(f"spec must be a dict or a path, not {type(spec).__name__}")


def sweep(spec, threads=None, progress=None):
    """Run a sweep on the sweep engine (every cell × seed in parallel on ``threads``
    workers, all cores when ``None``), with the GIL released.

    ``spec`` is a sweep as a dict (the sweep file's JSON; a ``base`` that is a file is read
    relative to the working directory) or the path of a sweep file (its ``base``
    relative to the file, as ``paddysim sweep`` reads it). ``progress`` is a callable
    ``progress(done, total)``, called on this thread after each run; ``None`` shows a tqdm
    bar when tqdm is installed; ``False`` shows nothing. Ctrl-C (or an exception from
    ``progress``) stops the sweep once the runs under way finish.

    Returns :class:`SweepResults`. Raises :class:`SweepError` for a sweep that is not
    valid, :class:`PaddysimError` when runs fail."""
    threads = _threads(threads)
    text, base_dir, source = _spec_text(spec, "sweep")
    bar = _Progress(progress, "sweep")
    try:
        jsonl, cells = _native.sweep(text, base_dir, source, threads, bar.callback)
    finally:
        bar.close()
    return SweepResults(jsonl, cells)


class Comparison(dict):
    """A comparison: the dict ``paddysim compare`` writes to ``compare.json`` (its
    ``cells``, each with every candidate's own figures and each candidate's ``paired``
    differences against the reference, mean, 95 % bootstrap interval ``ci95``, median and
    ``significant``, per metric); ``json`` is its text."""

    def __init__(self, text):
        super().__init__(json.loads(text))
        self.json = text


def compare(spec, seeds=None, threads=None, progress=None):
    """Run a comparison (every candidate on every cell and seed, on the sweep engine with
    the GIL released) and pair each candidate against the reference.

    ``spec`` is a compare file as a dict (scenario files relative to the working
    directory) or its path (relative to the file, as ``paddysim compare`` reads it);
    ``seeds`` overrides its seed count; ``threads`` and ``progress`` as for :func:`sweep`
    (``progress(done, total)`` counts the runs of every scenario). ``--tune-first`` is the
    command's only.

    Returns :class:`Comparison`, equal to ``compare.json``. Raises :class:`SweepError` for
    a file that is not valid (naming the field and the value), :class:`PaddysimError`
    when runs fail."""
    threads = _threads(threads)
    if seeds is not None:
        if isinstance(seeds, bool) or not isinstance(seeds, int):
            raise TypeError("seeds must be an integer")
        if not 1 <= seeds <= 1000:
            raise ValueError(f"seeds = {seeds}: must be in [1, 1000]")
    text, base_dir, source = _spec_text(spec, "compare")
    bar = _Progress(progress, "compare")
    try:
        text = _native.compare(text, base_dir, source, seeds, threads, bar.callback)
    finally:
        bar.close()
    return Comparison(text)


class TableRecords(list):
    """The paper's Table 1, simulated: one record per cell (speed × L_T), the simulated
    statistics beside the paper's values, equal to what ``paddysim table --json``
    prints; ``json`` is that text exactly."""

    def __init__(self, text):
        super().__init__(json.loads(text))
        self.json = text

    def to_pandas(self):
        """The records as a flat pandas DataFrame (``rms.mean_m``, …); needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("to_pandas() needs pandas: pip install pandas") from e
        return pd.json_normalize(list(self))


def table(seeds=8, threads=None, progress=None):
    """The paper's Table 1 with ``seeds`` seeds per cell (3 speeds × 9 target point
    distances), run on the sweep engine with the GIL released; ``threads`` and
    ``progress`` as for :func:`sweep`. Returns :class:`TableRecords`, the records of
    ``paddysim table --seeds SEEDS --json``."""
    if isinstance(seeds, bool) or not isinstance(seeds, int):
        raise TypeError("seeds must be an integer")
    if not 1 <= seeds < 2**32:
        raise ValueError(f"seeds = {seeds}: must be at least 1")
    threads = _threads(threads)
    bar = _Progress(progress, "table")
    try:
        text = _native.table(seeds, threads, bar.callback)
    finally:
        bar.close()
    return TableRecords(text)
