"""Checkpoints: plain containers of tensors, loaded with ``torch.load(weights_only=True)``.

A checkpoint (nanoGPT style) holds everything needed to rebuild the model
and its input, to turn its outputs into poses and covariances, and to resume
training exactly:

- ``format`` ("gridodom-checkpoint"), ``version``
- ``model``: ``{"name", "plugin", "args"}`` (builder keyword arguments,
  ``input_shape`` included); ``encoder``: ``{"name", "args"}``
- ``state_dict``: the model weights
- ``scaling``: ``{"mean": [3], "std": [3]}`` target standardisation (training set)
- ``calibration``: ``{"cov_scale": float, "cov_const": 3 x 3 list or None}``
- ``train``: ``{"optimizer", "step", "epoch", "step_in_epoch", "rng_torch",
  "best_score", "history", "log"}`` (absent in an exported/stripped file)
- ``config``: the resolved training config as a plain dict
- ``proposers`` (optional): ``{"pretrained-coarse": "proposer.pt"}``, the networks adapted together with this one
  (``gridodom adapt``): where a search names a key as this network's proposer, the file of that name beside this
  one runs instead (``NetworkEstimator.from_checkpoint``)
- ``release``: ``{"step", "epoch", "best_score"}`` in a released file (``release_checkpoint``:
  the weights without the training state; the shipped ``gridodom/weights/gridnet-universal.pt``
  is one, found under the name ``"pretrained"`` wherever a checkpoint is taken, and the keyframe
  hybrid's coarse proposer ``gridodom/weights/gridnet-coarse.pt`` another, ``"pretrained-coarse"``)

Only tensors, numbers, strings, lists and dicts, so that loading cannot run
code (``weights_only=True`` refuses anything else).
"""

from __future__ import annotations

import io
from pathlib import Path

import torch

from gridodom.errors import CheckpointError
from gridodom.io import atomic_write_bytes

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_VERSION", "PRETRAINED", "PRETRAINED_COARSE", "SHIPPED", "save_checkpoint", "load_checkpoint",
           "check_same_model", "check_widening", "widen_state_dict", "resolve_checkpoint", "pretrained_path", "release_checkpoint"]

CHECKPOINT_FORMAT = "gridodom-checkpoint"
CHECKPOINT_VERSION = 1
_REQUIRED = ("model", "encoder", "state_dict", "scaling", "calibration")
PRETRAINED = "pretrained"  # the name that means the shipped weights wherever a checkpoint is taken
PRETRAINED_COARSE = "pretrained-coarse"  # the shipped coarse network: the keyframe hybrid's proposer
SHIPPED = {PRETRAINED: "gridnet-universal.pt", PRETRAINED_COARSE: "gridnet-coarse.pt"}  # in gridodom/weights/


def save_checkpoint(path, ckpt: dict) -> Path:
    """Write ``ckpt`` atomically (temporary file, then rename)."""
    doc = {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, **ckpt}
    buf = io.BytesIO()
    torch.save(doc, buf)
    return atomic_write_bytes(path, buf.getvalue())


def pretrained_path(name: str = PRETRAINED) -> Path:
    """The shipped weights of ``name`` (one of ``SHIPPED``: package data in ``gridodom/weights/``)."""
    if name not in SHIPPED:
        raise CheckpointError(f"no shipped weights named {name!r}; one of {', '.join(SHIPPED)}")
    p = Path(__file__).resolve().parent / "weights" / SHIPPED[name]
    if not p.is_file():
        raise CheckpointError(f"this install of gridodom has no shipped weights ({p} is missing); "
                              f"train a network with python -m gridodom.train and give its run folder instead")
    return p


def release_checkpoint(src, dst, inference: dict | None = None, calibration: dict | None = None,
                       note: dict | None = None, proposers: dict | None = None) -> Path:
    """Write ``src`` without its training state (optimizer, RNG, history): weights to ship or share.

    ``inference``: how the network is best run (``{"passes": 3, "symmetric": false}``),
    the defaults of ``NetworkEstimator.from_checkpoint`` for this file. ``calibration``: the
    covariance calibration to ship instead of ``src``'s. ``note``: more of how the file was made,
    added to its ``release`` record. ``proposers``: the file's ``proposers`` record (None: ``src``'s, if any).
    """
    ckpt = load_checkpoint(src)
    keep = {k: v for k, v in ckpt.items() if k not in ("train", "path", "format", "version")}
    if inference is not None:
        keep["inference"] = dict(inference)
    if calibration is not None:
        keep["calibration"] = dict(calibration)
    if proposers is not None:
        keep["proposers"] = dict(proposers)
    state = ckpt.get("train") or ckpt.get("release") or {}  # a released file keeps its record
    keep["release"] = {k: state.get(k, ckpt.get(k)) for k in ("step", "epoch", "best_score")
                       if state.get(k, ckpt.get(k)) is not None}  # no "train": not resumable
    keep["release"].update(note or {})
    return save_checkpoint(dst, keep)


