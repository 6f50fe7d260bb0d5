"""Running the comparison: data builds and trainings in this process, every method's evaluation (reused from
the run cache when nothing it depends on changed), and the files each step writes.

``compare`` reads as its steps: ``start_run``, ``prepare_benchmarks``, ``build_methods``, ``stamp``,
``run_benchmark`` per benchmark, ``run_skip_study``, ``write_index``, ``write_readme``. What they carry from
one to the next is one ``CompareRun``.
"""

from __future__ import annotations

import functools
import logging
import sys
import time
import traceback
from collections.abc import Callable
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
import torch

from data_tools.carmen import main as carmen_main
from data_tools.rosbag import main as rosbag_main
from data_tools.simulate import main as simulate_main
from gridodom.calibration import ScaledCovariance, calibrate
from gridodom.checkpoint import SHIPPED, pretrained_path
from gridodom.cli import load_sequences
from gridodom.commands.compare.plots import (
    plot_bars,
    plot_drift_vs_time,
    plot_overlay,
    plot_skip_study,
)
from gridodom.commands.compare.readme import check_markers, expect_markdown, write_expect
from gridodom.commands.compare.spec import (
    BenchmarkSpec,
    CompareConfig,
    MethodSpec,
    factory_key,
    method_factory,
    runs_on,
)
from gridodom.commands.compare.tables import (
    TABLE_COLUMNS,
    headline_markdown,
    method_notes,
    table2_markdown,
    table_csv,
    table_markdown,
)
from gridodom.commands.compare.timing import MAX_PAIRS, time_in_turns
from gridodom.commands.train import main as train_main
from gridodom.config import save_config, to_dict
from gridodom.errors import CheckpointError, ConfigError, GridodomError
from gridodom.evaluation import evaluate, select_indices
from gridodom.interrupt import Interrupted
from gridodom.io import atomic_write_json, atomic_write_text
from gridodom.report import machine_info, write_evaluation
from gridodom.runcache import (
    PACKAGES,
    code_version,
    data_digest,
    file_digest,
    forget_run,
    load_run,
    save_run,
)
from gridodom.threads import cpu_cores

__all__ = ["COMMANDS", "Built", "CompareRun", "BenchmarkTables", "compare", "run_command", "run_key",
           "build_method", "evaluate_method"]

logger = logging.getLogger(__name__)

# the commands a `build:` or `train:` list may name (its first item), run in this process by their main(argv)
COMMANDS: dict[str, Callable[[list[str]], int]] = {
    "data_tools.simulate": simulate_main,
    "data_tools.carmen": carmen_main,
    "data_tools.rosbag": rosbag_main,
    "gridodom.train": train_main,
}


class Built(NamedTuple):
    """A method's estimator (a ``PairEstimator``), or None and why the method is absent."""

    estimator: object | None
    absent: str


@dataclass
class CompareRun:
    """What one comparison carries from step to step (``compare``)."""

    cfg: CompareConfig
    quick: bool
    machine: dict  # machine_info, taken before any command runs
    methods: dict[str, MethodSpec]  # by name, in the config's order
    benches: list[BenchmarkSpec]  # the benchmarks this run covers (--quick: cfg.quick_benchmarks)
    data: dict[str, Path | GridodomError] = field(default_factory=dict)  # benchmark -> data set, or why it has none
    built: dict[str, Built] = field(default_factory=dict)  # the methods some covered benchmark runs
    provenance: str = ""  # command, config, time and machine: the first line of every file written
    index: list[str] = field(default_factory=list)  # index.md, line by line
    results: dict[str, list[dict]] = field(default_factory=dict)  # benchmark -> its table's rows
    cal_cache: dict = field(default_factory=dict)  # covariance scales, fitted once per method and split
    skip_rows: list[dict] = field(default_factory=list)  # the frame-skip table
    skip_points: dict[str, dict[str, list]] = field(default_factory=dict)  # benchmark -> method -> (step m, summary)
    reused: list[str] = field(default_factory=list)  # "<folder>/<method>" taken from a previous run's estimates

    @property
    def out(self) -> Path:
        return Path(self.cfg.out)

    @property
    def runs(self) -> Path:
        return Path(self.cfg.runs)


