"""Every method on every benchmark: the drift comparison tables and plots.

``python -m gridodom.compare --config configs/benchmark.yaml [--out results] [--quick]``

Steps:

1. make sure each benchmark's data set exists (build it with the command its
   config names, e.g. the simulator or the CARMEN importer);
2. make sure each method can be built: a learned method whose checkpoint is
   missing is trained first with the command its config names, or its row says
   why it is absent;
3. run every method on every benchmark through ``gridodom.evaluation`` (one
   evaluation loop, one set of metrics) and keep each run's files
   (``metrics.json``, trajectories) under ``runs/compare/<benchmark>/<method>/``
   (``runs/compare-quick/`` for ``--quick``);
4. write per-benchmark tables (markdown and CSV), the first paper's Table 2
   layout, the frame-skip study (error against step length), trajectory
   overlays and a bar chart of per-step error and speed into ``results/``.

Methods are named in the config by a factory ``"module:callable"`` that
returns a ``PairEstimator``, so gridodom never imports ``baselines``: the
config says where each method lives.
"""

from __future__ import annotations

import argparse
import csv
import functools
import importlib
import io
import math
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gridodom.calibration import ScaledCovariance, calibrate
from gridodom.cli import load_sequences, run_main
from gridodom.config import load_config, save_config, to_dict
from gridodom.errors import ConfigError, GridodomError
from gridodom.evaluation import evaluate, select_indices
from gridodom.interrupt import Interrupted, graceful_stop
from gridodom.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from gridodom.report import format_value, machine_info, write_evaluation
from gridodom.runcache import code_version, data_digest, file_digest, forget_run, load_run, save_run

__all__ = ["BenchmarkSpec", "CalibrationSpec", "MethodSpec", "SkipStudy", "CompareConfig", "compare", "main"]


@dataclass
class CalibrationSpec:
    """Where a benchmark's covariance scales are learned (``gridodom.calibration``): never its own split."""

    data: str  # dataset folder of the same sensor (e.g. the simulator's, for the simulated hard cases)
    split: str = "val"
    max_steps: int | None = 300  # steps per sequence


@dataclass
class BenchmarkSpec:
    name: str  # e.g. "sim", "freiburg-079"
    data: str  # dataset folder (relative to the working directory)
    split: str = "test"  # which split of the data set to evaluate ("all" for a single log)
    build: list[str] = field(default_factory=list)  # `python -m ...` arguments that build the data when missing
    skip: int = 1  # use every K-th scan
    max_steps: int | None = None  # evaluate only the first N steps of each sequence
    methods: list[str] = field(default_factory=list)  # only these methods (empty: all)
    description: str = ""  # one line for the table's heading
    table2: bool = False  # also write the first paper's Table 2 layout for this benchmark
    # scale every method's covariance by the factor that makes its mean NEES 3 on this split (None: as is)
    calibration: CalibrationSpec | None = None


@dataclass
class MethodSpec:
    name: str  # row name in the tables
    factory: str  # "module:callable" returning a PairEstimator
    args: dict = field(default_factory=dict)  # keyword arguments of the factory
    checkpoint: str = ""  # file the method needs (passed as args["checkpoint"]); trained when missing
    train: list[str] = field(default_factory=list)  # `python -m ...` arguments that make the checkpoint
    benchmarks: list[str] = field(default_factory=list)  # only on these benchmarks (empty: all)
    description: str = ""
    max_steps: int | None = None  # at most N steps per sequence (a slow reference method); its row says so


@dataclass
class SkipStudy:
    benchmarks: list[str] = field(default_factory=list)  # benchmarks to take every 1, 2, 4, 8 scans of
    skips: list[int] = field(default_factory=lambda: [1, 2, 4, 8])
    methods: list[str] = field(default_factory=list)  # only these methods (empty: all)
    max_steps: int | None = None


@dataclass
class CompareConfig:
    out: str = "results"  # tables and plots
    runs: str = "runs/compare"  # per-run evaluation folders
    benchmarks: list[BenchmarkSpec] = field(default_factory=list)
    methods: list[MethodSpec] = field(default_factory=list)
    skip_study: SkipStudy = field(default_factory=SkipStudy)
    quick_max_steps: int = 40  # --quick: steps per sequence
    quick_benchmarks: list[str] = field(default_factory=list)  # --quick: only these (empty: all)
    plots: bool = True
    overlay_methods: list[str] = field(default_factory=list)  # methods drawn in the trajectory overlays (empty: all)
    readme_benchmarks: list[str] = field(default_factory=lambda: ["sim", "freiburg-079"])  # in README's headline


