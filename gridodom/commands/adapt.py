"""Adapt the network to your robot without labels: ``python -m gridodom.adapt INPUT --out DIR [--minutes 15]``.

INPUT is a CARMEN log, a ROS bag (``--scan-topic``) or a data set folder. The
command fine-tunes the shipped network (or ``--checkpoint``) on labels made from
the input's own scans, and writes a checkpoint that ``--checkpoint DIR`` takes
everywhere (``gridodom odometry``, ``evaluate``, the benchmark). No reference
pose of the input is read for that: the part adapted on has its poses removed
before anything else is done with it.

Steps:

1. cut every sequence at ``1 - holdout``: the last share is neither labelled
   nor trained on (``--holdout 0``: adapt on all of it);
2. label the first part with the exact matcher that suits its spacing (the 10 Hz
   window, or the wide coarse-to-fine one on a keyframe log; the wheel odometry
   as window centre and prior where the log has odometry the scans agree with:
   ``gridodom label``'s auto), keeping a step only where the forward and backward
   matches agree, the covariance is tight and the scans' points agree under it
   (``ADAPT_RULES``);
3. simulate a small data set of the built-in simulator's random scanners and
   worlds (``SIM_CONFIG``, ``SIM_OVERRIDES``), so that the network does not forget what it knew;
4. time a few training steps, and size the run to what is left of ``--minutes``;
5. fine-tune from the checkpoint on the labels (half the pairs; on a keyframe log
   every label is re-drawn as a search pass sees it, ``gridodom.pairs``) mixed
   with the simulated pairs, at a lower rate than the shipped stages (``ADAPT_LR``);
6. write ``DIR/best.pt``: the adapted weights with the checkpoint's search
   settings and calibration (the run itself is in ``DIR/run``);
   with ``--with-proposer``, the proposer network the log's search runs first
   (the shipped coarse one) is adapted the same way on the same labels
   (``PROPOSER_SHARE`` of the training time, ``DIR/proposer-run``) into
   ``DIR/proposer.pt``, and ``DIR/best.pt`` names it (its ``proposers``
   record), so that wherever the adapted network runs, the adapted proposer
   runs in front of it (off by default: which of the two networks to adapt
   differed from log to log, results/adapt);
7. score the checkpoint, the adapted network and the matcher on the held-out
   part (where it has reference poses), print the table and write it to
   ``DIR/holdout.csv`` (the comparison's columns, rows ``shipped``, ``adapted``,
   ``matcher`` and, where the labels used the wheel odometry, ``labeller``).

A stop by Ctrl-C or SIGTERM keeps the training state (``DIR/run/last.pt``):
the same command again goes on from there. Refused, with the reason: a part to
adapt on shorter than ``MIN_PAIRS`` pairs, labels of which fewer than
``MIN_KEPT_SHARE`` are sure or fewer than ``MIN_PAIRS`` are kept (no checkpoint
is written), a budget too small for one pass over the labels.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import logging
import math
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from data_tools.readers import read_input
from gridodom.cli import run_main
from gridodom.commands.label import LabelRules, label_sequences, labelling_method
from gridodom.commands.odometry import build_method, is_sparse
from gridodom.errors import CheckpointError, ConfigError, DataFormatError
from gridodom.interrupt import Interrupted
from gridodom.io import atomic_write_bytes, atomic_write_json, atomic_write_text, write_dataset
from gridodom.presets import CSM_CONFIG, network_preset
from gridodom.scan import Sequence
from gridodom.search import SearchOptions

__all__ = ["ADAPT_RULES", "ADAPT_LR", "MIN_PAIRS", "MIN_KEPT_SHARE", "SIM_CONFIG", "LABEL_SHARE", "PROPOSER_SHARE",
           "AdaptResult", "split_holdout", "adapt_config", "proposer_to_adapt", "adapt", "main"]

logger = logging.getLogger(__name__)

# A label is one matched step; on a keyframe log the trainer's pairs are single steps, so a run of two kept scans
# is already a label (``gridodom label``'s default of 10 is for multi-frame pairs along a stream). The scans must
# agree under the match at least 3/4 as well as they typically do (a match that the covariance and the backward
# match both like, and the points do not, is a corridor's alias).
ADAPT_RULES = LabelRules(min_segment_scans=2, min_agreement_factor=0.75)
MIN_PAIRS = 100  # consecutive pairs in the part adapted on, and labels kept: fewer teach the network nothing
MIN_KEPT_SHARE = 0.5  # a log whose matcher is unsure of more than half its steps is not labelled well enough
LABEL_SHARE = 0.5  # of the training pairs; the simulator's pairs are the rest
ADAPT_LR = 1e-4  # peak rate (the shipped stages: 3e-4 from their start; here the weights only move a little)
SIM_CONFIG = "configs/sim-universal.yaml"  # the shipped network's main simulated data (random scanners)
SIM_OVERRIDES = ("dataset.train.trajectories=12", "dataset.val.trajectories=0", "dataset.test.trajectories=0")
PROBE_STEPS = 8  # timed training steps (after PROBE_WARMUP) that size the run
PROBE_WARMUP = 3  # the first steps run slower (allocation, thread pools, caches)
RESERVE_S = 20.0  # of the budget, for writing the checkpoint at the end
PROPOSER_SHARE = 0.3  # of the training time, for the proposer network (smaller and cheaper per pass than the network)

# the pairs of the 10 Hz envelope, and the wide ones trained re-drawn (as the shipped stages drew them)
_WIDE = {"max_gap_frames": 40, "max_dist_m": 2.0, "max_angle_deg": 90.0, "redraw_prob": 1.0}
_KEYFRAME = {"max_gap_frames": 1, "max_dist_m": 2.0, "max_angle_deg": 90.0, "redraw_prob": 1.0}


@dataclass
class AdaptResult:
    """What ``adapt`` did: where the checkpoint is, the label counts, the training it ran, the held-out rows."""

    checkpoint: Path
    proposer: Path | None  # the adapted proposer (None: none adapted)
    labelled_by: str
    label_counts: dict
    label_pairs: int
    train_pairs: int
    train_s: float
    holdout_rows: list[dict]
    seconds: float


def split_holdout(sequences: list[Sequence], holdout: float) -> tuple[list[Sequence], list[Sequence]]:
    """(the first ``1 - holdout`` of every sequence without its reference poses, the rest with them)."""
    if not 0 <= holdout < 1:
        raise ConfigError(f"--holdout must be in [0, 1), got {holdout}")
    first, rest = [], []
    for s in sequences:
        cut = int(math.floor((1 - holdout) * len(s) + 1e-9)) if holdout > 0 else len(s)  # 0.7 * 170: 119
        if cut - 1 < MIN_PAIRS:
            raise DataFormatError(
                f"{s.name}: {len(s)} scans leave {max(cut - 1, 0)} pairs to adapt on (holdout {holdout:g}); "
                f"adapting needs at least {MIN_PAIRS} consecutive pairs, i.e. a log of at least "
                f"{math.ceil((MIN_PAIRS + 1) / (1 - holdout))} scans")
        first.append(dataclasses.replace(s.subset(np.arange(cut)), poses=None))  # never read from here on
        if cut < len(s) - 1:
            rest.append(s.subset(np.arange(cut, len(s)), name=f"{s.name}-holdout"))
    return first, rest


def adapt_config(base: dict, labels_root, sim_root, sparse: bool, init_from, run_dir: Path,
                 total_pairs: int, epochs: int, seed: int = 0, device: str = "cpu", progress: bool = True,
                 threads: int | None = None):
    """The training config of an adapting run: the checkpoint's own (model, grid, augmentation), its data
    replaced by the simulated set (10 Hz pairs and wide re-drawn ones) and the labels (``LABEL_SHARE`` of the
    pairs: on a keyframe log single steps, all re-drawn; on a stream the 10 Hz envelope plus wide re-drawn
    pairs), started from ``init_from`` at ``ADAPT_LR``."""
    from gridodom.commands.train import TrainRoot
    from gridodom.config import from_dict

    cfg = json.loads(json.dumps(base))  # a copy
    sim_share = (1 - LABEL_SHARE) / 2
    labels = ([{"root": str(labels_root), "weight": LABEL_SHARE, **_KEYFRAME}] if sparse else
              [{"root": str(labels_root), "weight": LABEL_SHARE / 2},
               {"root": str(labels_root), "weight": LABEL_SHARE / 2, **_WIDE}])
    cfg["data"] = {**cfg.get("data", {}), "root": str(sim_root), "build_default": False, "weight": sim_share,
                   "max_gap_frames": 3, "max_dist_m": 0.5, "max_angle_deg": 10.0,
                   "mix": [{"root": str(sim_root), "weight": sim_share, **_WIDE}, *labels]}
    cfg["train"] = {**cfg.get("train", {}), "name": run_dir.name, "out_dir": str(run_dir.parent), "seed": seed,
                    "epochs": epochs, "pairs_per_epoch": max(total_pairs // epochs, 1), "lr": ADAPT_LR,
                    "min_lr": 1e-5, "warmup_steps": 50, "init_from": str(init_from), "init_widen": False,
                    "eval_test": False, "ckpt_every_steps": 50, "device": device, "progress": progress}
    if threads is not None:
        cfg["train"]["threads"] = threads
    return from_dict(TrainRoot, cfg, "adapt config")


# ---------------------------------------------------------------------------- the steps


def _settings_digest(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _label(first: list[Sequence], out: Path, method: str, csm_config: str) -> tuple[str, str, dict, int]:
    """Label ``first`` into ``out/labels`` (kept when an earlier run of the same settings wrote it): (method,
    why, counts, label pairs)."""
    root = out / "labels"
    record = out / "labels.json"
    if (root / "manifest.json").is_file() and record.is_file():
        r = json.loads(record.read_text())
        logger.info(f"labels of an earlier run with the same settings: {root}")
        return r["method"], r["reason"], r["counts"], r["pairs"]
    name, why = labelling_method(first, method, csm_config)
    logger.info(f"labelling {sum(len(s) - 1 for s in first)} pairs by {name} ({why}), forwards and backwards")
    written, counts, report = label_sequences([(s, "train") for s in first], name, ADAPT_RULES, csm_config)
    pairs = sum(len(s) - 1 for s, _ in written)
    share = counts["kept"] / max(counts["steps"], 1)
    if share < MIN_KEPT_SHARE or pairs < MIN_PAIRS:
        raise DataFormatError(
            f"{', '.join(s.name for s in first)}: the matcher ({name}) is sure of {counts['kept']} of "
            f"{counts['steps']} steps ({100 * share:.0f} %; failed {counts['failed']}, forward/backward disagree "
            f"{counts['disagree']}, covariance too wide {counts['loose']}, scans agree too little "
            f"{counts['unconfirmed']}), {pairs} labels in runs of kept steps; adapting needs at least "
            f"{100 * MIN_KEPT_SHARE:.0f} % and {MIN_PAIRS} labels. No checkpoint written")
    if root.exists():
        shutil.rmtree(root)
    write_dataset(root, written, description=f"labels by {name} for gridodom adapt",
                  source={"labelled_by": name, "rules": dataclasses.asdict(ADAPT_RULES), "report": report})
    atomic_write_json(record, {"method": name, "reason": why, "counts": counts, "pairs": pairs})
    return name, why, counts, pairs


def _simulated(root: Path, progress: bool) -> Path:
    """The simulated data set at ``root`` (built when missing)."""
    if (root / "manifest.json").is_file():
        return root
    from data_tools.simulate import simulate

    if root.exists():
        shutil.rmtree(root)  # an interrupted build
    logger.info(f"simulating the data that keeps the network's other scanners in mind: {root}")
    simulate(root, SIM_CONFIG, SIM_OVERRIDES, previews=False, progress=progress)
    return root


def _probe_rate(cfg, probe_dir: Path) -> float:
    """Training pairs per second of ``cfg`` on this machine: ``PROBE_STEPS`` steps timed wall to wall (data
    included) after ``PROBE_WARMUP`` steps."""
    from gridodom.commands.train import train
    from gridodom.threads import cpu_cores

    marks = []
    # the thread tuner's own first probe would time one thread too: the probe runs at the count it settles on alone
    threads = cfg.train.threads or cpu_cores()
    probe = dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, name=probe_dir.name, out_dir=str(probe_dir.parent), epochs=1, ckpt_every_steps=0, threads=threads,
        pairs_per_epoch=cfg.train.batch_size * (PROBE_WARMUP + PROBE_STEPS + 1), progress=False, warmup_steps=1))
    try:
        train(probe, stop_after_step=PROBE_WARMUP + PROBE_STEPS,
              on_step=lambda step, s: marks.append(time.perf_counter()))
    finally:
        shutil.rmtree(probe_dir, ignore_errors=True)
    steady = marks[PROBE_WARMUP - 1:]
    return cfg.train.batch_size * (len(steady) - 1) / (steady[-1] - steady[0])


def _release(run_dir: Path, shipped: dict, out: Path, proposers: dict | None = None) -> Path:
    """``out``: the run's final weights without training state, with the shipped file's search settings and
    calibration (the run validates nothing: its pairs are the labels'), where they were adapted from, and the
    ``proposers`` record (None: none)."""
    from gridodom.checkpoint import release_checkpoint

    return release_checkpoint(run_dir / "last.pt", out, shipped.get("inference"), shipped["calibration"],
                              {"adapted_from": shipped["path"]}, proposers=proposers or {})


def _kept_proposers(shipped: dict, out: Path) -> dict:
    """The proposers a checkpoint adapted before carries (its ``proposers`` record), copied into ``out`` beside the
    checkpoint adapted from it, so that it keeps running behind them."""
    record = dict(shipped.get("proposers") or {})
    for file in record.values():
        src = Path(shipped["path"]).parent / file
        if not src.is_file():
            raise CheckpointError(f"{shipped['path']}: its proposers record names {file}, which is not beside it")
        if src.resolve() != (out / file).resolve():
            atomic_write_bytes(out / file, src.read_bytes())
    return record


def proposer_to_adapt(shipped: dict, sparse: bool) -> tuple[str, dict] | None:
    """(the name the log's search gives its proposer network, that network's checkpoint) where the search of the
    log's regime (``keyframe-search`` on a keyframe log, the checkpoint's own record on a stream) runs a proposer
    whose checkpoint carries a training config; None otherwise. For a checkpoint adapted before, the proposer
    adapted with it (its ``proposers`` record)."""
    from gridodom.checkpoint import load_checkpoint  # torch: imported where a network is
    from gridodom.odometer import own_proposer

    search = SearchOptions.from_dict(shipped.get("inference") or {})
    if sparse:
        search = search.replace(**network_preset("keyframe-search"))
    if not search.proposes:
        return None
    ckpt = load_checkpoint(own_proposer(shipped, search).proposer)
    if "config" not in ckpt:
        logger.info(f"the proposer {ckpt['path']} carries no training config: it stays as it is")
        return None
    return search.proposer, ckpt


def _count_rows(est) -> dict:
    """Count the rows ``est`` runs through its network (a matcher: nothing to count)."""
    from gridodom.speed import count_passes

    return count_passes(est) if hasattr(est, "predict_encoded") else {"rows": math.nan}


def holdout_rows(holdout: list[Sequence], checkpoints: dict[str, str], matchers: dict[str, str], sparse: bool,
                 csm_config: str = CSM_CONFIG, progress: bool = True) -> list[dict]:
    """The comparison's metric rows on ``holdout``: each checkpoint's network alone (the search of the log's
    regime) and each matcher, named by the keys; ``estimator`` says what ran, ``passes_per_pair`` the network
    rows per pair, ``proposer_passes_per_pair`` its proposer network's (``SearchOptions.proposer``)."""
    from gridodom.evaluation import evaluate

    rows = []
    runs = [(k, "network", c) for k, c in checkpoints.items()] + [(k, m, None) for k, m in matchers.items()]
    for row_name, method, ckpt in runs:
        est = build_method(method, ckpt, csm_config, sparse=sparse)
        seen = _count_rows(est)
        ev = evaluate(est, holdout, progress=progress)
        steps = sum(len(r.est_rel) for r in ev.results)
        what = f"network ({'keyframe-search' if sparse else 'stream'}) of {ckpt}" if ckpt else method
        rows.append({"method": row_name, **ev.summary, "estimator": what,
                     "passes_per_pair": seen["rows"] / steps if steps else math.nan,
                     "proposer_passes_per_pair": seen.get("proposer_rows", math.nan) / steps if steps else math.nan})
        logger.info(f"holdout, {row_name} ({what}): fail {100 * ev.summary['fail_rate']:.1f} %, "
                    f"seg10 {ev.summary['seg10_trans_pct']:.2f} %, {ev.summary['ms_per_pair']:.1f} ms/pair")
    return rows