@dataclass
class BenchmarkTables:
    """What one benchmark's files are written from, filled method by method (``evaluate_row``)."""

    bench: BenchmarkSpec
    seqs: list  # the evaluated sequences
    max_steps: int | None  # steps per sequence of a method without a cap of its own
    cal_seqs: list | None  # the sequences covariances are calibrated on (None: not calibrated)
    cal_steps: int | None  # steps per calibration sequence
    rows: list[dict] = field(default_factory=list)  # the table, one row per method (absent ones included)
    per_seq: dict[str, list[dict]] = field(default_factory=dict)  # method -> per-sequence rows (Table 2)
    trajs: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # sequence -> method -> (N, 3) poses
    notes: list[str] = field(default_factory=list)  # the "On this benchmark" list
    scaled: list[str] = field(default_factory=list)  # "<method> x <scale>" of the calibrated methods
    timed: list[tuple] = field(default_factory=list)  # (row, estimator, max steps) of the rows timed in turns


def compare(cfg: CompareConfig, quick: bool = False, allow_train: bool = True, command: str = "",
            config_path: str = "", readme=None) -> dict:
    """Run the comparison; returns {benchmark: rows}. Writes tables and plots into ``cfg.out`` and, for a full
    run, the "what to expect" table into the README at ``readme``."""
    run = start_run(cfg, quick, readme)
    prepare_benchmarks(run)
    build_methods(run, allow_train)
    stamp(run, command, config_path)
    for b in run.benches:
        run_benchmark(run, b)
    run_skip_study(run)
    write_index(run)
    write_readme(run, readme)
    return run.results


# ---- the steps of compare, in their order


def start_run(cfg: CompareConfig, quick: bool, readme=None) -> CompareRun:
    """The run's state before anything is built: unique method names, the benchmarks it covers; a README
    to be written must have its markers before an hour of evaluations, not after."""
    if readme is not None and not quick:
        check_markers(readme)
    Path(cfg.out).mkdir(parents=True, exist_ok=True)
    machine = machine_info("cpu")
    methods = {m.name: m for m in cfg.methods}
    if len(methods) != len(cfg.methods):
        raise ConfigError("method names in the config must be unique")
    benches = [b for b in cfg.benchmarks if not (quick and cfg.quick_benchmarks and b.name not in cfg.quick_benchmarks)]
    return CompareRun(cfg, quick, machine, methods, benches)


def prepare_benchmarks(run: CompareRun) -> None:
    """Each benchmark's data set, built when missing (before any training: a fine-tuning may need it); a build
    that fails is kept as the reason its benchmark is skipped."""
    for b in run.benches:
        try:
            run.data[b.name] = ensure_data(b)
        except GridodomError as e:
            run.data[b.name] = e


def build_methods(run: CompareRun, allow_train: bool) -> None:
    """Build (and train) only the methods that the covered benchmarks run."""
    for m in run.cfg.methods:
        if not any(runs_on(m, b) for b in run.benches):
            continue
        run.built[m.name] = build_method(m, allow_train)
        if run.built[m.name].absent:
            logger.info(f"{m.name}: absent ({run.built[m.name].absent})")


def stamp(run: CompareRun, command: str, config_path: str) -> None:
    """The provenance line (after the trainings, so its time is that of the evaluations) and index.md's head."""
    m = run.machine
    run.provenance = (f"Written by `{command}` (config `{config_path}`) on {time.strftime('%Y-%m-%d %H:%M')}; "
                      f"machine: {m['cpu']}, {m['threads']} threads, device {m['device']}.")
    run.index = ["# Benchmark results\n", run.provenance + "\n"]


def run_benchmark(run: CompareRun, b: BenchmarkSpec) -> None:
    """Every method on ``b``, then ``b``'s tables and plots; a benchmark without data is skipped, not fatal."""
    try:
        seqs = _sequences(run, b)
    except GridodomError as e:
        logger.info(f"benchmark {b.name} skipped: {e}")
        run.index.append(f"- {b.name}: skipped ({e})\n")
        return
    max_steps = run.cfg.quick_max_steps if run.quick else b.max_steps
    cal_seqs = _calibration_sequences(b)
    cal_steps = run.cfg.quick_max_steps if run.quick else (b.calibration.max_steps if b.calibration else None)
    tab = BenchmarkTables(b, seqs, max_steps, cal_seqs, cal_steps)
    for m in run.methods.values():
        if runs_on(m, b):
            evaluate_row(run, tab, m)
    if run.cfg.timing_rounds and tab.timed:
        time_rows(run, tab)
    run.results[b.name] = tab.rows
    write_benchmark_tables(run, tab)
    if run.cfg.plots:
        plot_benchmark(run, tab)