TABLE_COLUMNS = (
    ("method", "method"), ("steps", "steps"), ("rms_trans_m", "RMS m"), ("rms_rot_deg", "RMS deg"),
    ("mae_dx_m", "MAE dx m"), ("mae_dy_m", "MAE dy m"), ("mae_dtheta_deg", "MAE dth deg"),
    ("fail_rate", "fail"), ("drift_rms_m", "drift RMS m"), ("drift_rms_deg", "drift RMS deg"),
    ("end_trans_m", "end m"), ("end_rot_deg", "end deg"), ("end_pct", "end %"),
    ("seg2_trans_pct", "seg2 %"), ("seg5_trans_pct", "seg5 %"), ("seg10_trans_pct", "seg10 %"),
    ("seg20_trans_pct", "seg20 %"), ("seg2_rot_deg_per_m", "seg2 deg/m"),
    ("seg5_rot_deg_per_m", "seg5 deg/m"), ("seg10_rot_deg_per_m", "seg10 deg/m"),
    ("seg20_rot_deg_per_m", "seg20 deg/m"), ("nees_mean", "NEES"), ("cov95_coverage", "cov95"),
    ("ms_per_pair", "ms/pair"), ("cpu_ms_per_pair", "CPU ms/pair"), ("pairs_per_s", "pairs/s"),
    ("parameters", "params"),
)


def resolve_factory(spec: str):
    """``"package.module:attr.attr"`` -> the callable it names."""
    if ":" not in spec:
        raise ConfigError(f"factory {spec!r}: expected 'module:callable'")
    mod, attr = spec.split(":", 1)
    try:
        obj = importlib.import_module(mod)
    except ImportError as e:
        raise ConfigError(f"factory {spec!r}: cannot import {mod} ({e})") from e
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"factory {spec!r}: {obj!r} has no attribute {part!r}")
        obj = getattr(obj, part)
    return obj


def _python_m(args: list[str], log) -> None:
    cmd = [sys.executable, "-m", *args]
    log("running: " + " ".join(cmd))
    child = subprocess.Popen(cmd)
    try:
        code = child.wait()
    except Interrupted as e:  # pass the stop on, so that a training run writes its checkpoint before it ends
        if e.signum == signal.SIGTERM:  # Ctrl-C's SIGINT reaches the child itself (same process group)
            child.send_signal(signal.SIGTERM)
        try:
            child.wait(timeout=300)
        except subprocess.TimeoutExpired:
            child.kill()
        raise
    if code != 0:
        raise GridodomError(f"command failed with exit code {code}: {' '.join(cmd)}")


def ensure_data(b: BenchmarkSpec, log=print) -> Path:
    path = Path(b.data)
    if not (path / "manifest.json").is_file() and not path.is_file():
        if not b.build:
            raise GridodomError(f"benchmark {b.name}: {path} missing and no build command configured")
        _python_m(b.build, log)
        if not (path / "manifest.json").is_file():
            raise GridodomError(f"benchmark {b.name}: build command did not produce {path}/manifest.json")
    return path


def build_method(m: MethodSpec, allow_train: bool, log=print):
    """The estimator of ``m`` or a reason string why it is absent."""
    args = dict(m.args)
    if m.checkpoint:
        ck = Path(m.checkpoint)
        if not ck.is_file():
            if not m.train:
                return None, f"checkpoint {ck} missing (no training command configured)"
            if not allow_train:
                return None, f"checkpoint {ck} missing; train it with `python -m {' '.join(m.train)}`"
            try:
                _python_m(m.train, log)
            except GridodomError as e:
                return None, f"training failed: {e}"
            if not ck.is_file():
                return None, f"training did not write {ck}"
        args["checkpoint"] = str(ck)
    try:
        return resolve_factory(m.factory)(**args), ""
    except ImportError as e:
        return None, f"not installed ({e})"
    except Exception as e:  # noqa: BLE001 - one broken method must not stop the comparison
        log(f"{m.name}: cannot build: {type(e).__name__}: {e}")
        return None, f"cannot build: {type(e).__name__}: {e}"


