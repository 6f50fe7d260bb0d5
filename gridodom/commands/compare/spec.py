"""The comparison's config (``configs/benchmark.yaml`` mirrors ``CompareConfig``) and the factories its rows name.

A method row names its factory by a name of ``baselines.methods.FACTORIES`` (``factory: csm``); an old
``"module:callable"`` string still works, with a warning, and is the way to name a method of your own.
"""

from __future__ import annotations

import importlib
import warnings
from dataclasses import dataclass, field

from baselines.methods import FACTORIES, factory
from gridodom.config import load_config
from gridodom.errors import ConfigError

__all__ = ["FAMILIES", "BenchmarkSpec", "CalibrationSpec", "MethodSpec", "SkipStudy", "CompareConfig",
           "load_compare_config", "resolve_factory", "method_factory", "factory_key", "runs_on"]

# what kind of method a row is (``family:``), and what that means; the README's "what to expect" table has one
# row per family and regime, in this order
FAMILIES = {
    "learned": "a network alone",
    "hybrid": "a network's estimate centring an exact matcher",
    "matcher": "the project's correlative scan matchers",
    "peer": "other projects' matchers (Karto, small_gicp, KISS-ICP)",
    "floor": "zero motion and raw odometry, for scale",
}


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
    build: list[str] = field(default_factory=list)  # `python -m` arguments (a module of COMMANDS first) building it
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
    factory: str  # a name of baselines.methods.FACTORIES (an old "module:callable" still works, with a warning)
    args: dict = field(default_factory=dict)  # keyword arguments of the factory
    checkpoint: str = ""  # file the method needs (passed as args["checkpoint"]); trained when missing
    train: list[str] = field(default_factory=list)  # `python -m` arguments (a module of COMMANDS first) making it
    benchmarks: list[str] = field(default_factory=list)  # only on these benchmarks (empty: all)
    description: str = ""  # one line: what the method is
    max_steps: int | None = None  # at most N steps per sequence (a slow reference method); its row says so
    family: str = ""  # one of FAMILIES ("": none, left out of the README's table)
    odometry: bool = False  # it takes the wheel odometry (the README's table keeps the two apart)

    def __post_init__(self):
        if self.family and self.family not in FAMILIES:
            raise ConfigError(f"method {self.name}: family {self.family!r} is not one of {', '.join(FAMILIES)}")


@dataclass
class SkipStudy:
    benchmarks: list[str] = field(default_factory=list)  # benchmarks to take every 1, 2, 4, 8 scans of
    skips: list[int] = field(default_factory=lambda: [1, 2, 4, 8])
    methods: list[str] = field(default_factory=list)  # only these methods (empty: all)
    max_steps: int | None = None


def _default_regimes() -> dict[str, list[str]]:
    return {"10 Hz sim": ["sim"], "10 Hz real": ["freiburg-079-last30"], "keyframe real": ["intel", "aces"]}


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
    # after a benchmark's rows ran, each is timed again, the rows taking turns on the same blocks of pairs for this
    # many rounds (0: off); its ms/pair is then its time over those pairs, the run's own stays as run_ms_per_pair
    # (gridodom/commands/compare/timing.py)
    timing_rounds: int = 0
    timing_max_turn_s: float = 3.0  # a slow row times fewer pairs a turn than the others, to take at most this
    overlay_methods: list[str] = field(default_factory=list)  # methods drawn in the trajectory overlays (empty: all)
    # the README's "what to expect" table: regime -> the benchmarks it averages over
    readme_regimes: dict[str, list[str]] = field(default_factory=_default_regimes)

    def __post_init__(self):
        if self.timing_rounds < 0 or not self.timing_max_turn_s > 0:
            raise ConfigError(f"timing_rounds must be >= 0 and timing_max_turn_s > 0, got {self.timing_rounds}, "
                              f"{self.timing_max_turn_s}")
        for regime, names in self.readme_regimes.items():
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise ConfigError(f"readme_regimes.{regime}: expected a list of benchmark names, got {names!r}")


def load_compare_config(path, overrides: list[str] = (), out: str | None = None, quick: bool = False) -> CompareConfig:
    """``path`` with ``--set`` ``overrides``; ``out`` replaces its tables folder, and a ``quick`` run keeps its
    evaluations apart (``<runs>-quick``) unless the overrides name ``runs``."""
    cfg = load_config(CompareConfig, path, list(overrides))
    if out:
        cfg.out = out
    if quick and not any(x.startswith("runs=") for x in overrides):
        cfg.runs = cfg.runs.rstrip("/") + "-quick"  # a smoke run must not overwrite the full run's files
    return cfg


def resolve_factory(spec: str):
    """``"package.module:attr.attr"`` -> the callable it names (the old way to name a factory)."""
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


def method_factory(spec: str):
    """The callable a method row's ``factory`` names: a name of ``baselines.methods.FACTORIES``, or a
    ``"module:callable"`` string for a method of your own outside the project (a plugin)."""
    if ":" not in spec:
        return factory(spec)
    fn = resolve_factory(spec)
    name = _registered_name(fn)
    if name:
        warnings.warn(f"factory {spec!r} is registered: write `factory: {name}`", FutureWarning, stacklevel=2)
    return fn


def _registered_name(fn) -> str:
    return next((n for n, f in FACTORIES.items() if f is fn), "")


def factory_key(spec: str) -> str:
    """The factory as the run cache knows it: an old ``"module:callable"`` string of a registered factory counts
    as its name, so that an old and a new config of the same method share their saved runs."""
    if ":" not in spec:
        return spec
    try:
        return _registered_name(resolve_factory(spec)) or spec
    except ConfigError:
        return spec


def runs_on(m: MethodSpec, b: BenchmarkSpec) -> bool:
    """Whether the comparison runs ``m`` on ``b`` (both rows may restrict it)."""
    return not ((b.methods and m.name not in b.methods) or (m.benchmarks and b.name not in m.benchmarks))