def run_skip_study(run: CompareRun) -> None:
    """Every built method of ``cfg.skip_study`` on its benchmarks at every skip, then the frame-skip files."""
    st = run.cfg.skip_study
    for bname in st.benchmarks:
        b = next((x for x in run.benches if x.name == bname), None)
        if b is None:
            continue
        try:
            seqs = _sequences(run, b)
        except GridodomError as e:
            logger.info(f"skip study {bname} skipped: {e}")
            continue
        max_steps = run.cfg.quick_max_steps if run.quick else st.max_steps
        for name, (est, _) in run.built.items():
            m = run.methods[name]
            if est is None or (st.methods and name not in st.methods) or not runs_on(m, b):
                continue
            for k in st.skips:
                evaluate_skip(run, m, b, seqs, k, max_steps)
    if run.skip_rows:
        write_skip_study(run)


def write_index(run: CompareRun) -> None:
    """The headline, ``index.md`` (with the reused evaluations), the resolved config and ``summary.json``."""
    if run.results:
        write_headline(run)
    if run.reused:
        run.index.append(f"\n{len(run.reused)} evaluation(s) reused from the saved estimates of an earlier run with "
                         f"the same configs, data and code: {', '.join(run.reused)}.\n")
        logger.info(f"reused {len(run.reused)} saved evaluation(s): {', '.join(run.reused)}")
    atomic_write_text(run.out / "index.md", "".join(run.index))
    save_config(run.out / "benchmark-config.yaml", run.cfg)
    atomic_write_json(run.out / "summary.json", {"provenance": run.provenance, "machine": run.machine,
                                                 "benchmarks": run.results, "skip_study": run.skip_rows})


def write_readme(run: CompareRun, readme=None) -> None:
    """The README's "what to expect" table, from this run's rows (a full run only: a quick one is a smoke run)."""
    if readme is None or run.quick:
        return
    write_expect(readme, expect_markdown(run.results, run.cfg, run.machine, run.out, readme))
    logger.info(f"wrote the what-to-expect table into {readme}")


# ---- data and methods


def ensure_data(b: BenchmarkSpec) -> Path:
    path = Path(b.data)
    if not (path / "manifest.json").is_file() and not path.is_file():
        if not b.build:
            raise GridodomError(f"benchmark {b.name}: {path} missing and no build command configured")
        run_command(b.build)
        if not (path / "manifest.json").is_file():
            raise GridodomError(f"benchmark {b.name}: build command did not produce {path}/manifest.json")
    return path


@contextmanager
def _as_in_a_child_process():
    """Keep what a command run in this process may change but a child process could not: torch's and numba's
    thread counts (a training's thread tuner sets them, and the evaluations after it are timed) and the
    project's loggers (a command sends them to the console)."""
    threads = torch.get_num_threads(), numba.get_num_threads()
    loggers = [logging.getLogger(n) for n in PACKAGES]
    saved = [(lg.handlers[:], lg.level, lg.propagate) for lg in loggers]
    try:
        yield
    finally:
        torch.set_num_threads(threads[0])
        numba.set_num_threads(threads[1])
        for lg, (handlers, level, propagate) in zip(loggers, saved):
            lg.handlers[:] = handlers
            lg.setLevel(level)
            lg.propagate = propagate


def run_command(args: list[str]) -> None:
    """Run ``python -m <args>`` in this process: ``args[0]`` names one of ``COMMANDS``, the rest is its argv.

    A nonzero exit status or an exception becomes a GridodomError naming the command. A stop by a signal
    (``Interrupted``) goes through: a training, whose loop handles the signal (``graceful_stop("flag")``),
    has written its checkpoint first.
    """
    if not args:
        raise ConfigError("empty command: expected a module and its arguments")
    main_fn = COMMANDS.get(args[0])
    if main_fn is None:
        raise ConfigError(f"command {args[0]!r}: not one the comparison runs; known: {', '.join(COMMANDS)}")
    line = " ".join([sys.executable, "-m", *args])  # the same command as a separate process
    logger.info("running: " + line)
    with _as_in_a_child_process():
        try:
            code = main_fn(list(args[1:]))
        except SystemExit as e:  # argparse: bad arguments, --help
            code = e.code
        except Interrupted as e:
            if e.message:  # what the command kept and how to go on, as its own run_main would say
                print(str(e), file=sys.stderr)
            raise
        except GridodomError as e:
            print(f"error: {e}", file=sys.stderr)
            code = 2
        except Exception:  # noqa: BLE001 - reported as the failed command it is
            traceback.print_exc()
            code = 1
    if isinstance(code, str):
        print(code, file=sys.stderr)
        code = 1
    if code:
        raise GridodomError(f"command failed with exit code {code}: {line}")


