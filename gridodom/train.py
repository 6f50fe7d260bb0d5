"""Train a pose network on scan pairs: ``python -m gridodom.train [--config C] [--set k=v] [--resume RUN]``.

Reads top to bottom (nanoGPT style):

1. config: ``TrainRoot`` defaults (= ``configs/gridnet.yaml``), a YAML file,
   ``--set`` overrides; on ``--resume`` the run's own config (architecture
   from the checkpoint) plus overrides;
2. data: the dataset folder's train / val / test splits (the default
   simulated set is built with ``data_tools.simulate`` when missing);
3. encoder + model from the registries; targets standardised with training
   statistics (stored in the checkpoint);
4. AdamW, linear warm-up then cosine decay, bf16 autocast where supported;
   batches rasterized on the fly in the main process (numba), seeded from
   (seed, epoch, step) so that a resumed or distributed run sees the same pairs;
5. per epoch: validation with the DESIGN.md metrics on consecutive val pairs,
   covariance calibration (NEES scale, or a constant covariance for models
   without an uncertainty head), ``metrics.csv``, ``loss_curve.png``, best
   and last checkpoints (atomic); last also every ``ckpt_every_steps``;
6. at the end: the best checkpoint evaluated on the test split
   (``<run>/test/``, the files every evaluation writes) and the drift table printed.

Multi-GPU / multi-node: launch with ``torchrun``; each rank encodes its share
of every global batch and DistributedDataParallel averages the gradients
(gloo on CPU, nccl on CUDA).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from data_tools.simulate import simulate
from gridodom.calibration import fit_scale
from gridodom.checkpoint import check_same_model, load_checkpoint, save_checkpoint
from gridodom.cli import run_main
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
from gridodom.evaluate import evaluate_checkpoint
from gridodom.evaluation import evaluate
from gridodom.grid import GridSpec
from gridodom.interrupt import graceful_stop
from gridodom.io import atomic_write_bytes, atomic_write_text, load_dataset
from gridodom.metrics import CHI2_3DOF_95, nees
from gridodom.models import (
    count_parameters,
    gaussian_nll,
    get_model,
    import_plugin,
    model_entry,
    split_output,
)
from gridodom.odometer import NetworkEstimator, bf16_supported
from gridodom.pairs import Augment, PairLoader, PairSet
from gridodom.scan import Sequence
from gridodom.threads import ThreadTuner, cpu_cores, set_cpu_threads

__all__ = ["GridConfig", "ModelConfig", "DataConfig", "AugmentConfig", "TrainConfig", "TrainRoot",
           "TrainResult", "train", "ensure_default_data", "lr_at", "main", "DEFAULT_DATA_ROOT"]

DEFAULT_DATA_ROOT = "data/sim-default"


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
class DataConfig:
    root: str = DEFAULT_DATA_ROOT  # dataset folder with manifest.json (splits come from the manifest)
    build_default: bool = True  # simulate data.root when it is missing and is the default or sim_config is set
    sim_config: str = ""  # simulator config to build data.root with ("" = configs/sim.yaml)
    max_gap_frames: int = 3  # training pairs (i, j) with 1 <= j - i <= this ...
    max_dist_m: float = 0.5  # ... and a relative translation of at most this (the first paper: 0.5 m)
    max_angle_deg: float = 10.0  # ... and a relative rotation of at most this (the first paper: 10 deg)
    val_max_steps: int = 400  # per-epoch validation on the first N consecutive steps of each val sequence (0 = all)


@dataclass
class AugmentConfig:
    rotate_deg: float = 180.0  # rotate both scans by U(-a, a) about the first robot pose (label exact); 0 = off
    swap_prob: float = 0.5  # swap the two scans, label inverted
    beam_dropout: float = 0.1  # each scan drops each beam with probability U(0, this)
    range_noise_m: float = 0.0  # sigma of Gaussian noise added to every range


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


def ensure_default_data(root, sim_config: str = "", log=print) -> Path:
    """Build the default simulated data set at ``root`` with the simulator if it is missing."""
    root = Path(root)
    if (root / "manifest.json").is_file():
        return root
    sim_cfg = find_config(sim_config or "configs/sim.yaml")
    log(f"building the default data set {root} from {sim_cfg}")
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
    then overshot when they came back (measured: train L1 0.30 -> 0.54 at
    lr 5e-4, against a steady fall without the clip or with this split).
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
    """DESIGN.md metrics on consecutive val pairs, with the covariance calibrated on them.

    Returns the pooled figures plus ``cov_scale`` (raw NEES mean / 3) or
    ``cov_const`` (second moment of the errors) and the score.
    """
    est = NetworkEstimator(model, encoder, mean, std, name=name, device=device, precision=precision)
    ev = evaluate(est, sequences, max_steps=max_steps, progress=False, log=lambda *_: None)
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


# ---------------------------------------------------------------------------- training


def train(cfg: TrainRoot, resume=None, log=print, stop_after_step: int | None = None,
          on_step=None) -> TrainResult:
    """Train per ``cfg`` (or continue the run whose checkpoint/folder is ``resume``).

    ``on_step(step, seconds)``, if given, is called after every optimiser step with its wall time.
    """
    # -- distributed setup (torchrun sets these) ----------------------------------------------
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    device = cfg.train.device
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError("train.device is cuda but no CUDA device is available")
    if world > 1:
        import torch.distributed as dist

        if device.startswith("cuda"):
            device = f"cuda:{local_rank}"
            torch.cuda.set_device(local_rank)
        if not dist.is_initialized():
            dist.init_process_group(backend="nccl" if device.startswith("cuda") else "gloo")
    main_rank = rank == 0
    say = log if main_rank else (lambda *a, **k: None)
    tuner = None
    if device == "cpu":
        cores = max(cpu_cores() // world, 1)
        if cfg.train.threads:
            set_cpu_threads(cfg.train.threads)
        else:
            tuner = ThreadTuner(cores)
    amp = cfg.train.amp and bf16_supported(device)
    dev_type = "cuda" if device.startswith("cuda") else "cpu"
    precision = cfg.train.eval_precision

    # -- checkpoint to resume -----------------------------------------------------------------
    ckpt = None
    if resume is not None:
        p = Path(resume)
        ckpt = load_checkpoint(p / "last.pt" if p.is_dir() else p)
        if "train" not in ckpt:
            raise ConfigError(f"{ckpt['path']}: has no training state to resume from")
        run_dir = Path(ckpt["path"]).parent
    else:
        run_dir = _run_dir(cfg.train) if main_rank else None
        if world > 1:
            import torch.distributed as dist

            holder = [str(run_dir) if main_rank else None]
            dist.broadcast_object_list(holder, src=0)
            run_dir = Path(holder[0])
    if main_rank:
        run_dir.mkdir(parents=True, exist_ok=True)
        save_config(run_dir / "config.yaml", cfg)
    say(f"run {run_dir}  (world {world}, device {device}, bf16 autocast {amp})")

    # -- data ---------------------------------------------------------------------------------
    if cfg.data.build_default and (Path(cfg.data.root) == Path(DEFAULT_DATA_ROOT) or cfg.data.sim_config):
        if main_rank:
            ensure_default_data(cfg.data.root, cfg.data.sim_config, say)
        if world > 1:
            torch.distributed.barrier()
    ds = load_dataset(cfg.data.root)
    train_seqs, val_seqs = ds.sequences("train"), ds.sequences("val")
    if not train_seqs:
        raise DataFormatError(f"{cfg.data.root}: no sequence in the train split")
    pairs = PairSet.from_sequences(train_seqs, cfg.data.max_gap_frames, cfg.data.max_dist_m,
                                   cfg.data.max_angle_deg)
    augment = Augment(**dataclasses.asdict(cfg.augment))
    say(f"data {cfg.data.root}: {len(train_seqs)} train sequences ({len(pairs)} pairs), "
        f"{len(val_seqs)} val, {len(ds.names('test'))} test")

    # -- encoder, model, target scaling -------------------------------------------------------
    encoder = _encoder_for(cfg)
    model_rec = _model_record(cfg, encoder)
    if ckpt is not None:
        check_same_model(ckpt, model_rec, encoder.to_dict(), ckpt["path"])
        t_mean = np.asarray(ckpt["scaling"]["mean"], np.float64)
        t_std = np.asarray(ckpt["scaling"]["std"], np.float64)
    init = None
    if ckpt is None and cfg.train.init_from:
        p = Path(cfg.train.init_from)
        init = load_checkpoint(p / "best.pt" if p.is_dir() else p)
        check_same_model(init, model_rec, encoder.to_dict(), f"train.init_from {init['path']}")
    torch.manual_seed(cfg.train.seed)
    model = get_model(cfg.model.name, **model_rec["args"])
    if init is not None:  # fine-tuning: the weights only make sense with the scaling they learned
        model.load_state_dict(init["state_dict"])
        t_mean = np.asarray(init["scaling"]["mean"], np.float64)
        t_std = np.asarray(init["scaling"]["std"], np.float64)
        say(f"weights and target scaling from {init['path']} (trained {init.get('step')} steps)")
    elif ckpt is None:
        t_mean, t_std = target_scaling(model, pairs, augment, cfg.train.seed)
    if cfg.train.loss != "l1" and model.uncertainty == "none":
        raise ConfigError(f"train.loss={cfg.train.loss!r} needs an uncertainty head; model "
                          f"{cfg.model.name!r} has none (use train.loss=l1)")
    model.to(device)
    if len(encoder.input_shape) == 3:  # images: channels-last runs the convolutions faster
        model = model.to(memory_format=torch.channels_last)
    n_params = count_parameters(model)
    say(f"model {cfg.model.name}: {n_params:,} parameters; encoder {encoder!r}; "
        f"target mean {np.round(t_mean, 5).tolist()} std {np.round(t_std, 5).tolist()}")
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.train.lr, weight_decay=cfg.train.weight_decay)
    loader = PairLoader(pairs, encoder, cfg.train.batch_size, cfg.train.seed, augment,
                        cfg.train.pairs_per_epoch, rank=rank, world_size=world)
    steps_per_epoch = loader.steps_per_epoch
    total_steps = steps_per_epoch * cfg.train.epochs

    step, epoch, start_in_epoch = 0, 0, 0
    acc_loss, acc_l1, acc_n = 0.0, 0.0, 0  # training loss summed over the current log window
    best_score, history, log_rows = float("inf"), [], []
    calibration = {"cov_scale": 1.0, "cov_const": None}
    if ckpt is not None:
        st = ckpt["train"]
        model.load_state_dict(ckpt["state_dict"])
        opt.load_state_dict(st["optimizer"])
        step, epoch, start_in_epoch = int(st["step"]), int(st["epoch"]), int(st["step_in_epoch"])
        best_score = float(st["best_score"])
        history, log_rows = list(st["history"]), list(st["log"])
        acc_loss, acc_l1, acc_n = float(st["log_acc"][0]), float(st["log_acc"][1]), int(st["log_acc"][2])
        calibration = dict(ckpt["calibration"])
        torch.set_rng_state(st["rng_torch"])
        say(f"resumed at step {step} (epoch {epoch}, step {start_in_epoch} of {steps_per_epoch})")
    if world > 1:
        from torch.nn.parallel import DistributedDataParallel as DDP

        net = DDP(model, device_ids=[local_rank] if dev_type == "cuda" else None)
    else:
        net = model

    def checkpoint(path: Path, with_state: bool, metrics: dict | None = None) -> None:
        state = {
            "model": model_rec,
            "encoder": encoder.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
            "scaling": {"mean": t_mean.tolist(), "std": t_std.tolist()},
            "calibration": calibration,
            "config": to_dict(cfg),
            "parameters": n_params,
            "metrics": metrics or {},
            "step": step,
            "epoch": epoch,
        }
        if with_state:
            state["train"] = {"optimizer": opt.state_dict(), "step": step, "epoch": epoch,
                              "step_in_epoch": step_in_epoch, "rng_torch": torch.get_rng_state(),
                              "best_score": best_score, "history": history, "log": log_rows,
                              "log_acc": [acc_loss, acc_l1, acc_n]}
        save_checkpoint(path, state)

    def write_logs() -> None:
        _write_csv(run_dir / "metrics.csv", history)
        _write_csv(run_dir / "train_log.csv", log_rows)

    # -- loop -----------------------------------------------------------------------------------
    bar = None
    if cfg.train.progress and main_rank:
        from tqdm import tqdm

        bar = tqdm(total=total_steps, initial=step, desc=f"train {cfg.model.name}", unit="step",
                   dynamic_ncols=True)
    interrupted = False
    groups = None  # parameter groups clipped apart (found on the first batch)
    stopper = graceful_stop("flag")  # SIGTERM / SIGINT: finish the step, write last.pt, exit non-zero
    stop = stopper.__enter__()

    def stop_here() -> None:
        if main_rank:
            checkpoint(run_dir / "last.pt", True)
            write_logs()
        stop.raise_if_requested(f"wrote {run_dir / 'last.pt'} at step {step} of {total_steps}; "
                                f"continue with: python -m gridodom.train --resume {run_dir}")
    step_in_epoch = start_in_epoch
    try:
        while epoch < cfg.train.epochs:
            net.train()
            t_epoch, pairs_seen = time.perf_counter(), 0
            for step_in_epoch, (xb, yb) in enumerate(loader.epoch(epoch, start_in_epoch), start=start_in_epoch):
                t_step = time.perf_counter()
                if tuner is not None:
                    tuner.begin()
                for g in opt.param_groups:
                    g["lr"] = lr_at(step, total_steps, cfg.train)
                x = torch.from_numpy(xb).to(device, non_blocking=True)
                if x.ndim == 4:
                    x = x.contiguous(memory_format=torch.channels_last)
                y = torch.from_numpy(((yb - t_mean) / t_std).astype(np.float32)).to(device)
                if groups is None:
                    groups = clip_groups(model, x)
                with torch.autocast(dev_type, dtype=torch.bfloat16, enabled=amp):
                    out = net(x)  # (B, 3 + U)
                loss, l1 = _loss(out, y, model.uncertainty, cfg.train.loss)
                if not torch.isfinite(loss):
                    raise GridodomError(f"loss became {loss.item()} at step {step}; lower train.lr")
                opt.zero_grad(set_to_none=True)
                loss.backward()
                if cfg.train.grad_clip:
                    for group in groups:
                        torch.nn.utils.clip_grad_norm_(group, cfg.train.grad_clip)
                opt.step()
                step_s = time.perf_counter() - t_step
                if tuner is not None:
                    tuner.end(step_s)
                if on_step is not None:
                    on_step(step, step_s)
                step += 1
                pairs_seen += len(yb) * world
                acc_loss, acc_l1, acc_n = acc_loss + loss.item(), acc_l1 + l1.item(), acc_n + 1
                if acc_n >= cfg.train.log_every_steps:
                    log_rows.append({"step": step, "epoch": epoch, "lr": opt.param_groups[0]["lr"],
                                     "loss": acc_loss / acc_n, "l1": acc_l1 / acc_n})
                    acc_loss, acc_l1, acc_n = 0.0, 0.0, 0
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(epoch=epoch, loss=f"{loss.item():.3f}", lr=f"{opt.param_groups[0]['lr']:.1e}")
                step_in_epoch += 1  # the checkpoint records the next step to run
                if main_rank and cfg.train.ckpt_every_steps and step % cfg.train.ckpt_every_steps == 0 \
                        and step_in_epoch < steps_per_epoch:
                    checkpoint(run_dir / "last.pt", True)
                    write_logs()
                if stop_after_step is not None and step >= stop_after_step:
                    raise _Stop()
                if step_in_epoch < steps_per_epoch and _any_rank(bool(stop), world, device):
                    stop_here()
            train_rate = pairs_seen / max(time.perf_counter() - t_epoch, 1e-9)
            # -- end of epoch: validate, calibrate, checkpoint ------------------------------------
            epoch += 1
            start_in_epoch, step_in_epoch = 0, 0
            row = {"epoch": epoch, "step": step, "lr": opt.param_groups[0]["lr"],
                   "train_loss": log_rows[-1]["loss"] if log_rows else float("nan"),
                   "train_l1": log_rows[-1]["l1"] if log_rows else float("nan"),
                   "train_pairs_per_s": train_rate}
            if main_rank:
                metrics = {}
                if val_seqs:
                    metrics = validate(model, encoder, t_mean, t_std, val_seqs, cfg.data.val_max_steps or None,
                                       precision, device, cfg.train.score_lever_m, cfg.model.name)
                    row.update({f"val_{k}": v for k, v in metrics.items() if k != "cov_const"})
                score = metrics.get("score", -float(step))  # without val data the last is the best
                history.append(row)
                if score < best_score:
                    best_score = score
                    calibration = {"cov_scale": float(metrics.get("cov_scale", 1.0)),
                                   "cov_const": metrics.get("cov_const")}
                    checkpoint(run_dir / "best.pt", False, metrics)
                checkpoint(run_dir / "last.pt", True, metrics)
                write_logs()
                plot_curves(run_dir / "loss_curve.png", log_rows, history)
                msg = f"epoch {epoch}/{cfg.train.epochs} step {step}: train {row['train_loss']:.4f}, " \
                      f"{train_rate:.0f} pairs/s"
                if metrics:
                    msg += (f"; val RMS {metrics['rms_trans_m']:.4f} m / {metrics['rms_rot_deg']:.3f} deg, "
                            f"MAE {metrics['mae_dx_m']:.4f} / {metrics['mae_dy_m']:.4f} m / "
                            f"{metrics['mae_dtheta_deg']:.3f} deg, NEES raw {metrics['nees_raw']:.2f}")
                if bar is not None:
                    bar.write(msg)
                else:
                    say(msg)
            if world > 1:
                torch.distributed.barrier()
            if epoch < cfg.train.epochs and _any_rank(bool(stop), world, device):
                stop_here()  # last.pt of this epoch is written
    except _Stop:
        interrupted = True
    finally:
        stopper.__exit__(None, None, None)
        if bar is not None:
            bar.close()
    if world > 1 and not interrupted:
        _check_ranks_agree(model)
    result = TrainResult(run_dir, run_dir / "best.pt", run_dir / "last.pt", history, None, interrupted)
    if interrupted or not main_rank:
        return result

    # -- test split ----------------------------------------------------------------------------
    test_names = ds.names("test")
    if cfg.train.eval_test and test_names:
        result.test_summary = evaluate_checkpoint(result.best, [ds.load(n) for n in test_names],
                                                  run_dir / "test", precision, device, log=say,
                                                  progress=cfg.train.progress)
    return result


def _any_rank(flag: bool, world: int, device: str = "cpu") -> bool:
    """``flag`` on any rank (a signal may reach the ranks at different steps; all must stop at the same one)."""
    if world == 1:
        return flag
    import torch.distributed as dist

    t = torch.tensor([1.0 if flag else 0.0], device=device)  # nccl reduces CUDA tensors only
    dist.all_reduce(t, op=dist.ReduceOp.MAX)
    return bool(t.item())


def _check_ranks_agree(model: torch.nn.Module) -> None:
    """After DDP training every rank must hold the same weights; GridodomError otherwise."""
    import torch.distributed as dist

    vec = torch.cat([p.detach().double().reshape(-1).cpu() for p in model.parameters()])
    ref = vec.clone()
    dist.broadcast(ref, src=0)
    diff = torch.tensor([float((vec - ref).abs().max())], dtype=torch.float64)
    dist.all_reduce(diff, op=dist.ReduceOp.MAX)
    if diff.item() > 0:
        raise GridodomError(f"ranks disagree on the weights after training (max diff {diff.item():.3g})")
    if dist.get_rank() == 0:
        print(f"ranks agree: {dist.get_world_size()} ranks, identical weights", flush=True)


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
    p = argparse.ArgumentParser(prog="python -m gridodom.train", description=__doc__.split("\n")[0])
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
    if int(os.environ.get("RANK", "0")) == 0:
        print(f"best checkpoint: {res.best}")
    if int(os.environ.get("WORLD_SIZE", "1")) > 1:
        import torch.distributed as dist

        if dist.is_initialized():
            dist.destroy_process_group()
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