def _holdout_tables(rows: list[dict], out: Path) -> str:
    from gridodom.commands.compare.tables import (
        HEADLINE_COLUMNS,
        TABLE_COLUMNS,
        table_csv,
        table_markdown,
    )

    extra = (("passes_per_pair", "passes/pair"), ("proposer_passes_per_pair", "proposer passes/pair"),
             ("estimator", "what ran"))
    atomic_write_text(out / "holdout.csv", table_csv(rows, TABLE_COLUMNS + extra))
    md = table_markdown(rows, HEADLINE_COLUMNS + extra[:2])
    atomic_write_text(out / "holdout.md", md)
    return md


def adapt(sequences: list[Sequence], out, checkpoint: str = "pretrained", minutes: float = 15.0,
          holdout: float = 0.3, method: str = "auto", csm_config: str = CSM_CONFIG, seed: int = 0,
          device: str = "cpu", progress: bool = True, source: str = "", train_pairs: int | None = None,
          sim_root=None, threads: int | None = None, adapt_proposer: bool = False) -> AdaptResult:
    """Adapt ``checkpoint`` to ``sequences`` into ``out`` (the module docstring's steps); the same call again
    after a stop goes on where it stopped.

    ``train_pairs``: train exactly this many pairs (in one epoch), whatever the time (no timing probe; reproducible
    whatever the machine). ``sim_root``: a simulated data set to mix in instead of building ``out/sim``.
    ``threads``: CPU threads for training (None: the checkpoint config's, 0 there: a tuner follows the load).
    ``adapt_proposer``: also adapt the proposer network the log's search runs (``proposer_to_adapt``).
    """
    from gridodom.checkpoint import load_checkpoint

    t_start = time.perf_counter()
    out = Path(out)
    if not minutes > 0 or not math.isfinite(minutes):
        raise ConfigError(f"--minutes must be a positive number, got {minutes}")
    shipped = load_checkpoint(checkpoint)
    if "config" not in shipped:
        raise ConfigError(f"{shipped['path']}: carries no training config to adapt with (train it with gridodom "
                          f"train, or give the shipped weights)")
    first, rest = split_holdout(sequences, holdout)
    sparse = is_sparse(first)
    settings = {"source": source, "scans": [len(s) for s in sequences], "names": [s.name for s in sequences],
                "checkpoint": shipped["path"], "minutes": minutes, "holdout": holdout, "method": method,
                "csm_config": csm_config, "seed": seed, "rules": dataclasses.asdict(ADAPT_RULES),
                "train_pairs": train_pairs, "sim_root": None if sim_root is None else str(sim_root),
                **({"adapt_proposer": True} if adapt_proposer else {})}
    digest = _settings_digest(settings)
    record_path = out / "adapt.json"
    if record_path.is_file() and json.loads(record_path.read_text()).get("digest") != digest:
        raise ConfigError(f"{out} holds an adapt run with other settings ({record_path}); give another --out "
                          f"or --fresh to start over there")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(record_path, {"digest": digest, "settings": settings, "started": time.time()})
    logger.info(f"adapting {shipped['path']} to {', '.join(s.name for s in first)} "
                f"({'keyframe log' if sparse else '10 Hz stream'}; {sum(len(s) for s in first)} scans, "
                f"{sum(len(s) for s in rest)} held out)")

    name, why, counts, label_pairs = _label(first, out, method, csm_config)
    dropped = counts["steps"] - counts["kept"]
    logger.info(f"labels by {name}: {label_pairs} pairs kept of {counts['steps']} ({dropped} dropped: failed "
                f"{counts['failed']}, disagree {counts['disagree']}, covariance {counts['loose']}, scans "
                f"{counts['unconfirmed']}; steps outside runs of kept ones {counts['kept'] - label_pairs})")
    sim = _simulated(out / "sim", progress) if sim_root is None else Path(sim_root)
    proposer = proposer_to_adapt(shipped, sparse) if adapt_proposer else None
    run_dir, best = out / "run", out / "best.pt"
    t_train = time.perf_counter()
    plan = [(shipped, run_dir, 1 - PROPOSER_SHARE if proposer else 1.0)]
    if proposer:
        plan.append((proposer[1], out / "proposer-run", 1.0))  # what the network left of the budget
    runs = []
    for ckpt, rdir, share in plan:
        try:
            runs.append(_train(ckpt, out, sim, sparse, rdir, label_pairs, minutes, t_start, seed, device, progress,
                               threads, train_pairs, share))
        except Interrupted as e:  # the trainer's message names its own command
            raise Interrupted(e.signum, f"adapt stopped: the training so far is in {rdir / 'last.pt'}; the same "
                                        f"gridodom adapt command again goes on from there") from e
    train_s = time.perf_counter() - t_train
    proposer_path, proposers = None, _kept_proposers(shipped, out)
    if proposer:  # written first: the network's file names it
        proposer_path = _release(runs[1].run_dir, proposer[1], out / "proposer.pt")
        proposers = {proposer[0]: proposer_path.name}
    ckpt_path = _release(runs[0].run_dir, shipped, best, proposers)
    trained = load_checkpoint(runs[0].run_dir / "last.pt")["config"]["train"]
    logger.info(f"wrote {ckpt_path}{f' and its proposer {proposer_path}' if proposer else ''} "
                f"({train_s / 60:.1f} min of training)")

    rows = []
    if rest and all(s.poses is not None for s in rest):
        matchers = {"matcher": "csm-wide" if sparse else "csm"}
        if name not in matchers.values():
            matchers["labeller"] = name
        rows = holdout_rows(rest, {"shipped": shipped["path"], "adapted": str(ckpt_path)}, matchers, sparse,
                            csm_config, progress)
        print(_holdout_tables(rows, out))
    elif rest:
        logger.info("the held-out part has no reference poses: not scored")
    total_s = time.perf_counter() - t_start
    done = {"digest": digest, "settings": settings, "checkpoint": str(ckpt_path), "labelled_by": name,
            "labelled_because": why, "label_counts": counts, "label_pairs": label_pairs,
            "train_pairs": int(trained["pairs_per_epoch"] * trained["epochs"]), "train_s": train_s,
            "seconds": total_s, "sparse": sparse, "proposer": None if proposer_path is None else str(proposer_path)}
    atomic_write_json(record_path, done)
    return AdaptResult(ckpt_path, proposer_path, name, counts, label_pairs, done["train_pairs"], train_s, rows, total_s)


