"""Train a pose network on scan pairs: ``python -m gridodom.train [--config C] [--set k=v] [--resume RUN]``.

Reads top to bottom (nanoGPT style); ``train`` runs the steps by name:

1. config (``resolve_config``): ``TrainRoot`` defaults (= ``configs/gridnet.yaml``),
   a YAML file, ``--set`` overrides; on ``--resume`` the run's own config
   (architecture from the checkpoint) plus overrides;
2. data (``_load_data``): the dataset folder's train / val / test splits (the
   default simulated set is built with ``data_tools.simulate`` when missing);
3. encoder + model from the registries (``_build_model``); targets
   standardised with training statistics (stored in the checkpoint);
4. the loop (``_Trainer``, its state a ``TrainingState``): AdamW, linear
   warm-up then cosine decay, bf16 autocast where supported; batches
   rasterized on the fly in the main process (numba), seeded from
   (seed, epoch, step) so that a resumed or distributed run sees the same pairs;
5. per epoch (``_Trainer.end_epoch``): validation with the docs/design.md metrics
   on consecutive val pairs, covariance calibration (NEES scale, or a
   constant covariance for models without an uncertainty head),
   ``metrics.csv``, ``loss_curve.png``, best and last checkpoints (atomic);
   last also every ``ckpt_every_steps``;
6. at the end (``_finish``): the best checkpoint evaluated on the test split
   (``<run>/test/``, the files every evaluation writes) and the drift table printed.

Progress goes to the module's logger; the command shows it on the console.

Multi-GPU / multi-node: launch with ``torchrun``; each rank encodes its share
of every global batch and DistributedDataParallel averages the gradients
(gloo on CPU, nccl on CUDA).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import gc
import io
import logging
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import torch.distributed.nn  # noqa: F401  (before init_process_group: see _join_process_group)
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

import baselines.scan1d  # noqa: F401  (registers the scan1d models and the bins1d encoder)
from data_tools.simulate import simulate
from gridodom.calibration import fit_scale
from gridodom.checkpoint import (
    check_same_model,
    check_widening,
    load_checkpoint,
    save_checkpoint,
    widen_state_dict,
)
from gridodom.cli import run_main
from gridodom.commands.evaluate import evaluate_checkpoint
from gridodom.config import (
    apply_overrides,
    find_config,
    from_dict,
    load_config,
    save_config,
    to_dict,
)
from gridodom.encoders import Encoder, build_encoder
from gridodom.errors import ConfigError, DataFormatError, GridodomError
from gridodom.evaluation import PROGRESS_INTERVAL_S, evaluate
from gridodom.grid import GridSpec
from gridodom.interrupt import graceful_stop
from gridodom.io import SPLITS, Dataset, atomic_write_bytes, atomic_write_text, load_dataset
from gridodom.metrics import CHI2_3DOF_95, nees
from gridodom.models import (
    count_parameters,
    gaussian_nll,
    get_model,
    import_plugin,
    model_entry,
    split_output,
)
from gridodom.models.gridwarp import draw_starts, move_grids
from gridodom.odometer import NetworkEstimator, bf16_supported
from gridodom.pairs import Augment, PairLoader, PairSet
from gridodom.scan import Sequence
from gridodom.threads import ThreadTuner, cpu_cores, set_cpu_threads

__all__ = ["GridConfig", "ModelConfig", "DataSource", "DataConfig", "AugmentConfig", "TrainConfig", "TrainRoot",
           "TrainResult", "TrainingState", "train", "ensure_default_data", "lr_at", "main", "DEFAULT_DATA_ROOT"]

DEFAULT_DATA_ROOT = "data/sim-default"

log = logging.getLogger(__name__)
# every torchrun rank runs the same code: only rank 0 reports progress (warnings pass from any rank)
log.addFilter(lambda r: r.levelno >= logging.WARNING or os.environ.get("RANK", "0") == "0")


# ---------------------------------------------------------------------------- config


@dataclass
class GridConfig:
    size_cells: int = 224  # cells per side of each scan's grid (the first paper: 224)
    span_m: float = 15.0  # metres per side, robot at the centre (the first paper: 15 m)
    robot_radius_m: float = 0.2  # hits inflated by this radius (robot safety radius)

    def spec(self) -> GridSpec:
        return GridSpec(self.size_cells, self.span_m, self.robot_radius_m)


@dataclass
class ModelConfig:
    name: str = "gridnet"  # registered model (gridodom.models): gridnet, seed001, or a plugin's
    plugin: str = ""  # module imported first so that it registers its models (e.g. baselines.scan1d)
    encoder: str = ""  # input encoder (gridodom.encoders); "" = the model's declared default
    encoder_args: dict = field(default_factory=dict)  # extra encoder arguments (grid encoder: the grid section)
    args: dict = field(default_factory=dict)  # keyword arguments of the model builder (see its docstring)


@dataclass
class DataSource:
    """A further data set whose pairs join the training pairs (``data.mix``)."""

    root: str = ""  # dataset folder (e.g. labels made by gridodom.label, or a second simulated set)
    splits: list[str] = field(default_factory=lambda: ["train"])  # its splits to train on
    weight: float = 1.0  # its share of the drawn pairs, against data.root's train pairs at data.weight
    max_gap_frames: int = 0  # pair limits; 0 = data.max_gap_frames ...
    max_dist_m: float = 0.0  # ... 0 = data.max_dist_m
    max_angle_deg: float = 0.0  # ... 0 = data.max_angle_deg
    min_dist_m: float = 0.0  # only its pairs at least this far apart (keyframe-like pairs; 0: all)
    redraw_prob: float = -1.0  # its pairs' re-draw probability (< 0: augment.redraw_prob; 1: as passes see them)
    redraw_m: float = 0.0  # its pairs' residual bounds (0: augment.redraw_m ...
    redraw_deg: float = 0.0  # ... and augment.redraw_deg)


@dataclass
class DataConfig:
    root: str = DEFAULT_DATA_ROOT  # dataset folder with manifest.json (splits come from the manifest)
    build_default: bool = True  # simulate data.root when it is missing and is the default or sim_config is set
    sim_config: str = ""  # simulator config to build data.root with ("" = configs/sim.yaml)
    max_gap_frames: int = 3  # training pairs (i, j) with 1 <= j - i <= this ...
    max_dist_m: float = 0.5  # ... and a relative translation of at most this (the first paper: 0.5 m)
    max_angle_deg: float = 10.0  # ... and a relative rotation of at most this (the first paper: 10 deg)
    val_max_steps: int = 400  # per-epoch validation on the first N consecutive steps of each val sequence (0 = all)
    mix: list[DataSource] = field(default_factory=list)  # further data sets to train on (validation: data.root's)
    weight: float = 1.0  # data.root's share of the drawn pairs when data.mix is set


@dataclass
class AugmentConfig:
    rotate_deg: float = 180.0  # rotate both scans by U(-a, a) about the first robot pose (label exact); 0 = off
    swap_prob: float = 0.5  # swap the two scans, label inverted
    beam_dropout: float = 0.1  # each scan drops each beam with probability U(0, this)
    range_noise_m: float = 0.0  # sigma of Gaussian noise added to every range
    redraw_prob: float = 0.0  # re-draw scan 1 through an estimate off the label by a residual (label: the residual) ...
    redraw_m: float = 0.0  # ... of s * U(-this, this) m in dx and dy (s ~ U(0, 1) per pair) ...
    redraw_deg: float = 0.0  # ... and s * U(-this, this) deg: the pairs a refinement pass sees (gridodom.pairs)


@dataclass
class TrainConfig:
    name: str = "gridnet"  # run folder <out_dir>/<name> (a numbered suffix is added if it exists)
    out_dir: str = "runs"  # parent folder of runs
    seed: int = 0  # seeds weights, pair order and augmentation
    epochs: int = 10  # passes of pairs_per_epoch pairs
    pairs_per_epoch: int = 30000  # pairs per epoch (0 = every training pair once)
    batch_size: int = 64  # global batch (split over ranks when distributed)
    lr: float = 1e-3  # peak learning rate (AdamW)
    min_lr: float = 1e-5  # cosine decay ends here
    warmup_steps: int = 300  # linear warm-up from 0 (keeps ReLU units alive)
    weight_decay: float = 1e-4  # AdamW decoupled weight decay
    grad_clip: float = 5.0  # clip the gradient norm, pose and uncertainty-only parameters apart (0 = off)
    loss: str = "l1+nll"  # l1 | nll (Gaussian, predicted covariance) | l1+nll (nll with the mean detached)
    device: str = "cpu"  # cpu | cuda | cuda:N
    amp: bool = True  # bf16 autocast where the device supports it
    threads: int = 0  # torch/numba threads on CPU; 0 = auto: re-measured when steps slow down (gridodom.threads)
    ckpt_every_steps: int = 250  # also write last.pt every N steps (mid-epoch resume)
    log_every_steps: int = 25  # training loss averaged over N steps in train_log.csv
    eval_precision: str = "auto"  # inference for validation/test: fp32 | bf16 | auto
    eval_test: bool = True  # evaluate the best checkpoint on the test split at the end
    init_from: str = ""  # checkpoint (or run folder) whose weights and target scaling start a new run (fine-tuning)
    init_widen: bool = False  # init_from's model takes fewer input channels: the new ones start at zero weights
    warp_move_share: float = 0.0  # (a warping model) share of its drawn starts with scan 2's grids moved (draw_starts)
    score_lever_m: float = 2.0  # val score = rms_trans_m + lever * rms_rot_rad (picks the best checkpoint)
    progress: bool = True  # progress bar


@dataclass
class TrainRoot:
    grid: GridConfig = field(default_factory=GridConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    data: DataConfig = field(default_factory=DataConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    augment: AugmentConfig = field(default_factory=AugmentConfig)

    def __post_init__(self):
        if self.train.loss not in ("l1", "nll", "l1+nll"):
            raise ConfigError(f"train.loss must be l1, nll or l1+nll, got {self.train.loss!r}")
        if self.train.eval_precision not in ("fp32", "bf16", "auto"):
            raise ConfigError(f"train.eval_precision must be fp32, bf16 or auto, got {self.train.eval_precision!r}")
        for k in ("epochs", "batch_size"):
            if getattr(self.train, k) < 1:
                raise ConfigError(f"train.{k} must be >= 1, got {getattr(self.train, k)}")
        if not 0.0 <= self.train.warp_move_share <= 1.0:
            raise ConfigError(f"train.warp_move_share must be in [0, 1], got {self.train.warp_move_share}")


@dataclass
class TrainResult:
    run_dir: Path
    best: Path
    last: Path
    history: list[dict]
    test_summary: dict | None = None
    interrupted: bool = False


class _Stop(Exception):
    """Raised by the ``stop_after_step`` test hook: an abrupt end, as a kill would be."""


# ---------------------------------------------------------------------------- pieces


def lr_at(step: int, total: int, cfg: TrainConfig) -> float:
    """Linear warm-up to ``lr`` over ``warmup_steps``, then cosine decay to ``min_lr`` at ``total``."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    span = max(total - cfg.warmup_steps, 1)
    t = min((step - cfg.warmup_steps) / span, 1.0)
    return cfg.min_lr + 0.5 * (cfg.lr - cfg.min_lr) * (1.0 + math.cos(math.pi * t))