def resolve_checkpoint(path) -> Path:
    """A checkpoint file, a run folder (its ``best.pt``, else ``last.pt``), or a shipped network's name
    (``SHIPPED``: ``"pretrained"``, ``"pretrained-coarse"``)."""
    if str(path) in SHIPPED:
        return pretrained_path(str(path))
    p = Path(path)
    if p.is_dir():
        for name in ("best.pt", "last.pt"):
            if (p / name).is_file():
                return p / name
        raise CheckpointError(f"{p}: run folder without best.pt or last.pt")
    if not p.is_file():
        raise CheckpointError(f"{p}: no such checkpoint")
    return p


def load_checkpoint(path, map_location="cpu") -> dict:
    """Read a checkpoint safely; CheckpointError for a foreign, corrupt or code-carrying file."""
    p = resolve_checkpoint(path)
    try:
        doc = torch.load(p, map_location=map_location, weights_only=True)
    except Exception as e:  # noqa: BLE001 - a corrupt file fails inside torch's unpickler in many ways (IndexError, ...)
        raise CheckpointError(f"{p}: not a loadable weights-only checkpoint ({type(e).__name__}: "
                              f"{str(e).splitlines()[0] if str(e) else ''})") from e
    if not isinstance(doc, dict) or doc.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{p}: not a {CHECKPOINT_FORMAT} file")
    if doc.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{p}: checkpoint version {doc.get('version')}, this gridodom reads "
                              f"{CHECKPOINT_VERSION}")
    missing = [k for k in _REQUIRED if k not in doc]
    if missing:
        raise CheckpointError(f"{p}: checkpoint lacks {missing}")
    swap = doc.get("proposers", {})
    if not (isinstance(swap, dict) and all(isinstance(k, str) and isinstance(v, str) and v and Path(v).name == v
                                           and v not in (".", "..") for k, v in swap.items())):
        raise CheckpointError(f"{p}: proposers record must map names to file names beside it, got {swap!r}")
    doc["path"] = str(p)
    return doc


def _differences(what: str, want: dict, got: dict, keys=None) -> list[str]:
    """"what.key: checkpoint X, config Y" for every key (default: all but "plugin") whose values differ."""
    keys = sorted((set(want) | set(got)) - {"plugin"}) if keys is None else keys
    return [f"{what}.{key}: checkpoint {want.get(key)!r}, config {got.get(key)!r}"
            for key in keys if _plain(want.get(key)) != _plain(got.get(key))]


def check_same_model(ckpt: dict, model: dict, encoder: dict, where: str = "checkpoint") -> None:
    """CheckpointError unless the model and encoder records equal the checkpoint's."""
    problems = _differences("model", ckpt["model"], model) + _differences("encoder", ckpt["encoder"], encoder)
    if problems:
        raise CheckpointError(f"{where} was made with a different model or input: " + "; ".join(problems))


def check_widening(ckpt: dict, model: dict, encoder: dict, where: str = "checkpoint") -> None:
    """CheckpointError unless the model is the checkpoint's with more input channels, its input a superset.

    The model records must agree in everything but the input's channel count
    (which may only grow), and every argument of the checkpoint's encoder must
    have the same value in the new one (``GridContextEncoder`` keeps
    ``GridEncoder``'s grid as its first two channels).
    """
    def without_shape(rec):
        args = {k: v for k, v in dict(rec.get("args") or {}).items() if k != "input_shape"}
        return {**rec, "args": args}, list(_plain(dict(rec.get("args") or {}).get("input_shape") or []))

    (want, w_shape), (got, g_shape) = without_shape(ckpt["model"]), without_shape(model)
    problems = _differences("model", want, got)
    if not w_shape or len(w_shape) != len(g_shape) or w_shape[1:] != g_shape[1:] or g_shape[0] < w_shape[0]:
        problems.append(f"model.input_shape: checkpoint {w_shape}, config {g_shape} (only the channels may grow)")
    e_args, n_args = dict(ckpt["encoder"].get("args") or {}), dict(encoder.get("args") or {})
    problems += _differences("encoder.args", e_args, n_args, keys=sorted(e_args))
    if problems:
        raise CheckpointError(f"{where} cannot be widened into this model: " + "; ".join(problems))


def widen_state_dict(state: dict, target: dict, where: str = "checkpoint") -> dict:
    """``state`` with every tensor that has fewer input channels (dim 1) than ``target``'s zero-padded to them.

    The new channels' weights start at zero, so the widened model computes
    exactly what the old one did until training moves them. Any other shape
    difference, or a missing or extra key, is a CheckpointError.
    """
    if set(state) != set(target):
        raise CheckpointError(f"{where}: weights differ in keys: missing {sorted(set(target) - set(state))[:5]}, "
                              f"unexpected {sorted(set(state) - set(target))[:5]}")
    out, widened = {}, []
    for key, v in state.items():
        t = target[key]
        if v.shape == t.shape:
            out[key] = v
        elif v.ndim == t.ndim >= 2 and v.shape[0] == t.shape[0] and v.shape[2:] == t.shape[2:] \
                and v.shape[1] < t.shape[1]:
            w = torch.zeros(t.shape, dtype=v.dtype)
            w[:, : v.shape[1]] = v
            out[key] = w
            widened.append(key)
        else:
            raise CheckpointError(f"{where}: {key} has shape {tuple(v.shape)}, the model {tuple(t.shape)}")
    if not widened:
        raise CheckpointError(f"{where}: nothing to widen (the model takes the same input)")
    return out


def _plain(v):
    """Tuples and lists compare equal (configs use lists, builders tuples)."""
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v