def build_method(m: MethodSpec, allow_train: bool) -> Built:
    """The estimator of ``m`` or a reason string why it is absent."""
    args = dict(m.args)
    if m.checkpoint in SHIPPED:
        try:
            args["checkpoint"] = str(pretrained_path(m.checkpoint))
        except CheckpointError as e:
            return Built(None, str(e))
    elif m.checkpoint:
        ck = Path(m.checkpoint)
        if not ck.is_file():
            if not m.train:
                return Built(None, f"checkpoint {ck} missing (no training command configured)")
            if not allow_train:
                return Built(None, f"checkpoint {ck} missing; train it with `python -m {' '.join(m.train)}`")
            try:
                run_command(m.train)
            except GridodomError as e:
                return Built(None, f"training failed: {e}")
            if not ck.is_file():
                return Built(None, f"training did not write {ck}")
        args["checkpoint"] = str(ck)
    try:
        return Built(method_factory(m.factory)(**args), "")
    except ImportError as e:
        return Built(None, f"not installed ({e})")
    except Exception as e:  # noqa: BLE001 - one broken method must not stop the comparison
        logger.info(f"{m.name}: cannot build: {type(e).__name__}: {e}")
        return Built(None, f"cannot build: {type(e).__name__}: {e}")


def _sequences(run: CompareRun, b: BenchmarkSpec) -> list:
    """``b``'s sequences; GridodomError when its data set is missing or could not be built."""
    data = run.data[b.name]
    if isinstance(data, GridodomError):
        raise data
    return load_sequences([data], b.split)


def _calibration_sequences(b: BenchmarkSpec):
    """The sequences ``b`` calibrates on (None: no calibration, or its data are missing)."""
    c = b.calibration
    if c is None:
        return None
    if Path(c.data).resolve() == Path(b.data).resolve() and c.split == b.split:
        raise ConfigError(f"benchmark {b.name}: calibration on the evaluated split itself ({c.data} {c.split})")
    try:
        return load_sequences([c.data], c.split)
    except GridodomError as e:
        logger.info(f"benchmark {b.name}: no calibration ({e})")
        return None


def calibrated(est, name: str, b: BenchmarkSpec, cal_seqs, cache: dict, max_steps):
    """``est`` with its covariance scaled as fitted on ``b.calibration``'s split, and a note; cached per split.

    Methods without a covariance (or whose evaluation there fails) are returned as they are.
    """
    c = b.calibration
    if c is None or cal_seqs is None:
        return est, ""
    key = (name, c.data, c.split, b.skip, max_steps)
    if key not in cache:
        try:
            _, scale, ev = calibrate(est, cal_seqs, b.skip, max_steps)
            cache[key] = (scale, ev.summary["steps"])
        except Exception as e:  # noqa: BLE001
            logger.info(f"{name}: calibration on {c.data} {c.split} failed: {type(e).__name__}: {e}")
            cache[key] = (None, 0)
    scale, steps = cache[key]
    if scale is None:
        return est, ""
    logger.info(f"{name}: covariance x {scale:.3g} (mean NEES 3 on {c.data} split {c.split}, {steps} steps)")
    return ScaledCovariance(est, scale), f"x {scale:.3g}"


# ---- evaluations and the run cache