def _train(shipped: dict, out: Path, sim: Path, sparse: bool, run_dir: Path, label_pairs: int, minutes: float,
           t_start: float, seed: int, device: str, progress: bool, threads, train_pairs, share: float = 1.0):
    """The training run of checkpoint ``shipped``: an earlier one's ``run_dir/last.pt`` continued, else a new one
    of ``train_pairs`` pairs in one epoch, or of as many as ``share`` of what is left of ``minutes`` allows
    (``_budget``)."""
    from gridodom.checkpoint import load_checkpoint
    from gridodom.commands.train import train

    if (run_dir / "last.pt").is_file() and "train" in load_checkpoint(run_dir / "last.pt"):
        logger.info(f"going on with the training in {run_dir}, where an earlier run stopped")
        return train(_resumed_config(run_dir, progress), resume=run_dir)
    if run_dir.exists():
        shutil.rmtree(run_dir)  # stopped before its first checkpoint: nothing to keep

    def config(total, epochs):
        return adapt_config(shipped["config"], out / "labels", sim, sparse, shipped["path"], run_dir, total, epochs,
                            seed, device, progress, threads)
    if train_pairs is not None:
        if train_pairs < 1:
            raise ConfigError(f"--pairs must be >= 1, got {train_pairs}")
        logger.info(f"training {train_pairs} pairs (as asked)")
        return train(config(train_pairs, 1))
    rate = _probe_rate(config(1, 1), out / "probe")
    total, epochs, left = _budget(rate, label_pairs, minutes, time.perf_counter() - t_start, share)
    logger.info(f"training {Path(shipped['path']).name}: {total} pairs in {epochs} epochs ({rate:.0f} pairs/s "
                f"measured; {left / 60:.1f} min of the budget for it)")
    return train(config(total, epochs))