def ensure_default_data(root, sim_config: str = "") -> Path:
    """Build the default simulated data set at ``root`` with the simulator if it is missing."""
    root = Path(root)
    if (root / "manifest.json").is_file():
        return root
    sim_cfg = find_config(sim_config or "configs/sim.yaml")
    log.info(f"building the default data set {root} from {sim_cfg}")
    simulate(root, sim_cfg)
    if not (root / "manifest.json").is_file():
        raise DataFormatError(f"the simulator ran but wrote no {root / 'manifest.json'}")
    return root


PAPER_SCALING = (np.zeros(3), np.array([1.0, 1.0, np.radians(100.0)]))  # m, m, deg / 100 (second paper)


def target_scaling(model, pairs: PairSet, augment: Augment, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and std (3,) that standardise the targets.

    From the training labels as augmentation shows them (default), or the
    second paper's fixed metres and degrees / 100 for a model whose
    ``target_scaling`` attribute is ``"paper"``.
    """
    kind = getattr(model, "target_scaling", "standard")
    if kind == "paper":
        return PAPER_SCALING[0].copy(), PAPER_SCALING[1].copy()
    if kind != "standard":
        raise ConfigError(f"model target_scaling must be standard or paper, got {kind!r}")
    return pairs.label_stats(augment, seed)


def _model_record(cfg: TrainRoot, encoder: Encoder) -> dict:
    return {"name": cfg.model.name, "plugin": cfg.model.plugin,
            "args": {**_listify(cfg.model.args), "input_shape": list(encoder.input_shape)}}


def _listify(v):
    if isinstance(v, (list, tuple)):
        return [_listify(x) for x in v]
    if isinstance(v, dict):
        return {k: _listify(x) for k, x in v.items()}
    return v


def _encoder_for(cfg: TrainRoot) -> Encoder:
    import_plugin(cfg.model.plugin)
    name = cfg.model.encoder or model_entry(cfg.model.name).encoder
    return build_encoder(name, cfg.grid.spec(), cfg.model.encoder_args)


def _loss(out: torch.Tensor, y: torch.Tensor, uncertainty: str, kind: str) -> tuple[torch.Tensor, torch.Tensor]:
    """(training loss, L1 in standardised units) for outputs (B, 3 + U) and targets (B, 3)."""
    mean, params = split_output(out.float(), uncertainty)
    l1 = (mean - y).abs().mean()
    if kind == "l1":
        return l1, l1
    if params is None:
        raise ConfigError(f"train.loss={kind!r} needs a model with an uncertainty head")
    if kind == "nll":
        return gaussian_nll(mean, params, y).mean(), l1
    return l1 + gaussian_nll(mean.detach(), params, y).mean(), l1


def clip_groups(model: torch.nn.Module, x: torch.Tensor) -> list[list[torch.nn.Parameter]]:
    """The parameters the pose outputs depend on, and the rest (an uncertainty head on detached features).

    Their gradient norms are clipped apart: one global clip let NLL spikes of
    the uncertainty head shrink the pose gradients now and then, and Adam
    then overshot when they came back (the training L1 rose again).
    Found with one backward pass of the pose outputs for a random input in
    eval mode (no BatchNorm statistics or global random state are touched):
    parameters whose gradient is exactly zero belong to the rest.
    """
    params = [p for p in model.parameters() if p.requires_grad]
    was_training = model.training
    model.eval()
    model.zero_grad(set_to_none=True)
    g = torch.Generator(device=x.device).manual_seed(0)
    probe = torch.rand(x[:2].shape, generator=g, device=x.device)
    if probe.ndim == 4:
        probe = probe.contiguous(memory_format=torch.channels_last)
    model(probe)[:, :3].float().sum().backward()
    pose = [p for p in params if p.grad is not None and bool(p.grad.ne(0).any())]
    rest = [p for p in params if p.grad is None or not bool(p.grad.ne(0).any())]
    model.zero_grad(set_to_none=True)
    model.train(was_training)
    return [g for g in (pose, rest) if g]


def validate(model, encoder: Encoder, mean, std, sequences: list[Sequence], max_steps: int | None,
             precision: str, device: str, lever_m: float, name: str) -> dict:
    """docs/design.md metrics on consecutive val pairs, with the covariance calibrated on them.

    Returns the pooled figures plus ``cov_scale`` (raw NEES mean / 3) or
    ``cov_const`` (second moment of the errors) and the score.
    """
    est = NetworkEstimator(model, encoder, mean, std, name=name, device=device, precision=precision)
    ev = evaluate(est, sequences, max_steps=max_steps, progress=False)
    err = np.concatenate([r.errors() for r in ev.results])
    ok = ~np.concatenate([r.flagged for r in ev.results])
    s = ev.summary
    out = {k: s[k] for k in ("rms_trans_m", "rms_rot_deg", "mae_dx_m", "mae_dy_m", "mae_dtheta_deg",
                             "fail_rate", "drift_rms_m", "drift_rms_deg", "seg10_trans_pct",
                             "seg10_rot_deg_per_m", "pairs_per_s")}
    out["cov_scale"], out["cov_const"] = 1.0, None
    if model.uncertainty != "none":
        cov = np.concatenate([r.cov for r in ev.results])
        q = nees(err[ok], cov[ok])
        q = q[np.isfinite(q)]
        out["nees_raw"] = float(q.mean()) if len(q) else float("nan")
        scale = fit_scale(ev)  # mean NEES / 3 over these same steps
        out["cov_scale"] = scale if scale is not None else 1.0
        q = q / out["cov_scale"]
    else:
        e = err[ok]
        c = e.T @ e / max(len(e), 1) + np.diag([1e-8, 1e-8, 1e-10])  # never singular
        out["cov_const"] = c.tolist()
        q = nees(e, np.broadcast_to(c, (len(e), 3, 3)))
        out["nees_raw"] = float(np.mean(q)) if len(q) else float("nan")
    out["nees_mean"] = float(np.mean(q)) if len(q) else float("nan")
    out["cov95_coverage"] = float(np.mean(q <= CHI2_3DOF_95)) if len(q) else float("nan")
    out["score"] = float(out["rms_trans_m"] + lever_m * np.radians(out["rms_rot_deg"]))
    return out


def _run_dir(cfg: TrainConfig) -> Path:
    base = Path(cfg.out_dir) / cfg.name
    d, k = base, 2
    while (d / "last.pt").exists() or (d / "config.yaml").exists():
        d, k = base.with_name(f"{base.name}-{k}"), k + 1
    return d


def _write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys)
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
    atomic_write_text(path, buf.getvalue())


def plot_curves(path: Path, log_rows: list[dict], history: list[dict]) -> None:
    """loss_curve.png: training loss per logged step, validation figures per epoch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    if log_rows:
        st = [r["step"] for r in log_rows]
        axes[0].plot(st, [r["loss"] for r in log_rows], lw=0.8, label="train loss")
        axes[0].plot(st, [r["l1"] for r in log_rows], lw=0.8, label="train L1 (std units)")
    val = [h for h in history if h.get("val_score") is not None and np.isfinite(h["val_score"])]
    if val:
        ax2 = axes[1]
        ax2.plot([h["step"] for h in val], [100 * h["val_rms_trans_m"] for h in val], "o-", label="val RMS cm")
        ax2.plot([h["step"] for h in val], [h["val_rms_rot_deg"] for h in val], "s-", label="val RMS deg")
        ax2.set_yscale("log")
        ax2.legend()
        ax2.set_xlabel("step")
        ax2.grid(True, lw=0.3, which="both")
    axes[0].set_xlabel("step")
    axes[0].legend()
    axes[0].grid(True, lw=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


# ---------------------------------------------------------------------------- training state


@dataclass
class TrainingState:
    """What the loop carries from step to step: all that a checkpoint needs to continue the run exactly.

    ``to_dict`` / ``from_dict`` are the checkpoint's ``train`` part, with the
    keys checkpoints have always had; the calibration lives at the
    checkpoint's top level, where every checkpoint (stripped ones too) has it.
    """

    optimizer: torch.optim.Optimizer  # AdamW: its moments are part of the state
    step: int = 0  # optimiser steps done
    epoch: int = 0  # epochs done
    step_in_epoch: int = 0  # the next step of the current epoch
    best_score: float = math.inf  # lowest validation score so far (picks best.pt)
    history: list[dict] = field(default_factory=list)  # one row per epoch (metrics.csv)
    log_rows: list[dict] = field(default_factory=list)  # training loss per log window (train_log.csv)
    window_loss: float = 0.0  # training loss summed over the open log window ...
    window_l1: float = 0.0  # ... L1 (standardised units) likewise ...
    window_steps: int = 0  # ... over this many steps
    calibration: dict = field(default_factory=lambda: {"cov_scale": 1.0, "cov_const": None})  # of best.pt

    def record_loss(self, loss: float, l1: float, lr: float, every: int) -> None:
        """Add a step's loss to the open window; after ``every`` steps it becomes a row of ``log_rows``."""
        self.window_loss += loss
        self.window_l1 += l1
        self.window_steps += 1
        if self.window_steps >= every:
            self.log_rows.append({"step": self.step, "epoch": self.epoch, "lr": lr,
                                  "loss": self.window_loss / self.window_steps,
                                  "l1": self.window_l1 / self.window_steps})
            self.window_loss, self.window_l1, self.window_steps = 0.0, 0.0, 0

    def to_dict(self) -> dict:
        """The checkpoint's ``train`` part, torch's global RNG state included."""
        return {"optimizer": self.optimizer.state_dict(), "step": self.step, "epoch": self.epoch,
                "step_in_epoch": self.step_in_epoch, "rng_torch": torch.get_rng_state(),
                "best_score": self.best_score, "history": self.history, "log": self.log_rows,
                "log_acc": [self.window_loss, self.window_l1, self.window_steps]}

    @classmethod
    def from_dict(cls, d: dict, optimizer: torch.optim.Optimizer, calibration: dict) -> TrainingState:
        """The state of a checkpoint's ``train`` part ``d``; loads ``optimizer`` and restores torch's RNG.

        ``calibration``: the checkpoint's top-level ``calibration``.
        """
        optimizer.load_state_dict(d["optimizer"])
        torch.set_rng_state(d["rng_torch"])
        loss, l1, n = d["log_acc"]
        return cls(optimizer, step=int(d["step"]), epoch=int(d["epoch"]), step_in_epoch=int(d["step_in_epoch"]),
                   best_score=float(d["best_score"]), history=list(d["history"]), log_rows=list(d["log"]),
                   window_loss=float(loss), window_l1=float(l1), window_steps=int(n),
                   calibration=dict(calibration))


# ---------------------------------------------------------------------------- setup


@dataclass
class _Runtime:
    """Where this process trains: its rank of ``world`` (torchrun sets them), device, autocast, threads."""

    world: int
    rank: int
    local_rank: int
    device: str
    amp: bool  # bf16 autocast
    tuner: ThreadTuner | None  # re-measures the CPU thread count (train.threads = 0 on a CPU)

    @property
    def main(self) -> bool:
        return self.rank == 0

    @property
    def dev_type(self) -> str:
        return "cuda" if self.device.startswith("cuda") else "cpu"


@dataclass
class _TrainData:
    dataset: Dataset
    train_seqs: list[Sequence]
    val_seqs: list[Sequence]
    pairs: PairSet  # training pairs
    augment: Augment


@dataclass
class _ModelBundle:
    """The model with what goes into its checkpoint: encoder, model record, target scaling."""

    model: torch.nn.Module
    encoder: Encoder
    record: dict  # the checkpoint's "model" entry
    mean: np.ndarray  # (3,) target standardisation: (dx m, dy m, dtheta rad)
    std: np.ndarray  # (3,)
    n_params: int


def _setup_runtime(cfg: TrainRoot) -> _Runtime:
    """Rank, device and threads of this process; joins the process group under torchrun."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    device = cfg.train.device
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError("train.device is cuda but no CUDA device is available")
    if world > 1:
        if device.startswith("cuda"):
            device = f"cuda:{local_rank}"
            torch.cuda.set_device(local_rank)
        _join_process_group(device)
    tuner = None
    if device == "cpu":
        if cfg.train.threads:
            set_cpu_threads(cfg.train.threads)
        else:
            tuner = ThreadTuner(max(cpu_cores() // world, 1))
    return _Runtime(world, rank, local_rank, device, cfg.train.amp and bf16_supported(device), tuner)


def _join_process_group(device: str) -> None:
    """Join torchrun's process group (nccl on CUDA, gloo on the CPU), unless this process already has.

    Whatever still holds the group when the run ends keeps gloo's worker threads alive past
    destroy_process_group, and a worker still freeing a collective's tensor while the interpreter
    shuts down aborts the process ("terminate called without an active exception") after a run
    that finished well. Two things hold it: a DDP wrapper left in reference cycles (collected by
    _leave_process_group), and torch.distributed.nn.functional, which takes the world group as a
    default argument when first imported after this call (so this module imports it first).
    """
    if not dist.is_initialized():
        dist.init_process_group(backend="nccl" if device.startswith("cuda") else "gloo")


def _leave_process_group() -> None:
    """Destroy the process group while the interpreter is whole (see _join_process_group)."""
    if dist.is_initialized():
        gc.collect()  # e.g. a caught exception's frames that hold the trainer and its DDP wrapper
        dist.destroy_process_group()


def _checkpoint_to_resume(resume) -> dict | None:
    """The checkpoint (run folder: its last.pt) to continue, or None for a new run."""
    if resume is None:
        return None
    p = Path(resume)
    ckpt = load_checkpoint(p / "last.pt" if p.is_dir() else p)
    if "train" not in ckpt:
        raise ConfigError(f"{ckpt['path']}: has no training state to resume from")
    return ckpt


def _prepare_run_dir(cfg: TrainRoot, rt: _Runtime, ckpt: dict | None) -> Path:
    """The run folder (the resumed checkpoint's, or a new one chosen by rank 0), with config.yaml."""
    if ckpt is not None:
        run_dir = Path(ckpt["path"]).parent
    else:
        run_dir = _run_dir(cfg.train) if rt.main else None
        if rt.world > 1:
            holder = [str(run_dir) if rt.main else None]
            dist.broadcast_object_list(holder, src=0)
            run_dir = Path(holder[0])
    if rt.main:
        run_dir.mkdir(parents=True, exist_ok=True)
        save_config(run_dir / "config.yaml", cfg)
    log.info(f"run {run_dir}  (world {rt.world}, device {rt.device}, bf16 autocast {rt.amp})")
    return run_dir


def _load_data(cfg: TrainRoot, rt: _Runtime) -> _TrainData:
    """The data set's splits and the training pairs (the default simulated set is built when missing)."""
    if cfg.data.build_default and (Path(cfg.data.root) == Path(DEFAULT_DATA_ROOT) or cfg.data.sim_config):
        if rt.main:
            ensure_default_data(cfg.data.root, cfg.data.sim_config)
        if rt.world > 1:
            dist.barrier()
    ds = load_dataset(cfg.data.root)
    train_seqs, val_seqs = ds.sequences("train"), ds.sequences("val")
    if not train_seqs:
        raise DataFormatError(f"{cfg.data.root}: no sequence in the train split")
    pairs = PairSet.from_sequences(train_seqs, cfg.data.max_gap_frames, cfg.data.max_dist_m,
                                   cfg.data.max_angle_deg)
    log.info(f"data {cfg.data.root}: {len(train_seqs)} train sequences ({len(pairs)} pairs), "
             f"{len(val_seqs)} val, {len(ds.names('test'))} test")
    if cfg.data.mix:
        pairs = PairSet.concat([pairs] + [_source_pairs(cfg.data, k, src) for k, src in enumerate(cfg.data.mix)],
                               [cfg.data.weight] + [src.weight for src in cfg.data.mix])
        train_seqs = pairs.sequences
    return _TrainData(ds, train_seqs, val_seqs, pairs, Augment(**dataclasses.asdict(cfg.augment)))


def _source_pairs(data: DataConfig, k: int, src: DataSource) -> PairSet:
    """The training pairs of ``data.mix[k]`` (its splits, its pair limits or data's)."""
    where = f"data.mix[{k}]"
    if not src.root:
        raise ConfigError(f"{where}.root: empty")
    if not src.weight >= 0 or not math.isfinite(src.weight):
        raise ConfigError(f"{where}.weight must be finite and >= 0, got {src.weight}")
    if not src.redraw_prob <= 1:
        raise ConfigError(f"{where}.redraw_prob must be <= 1 (< 0: augment.redraw_prob's), got {src.redraw_prob}")
    for name, v in (("redraw_m", src.redraw_m), ("redraw_deg", src.redraw_deg)):
        if not 0 <= v < math.inf:
            raise ConfigError(f"{where}.{name} must be finite and >= 0 (0: augment's), got {v}")
    if not 0 <= src.min_dist_m < math.inf:
        raise ConfigError(f"{where}.min_dist_m must be finite and >= 0, got {src.min_dist_m}")
    bad = [x for x in src.splits if x not in SPLITS]
    if bad or not src.splits:
        raise ConfigError(f"{where}.splits: {src.splits}; each one of {list(SPLITS)}")
    ds = load_dataset(src.root)
    seqs = [s for split in src.splits for s in ds.sequences(split)]
    if not seqs:
        raise DataFormatError(f"{where}: {src.root} has no sequence in the splits {src.splits}")
    pairs = PairSet.from_sequences(seqs, src.max_gap_frames or data.max_gap_frames,
                                   src.max_dist_m or data.max_dist_m, src.max_angle_deg or data.max_angle_deg,
                                   src.min_dist_m)
    if len(pairs) == 0:
        raise DataFormatError(f"{where}: {src.root} gives no pair within the limits")
    if src.redraw_prob >= 0:
        pairs.redraw = np.full(len(pairs), float(src.redraw_prob))
    if src.redraw_m or src.redraw_deg:
        pairs.redraw_scale = np.column_stack([np.full(len(pairs), src.redraw_m or np.nan),
                                              np.full(len(pairs), src.redraw_deg or np.nan)])
    log.info(f"data {where} {src.root} ({', '.join(src.splits)}): {len(seqs)} sequences, {len(pairs)} pairs, "
             f"weight {src.weight}")
    return pairs


def _build_model(cfg: TrainRoot, data: _TrainData, device: str, ckpt: dict | None) -> _ModelBundle:
    """Encoder and model from the registries, with weights and target scaling.

    Weights: seeded fresh, or those of ``train.init_from`` (fine-tuning; the
    resumed checkpoint's are loaded by ``_Trainer.resume``). Scaling: from the
    checkpoint that gives the weights (they only make sense with the scaling
    they learned), else from the training labels (``target_scaling``).
    """
    encoder = _encoder_for(cfg)
    record = _model_record(cfg, encoder)
    if ckpt is not None:
        check_same_model(ckpt, record, encoder.to_dict(), ckpt["path"])
    init = None
    if ckpt is None and cfg.train.init_from:
        p = Path(cfg.train.init_from)
        init = load_checkpoint(p / "best.pt" if p.is_dir() else p)
        if cfg.train.init_widen:
            check_widening(init, record, encoder.to_dict(), f"train.init_from {init['path']}")
        else:
            check_same_model(init, record, encoder.to_dict(), f"train.init_from {init['path']}")
    torch.manual_seed(cfg.train.seed)
    model = get_model(cfg.model.name, **record["args"])
    if init is not None:
        state = init["state_dict"]
        if cfg.train.init_widen:
            state = widen_state_dict(state, model.state_dict(), f"train.init_from {init['path']}")
        model.load_state_dict(state)
        log.info(f"weights and target scaling from {init['path']} (trained {init.get('step')} steps)")
    source = ckpt if ckpt is not None else init
    if source is not None:
        scaling = source["scaling"]
        t_mean, t_std = np.asarray(scaling["mean"], np.float64), np.asarray(scaling["std"], np.float64)
    else:
        t_mean, t_std = target_scaling(model, data.pairs, data.augment, cfg.train.seed)
    if cfg.train.loss != "l1" and model.uncertainty == "none":
        raise ConfigError(f"train.loss={cfg.train.loss!r} needs an uncertainty head; model "
                          f"{cfg.model.name!r} has none (use train.loss=l1)")
    if cfg.train.warp_move_share and not getattr(model, "warps", False):
        raise ConfigError(f"train.warp_move_share moves scan 2's grids under a warping model's drawn starts; model "
                          f"{cfg.model.name!r} does not warp (use 0)")
    model.to(device)
    if len(encoder.input_shape) == 3:  # images: channels-last runs the convolutions faster
        model = model.to(memory_format=torch.channels_last)
    n_params = count_parameters(model)
    log.info(f"model {cfg.model.name}: {n_params:,} parameters; encoder {encoder!r}; "
             f"target mean {np.round(t_mean, 5).tolist()} std {np.round(t_std, 5).tolist()}")
    return _ModelBundle(model, encoder, record, t_mean, t_std, n_params)


# ---------------------------------------------------------------------------- the loop


class _Trainer:
    """One run's loop: optimiser, pair loader and ``TrainingState`` around a ``_ModelBundle``.

    ``run`` goes epoch by epoch: ``train_epoch`` (a ``train_step`` per batch),
    then ``end_epoch`` (validate, calibrate, checkpoint, log). A signal lets
    the step finish, then ``stop_here`` writes last.pt and raises ``Interrupted``.
    """

    def __init__(self, cfg: TrainRoot, rt: _Runtime, run_dir: Path, data: _TrainData, net: _ModelBundle):
        self.cfg, self.rt, self.run_dir, self.data, self.net = cfg, rt, run_dir, data, net
        opt = torch.optim.AdamW(net.model.parameters(), lr=cfg.train.lr, weight_decay=cfg.train.weight_decay)
        self.state = TrainingState(opt)
        self.loader = PairLoader(data.pairs, net.encoder, cfg.train.batch_size, cfg.train.seed, data.augment,
                                 cfg.train.pairs_per_epoch, rank=rt.rank, world_size=rt.world)
        self.total_steps = self.loader.steps_per_epoch * cfg.train.epochs
        self.ddp = net.model  # what the steps call: the model, or its DistributedDataParallel wrapper
        self.groups = None  # parameter groups clipped apart (found on the first batch)
        self.bar = None
        self.stop = None  # the StopRequest of graceful_stop while run() runs

    def resume(self, ckpt: dict) -> None:
        """Continue from ``ckpt``: weights, optimiser, counters, logs, calibration, RNG."""
        self.net.model.load_state_dict(ckpt["state_dict"])
        s = self.state = TrainingState.from_dict(ckpt["train"], self.state.optimizer, ckpt["calibration"])
        log.info(f"resumed at step {s.step} (epoch {s.epoch}, step {s.step_in_epoch} of "
                 f"{self.loader.steps_per_epoch})")

    def distribute(self) -> None:
        """Wrap the model in DistributedDataParallel under torchrun (it averages the gradients)."""
        if self.rt.world > 1:
            self.ddp = DistributedDataParallel(
                self.net.model, device_ids=[self.rt.local_rank] if self.rt.dev_type == "cuda" else None)

    def run(self, stop_after_step: int | None = None, on_step=None) -> bool:
        """The epochs from the state's position on; True when ``stop_after_step`` cut the run short."""
        cfg, s = self.cfg.train, self.state
        if cfg.progress and self.rt.main:
            self.bar = tqdm(total=self.total_steps, initial=s.step, desc=f"train {self.cfg.model.name}",
                            unit="step", dynamic_ncols=True, mininterval=PROGRESS_INTERVAL_S, miniters=1)
        try:
            # SIGTERM / SIGINT: finish the step, write last.pt, exit non-zero
            with graceful_stop("flag") as self.stop:
                while s.epoch < cfg.epochs:
                    rate = self.train_epoch(stop_after_step, on_step)
                    self.end_epoch(rate)
                    if self.rt.world > 1:
                        dist.barrier()
                    if s.epoch < cfg.epochs and self._stop_requested():
                        self.stop_here()  # last.pt of this epoch is written
        except _Stop:
            return True
        finally:
            if self.bar is not None:
                self.bar.close()
        return False

    def train_epoch(self, stop_after_step: int | None, on_step) -> float:
        """The rest of the current epoch (from ``state.step_in_epoch``); returns training pairs/s."""
        s, every = self.state, self.cfg.train.ckpt_every_steps
        self.ddp.train()
        t_epoch, pairs_seen = time.perf_counter(), 0
        for xb, yb in self.loader.epoch(s.epoch, s.step_in_epoch):
            self.train_step(xb, yb, on_step)
            pairs_seen += len(yb) * self.rt.world
            s.step_in_epoch += 1  # the checkpoint records the next step to run
            mid_epoch = s.step_in_epoch < self.loader.steps_per_epoch
            if self.rt.main and every and s.step % every == 0 and mid_epoch:
                self.save_last()
            if stop_after_step is not None and s.step >= stop_after_step:
                raise _Stop()
            if mid_epoch and self._stop_requested():
                self.stop_here()
        return pairs_seen / max(time.perf_counter() - t_epoch, 1e-9)

    def train_step(self, xb: np.ndarray, yb: np.ndarray, on_step=None) -> None:
        """One optimiser step on encoded inputs ``xb`` (B, ...) and labels ``yb`` (B, 3) in metres / rad."""
        cfg, s, net, rt = self.cfg.train, self.state, self.net, self.rt
        t_step = time.perf_counter()
        if rt.tuner is not None:
            rt.tuner.begin()
        lr = lr_at(s.step, self.total_steps, cfg)
        for g in s.optimizer.param_groups:
            g["lr"] = lr
        x = torch.from_numpy(xb).to(rt.device, non_blocking=True)
        if x.ndim == 4:
            x = x.contiguous(memory_format=torch.channels_last)
        start = None
        if getattr(net.model, "warps", False):
            # a model that warps scan 2's features by the estimate so far learns from drawn estimates: its target
            # is the residual, the same draw on a resumed run (seeded by the step)
            starts, yb, moves = draw_starts(yb, np.random.default_rng([cfg.seed, s.step]),
                                            move_share=cfg.warp_move_share)
            start = torch.from_numpy(starts.astype(np.float32)).to(rt.device)
            if np.any(moves):
                x = x.clone()
                x[:, 1::2] = move_grids(x[:, 1::2], moves, net.model.spans_m)
        y = torch.from_numpy(((yb - net.mean) / net.std).astype(np.float32)).to(rt.device)  # (B, 3)
        if self.groups is None:
            self.groups = clip_groups(net.model, x)
        with torch.autocast(rt.dev_type, dtype=torch.bfloat16, enabled=rt.amp):
            out = self.ddp(x) if start is None else self.ddp(x, start)  # (B, 3 + U)
        loss, l1 = _loss(out, y, net.model.uncertainty, cfg.loss)
        if not torch.isfinite(loss):
            raise GridodomError(f"loss became {loss.item()} at step {s.step}; lower train.lr")
        s.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.grad_clip:
            for group in self.groups:
                torch.nn.utils.clip_grad_norm_(group, cfg.grad_clip)
        s.optimizer.step()
        step_s = time.perf_counter() - t_step
        if rt.tuner is not None:
            rt.tuner.end(step_s)
        if on_step is not None:
            on_step(s.step, step_s)
        s.step += 1
        s.record_loss(loss.item(), l1.item(), lr, cfg.log_every_steps)
        if self.bar is not None:
            # drawn by the update, at most every PROGRESS_INTERVAL_S (a postfix that refreshed would draw every step)
            self.bar.set_postfix(epoch=s.epoch, loss=f"{loss.item():.3f}", lr=f"{lr:.1e}", refresh=False)
            self.bar.update(1)

    def end_epoch(self, train_rate: float) -> None:
        """Close the epoch; on rank 0 validate, calibrate, write best / last checkpoints, logs, curves."""
        s = self.state
        s.epoch += 1
        s.step_in_epoch = 0
        row = {"epoch": s.epoch, "step": s.step, "lr": s.optimizer.param_groups[0]["lr"],
               "train_loss": s.log_rows[-1]["loss"] if s.log_rows else float("nan"),
               "train_l1": s.log_rows[-1]["l1"] if s.log_rows else float("nan"),
               "train_pairs_per_s": train_rate}
        if not self.rt.main:
            return
        metrics = self.validate_epoch() if self.data.val_seqs else {}
        row.update({f"val_{k}": v for k, v in metrics.items() if k != "cov_const"})
        score = metrics.get("score", -float(s.step))  # without val data the last is the best
        s.history.append(row)
        if score < s.best_score:
            s.best_score = score
            s.calibration = {"cov_scale": float(metrics.get("cov_scale", 1.0)), "cov_const": metrics.get("cov_const")}
            self.save_checkpoint(self.run_dir / "best.pt", False, metrics)
        self.save_checkpoint(self.run_dir / "last.pt", True, metrics)
        self.write_logs()
        plot_curves(self.run_dir / "loss_curve.png", s.log_rows, s.history)
        self._report_epoch(row, metrics, train_rate)

    def validate_epoch(self) -> dict:
        """``validate`` on the val split with the current weights."""
        cfg, net = self.cfg, self.net
        return validate(net.model, net.encoder, net.mean, net.std, self.data.val_seqs,
                        cfg.data.val_max_steps or None, cfg.train.eval_precision, self.rt.device,
                        cfg.train.score_lever_m, cfg.model.name)

    def _report_epoch(self, row: dict, metrics: dict, train_rate: float) -> None:
        msg = (f"epoch {self.state.epoch}/{self.cfg.train.epochs} step {self.state.step}: "
               f"train {row['train_loss']:.4f}, {train_rate:.0f} pairs/s")
        if metrics:
            msg += (f"; val RMS {metrics['rms_trans_m']:.4f} m / {metrics['rms_rot_deg']:.3f} deg, "
                    f"MAE {metrics['mae_dx_m']:.4f} / {metrics['mae_dy_m']:.4f} m / "
                    f"{metrics['mae_dtheta_deg']:.3f} deg, NEES raw {metrics['nees_raw']:.2f}")
        log.info(msg)  # the console handler writes it above the bar (gridodom.cli)

    def save_checkpoint(self, path: Path, with_state: bool, metrics: dict | None = None) -> None:
        """The model's checkpoint at ``path``; ``with_state``: with the ``train`` part to resume from."""
        s, net = self.state, self.net
        ckpt = {
            "model": net.record,
            "encoder": net.encoder.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in net.model.state_dict().items()},
            "scaling": {"mean": net.mean.tolist(), "std": net.std.tolist()},
            "calibration": s.calibration,
            "config": to_dict(self.cfg),
            "parameters": net.n_params,
            "metrics": metrics or {},
            "step": s.step,
            "epoch": s.epoch,
        }
        if with_state:
            ckpt["train"] = s.to_dict()
        save_checkpoint(path, ckpt)

    def write_logs(self) -> None:
        _write_csv(self.run_dir / "metrics.csv", self.state.history)
        _write_csv(self.run_dir / "train_log.csv", self.state.log_rows)

    def save_last(self) -> None:
        """last.pt with the training state, and the logs that go with it."""
        self.save_checkpoint(self.run_dir / "last.pt", True)
        self.write_logs()

    def _stop_requested(self) -> bool:
        return _any_rank(bool(self.stop), self.rt.world, self.rt.device)

    def stop_here(self) -> None:
        """A signal arrived: write last.pt (rank 0) and raise ``Interrupted`` with how to continue."""
        if self.rt.main:
            self.save_last()
        self.stop.raise_if_requested(f"wrote {self.run_dir / 'last.pt'} at step {self.state.step} of "
                                     f"{self.total_steps}; continue with: python -m gridodom.train "
                                     f"--resume {self.run_dir}")


# ---------------------------------------------------------------------------- training


def train(cfg: TrainRoot, resume=None, stop_after_step: int | None = None, on_step=None) -> TrainResult:
    """Train per ``cfg`` (or continue the run whose checkpoint/folder is ``resume``).

    Progress goes to this module's logger (``python -m gridodom.train`` prints
    it). ``stop_after_step``: end abruptly after that step, as a kill would
    (tests). ``on_step(step, seconds)``, if given, is called after every
    optimiser step with its wall time.
    """
    rt = _setup_runtime(cfg)
    ckpt = _checkpoint_to_resume(resume)
    run_dir = _prepare_run_dir(cfg, rt, ckpt)
    data = _load_data(cfg, rt)
    net = _build_model(cfg, data, rt.device, ckpt)
    trainer = _Trainer(cfg, rt, run_dir, data, net)
    if ckpt is not None:
        trainer.resume(ckpt)
    trainer.distribute()
    interrupted = trainer.run(stop_after_step, on_step)
    return _finish(trainer, interrupted)


def _finish(trainer: _Trainer, interrupted: bool) -> TrainResult:
    """Check that the ranks agree; on rank 0 evaluate the best checkpoint on the test split."""
    cfg, rt, run_dir, ds = trainer.cfg, trainer.rt, trainer.run_dir, trainer.data.dataset
    if rt.world > 1 and not interrupted:
        _check_ranks_agree(trainer.net.model)
    result = TrainResult(run_dir, run_dir / "best.pt", run_dir / "last.pt", trainer.state.history, None,
                         interrupted)
    if interrupted or not rt.main:
        return result
    test_names = ds.names("test")
    if cfg.train.eval_test and test_names:
        result.test_summary = evaluate_checkpoint(result.best, [ds.load(n) for n in test_names],
                                                  run_dir / "test", cfg.train.eval_precision, rt.device,
                                                  progress=cfg.train.progress)
    return result


def _any_rank(flag: bool, world: int, device: str = "cpu") -> bool:
    """``flag`` on any rank (a signal may reach the ranks at different steps; all must stop at the same one)."""
    if world == 1:
        return flag
    t = torch.tensor([1.0 if flag else 0.0], device=device)  # nccl reduces CUDA tensors only
    dist.all_reduce(t, op=dist.ReduceOp.MAX)
    return bool(t.item())


def _check_ranks_agree(model: torch.nn.Module) -> None:
    """After DDP training every rank must hold the same weights; GridodomError otherwise."""
    vec = torch.cat([p.detach().double().reshape(-1).cpu() for p in model.parameters()])
    ref = vec.clone()
    dist.broadcast(ref, src=0)
    diff = torch.tensor([float((vec - ref).abs().max())], dtype=torch.float64)
    dist.all_reduce(diff, op=dist.ReduceOp.MAX)
    if diff.item() > 0:
        raise GridodomError(f"ranks disagree on the weights after training (max diff {diff.item():.3g})")
    if dist.get_rank() == 0:
        log.info(f"ranks agree: {dist.get_world_size()} ranks, identical weights")


# ---------------------------------------------------------------------------- command line


def resolve_config(config_path=None, overrides=None, resume=None) -> TrainRoot:
    """The config of a new run (YAML + overrides) or of a resumed one (its own + overrides)."""
    if resume is None:
        return load_config(TrainRoot, config_path, overrides)
    if config_path is not None:
        raise ConfigError("--resume takes the run's own config; pass changes with --set, not --config")
    p = Path(resume)
    ckpt = load_checkpoint(p / "last.pt" if p.is_dir() else p)
    data = apply_overrides(ckpt["config"], overrides, TrainRoot)
    return from_dict(TrainRoot, data, f"{ckpt['path']} config")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="gridodom train", description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, default=None, help="YAML config (default: the built-in defaults)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value, e.g. --set train.lr=3e-4 (repeatable)")
    p.add_argument("--resume", default=None, metavar="RUN", help="run folder or last.pt to continue")
    p.add_argument("--device", default=None, help="shorthand for --set train.device=...")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    overrides = list(args.overrides)
    if args.device:
        overrides.append(f"train.device={args.device}")
    if args.no_progress:
        overrides.append("train.progress=false")
    cfg = resolve_config(args.config, overrides, args.resume)
    res = train(cfg, resume=args.resume)
    if int(os.environ.get("WORLD_SIZE", "1")) > 1:
        _leave_process_group()  # after a failure the process exits as it is: a peer may be stuck in a collective
    if int(os.environ.get("RANK", "0")) == 0:
        print(f"best checkpoint: {res.best}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