def run_key(m: MethodSpec, b: BenchmarkSpec, skip: int, max_steps: int | None, data_path,
            cal_steps: int | None) -> dict:
    """What a saved evaluation of ``m`` on ``b`` must have been made with to be reused
    (``gridodom.runcache``): configs, the digests of the data and of every file the method reads, the code.
    A row's description, family and odometry flag say what it is, not how it runs: they are not part of the key."""
    method = {k: v for k, v in to_dict(m).items() if k not in ("description", "family", "odometry")}
    method["factory"] = factory_key(m.factory)
    files = {}
    for v in [m.checkpoint, *m.args.values()]:
        if isinstance(v, str) and v in SHIPPED:
            with suppress(CheckpointError):
                files[v] = file_digest(pretrained_path(v))
        elif isinstance(v, str) and v and Path(v).is_file():
            files[v] = file_digest(v)
    cal = None
    if b.calibration is not None and cal_steps is not None:
        cal = {**to_dict(b.calibration), "max_steps": cal_steps, "digest": data_digest(b.calibration.data)}
    return {"method": method, "benchmark": {"name": b.name, "data": b.data, "split": b.split},
            "skip": skip, "max_steps": max_steps, "calibration": cal, "data": data_digest(data_path),
            "files": files, "code": code_version()}


def evaluate_method(est, m: MethodSpec, b: BenchmarkSpec, seqs, folder: Path, key: dict, skip: int,
                    max_steps: int | None, calibrate_fn=None) -> tuple:
    """(Evaluation, info) of ``est`` on ``seqs``: reused from ``folder`` when saved under ``key``, else run
    (after ``calibrate_fn(est) -> (est, note)``) with its estimates, files and run record written there."""
    saved = load_run(folder, key)
    if saved is not None:
        ev, info = saved
        logger.info(f"{m.name}: reused the saved estimates in {folder} (same configs, data and code)")
        return ev, {**info, "reused": True}
    forget_run(folder)
    note = ""
    if calibrate_fn is not None:
        est, note = calibrate_fn(est)
    if hasattr(est, "reset_counts"):
        est.reset_counts()
    ev = evaluate(est, seqs, skip, max_steps, progress=True, estimates_dir=folder / "estimates")
    write_evaluation(folder, ev, seqs, {"method": to_dict(m), "benchmark": to_dict(b)}, skip=skip,
                     max_steps=max_steps, plots=False)
    info = {"scale_note": note, "counts_note": est.counts_note() if hasattr(est, "counts_note") else ""}
    save_run(folder, key, ev, info)
    return ev, info


def _evaluate_cached(run: CompareRun, m: MethodSpec, b: BenchmarkSpec, seqs, folder: str, key: dict, skip: int,
                     max_steps: int | None, calibrate_fn=None) -> tuple:
    """``evaluate_method`` in ``run.runs/folder/<method>``, noting a reuse of saved estimates."""
    ev, info = evaluate_method(run.built[m.name].estimator, m, b, seqs, run.runs / folder / m.name, key, skip,
                               max_steps, calibrate_fn)
    if info.get("reused"):
        run.reused.append(f"{folder}/{m.name}")
    return ev, info


def _min_steps(a: int | None, b: int | None) -> int | None:
    return b if a is None else a if b is None else min(a, b)


def _row(method: str, summary: dict, est) -> dict:
    r = {"method": method, **summary}
    r["parameters"] = getattr(est, "num_parameters", None)
    return r


def evaluate_row(run: CompareRun, tab: BenchmarkTables, m: MethodSpec) -> None:
    """``m``'s row on ``tab.bench`` (an absent method's row says why), its notes, Table 2 rows and overlays."""
    b, name = tab.bench, m.name
    est, why = run.built[name]
    if est is None:
        tab.rows.append({"method": name, "absent": why})
        return
    logger.info(f"== {b.name}: {name}")
    m_steps = _min_steps(tab.max_steps, m.max_steps)
    m_cal_steps = _min_steps(tab.cal_steps, m.max_steps)
    key = run_key(m, b, b.skip, m_steps, run.data[b.name], m_cal_steps if tab.cal_seqs is not None else None)
    calibrate_fn = functools.partial(calibrated, name=name, b=b, cal_seqs=tab.cal_seqs, cache=run.cal_cache,
                                     max_steps=m_cal_steps)
    try:
        ev, info = _evaluate_cached(run, m, b, tab.seqs, b.name, key, b.skip, m_steps, calibrate_fn)
    except Exception as e:  # noqa: BLE001 - one failed evaluation must not stop the comparison
        traceback.print_exc()
        tab.rows.append({"method": name, "absent": f"evaluation failed: {type(e).__name__}: {e}"})
        return
    if info.get("scale_note"):
        tab.scaled.append(f"{name} {info['scale_note']}")
    whole = m_steps == tab.max_steps  # Table 2 and the overlays compare whole trajectories only
    row = _row(name if whole else f"{name} (first {m_steps} steps)", ev.summary, est)
    tab.rows.append(row)
    tab.timed.append((row, est, m_steps))
    if info.get("counts_note"):  # e.g. the hybrid: pairs it re-matched with the full window
        tab.notes.append(f"- {row['method']}: {info['counts_note']}\n")
        logger.info(f"{name}: {info['counts_note']}")
    for why in [*ev.failures, *ev.summary.get("metric_errors", [])]:
        tab.notes.append(f"- {row['method']}: not scored: {why}\n")
    if whole:
        tab.per_seq[name] = ev.rows
        if not run.cfg.overlay_methods or name in run.cfg.overlay_methods:
            for r in ev.results:
                tab.trajs.setdefault(r.name, {})[name] = r.est_poses()