def _budget(rate: float, label_pairs: int, minutes: float, spent: float, share: float = 1.0
            ) -> tuple[int, int, float]:
    """(pairs, epochs, seconds) of a run trained at ``rate`` pairs/s in ``share`` of what ``minutes`` leaves after
    ``spent`` seconds; ConfigError where that is less than one pass over the labels."""
    left = share * (minutes * 60 - spent - RESERVE_S)
    # the epochs' ends, the tuner's probes and the machine's noise cost some of it: rather early than late
    total = int(0.85 * rate * max(left, 0.0))
    one_pass = math.ceil(label_pairs / LABEL_SHARE)  # every label once, with the simulator's share
    if total < one_pass:
        need = (spent + one_pass / (0.85 * rate) / share + RESERVE_S) / 60
        raise ConfigError(
            f"--minutes {minutes:g} leaves {max(left, 0) / 60:.1f} min to train after labelling and timing "
            f"({spent / 60:.1f} min), about {total} pairs at {rate:.0f} pairs/s; one pass over the "
            f"{label_pairs} labels (with the simulator's pairs: {one_pass}) needs --minutes {math.ceil(need)} "
            f"or more")
    return total, int(min(5, total // one_pass)), left


def _resumed_config(run_dir: Path, progress: bool):
    from gridodom.commands.train import resolve_config

    return resolve_config(None, [f"train.progress={str(progress).lower()}"], run_dir)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom adapt", description=__doc__.split("\n")[0])
    p.add_argument("input", help="CARMEN log, ROS bag or data set folder")
    p.add_argument("--out", type=Path, required=True, help="folder of the adapted checkpoint (DIR/best.pt) and its run")
    p.add_argument("--checkpoint", default="pretrained", help="the network to adapt (default: the shipped one)")
    p.add_argument("--minutes", type=float, default=15.0, help="time budget, labelling and training (default 15)")
    p.add_argument("--holdout", type=float, default=0.3,
                   help="last share of each sequence kept out of labels and training, and scored at the end")
    p.add_argument("--method", default="auto", help="the matcher that labels (default: what auto picks)")
    p.add_argument("--scan-topic", default=None, help="ROS bags: the LaserScan topic")
    p.add_argument("--odom-topic", default=None, help="ROS bags: the wheel odometry topic")
    p.add_argument("--pose-topic", default=None, help="ROS bags: reference poses (only to score the held-out part)")
    p.add_argument("--csm-config", default=CSM_CONFIG)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    p.add_argument("--pairs", type=int, default=None,
                   help="train exactly this many pairs, whatever the time (instead of sizing the run to --minutes)")
    p.add_argument("--sim-data", type=Path, default=None,
                   help="a simulated data set to mix in (default: a small one is built into --out)")
    p.add_argument("--with-proposer", action="store_true",
                   help="also adapt the proposer network the log's search runs first (the shipped coarse one)")
    p.add_argument("--fresh", action="store_true", help="start over in --out (what an earlier run left is removed)")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    seqs = read_input(a.input, scan_topic=a.scan_topic, odom_topic=a.odom_topic, pose_topic=a.pose_topic)
    if a.fresh and a.out.exists():
        for name in ("adapt.json", "labels.json", "best.pt", "proposer.pt"):
            (a.out / name).unlink(missing_ok=True)
        for name in ("labels", "run", "proposer-run", "probe"):
            shutil.rmtree(a.out / name, ignore_errors=True)
    res = adapt(seqs, a.out, a.checkpoint, a.minutes, a.holdout, a.method, a.csm_config, a.seed, a.device,
                not a.no_progress, source=str(a.input), train_pairs=a.pairs, sim_root=a.sim_data,
                adapt_proposer=a.with_proposer)
    with_proposer = f" with its proposer {res.proposer}" if res.proposer else ""
    print(f"adapted checkpoint: {res.checkpoint}{with_proposer} (labels by {res.labelled_by}: {res.label_pairs} "
          f"pairs; {res.train_s / 60:.1f} min of training; {res.seconds / 60:.1f} min in all); use it with "
          f"--checkpoint {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