def calibrated(est, name: str, b: BenchmarkSpec, cal_seqs, cache: dict, max_steps, log=print):
    """``est`` with its covariance scaled as fitted on ``b.calibration``'s split, and a note; cached per split.

    Methods without a covariance (or whose evaluation there fails) are returned as they are.
    """
    c = b.calibration
    if c is None or cal_seqs is None:
        return est, ""
    key = (name, c.data, c.split, b.skip, max_steps)
    if key not in cache:
        try:
            _, scale, ev = calibrate(est, cal_seqs, b.skip, max_steps, log=log)
            cache[key] = (scale, ev.summary["steps"])
        except Exception as e:  # noqa: BLE001
            log(f"{name}: calibration on {c.data} {c.split} failed: {type(e).__name__}: {e}")
            cache[key] = (None, 0)
    scale, steps = cache[key]
    if scale is None:
        return est, ""
    log(f"{name}: covariance x {scale:.3g} (mean NEES 3 on {c.data} split {c.split}, {steps} steps)")
    return ScaledCovariance(est, scale), f"x {scale:.3g}"


def _row(method: str, summary: dict, est) -> dict:
    r = {"method": method, **summary}
    r["parameters"] = getattr(est, "num_parameters", None)
    return r


def _cell(v, key):
    if key == "parameters":
        return "-" if v is None else f"{int(v):,}"
    return format_value(v, key)


def table_markdown(rows: list[dict], columns=TABLE_COLUMNS) -> str:
    head = "| " + " | ".join(c[1] for c in columns) + " |"
    sep = "|" + "|".join(" --- " for _ in columns) + "|"
    body = []
    for r in rows:
        if r.get("absent"):
            body.append("| " + r["method"] + " | " + f"absent: {r['absent']}" + " |" * (len(columns) - 1))
        else:
            body.append("| " + " | ".join(_cell(r.get(k), k) for k, _ in columns) + " |")
    return "\n".join([head, sep, *body]) + "\n"