def time_rows(run: CompareRun, tab: BenchmarkTables) -> None:
    """The benchmark's rows timed again taking turns (``timing.time_in_turns``): a row's ``ms_per_pair`` (and
    ``pairs_per_s``) become its time over the turns' pairs, its run's own time stays as ``run_ms_per_pair``."""
    b = tab.bench
    # a method whose first pairs of a sequence pay for work its others reuse (``per_sequence_setup``: a sigma chosen
    # per sequence) would be timed without it: such a row keeps its run's time
    setup = [row["method"] for row, est, _ in tab.timed if getattr(est, "per_sequence_setup", False)]
    entries = [(row["method"], est, row.get("ms_per_pair"), steps) for row, est, steps in tab.timed
               if row["method"] not in setup]
    logger.info(f"== {b.name}: timing {len(entries)} rows in turns")
    rounds = run.cfg.timing_rounds
    got = time_in_turns(entries, tab.seqs, b.skip, rounds, run.cfg.timing_max_turn_s)
    for row, _, _ in tab.timed:
        t = got.get(row["method"])
        row["run_ms_per_pair"] = row.get("ms_per_pair")
        if t is None:
            continue
        row["ms_per_pair"] = t["ms_per_pair"]
        row["pairs_per_s"] = 1e3 / t["ms_per_pair"] if t["ms_per_pair"] > 0 else None
    untimed = [row["method"] for row, _, _ in tab.timed if row["method"] not in got and row["method"] not in setup]
    tab.notes.append(
        f"- ms/pair and pairs/s: timed again after every row had run, the rows taking turns in a rotating order "
        f"on the same pairs ({rounds} blocks of up to {MAX_PAIRS} pairs spread over the benchmark's sequences; a "
        f"row slower than {run.cfg.timing_max_turn_s:g} s a turn on the first pairs of each block; "
        f"{cpu_cores()} threads): a row's time over those pairs; run ms/pair is the row's own run"
        + (f"; not timed in turns (a turn failed): {', '.join(untimed)}" if untimed else "")
        + (f"; its run's time kept (per-sequence work a turn would not repeat): {', '.join(setup)}" if setup else "")
        + "\n")


def evaluate_skip(run: CompareRun, m: MethodSpec, b: BenchmarkSpec, seqs, k: int, max_steps: int | None) -> None:
    """One point of the frame-skip study: ``m`` on every ``k``-th scan of ``b`` (no calibration)."""
    logger.info(f"== skip study {b.name}: {m.name}, skip {k}")
    k_steps = _min_steps(max_steps, m.max_steps)
    key = run_key(m, b, k, k_steps, run.data[b.name], None)
    try:
        ev, _ = _evaluate_cached(run, m, b, seqs, f"{b.name}-skip{k}", key, k, k_steps)
    except Exception as e:  # noqa: BLE001
        logger.info(f"{m.name} skip {k} failed: {e}")
        return
    step = _mean_step_m(seqs, k, max_steps)
    run.skip_points.setdefault(b.name, {}).setdefault(m.name, []).append((step, ev.summary))
    run.skip_rows.append({"benchmark": b.name, "skip": k, "mean_step_m": step,
                          **_row(m.name, ev.summary, run.built[m.name].estimator)})


def _mean_step_m(sequences, skip: int, max_steps) -> float:
    lens = []
    for s in sequences:
        if s.poses is None:
            continue
        idx = select_indices(len(s), skip, max_steps)
        lens.append(np.linalg.norm(np.diff(s.poses[idx, :2], axis=0), axis=1))
    return float(np.concatenate(lens).mean()) if lens else float("nan")


# ---- the files


def _calibration_note(tab: BenchmarkTables) -> str:
    c = tab.bench.calibration
    if tab.cal_seqs is None:
        return f"- covariances not calibrated: `{c.data}` split `{c.split}` is missing\n"
    return (f"- covariances scaled to mean NEES 3 on `{c.data}` split `{c.split}` ("
            f"{f'first {tab.cal_steps}' if tab.cal_steps else 'all'} steps per sequence; `gridodom.calibration`): "
            + (", ".join(tab.scaled) if tab.scaled else "none applicable") + "\n")


def write_benchmark_tables(run: CompareRun, tab: BenchmarkTables) -> None:
    """``<benchmark>.md`` (with the method notes), ``.csv`` and, if asked for, ``-table2.md``; its index line."""
    b, out, seqs = tab.bench, run.out, tab.seqs
    heading = (f"# {b.name}: {b.description}\n\n{run.provenance} Split `{b.split}`, skip {b.skip}, "
               f"max steps {tab.max_steps or 'all'}; {len(seqs)} sequence(s), {sum(len(s) for s in seqs)} scans.\n\n")
    notes = ([_calibration_note(tab)] if b.calibration is not None else []) + tab.notes
    atomic_write_text(out / f"{b.name}.md", heading + table_markdown(tab.rows) + method_notes(tab.rows, run.methods)
                      + ("\nOn this benchmark:\n\n" + "".join(notes) if notes else ""))
    atomic_write_text(out / f"{b.name}.csv", table_csv(tab.rows))
    run.index.append(f"- [{b.name}]({b.name}.md): {b.description}\n")
    if b.table2:
        shown = [m for m in tab.per_seq if m in ("gridnet", "seed001", "csm-exhaustive", "csm-bnb", "hybrid")]
        atomic_write_text(out / f"{b.name}-table2.md",
                          f"# {b.name}: the first paper's Table 2 layout\n\n{run.provenance}\n\n"
                          "RMS drift over the trajectory and end-of-trajectory error (position m, heading deg).\n\n"
                          + table2_markdown(tab.per_seq, shown))


def plot_benchmark(run: CompareRun, tab: BenchmarkTables) -> None:
    """The bar chart, drift against time (linked from the index) and one overlay per sequence."""
    b, out = tab.bench, run.out
    plot_bars(out / f"{b.name}-bars.png", tab.rows, f"{b.name}: per-step error and speed")
    if plot_drift_vs_time(out / f"{b.name}-drift-vs-time.png", tab.rows,
                          f"{b.name}: drift against time per pair, one point per method"):
        run.index.append(f"  - [{b.name}: drift against time per pair]({b.name}-drift-vs-time.png)\n")
    for s in tab.seqs:
        if s.name in tab.trajs:
            idx = select_indices(len(s), b.skip, tab.max_steps)
            plot_overlay(out / "trajectories" / f"{b.name}-{s.name}.png", s, tab.trajs[s.name], idx,
                         f"{b.name} / {s.name}: all methods")


def write_skip_study(run: CompareRun) -> None:
    cols = (("benchmark", "benchmark"), ("skip", "skip"), ("mean_step_m", "mean step m"), *TABLE_COLUMNS)
    atomic_write_text(run.out / "frame-skip.md", "# Frame-skip study\n\n" + run.provenance + "\n\n"
                      + table_markdown(run.skip_rows, cols))
    atomic_write_text(run.out / "frame-skip.csv", table_csv(run.skip_rows, cols))
    run.index.append("- [frame-skip](frame-skip.md): every 1, 2, 4, 8 scans\n")
    if run.cfg.plots:
        plot_skip_study(run.out / "frame-skip.png", run.skip_points)


def write_headline(run: CompareRun) -> None:
    """``headline.md``, first in the index: every method on every benchmark in a short table each."""
    atomic_write_text(run.out / "headline.md", headline_markdown(run.results, run.benches, run.provenance,
                                                                 run.cfg.methods))
    run.index.insert(2, "- [headline](headline.md): per-step error, 10 m segment drift, end error and speed of "
                        "every method on every benchmark\n")