def table_csv(rows: list[dict], columns=TABLE_COLUMNS) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow([k for k, _ in columns] + ["absent"])
    for r in rows:
        vals = []
        for k, _ in columns:
            v = r.get(k)
            vals.append("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v)
        w.writerow(vals + [r.get("absent", "")])
    return buf.getvalue()


def table2_markdown(per_seq: dict[str, list[dict]], methods: list[str]) -> str:
    """The first paper's Table 2: RMS drift and end-of-trajectory error per test trajectory."""
    head = "| trajectory | " + " | ".join(f"{m} RMS (m, deg) | {m} end (m, deg)" for m in methods) + " |"
    sep = "|" + "|".join(" --- " for _ in range(1 + 2 * len(methods))) + "|"
    names = []
    for m in methods:
        for r in per_seq.get(m, []):
            if r["name"] not in names:
                names.append(r["name"])
    body = []
    for n in names:
        cells = [n]
        for m in methods:
            r = next((x for x in per_seq.get(m, []) if x["name"] == n), None)
            if r is None:
                cells += ["-", "-"]
            else:
                cells.append(f"{_cell(r['drift_rms_m'], 'drift_rms_m')}, {_cell(r['drift_rms_deg'], 'x')}")
                cells.append(f"{_cell(r['end_trans_m'], 'end_trans_m')}, {_cell(r['end_rot_deg'], 'x')}")
        body.append("| " + " | ".join(cells) + " |")
    return "\n".join([head, sep, *body]) + "\n"


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def plot_overlay(path: Path, seq, trajectories: dict[str, np.ndarray], idx, title: str) -> None:
    """Every method's chained trajectory over the reference, with a faint scan map."""
    from gridodom.report import plot_trajectory

    names = list(trajectories)
    first = trajectories[names[0]]
    plot_trajectory(path, seq, first, idx, title, other={n: trajectories[n] for n in names[1:]}, label=names[0])


def plot_bars(path: Path, rows: list[dict], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if not r.get("absent") and r.get("rms_trans_m") is not None]
    if not rows:
        return
    names = [r["method"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=100)
    for ax, key, label in zip(axes, ("rms_trans_m", "rms_rot_deg", "ms_per_pair"),
                              ("per-step RMS [m]", "per-step RMS [deg]", "ms per pair (log)")):
        vals = [r.get(key) if r.get(key) is not None else np.nan for r in rows]
        ax.bar(range(len(vals)), vals, color=[f"C{i}" for i in range(len(vals))])
        ax.set_xticks(range(len(vals)), names, rotation=40, ha="right", fontsize=8)
        ax.set_title(label, fontsize=9)
        if key == "ms_per_pair":
            ax.set_yscale("log")
        ax.grid(True, axis="y", lw=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    atomic_write_bytes(path, _png(fig))


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points (cost, error) that no other point beats on both, by increasing cost."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot_drift_vs_time(path: Path, rows: list[dict], title: str) -> bool:
    """10 m segment drift (% of distance) against wall time per pair (log), one point per method, with the
    Pareto front; False when fewer than two methods have both figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = [(r["method"], r.get("ms_per_pair"), r.get("seg10_trans_pct")) for r in rows if not r.get("absent")]
    pts = [(n, t, d) for n, t, d in pts if t is not None and d is not None and math.isfinite(t) and math.isfinite(d)
           and t > 0]
    if len(pts) < 2:
        return False
    front = pareto_front([(t, d) for _, t, d in pts])
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    for k, (n, t, d) in enumerate(pts):
        on = k in front
        ax.plot(t, d, "o", ms=7 if on else 5, color=f"C{k % 10}", mec="k" if on else "none")
        ax.annotate(n, (t, d), textcoords="offset points", xytext=(5, 4), fontsize=7,
                    fontweight="bold" if on else "normal")
    fx = [pts[i][1] for i in front]
    fy = [pts[i][2] for i in front]
    ax.step(fx, fy, where="post", color="0.3", lw=1.0, ls="--", label="Pareto front (nothing is faster and drifts less)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per pair [ms] (log)")
    ax.set_ylabel("10 m segment drift [% of distance] (log)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    atomic_write_bytes(path, _png(fig))
    return True


def plot_skip_study(path: Path, study: dict[str, dict[str, list[tuple[float, dict]]]]) -> None:
    """Per benchmark: per-step RMS (m, deg) against mean step length, one line per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    benches = list(study)
    if not benches:
        return
    fig, axes = plt.subplots(len(benches), 2, figsize=(11, 3.8 * len(benches)), dpi=100, squeeze=False)
    for bi, b in enumerate(benches):
        for k, (key, label) in enumerate((("rms_trans_m", "per-step RMS [m]"), ("rms_rot_deg", "per-step RMS [deg]"))):
            ax = axes[bi, k]
            for mi, (m, pts) in enumerate(study[b].items()):
                pts = sorted(pts, key=lambda p: p[0])
                xs = [p[0] for p in pts]
                ys = [p[1].get(key) if p[1].get(key) is not None else np.nan for p in pts]
                ax.plot(xs, ys, "o-", color=f"C{mi}", label=m, lw=1.2, ms=4)
            ax.set_xlabel("mean reference step length [m]")
            ax.set_ylabel(label)
            ax.set_yscale("log")
            ax.set_title(f"{b}: error against step length (skip 1, 2, 4, 8)", fontsize=9)
            ax.grid(True, lw=0.3, which="both")
            ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write_bytes(path, _png(fig))


def run_key(m: MethodSpec, b: BenchmarkSpec, skip: int, max_steps: int | None, data_path,
            cal_steps: int | None) -> dict:
    """What a saved evaluation of ``m`` on ``b`` must have been made with to be reused
    (``gridodom.runcache``): configs, the digests of the data and of every file the method reads, the code."""
    method = {k: v for k, v in to_dict(m).items() if k != "description"}
    files = {}
    for v in [m.checkpoint, *m.args.values()]:
        if isinstance(v, str) and v and Path(v).is_file():
            files[v] = file_digest(v)
    cal = None
    if b.calibration is not None and cal_steps is not None:
        cal = {**to_dict(b.calibration), "max_steps": cal_steps, "digest": data_digest(b.calibration.data)}
    return {"method": method, "benchmark": {"name": b.name, "data": b.data, "split": b.split},
            "skip": skip, "max_steps": max_steps, "calibration": cal, "data": data_digest(data_path),
            "files": files, "code": code_version()}


def evaluate_method(est, m: MethodSpec, b: BenchmarkSpec, seqs, folder: Path, key: dict, skip: int,
                    max_steps: int | None, calibrate_fn=None, log=print) -> tuple:
    """(Evaluation, info) of ``est`` on ``seqs``: reused from ``folder`` when saved under ``key``, else run
    (after ``calibrate_fn(est) -> (est, note)``) with its estimates, files and run record written there."""
    saved = load_run(folder, key)
    if saved is not None:
        ev, info = saved
        log(f"{m.name}: reused the saved estimates in {folder} (same configs, data and code)")
        return ev, {**info, "reused": True}
    forget_run(folder)
    note = ""
    if calibrate_fn is not None:
        est, note = calibrate_fn(est)
    if hasattr(est, "reset_counts"):
        est.reset_counts()
    ev = evaluate(est, seqs, skip, max_steps, progress=True, log=log, estimates_dir=folder / "estimates")
    write_evaluation(folder, ev, seqs, {"method": to_dict(m), "benchmark": to_dict(b)}, skip=skip,
                     max_steps=max_steps, plots=False)
    info = {"scale_note": note, "counts_note": est.counts_note() if hasattr(est, "counts_note") else ""}
    save_run(folder, key, ev, info)
    return ev, info


def _calibration_sequences(b: BenchmarkSpec, log=print):
    """The sequences ``b`` calibrates on (None: no calibration, or its data are missing)."""
    c = b.calibration
    if c is None:
        return None
    if Path(c.data).resolve() == Path(b.data).resolve() and c.split == b.split:
        raise ConfigError(f"benchmark {b.name}: calibration on the evaluated split itself ({c.data} {c.split})")
    try:
        return load_sequences([c.data], c.split)
    except GridodomError as e:
        log(f"benchmark {b.name}: no calibration ({e})")
        return None


def _min_steps(a: int | None, b: int | None) -> int | None:
    return b if a is None else a if b is None else min(a, b)


def _runs_on(m: MethodSpec, b: BenchmarkSpec) -> bool:
    return not ((b.methods and m.name not in b.methods) or (m.benchmarks and b.name not in m.benchmarks))


HEADLINE_COLUMNS = (
    ("method", "method"), ("rms_trans_m", "RMS m"), ("rms_rot_deg", "RMS deg"), ("fail_rate", "fail"),
    ("seg10_trans_pct", "seg10 %"), ("seg10_rot_deg_per_m", "seg10 deg/m"), ("end_trans_m", "end m"),
    ("end_pct", "end %"), ("nees_mean", "NEES"), ("ms_per_pair", "ms/pair"), ("cpu_ms_per_pair", "CPU ms/pair"),
)


def method_notes(rows: list[dict], methods: dict[str, MethodSpec]) -> str:
    """The descriptions of the methods in ``rows`` (what each is, what it cannot cover), as a list."""
    lines = []
    for r in rows:
        name = r["method"].split(" (first ")[0]
        m = methods.get(name)
        if m is not None and m.description:
            lines.append(f"- {name}: {m.description}\n")
    return ("\n" + "".join(lines)) if lines else ""


def headline_markdown(results: dict[str, list[dict]], benches: list[BenchmarkSpec], provenance: str,
                      methods: list[MethodSpec] = ()) -> str:
    """One short table per benchmark: the figures that answer "which drifts least, at what cost?"."""
    parts = ["# Headline: every method on every benchmark\n\n", provenance, "\n\n",
             "Per-step RMS error, failure rate, 10 m segment drift (translation % of distance, heading deg per m), "
             "end-of-trajectory error (m and % of path), mean NEES (3 = calibrated) and time per pair: wall-clock "
             "(ms/pair) and CPU time of all the process's threads (CPU ms/pair; above ms/pair where a method "
             "uses more than one core). "
             "Full tables (MAE, 2/5/20 m segments, coverage, pairs/s, parameters) are in each benchmark's file.\n"]
    for b in benches:
        if b.name not in results:
            continue
        parts.append(f"\n## {b.name}\n\n{b.description}\n\n")
        parts.append(table_markdown(results[b.name], HEADLINE_COLUMNS))
        parts.append(method_notes(results[b.name], {m.name: m for m in methods}))
    return "".join(parts)


README_START, README_END = "<!-- headline:start -->", "<!-- headline:end -->"


def update_readme(path, results: dict[str, list[dict]], benches: list[BenchmarkSpec], provenance: str,
                  methods: list[MethodSpec], names: list[str]) -> bool:
    """Replace the block between the headline markers of the README at ``path`` with the headline tables of
    the benchmarks ``names``; False (nothing written) when the file has no such block."""
    path = Path(path)
    text = path.read_text() if path.is_file() else ""
    if README_START not in text or README_END not in text:
        return False
    parts = [provenance, "\n"]
    for b in benches:
        if b.name in names and b.name in results:
            parts.append(f"\n### {b.name}\n\n{b.description}\n\n")
            parts.append(table_markdown(results[b.name], HEADLINE_COLUMNS))
            parts.append(method_notes(results[b.name], {m.name: m for m in methods}))
    head, rest = text.split(README_START, 1)
    tail = rest.split(README_END, 1)[1]
    atomic_write_text(path, head + README_START + "\n" + "".join(parts) + README_END + tail)
    return True


def _mean_step_m(sequences, skip: int, max_steps) -> float:
    lens = []
    for s in sequences:
        if s.poses is None:
            continue
        idx = select_indices(len(s), skip, max_steps)
        lens.append(np.linalg.norm(np.diff(s.poses[idx, :2], axis=0), axis=1))
    return float(np.concatenate(lens).mean()) if lens else float("nan")


def compare(cfg: CompareConfig, quick: bool = False, allow_train: bool = True, command: str = "",
            config_path: str = "", log=print, readme=None) -> dict:
    """Run the comparison; returns {benchmark: rows}. Writes tables and plots into ``cfg.out``."""
    out = Path(cfg.out)
    runs = Path(cfg.runs)
    out.mkdir(parents=True, exist_ok=True)
    machine = machine_info("cpu")
    methods = {m.name: m for m in cfg.methods}
    if len(methods) != len(cfg.methods):
        raise ConfigError("method names in the config must be unique")
    benches = [b for b in cfg.benchmarks if not (quick and cfg.quick_benchmarks and b.name not in cfg.quick_benchmarks)]
    data: dict[str, Path | GridodomError] = {}
    for b in benches:  # data first: a method's training may need a benchmark's data (fine-tuning)
        try:
            data[b.name] = ensure_data(b, log)
        except GridodomError as e:
            data[b.name] = e
    built: dict[str, tuple] = {}
    for m in cfg.methods:
        if not any(_runs_on(m, b) for b in benches):
            continue  # only build (and train) what the selected benchmarks use
        built[m.name] = build_method(m, allow_train, log)
        if built[m.name][1]:
            log(f"{m.name}: absent ({built[m.name][1]})")
    stamp = time.strftime("%Y-%m-%d %H:%M")
    provenance = (f"Written by `{command}` (config `{config_path}`) on {stamp}; machine: {machine['cpu']}, "
                  f"{machine['threads']} threads, device {machine['device']}.")
    results: dict[str, list[dict]] = {}
    cal_cache: dict = {}
    reused: list[str] = []  # evaluations taken from a previous run's saved estimates
    index = ["# Benchmark results\n", provenance + "\n"]
    for b in benches:
        try:
            if isinstance(data[b.name], GridodomError):
                raise data[b.name]
            seqs = load_sequences([data[b.name]], b.split)
        except GridodomError as e:
            log(f"benchmark {b.name} skipped: {e}")
            index.append(f"- {b.name}: skipped ({e})\n")
            continue
        max_steps = cfg.quick_max_steps if quick else b.max_steps
        rows, per_seq, trajs, counted, scaled = [], {}, {}, [], []
        cal_seqs = _calibration_sequences(b, log)
        cal_steps = cfg.quick_max_steps if quick else (b.calibration.max_steps if b.calibration else None)
        for name, m in methods.items():
            if not _runs_on(m, b):
                continue
            est, why = built[name]
            if est is None:
                rows.append({"method": name, "absent": why})
                continue
            log(f"== {b.name}: {name}")
            m_steps = _min_steps(max_steps, m.max_steps)
            m_cal_steps = _min_steps(cal_steps, m.max_steps)
            key = run_key(m, b, b.skip, m_steps, data[b.name], m_cal_steps if cal_seqs is not None else None)
            try:
                ev, info = evaluate_method(est, m, b, seqs, runs / b.name / name, key, b.skip, m_steps,
                                           functools.partial(calibrated, name=name, b=b, cal_seqs=cal_seqs,
                                                             cache=cal_cache, max_steps=m_cal_steps, log=log),
                                           log)
            except Exception as e:  # noqa: BLE001
                traceback.print_exc()
                rows.append({"method": name, "absent": f"evaluation failed: {type(e).__name__}: {e}"})
                continue
            if info.get("reused"):
                reused.append(f"{b.name}/{name}")
            if info.get("scale_note"):
                scaled.append(f"{name} {info['scale_note']}")
            rows.append(_row(name if m_steps == max_steps else f"{name} (first {m_steps} steps)", ev.summary, est))
            if info.get("counts_note"):  # e.g. the hybrid: pairs it re-matched with the full window
                counted.append(f"- {rows[-1]['method']}: {info['counts_note']}\n")
                log(f"{name}: {info['counts_note']}")
            for why in [*ev.failures, *ev.summary.get("metric_errors", [])]:
                counted.append(f"- {rows[-1]['method']}: not scored: {why}\n")
            if m_steps == max_steps:  # Table 2 compares whole trajectories only
                per_seq[name] = ev.rows
            if m_steps == max_steps and (not cfg.overlay_methods or name in cfg.overlay_methods):
                for r in ev.results:  # overlays: methods run on the whole benchmark
                    trajs.setdefault(r.name, {})[name] = r.est_poses()
        results[b.name] = rows
        heading = f"# {b.name}: {b.description}\n\n{provenance} Split `{b.split}`, skip {b.skip}, " \
                  f"max steps {max_steps or 'all'}; {len(seqs)} sequence(s), " \
                  f"{sum(len(s) for s in seqs)} scans.\n\n"
        if b.calibration is not None:
            c = b.calibration
            if cal_seqs is None:
                counted.insert(0, f"- covariances not calibrated: `{c.data}` split `{c.split}` is missing\n")
            else:
                counted.insert(0, f"- covariances scaled to mean NEES 3 on `{c.data}` split `{c.split}` ("
                                  f"{f'first {cal_steps}' if cal_steps else 'all'} steps per sequence; "
                                  "`gridodom.calibration`): "
                                  + (", ".join(scaled) if scaled else "none applicable") + "\n")
        atomic_write_text(out / f"{b.name}.md", heading + table_markdown(rows) + method_notes(rows, methods)
                          + ("\nOn this benchmark:\n\n" + "".join(counted) if counted else ""))
        atomic_write_text(out / f"{b.name}.csv", table_csv(rows))
        index.append(f"- [{b.name}]({b.name}.md): {b.description}\n")
        if b.table2:
            shown = [m for m in per_seq if m in ("gridnet", "seed001", "csm-exhaustive", "csm-bnb", "hybrid")]
            atomic_write_text(out / f"{b.name}-table2.md",
                              f"# {b.name}: the first paper's Table 2 layout\n\n{provenance}\n\n"
                              "RMS drift over the trajectory and end-of-trajectory error (position m, heading deg).\n\n"
                              + table2_markdown(per_seq, shown))
        if cfg.plots:
            plot_bars(out / f"{b.name}-bars.png", rows, f"{b.name}: per-step error and speed")
            if plot_drift_vs_time(out / f"{b.name}-drift-vs-time.png", rows,
                                  f"{b.name}: drift against time per pair, one point per method"):
                index.append(f"  - [{b.name}: drift against time per pair]({b.name}-drift-vs-time.png)\n")
            for s in seqs:
                if s.name in trajs:
                    idx = select_indices(len(s), b.skip, max_steps)
                    plot_overlay(out / "trajectories" / f"{b.name}-{s.name}.png", s, trajs[s.name], idx,
                                 f"{b.name} / {s.name}: all methods")
    # frame-skip study
    st = cfg.skip_study
    study: dict[str, dict[str, list]] = {}
    skip_rows = []
    for bname in st.benchmarks:
        b = next((x for x in benches if x.name == bname), None)
        if b is None:
            continue
        try:
            if isinstance(data[b.name], GridodomError):
                raise data[b.name]
            seqs = load_sequences([data[b.name]], b.split)
        except GridodomError as e:
            log(f"skip study {bname} skipped: {e}")
            continue
        max_steps = cfg.quick_max_steps if quick else st.max_steps
        for name, (est, _) in built.items():
            if est is None or (st.methods and name not in st.methods):
                continue
            if not _runs_on(methods[name], b):
                continue
            for k in st.skips:
                log(f"== skip study {bname}: {name}, skip {k}")
                k_steps = _min_steps(max_steps, methods[name].max_steps)
                key = run_key(methods[name], b, k, k_steps, data[b.name], None)
                try:
                    ev, info = evaluate_method(est, methods[name], b, seqs, runs / f"{bname}-skip{k}" / name, key,
                                               k, k_steps, log=log)
                except Exception as e:  # noqa: BLE001
                    log(f"{name} skip {k} failed: {e}")
                    continue
                if info.get("reused"):
                    reused.append(f"{bname}-skip{k}/{name}")
                step = _mean_step_m(seqs, k, max_steps)
                study.setdefault(bname, {}).setdefault(name, []).append((step, ev.summary))
                skip_rows.append({"benchmark": bname, "skip": k, "mean_step_m": step, **_row(name, ev.summary, est)})
    if skip_rows:
        cols = (("benchmark", "benchmark"), ("skip", "skip"), ("mean_step_m", "mean step m"), *TABLE_COLUMNS)
        atomic_write_text(out / "frame-skip.md", "# Frame-skip study\n\n" + provenance + "\n\n"
                          + table_markdown(skip_rows, cols))
        atomic_write_text(out / "frame-skip.csv", table_csv(skip_rows, cols))
        index.append("- [frame-skip](frame-skip.md): every 1, 2, 4, 8 scans\n")
        if cfg.plots:
            plot_skip_study(out / "frame-skip.png", study)
    if results:
        atomic_write_text(out / "headline.md", headline_markdown(results, benches, provenance, cfg.methods))
        index.insert(2, "- [headline](headline.md): per-step error, 10 m segment drift, end error and speed of "
                        "every method on every benchmark\n")
        if readme is not None and not quick:
            if update_readme(readme, results, benches, provenance, cfg.methods, cfg.readme_benchmarks):
                log(f"wrote the headline tables into {readme}")
            else:
                log(f"{readme}: no {README_START} ... {README_END} block, not updated")
    if reused:
        index.append(f"\n{len(reused)} evaluation(s) reused from the saved estimates of an earlier run with the "
                     f"same configs, data and code: {', '.join(reused)}.\n")
        log(f"reused {len(reused)} saved evaluation(s): {', '.join(reused)}")
    atomic_write_text(out / "index.md", "".join(index))
    save_config(out / "benchmark-config.yaml", cfg)
    atomic_write_json(out / "summary.json", {"provenance": provenance, "machine": machine, "benchmarks": results,
                                             "skip_study": skip_rows})
    return results


def read_tum_poses(path) -> np.ndarray:
    """(N, 3) x, y, theta of a TUM file written by ``report.tum_text`` (planar: yaw from qz, qw)."""
    vals = np.loadtxt(path, ndmin=2)
    if vals.shape[1] != 8:
        raise GridodomError(f"{path}: expected 8 columns (t x y z qx qy qz qw), got {vals.shape[1]}")
    return np.c_[vals[:, 1], vals[:, 2], 2.0 * np.arctan2(vals[:, 6], vals[:, 7])]


def redraw_overlays(cfg: CompareConfig, log=print) -> int:
    """Trajectory overlays again from the saved runs (``cfg.runs``), without running any method."""
    import json

    n = 0
    runs, out = Path(cfg.runs), Path(cfg.out)
    for b in cfg.benchmarks:
        if not (runs / b.name).is_dir():
            continue
        seqs = load_sequences([Path(b.data)], b.split)
        order = [m.name for m in cfg.methods if not cfg.overlay_methods or m.name in cfg.overlay_methods]
        for s in seqs:
            trajs, idx = {}, None
            for name in order:
                d = runs / b.name / name
                tum = d / "trajectories" / f"{s.name}.tum"
                if not tum.is_file():
                    continue
                meta = json.loads((d / "metrics.json").read_text())
                if meta["config"]["method"].get("max_steps"):
                    continue  # a method run on part of the benchmark
                trajs[name] = read_tum_poses(tum)
                idx = select_indices(len(s), b.skip, b.max_steps)
            if trajs:
                plot_overlay(out / "trajectories" / f"{b.name}-{s.name}.png", s, trajs, idx,
                             f"{b.name} / {s.name}: all methods")
                n += 1
    log(f"redrew {n} trajectory overlays into {out / 'trajectories'}")
    summary = out / "summary.json"
    if summary.is_file():  # drift against time, from the rows the last full run wrote
        for name, rows in json.loads(summary.read_text())["benchmarks"].items():
            plot_drift_vs_time(out / f"{name}-drift-vs-time.png", rows,
                               f"{name}: drift against time per pair, one point per method")
        log(f"redrew the drift-against-time plots from {summary}")
    return n


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gridodom.compare", description=__doc__.split("\n")[0])
    p.add_argument("--config", default="configs/benchmark.yaml")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config field")
    p.add_argument("--out", default=None, help="tables and plots folder (default: config's out)")
    p.add_argument("--quick", action="store_true", help="few steps per sequence: a smoke run in minutes")
    p.add_argument("--no-train", action="store_true", help="do not train missing checkpoints; mark them absent")
    p.add_argument("--readme", default=None, metavar="README.md",
                   help="also write the headline tables between the headline markers of this file")
    p.add_argument("--redraw", action="store_true",
                   help="only redraw the trajectory overlays and drift plots from the saved runs and summary.json")
    a = p.parse_args(argv)
    cfg = load_config(CompareConfig, a.config, a.set)
    if a.out:
        cfg.out = a.out
    if a.quick and not any(x.startswith("runs=") for x in a.set):
        cfg.runs = cfg.runs.rstrip("/") + "-quick"  # a smoke run must not overwrite the full run's files
    if a.redraw:
        redraw_overlays(cfg)
        return 0
    command = "python -m gridodom.compare " + " ".join(argv if argv is not None else sys.argv[1:])
    with graceful_stop("raise"):
        try:
            res = compare(cfg, quick=a.quick, allow_train=not a.no_train, command=command.strip(),
                          config_path=a.config, readme=a.readme)
        except Interrupted as e:
            e.message = (f"the evaluations finished so far are saved under {cfg.runs}; run the same command "
                         "again and it reuses them")
            raise
    for bench, rows in res.items():
        print(f"\n## {bench}\n")
        print(table_markdown(rows, TABLE_COLUMNS[:13]))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
