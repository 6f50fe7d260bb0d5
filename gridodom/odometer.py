"""Running a trained network: a batched ``PairEstimator`` and a streaming ``Odometer``.

``NetworkEstimator`` turns M scan pairs into M relative poses with
covariances, in batches: encode (rasterize) -> network -> un-standardise the
mean -> covariance. The covariance is the one the metrics use: of the error
``E = inv(T) * T^`` in (dx, dy, dtheta) (m, m, rad), i.e. a perturbation on
the right of the estimate. For a model with a Cholesky head it is
``J D (s L L^T) D J^T`` with ``L`` from the network, ``s`` the calibration
scale fitted on the validation split, ``D = diag(target std)`` and
``J = blockdiag(R(-theta^), 1)``; for a model without one it is the constant
covariance of the validation errors.

``Odometer`` chains the estimates of a scan stream: ``step(scan) -> (pose,
covariance)``, propagating the covariance to first order, and counts the
scans it could not use (``Odometer.stats``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from gridodom import se2
from gridodom.agreement import scan_agreement
from gridodom.checkpoint import PRETRAINED, load_checkpoint, resolve_checkpoint
from gridodom.encoders import Encoder, check_encoder, encoder_from_dict
from gridodom.errors import CheckpointError, ConfigError, ValidationError
from gridodom.evaluation import Estimates
from gridodom.headings import heading_proposals
from gridodom.models import (
    LOG_DIAG_RANGE,
    get_model,
    import_plugin,
    prepare_for_inference,
    split_output,
)
from gridodom.pairs import transform_scans
from gridodom.scan import Scan, Sequence
from gridodom.search import SEARCH_FIELDS, SearchOptions
from gridodom.threads import ThreadTuner, cpu_cores, set_cpu_threads

__all__ = ["INFERENCE_KEYS", "model_from_checkpoint", "bf16_supported", "default_batch_size", "NetworkEstimator", "Odometer", "covariance_from_params",
           "estimator_from_checkpoint", "OdometerStats", "KeyframeState", "plan_keyframes", "keyframe_steps",
           "fuse_keyframe_matches", "own_proposer"]


def bf16_supported(device: str = "cpu") -> bool:
    """Whether bf16 matmuls/convolutions are fast here (CUDA, or a CPU with AVX512-BF16/AMX)."""
    if str(device).startswith("cuda"):
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    flags = _cpu_flags()
    if flags is not None:  # oneDNN also "supports" bf16 on plain AVX-512, emulated there: slower than fp32
        return bool(flags & {"amx_bf16", "avx512_bf16"})
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


@functools.cache
def _cpu_flags() -> frozenset[str] | None:
    """The CPU's feature flags from /proc/cpuinfo (Linux), else None."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.split(":", 1)[1].split())
    return None


def model_from_checkpoint(ckpt: dict) -> tuple[torch.nn.Module, Encoder]:
    """Rebuild the (fp32, CPU, eval-mode) model and its encoder from a loaded checkpoint."""
    where = ckpt.get("path", "checkpoint")
    rec = ckpt["model"]
    import_plugin(rec.get("plugin", ""))
    encoder = encoder_from_dict(ckpt["encoder"])
    args = dict(rec.get("args") or {})
    if tuple(args.get("input_shape", ())) != tuple(encoder.input_shape):
        raise CheckpointError(f"{where}: model input shape {args.get('input_shape')} does not match "
                              f"the encoder's {encoder.input_shape}")
    try:
        model = get_model(rec["name"], **args)
        model.load_state_dict(ckpt["state_dict"])
    except (RuntimeError, ValueError, KeyError) as e:
        raise CheckpointError(f"{where}: weights do not fit model {rec.get('name')!r} {args}: "
                              f"{str(e).splitlines()[0]}") from e
    return model.eval(), encoder


def covariance_from_params(params: np.ndarray, poses: np.ndarray, std: np.ndarray,
                           scale: float = 1.0) -> np.ndarray:
    """(M, 6) Cholesky parameters of the standardised covariance -> (M, 3, 3) metric covariance.

    See the module docstring: ``J D (scale L L^T) D J^T``.
    """
    p = np.asarray(params, np.float64)
    m = len(p)
    d = np.exp(np.clip(p[:, :3], *LOG_DIAG_RANGE))
    L = np.zeros((m, 3, 3))
    L[:, 0, 0], L[:, 1, 1], L[:, 2, 2] = d[:, 0], d[:, 1], d[:, 2]
    L[:, 1, 0], L[:, 2, 0], L[:, 2, 1] = p[:, 3], p[:, 4], p[:, 5]
    sigma = scale * L @ np.swapaxes(L, 1, 2)
    sigma = sigma * np.outer(std, std)[None]  # D S D
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    J = np.zeros((m, 3, 3))
    J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1], J[:, 2, 2] = c, s, -s, c, 1.0  # R(-theta)
    return J @ sigma @ np.swapaxes(J, 1, 2)


MAP_CACHE_SCANS = 1024  # scans whose maps a warping model's estimator keeps (NetworkEstimator._scan_maps)


def default_batch_size(device, input_shape: tuple[int, ...] | None = None) -> int:
    """Pairs per network call: 24 on a CPU for 224-cell grids, 256 on a GPU.

    On the CPU smaller batches keep each layer's activations closer to the
    caches, which makes a pair cheaper (results/cost/README.md measures it);
    a grid input (C, H, W) of fewer cells takes proportionally more pairs for
    the same activations (96 for 112-cell grids), up to 256.
    """
    if torch.device(device).type == "cuda":
        return 256
    if input_shape is not None and len(input_shape) == 3:
        return int(min(256, 24 * max(1, (224 * 224) // max(1, input_shape[1] * input_shape[2]))))
    return 24


# how a network is run: the fields of ``SearchOptions``, which a checkpoint's ``inference`` record may set
INFERENCE_KEYS = SEARCH_FIELDS
SAME_BASIN_M, SAME_BASIN_DEG = 0.1, 5.0  # a search's screened answers this close are one basin: one goes on
# the previous step's answer starts a search from the nearest node of this lattice (2 cm, 1 deg): a re-search in a
# later round then waits for the answer before it to move by more than rounding (chosen on intel: results/cost)
GUESS_SNAP_M, GUESS_SNAP_DEG = 0.02, 1.0
START_CHECK_M = 0.05  # forward-backward disagreement of a start's answer: per this many metres ... (and per degree)


class _SearchOption:
    """A search option read as an estimator's attribute: ``est.passes`` is ``est.search.passes``.

    Read-only: an assignment would leave the record behind it unchanged, so it
    says how to change the record instead.
    """

    def __set_name__(self, owner, name: str):
        self.name = name

    def __get__(self, obj, objtype=None):
        return self if obj is None else getattr(obj.search, self.name)

    def __set__(self, obj, value):
        raise AttributeError(f"{type(obj).__name__}.{self.name} is read from its search options: "
                             f"est.search = est.search.replace({self.name}=...)")


class NetworkEstimator:
    """A trained pose network as a ``gridodom.evaluation.PairEstimator`` (batched).

    ``precision``: "fp32", "bf16" (weights and activations; faster on CPUs
    with AMX) or "auto" (bf16 where ``bf16_supported``). ``batch_size``:
    pairs per network call (None: ``default_batch_size``). ``search``
    (``gridodom.search.SearchOptions``; None: its defaults, one pass from zero
    motion) says how each pair is searched; its fields read as attributes too
    (``est.passes``). ``passes``: refinement passes (``_refined``);
    ``starts``: starting estimates searched from, each answer checked by
    ``check_passes`` backward passes and by how many scan points agree under
    it, weighted ``agree_weight`` (``_searched``), for steps beyond the
    training envelope (keyframe logs).
    ``motion_start`` (with ``starts``): the previous step's answer is one more
    start, a constant-velocity guess (``estimate_pairs``' ``prior``; ``estimate``
    finds it among consecutive pairs); ``motion_weight`` (0: off) adds to
    every answer's score this much per metre it lies from that guess (a
    motion model: along a bare corridor the answers score alike, and a
    robot's motion changes little from one step to the next).
    ``screen_keep`` (with ``starts``; 0: off): after ``screen_passes``
    passes from every start only this many go on, those the scans and the
    covariance like best (``_searched``).
    ``heading_proposals`` (with ``starts``; 0: off): every start is searched
    turned by each of this many headings the pair's wall directions propose
    (``gridodom.headings``; ``_starts``), so the starts need span only the
    step's translation.
    ``warp_anchor_m`` (a warping model; 0: off) and ``warp_anchor_deg``: a
    pass draws scan 2 anew at the estimate so far snapped to a lattice of that
    many metres and degrees, encodes it (kept by content, like every scan) and
    warps its maps only by what is left (``_pass``): a warp of a metre and tens
    of degrees is biased, one within a lattice cell is not (results/cost).
    ``symmetric``: the forward-backward average (``estimate_pairs``).
    ``keyframe_m`` (0: off) and ``keyframe_deg``: along a chain of consecutive
    pairs, each scan is matched against a keyframe until it lies this far from
    it, ``keyframe_passes`` passes from the chained steps (``estimate``,
    ``plan_keyframes``); the streaming ``Odometer`` does the same.
    ``keyframe_fuse`` (0: off): the direct steps join the keyframe matches,
    their covariances times this (``fuse_keyframe_matches``); with
    ``keyframe_smooth`` a batch is smoothed too, each scan's pose hearing the
    matches after it (offline: the ``Odometer`` filters, it cannot wait).
    """

    # the fields of ``search`` as attributes, read-only
    passes = _SearchOption()
    symmetric = _SearchOption()
    starts = _SearchOption()
    check_passes = _SearchOption()
    agree_weight = _SearchOption()
    motion_start = _SearchOption()
    motion_weight = _SearchOption()
    screen_keep = _SearchOption()
    screen_passes = _SearchOption()
    heading_proposals = _SearchOption()
    keyframe_m = _SearchOption()
    keyframe_deg = _SearchOption()
    keyframe_passes = _SearchOption()
    keyframe_fuse = _SearchOption()
    keyframe_smooth = _SearchOption()
    warp_anchor_m = _SearchOption()
    warp_anchor_deg = _SearchOption()
    proposer = _SearchOption()
    proposer_passes = _SearchOption()
    proposer_keyframe_passes = _SearchOption()
    proposer_checks = _SearchOption()

    def __init__(self, model: torch.nn.Module, encoder: Encoder, target_mean, target_std, *,
                 cov_scale: float = 1.0, cov_const=None, search: SearchOptions | None = None, name: str = "gridnet",
                 device: str = "cpu", precision: str = "fp32", batch_size: int | None = None,
                 min_returns: int = 10):
        if precision == "auto":
            precision = "bf16" if bf16_supported(device) else "fp32"
        if precision not in ("fp32", "bf16"):
            raise ValidationError(f"precision must be fp32, bf16 or auto, got {precision!r}")
        if search is None:
            search = SearchOptions()
        self.name = name
        self.encoder = encoder
        self.device = torch.device(device)
        self.precision = precision
        self.dtype = torch.bfloat16 if precision == "bf16" else torch.float32
        self.uncertainty = model.uncertainty
        self.net = prepare_for_inference(model, self.dtype, self.device)
        self.mean = np.asarray(target_mean, np.float64).reshape(3)
        self.std = np.asarray(target_std, np.float64).reshape(3)
        self.cov_scale = float(cov_scale)
        self.cov_const = None if cov_const is None else np.asarray(cov_const, np.float64).reshape(3, 3)
        self.batch_size = int(batch_size or default_batch_size(self.device, encoder.input_shape))
        self._batch_size_given = batch_size  # a proposer network runs at its own default unless one was given
        self.min_returns = int(min_returns)
        self._keyframe: tuple[str | None, KeyframeState | None] = (None, None)  # where the last batch's chain stands
        self._buf = None
        self._inputs: tuple[torch.Tensor, torch.Tensor] | None = None  # _network_input's buffers
        self.warps = bool(getattr(model, "warps", False))  # encodes each scan once, a pass warps its maps
        self.search = search
        if self.warps:
            _check_spans(model, encoder, name)
        self._maps: dict[bytes, tuple[torch.Tensor, torch.Tensor]] = {}  # a warping model's maps, by scan
        self._maps_of: list[tuple] = []  # ... and the last arrays' gathered maps
        self._answers: tuple[str | None, dict[int, np.ndarray]] = (None, {})  # the last batch's, by its scans 1
        self._proposer: tuple[str | None, NetworkEstimator | None] = (None, None)  # proposer_network's, by name

    @property
    def search(self) -> SearchOptions:
        """The search options; set a new record (``est.search.replace(...)``), checked against the model."""
        return self._search

    @search.setter
    def search(self, search: SearchOptions) -> None:
        if not isinstance(search, SearchOptions):
            raise ValidationError(f"search must be a SearchOptions (SearchOptions.from_dict for a mapping), "
                                  f"got {type(search).__name__}")
        if search.warp_anchor_m and not self.warps:
            raise ValidationError(f"{self.name}: warp_anchor_m anchors the warp of a model that warps scan 2's "
                                  f"feature maps (gridwarp); this model re-draws scan 2 itself: leave it 0")
        if search.proposes:
            try:
                resolve_checkpoint(search.proposer)
            except CheckpointError as e:
                raise CheckpointError(f"{self.name}: proposer: {e}") from e
        self._search = search

    @classmethod
    def from_checkpoint(cls, path, device: str = "cpu", precision: str = "fp32", batch_size: int | None = None,
                        encoder: Encoder | None = None, search: SearchOptions | None = None,
                        name: str | None = None, min_returns: int = 10, **fields) -> NetworkEstimator:
        """Load a checkpoint file, run folder or ``"pretrained"``; ``encoder``, if given, must make the trained input.

        The search: the checkpoint's ``inference`` record (the shipped weights
        say how they are best run; absent fields: ``SearchOptions``' defaults),
        or ``search`` in its place, with ``fields`` (``passes=3``, any field of
        ``SearchOptions``) changed on top. A proposer the checkpoint was
        adapted with (its ``proposers`` record) runs where the search names the
        one it was adapted from. A record with a key this version
        does not know is refused (CheckpointError): it asks for a search this
        code cannot run; a keyword that is not a field, ConfigError.
        """
        ckpt = load_checkpoint(path)
        recorded = _recorded_search(ckpt)
        model, enc = model_from_checkpoint(ckpt)
        if encoder is not None:
            check_encoder(ckpt["encoder"], encoder, ckpt["path"])
            enc = encoder
        cal = ckpt["calibration"]
        search = own_proposer(ckpt, (recorded if search is None else search).replace(**fields))
        return cls(model, enc, ckpt["scaling"]["mean"], ckpt["scaling"]["std"], cov_scale=cal.get("cov_scale", 1.0),
                   cov_const=cal.get("cov_const"), search=search, name=name or ckpt["model"]["name"], device=device,
                   precision=precision, batch_size=batch_size, min_returns=min_returns)

    @classmethod
    def from_pretrained(cls, **kw) -> NetworkEstimator:
        """The shipped network (``gridodom/weights/gridnet-universal.pt``), nothing to train."""
        return cls.from_checkpoint(PRETRAINED, **kw)

    # ------------------------------------------------------------------ raw network
    def predict_encoded(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Network outputs for encoded pairs (M, *input_shape): standardised mean (M, 3), params or None."""
        return self._predict(torch.from_numpy(np.ascontiguousarray(x)))

    @torch.inference_mode()
    def _predict(self, t: torch.Tensor) -> tuple[np.ndarray, np.ndarray | None]:
        """``predict_encoded`` on a tensor on the CPU, in either memory layout (channels-last: one copy fewer)."""
        if tuple(t.shape[1:]) != tuple(self.encoder.input_shape):
            raise CheckpointError(f"{self.name}: input of shape {tuple(t.shape[1:])}, the model was "
                                  f"trained on {tuple(self.encoder.input_shape)}")
        out = self.net(self._network_input(t)).float().cpu()
        mean, params = split_output(out, self.uncertainty)
        return mean.numpy().astype(np.float64), None if params is None else params.numpy().astype(np.float64)

    @torch.inference_mode()
    def predict_warped(self, a0: torch.Tensor, b1: torch.Tensor, start: np.ndarray | None
                       ) -> tuple[np.ndarray, np.ndarray | None]:
        """A warping model's outputs for M pairs given as its projected maps (``_scan_maps``) and the estimates so
        far ``start`` (M, 3; None: zero motion): standardised residual (M, 3), params or None."""
        st = None if start is None else torch.from_numpy(np.asarray(start, np.float32)).to(self.device)
        out = self.net.head(a0, b1, st).float().cpu()
        mean, params = split_output(out, self.uncertainty)
        return mean.numpy().astype(np.float64), None if params is None else params.numpy().astype(np.float64)

    def _network_input(self, t: torch.Tensor) -> torch.Tensor:
        """Encoded pairs (uint8, on the CPU) as the network takes them: its dtype, device and (4D) channels-last.

        On a CPU through two buffers kept from call to call (the dtype first,
        then the layout; input drawn channels-last skips the first), sized
        once for the largest call: a fresh tensor of a batch's grids is tens
        of MB of new pages on every call, and a search's calls vary in size
        from one to the next.
        """
        if t.ndim != 4 or self.device.type != "cpu":
            fmt = torch.channels_last if t.ndim == 4 else torch.contiguous_format
            return t.to(self.device).to(dtype=self.dtype, memory_format=fmt)
        n = len(t)
        if self._inputs is None or tuple(self._inputs[0].shape[1:]) != tuple(t.shape[1:]) or len(self._inputs[0]) < n:
            shape = (max(n, self.batch_size), *t.shape[1:])
            self._inputs = (torch.empty(shape, dtype=self.dtype),
                            torch.empty(shape, dtype=self.dtype, memory_format=torch.channels_last))
        plain, last = self._inputs
        if t.is_contiguous(memory_format=torch.channels_last):  # drawn channels-last: the dtype is all that changes
            return last[:n].copy_(t)
        return last[:n].copy_(plain[:n].copy_(t))

    def outputs_to_estimates(self, mean_std: np.ndarray, params: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Standardised network outputs -> (M, 3) relative poses and (M, 3, 3) covariances."""
        poses = mean_std * self.std + self.mean
        poses[:, 2] = se2.wrap_angle(poses[:, 2])
        if params is not None:
            cov = covariance_from_params(params, poses, self.std, self.cov_scale)
        elif self.cov_const is not None:
            cov = np.broadcast_to(self.cov_const, (len(poses), 3, 3)).copy()
        else:
            cov = np.full((len(poses), 3, 3), np.nan)
        return poses, cov

    # ------------------------------------------------------------------ pairs
    def _network_pass(self, r0, a0, r1, a1, poses=None) -> tuple[np.ndarray, np.ndarray]:
        """One network call per batch: (M, 3) poses of scans 1 in the frames of scans 0, (M, 3, 3) covariances;
        with ``poses`` (M, 3), of scans 1 drawn through them. A grid encoder draws the batch channels-last and
        moves scan 1's points itself (``encode_channels_last``); any other gets the scans moved first."""
        m = len(r0)
        draw = getattr(self.encoder, "encode_channels_last", None)
        if draw is None and poses is not None:
            r1, a1 = transform_scans(r1, a1, poses)
            poses = None
        c, *cells = self.encoder.input_shape
        shape = (*cells, c) if draw is not None else (c, *cells)
        if self._buf is None or self._buf.shape[1:] != shape or len(self._buf) < min(m, self.batch_size):
            self._buf = np.empty((min(m, self.batch_size), *shape), self.encoder.input_dtype)
        out, cov = np.zeros((m, 3)), np.zeros((m, 3, 3))
        for s in range(0, m, self.batch_size):
            sl = slice(s, min(s + self.batch_size, m))
            buf = self._buf[: sl.stop - sl.start]
            if draw is not None:
                x = draw(r0[sl], a0[sl], r1[sl], a1[sl], None if poses is None else poses[sl], out=buf)
                t = torch.from_numpy(x).permute(0, len(shape), *range(1, len(shape)))
            else:
                t = torch.from_numpy(self.encoder.encode(r0[sl], a0[sl], r1[sl], a1[sl], out=buf))
            out[sl], cov[sl] = self.outputs_to_estimates(*self._predict(t))
        return out, cov

    def _pass(self, r0, a0, r1, a1, poses=None) -> tuple[np.ndarray, np.ndarray]:
        """One pass on M pairs with scan 2 moved by the estimates so far ``poses`` (M, 3; None: as they are): the
        residuals (M, 3) and their covariances. A stacked-pair model sees scan 2 re-drawn through ``poses``; a
        warping one, scan 2's maps warped by them (each scan encoded once: ``_scan_maps``); with
        ``warp_anchor_m``, scan 2 re-drawn at the estimates' lattice nodes ``A`` and its maps warped by
        ``poses * inv(A)``."""
        if not self.warps:
            return self._network_pass(r0, a0, r1, a1, poses)
        m = len(r0)
        if poses is not None and self.warp_anchor_m:
            anchor = _snapped(poses, self.warp_anchor_m, np.radians(self.warp_anchor_deg))
            moved = np.any(anchor != 0.0, axis=1)  # the rest keep their scan (and its encoding) as it is
            if moved.any():
                r1, a1 = r1.copy(), a1.copy()
                r1[moved], a1[moved] = transform_scans(r1[moved], a1[moved], anchor[moved])
            poses = se2.compose(poses, se2.inverse(anchor))
        (first, _), (_, second) = self._scan_maps(r0, a0), self._scan_maps(r1, a1)
        res, cres = np.zeros((m, 3)), np.zeros((m, 3, 3))
        for s in range(0, m, self.batch_size):
            sl = slice(s, min(s + self.batch_size, m))
            start = None if poses is None else poses[sl]
            res[sl], cres[sl] = self.outputs_to_estimates(*self.predict_warped(first[sl], second[sl], start))
        return res, cres

    @torch.inference_mode()
    def _scan_maps(self, r, a) -> tuple[torch.Tensor, torch.Tensor]:
        """A warping model's maps of M scans (M, B) as a pair's first scan and as its second (``project``).

        Each scan is encoded once: the maps are kept by the scan's content
        (the last ``MAP_CACHE_SCANS`` scans), so the scan two consecutive
        pairs share, and every pass, start and check of a search, reuse them;
        the last few arrays asked for are answered without hashing again (an
        array must not change while the estimator holds it: the search's own
        arrays do not).
        """
        for entry in self._maps_of:
            if entry[0] is r and entry[1] is a:
                return entry[2]
        keys = [hashlib.blake2b(r[i].tobytes() + a[i].tobytes(), digest_size=16).digest() for i in range(len(r))]
        found = {k: self._maps[k] for k in keys if k in self._maps}
        rows = list({k: i for i, k in reversed(list(enumerate(keys))) if k not in found}.values())
        for s in range(0, len(rows), self.batch_size):
            sub = rows[s:s + self.batch_size]
            grids = torch.from_numpy(self.encoder.encode_scans(r[sub], a[sub]))
            first, second = self.net.project(self.net.encode(self._network_input(grids)))
            found.update((keys[i], (first[n], second[n])) for n, i in enumerate(sub))
        maps = (torch.stack([found[k][0] for k in keys]), torch.stack([found[k][1] for k in keys]))
        self._maps.update(found)
        for k in list(self._maps)[: max(len(self._maps) - MAP_CACHE_SCANS, 0)]:
            del self._maps[k]
        self._maps_of = [(r, a, maps), *self._maps_of[:3]]
        return maps

    def proposer_network(self) -> NetworkEstimator | None:
        """The ``proposer`` checkpoint as a plain estimator (one pass from zero motion, no keyframes) on this one's
        device and precision, loaded on first use; None where the search runs no proposer passes."""
        if not self.search.proposes:
            return None
        name, est = self._proposer
        if name != self.search.proposer:
            try:
                est = NetworkEstimator.from_checkpoint(self.search.proposer, device=str(self.device),
                                                       precision=self.precision, batch_size=self._batch_size_given,
                                                       search=SearchOptions(), name=f"{self.name} proposer")
            except CheckpointError as e:
                raise CheckpointError(f"{self.name}: proposer: {e}") from e
            self._proposer = (self.search.proposer, est)
        return est

    def _proposed(self, r0, a0, r1, a1, start=None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The proposer's ``proposer_passes`` passes on M pairs from ``start`` ((M, 3); None: zero motion): its
        (M, 3) answers and (M, 3, 3) covariances; ``start`` and None as they are where it runs none."""
        proposer = self.proposer_network()
        if proposer is None or not self.proposer_passes:
            return start, None
        return proposer._refined(r0, a0, r1, a1, start, self.proposer_passes)

    def _from_zero(self, r0, a0, r1, a1) -> tuple[np.ndarray, np.ndarray]:
        """``passes`` passes of M pairs from zero motion, after the proposer's ``proposer_passes``."""
        return self._refined(r0, a0, r1, a1, self._proposed(r0, a0, r1, a1)[0])

    def keyframe_match(self, ranges0, angles0, ranges1, angles1, guess) -> tuple[np.ndarray, np.ndarray]:
        """M scans matched against their keyframes from the chained guesses (M, 3): ``keyframe_passes`` passes,
        after the proposer's ``proposer_keyframe_passes``; (M, 3) poses, (M, 3, 3) covariances."""
        proposer = self.proposer_network()
        if proposer is not None and self.proposer_keyframe_passes:
            guess, _ = proposer.refine_pairs(ranges0, angles0, ranges1, angles1, guess, self.proposer_keyframe_passes)
        return self.refine_pairs(ranges0, angles0, ranges1, angles1, guess, self.keyframe_passes)

    def _refined(self, r0, a0, r1, a1, start=None, passes=None) -> tuple[np.ndarray, np.ndarray]:
        """``passes`` network passes: each re-draws scan 1 through the estimate so far and adds the residual.

        Pass k sees scan 1's points mapped by the estimate ``T`` into scan 0's
        frame, i.e. scan 1 as seen from the frame ``T_true * inv(T)``; its
        answer ``R`` makes the new estimate ``R * T``, with ``R``'s covariance
        carried through the composition's Jacobian. Each pass moves the pair
        towards zero motion, where the network is most accurate, so a step
        larger than its training envelope is covered in several moves and a
        bias proportional to the motion shrinks with every pass. ``start``
        (M, 3): the estimate before the first pass (None: zero motion, the
        plain pair).
        """
        passes = self.passes if passes is None else int(passes)
        if start is None:
            poses, covs = self._pass(r0, a0, r1, a1)
            todo = passes - 1
        else:
            poses, covs, todo = np.array(start, np.float64), None, passes
        for _ in range(todo):
            res, cres = self._pass(r0, a0, r1, a1, poses)
            j = _compose_left_jacobian(res, poses)
            poses = se2.compose(res, poses)
            covs = j @ cres @ np.swapaxes(j, 1, 2)
        return poses, covs

    def _candidate(self, r0, a0, r1, a1, start, passes=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One start's answer (``_refined`` from ``start``, (M, 3) or None), its covariance and its score.

        The answer ``T`` is checked backwards: ``check_passes`` passes on the
        swapped pair, started at ``inv(T)``. Where the scans really agree under
        ``T`` the backward answer stays at ``inv(T)``; a wrong basin (a turn
        mistaken for another) rarely holds both ways. But a corridor slid along
        its length looks the same both ways, in particular where its doors and
        far end lie beyond the grid; so the scans are asked too:
        ``gridodom.agreement.scan_agreement``, the share of visible points the
        other scan confirms under ``T`` (every point, whatever its range).
        Score: the forward-backward disagreement (per 5 cm and per degree) plus
        half the log-determinants of both covariances minus ``agree_weight``
        times the agreement; the lowest wins.
        """
        poses, covs = self._refined(r0, a0, r1, a1, start, passes)
        fb, ld, agree = self._score_parts(r0, a0, r1, a1, poses, covs, agreement=bool(self.agree_weight))
        score = fb + ld
        if self.agree_weight:
            score = score - self.agree_weight * agree
        return poses, covs, np.where(np.isfinite(score), score, np.inf)

    def _score_parts(self, r0, a0, r1, a1, poses, covs, agreement: bool = True):
        """``_candidate``'s score in parts, for M answers ``poses`` with covariances ``covs``: the forward-backward
        disagreement (M,), half the two log-determinants (M,) and the scans' agreement (M,; None unless
        ``agreement``)."""
        back, cback = np.array(se2.inverse(poses)), None
        checker = self.proposer_network() if self.proposer_checks else self
        for _ in range(self.check_passes):
            res, cback = checker._pass(r1, a1, r0, a0, back)
            back = se2.compose(res, back)
        d = se2.relative(poses, se2.inverse(back))
        fb = np.hypot(d[:, 0], d[:, 1]) / START_CHECK_M + np.degrees(np.abs(se2.wrap_angle(d[:, 2])))
        agree = scan_agreement(r0, a0, r1, a1, poses[None])[0] if agreement else None
        return fb, 0.5 * (_logdet(covs) + _logdet(cback)), agree

    def _searched(self, r0, a0, r1, a1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Passes from every one of ``starts``, each answer scored (``_candidate``).

        With ``screen_keep``, every start first runs ``screen_passes`` passes;
        per pair only the ``screen_keep`` answers with the least half
        log-determinant minus ``agree_weight`` times the scans' agreement run
        the remaining passes and the backward check. With a proposer
        (``proposer_passes``) its passes from every start are the screen's
        (its covariances scored), and the kept answers run all ``passes`` of
        this network: the cheap network finds the basins, this one picks and
        finishes. Returns the K answers (K, M, 3) per pair, their covariances
        (K, M, 3, 3) and scores (K, M).
        """
        m, cols = len(r0), np.arange(len(r0))
        inits = self._starts(r0, a0, r1, a1)
        if self.proposer_network() is not None and self.proposer_passes:
            # every start in one batch (the small network is cheap per pair, not per call)
            start = np.concatenate([np.zeros((m, 3)) if init is None else init for init in inits])
            ep, ec = (v.reshape(len(inits), m, *v.shape[1:]) for v in self._proposed(*_tiled(len(inits), r0, a0, r1, a1),
                                                                                   start))
            keep = np.arange(len(inits))[:, None].repeat(m, 1)
            if 0 < self.screen_keep < len(inits):
                sc = 0.5 * _logdet(ec) - self.agree_weight * scan_agreement(r0, a0, r1, a1, ep)
                keep = _distinct_best(ep, np.where(np.isfinite(sc), sc, np.inf), self.screen_keep)
            found = self._candidate(*_tiled(len(keep), r0, a0, r1, a1), ep[keep, cols].reshape(-1, 3))
            return tuple(v.reshape(len(keep), m, *v.shape[1:]) for v in found)
        if 0 < self.screen_keep < len(inits):
            sp = self.screen_passes
            early = [self._refined(r0, a0, r1, a1, init, sp) for init in inits]
            ep, ec = np.stack([e[0] for e in early]), np.stack([e[1] for e in early])
            sc = 0.5 * _logdet(ec) - self.agree_weight * scan_agreement(r0, a0, r1, a1, ep)
            keep = _distinct_best(ep, np.where(np.isfinite(sc), sc, np.inf), self.screen_keep)
            found = [self._candidate(r0, a0, r1, a1, ep[k, cols], self.passes - sp) for k in keep]
        else:
            found = [self._candidate(r0, a0, r1, a1, init) for init in inits]
        return tuple(np.stack(v) for v in zip(*found))

    def _starts(self, r0, a0, r1, a1) -> list[np.ndarray | None]:
        """``_searched``'s starting estimates of M pairs, (M, 3) each (None: zero motion, the plain pair).

        Each of ``starts``; with ``heading_proposals``, each of them turned by
        each of the pair's proposed headings (``gridodom.headings``), the best
        proposal's first: a pair with fewer proposals repeats its best, one
        whose scans show too few walls keeps the starts as they are.
        """
        m = len(r0)
        if not self.heading_proposals:
            return [None if not np.any(s) else np.broadcast_to(s, (m, 3)) for s in self.starts]
        turns = heading_proposals(r0, a0, r1, a1, self.heading_proposals)
        turns = np.nan_to_num(np.where(np.isnan(turns), turns[:, :1], turns), nan=0.0)
        inits = []
        for turn in turns.T:
            for s in self.starts:
                init = np.tile(np.asarray(s, np.float64), (m, 1))
                init[:, 2] = se2.wrap_angle(init[:, 2] + turn)
                inits.append(init)
        return inits

    def _searched_on(self, r0, a0, r1, a1, prior, follows, poses, covs, score) -> tuple[np.ndarray, np.ndarray]:
        """``_searched``'s answers, each pair also searched from its previous step's answer (``estimate_pairs``).

        A pair that ``follows`` another takes that pair's final answer, which
        may itself change when its own guess wins; so the guesses are searched
        in rounds, each only where a guess changed, until none does: the answer
        of pairs fed one by one, whatever the batch. A guess is searched from
        the nearest node of a lattice (``GUESS_SNAP_M``, ``GUESS_SNAP_DEG``),
        so an answer before it that moved by less than that costs no round.
        With ``motion_weight``, every answer of a pair with a guess scores
        that much more per metre it lies from that node.
        """
        m = len(r0)
        guess = np.full((m, 3), np.nan) if prior is None else np.array(prior, np.float64)
        if guess.shape != (m, 3):
            raise ValidationError(f"estimate_pairs: prior must be ({m}, 3), got {guess.shape}")
        link = np.full(m, -1, np.int64) if follows is None else np.asarray(follows, np.int64).reshape(-1)
        if len(link) != m or np.any(link >= m) or np.any(link == np.arange(m)):
            raise ValidationError(f"estimate_pairs: follows must be {m} indices of other pairs or -1, got {link}")
        out_p, out_c = _best(poses, covs, score)[:2]
        searched = np.full((m, 3), np.nan)
        for _ in range(m + 1):  # a chain settles in at most m rounds; a loop of links must not hang
            guess[link >= 0] = out_p[link[link >= 0]]
            start = _snapped(guess, GUESS_SNAP_M, np.radians(GUESS_SNAP_DEG))
            rows = np.flatnonzero(np.all(np.isfinite(start), axis=1) & np.any(start != searched, axis=1))
            if not len(rows):
                break
            rr0, ra0, rr1, ra1 = r0[rows], a0[rows], r1[rows], a1[rows]
            p, c, sc = self._candidate(rr0, ra0, rr1, ra1, self._proposed(rr0, ra0, rr1, ra1, start[rows])[0])
            searched[rows] = start[rows]
            # the guess's answer last: a tie goes to a fixed start, as without the guess
            all_p = np.concatenate([poses[:, rows], p[None]])
            all_s = np.concatenate([score[:, rows], sc[None]])
            if self.motion_weight:
                all_s = all_s + self.motion_weight * np.linalg.norm(all_p[..., :2] - start[rows, :2], axis=-1)
            out_p[rows], out_c[rows] = _best(all_p, np.concatenate([covs[:, rows], c[None]]), all_s)[:2]
        return out_p, out_c

    def estimate_pairs(self, ranges0, angles0, ranges1, angles1, prior=None, follows=None) -> Estimates:
        """Relative poses of M pairs of scans given as (M, B) ranges / angles (NaN padded).

        ``symmetric``: also estimate scan 0 in scan 1's frame and average the
        forward estimate with that one's inverse (a bias that is odd under the
        swap cancels; the network is trained on swapped pairs too), the
        covariance the mean of the two.

        With ``starts`` and ``motion_start``, each pair is also searched from
        its previous step's answer: ``prior`` (M, 3; NaN rows: none), or, where
        ``follows`` (M,) names a pair of this batch (-1: none), that pair's
        answer (``_searched_on``). A robot's motion changes little from one
        step to the next, so the guess often lies in a basin the fixed starts
        miss (a corridor step longer than their reach).
        """
        r0, a0, r1, a1 = _pair_arrays(ranges0, angles0, ranges1, angles1, "estimate_pairs")
        if self.starts is None:
            poses, covs = self._from_zero(r0, a0, r1, a1)
        else:
            found = self._searched(r0, a0, r1, a1)
            if self.motion_start:
                poses, covs = self._searched_on(r0, a0, r1, a1, prior, follows, *found)
            else:
                poses, covs, _ = _best(*found)
        if self.symmetric:
            # with starts the backward passes begin at the forward answer (zero motion may be out of reach)
            back, cback = (self._from_zero(r1, a1, r0, a0) if self.starts is None
                           else self._refined(r1, a1, r0, a0, se2.inverse(poses)))
            inv = se2.inverse(back)
            j = _inverse_jacobian(back)
            cinv = j @ cback @ np.swapaxes(j, 1, 2)
            d = se2.relative(poses, inv)  # half-way between the two along their difference
            poses = se2.compose(poses, 0.5 * d)
            covs = 0.5 * (covs + cinv)
        ok = (np.isfinite(r0).sum(1) >= self.min_returns) & (np.isfinite(r1).sum(1) >= self.min_returns)
        return Estimates(poses, covs, ok)

    def refine_pairs(self, ranges0, angles0, ranges1, angles1, start, passes=None) -> tuple[np.ndarray, np.ndarray]:
        """``passes`` (default ``passes``) network passes on M pairs from the estimates ``start`` (M, 3): (M, 3)
        poses and (M, 3, 3) covariances (``_refined``)."""
        r0, a0, r1, a1 = _pair_arrays(ranges0, angles0, ranges1, angles1, "refine_pairs")
        start = np.asarray(start, np.float64)
        if start.shape != (len(r0), 3) or not np.all(np.isfinite(start)):
            raise ValidationError(f"refine_pairs: start must be ({len(r0)}, 3) finite poses, got {start.shape}")
        return self._refined(r0, a0, r1, a1, start, passes)

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        """``PairEstimator``: poses of scans ``cur`` in the frames of scans ``prev`` of ``seq``."""
        prev, cur = np.asarray(prev, np.int64), np.asarray(cur, np.int64)
        est = self._estimate_steps(seq, prev, cur)
        chain = len(prev) > 0 and np.all(prev != cur) and np.all(prev[1:] == cur[:-1])
        if not self.keyframe_m or not chain:
            self._keyframe = (None, None)
            return est
        return self._keyframed(seq, prev, cur, est)

    def _keyframed(self, seq: Sequence, prev, cur, est: Estimates) -> Estimates:
        """The steps of a chain ``est`` re-made from matches against keyframes (``plan_keyframes``).

        Each step's network error adds up along the chain and its bias with
        it; matched against a keyframe, the scans in between share one pair's
        error. Step n becomes ``inv(K_n) * K_{n+1}`` with ``K`` the refined
        poses in the keyframe of scan n + 1 (identity where scan n is the
        keyframe), fused with the direct steps where ``keyframe_fuse`` is set;
        its covariance stays the direct step's.
        """
        name, state = self._keyframe
        state = state if name == seq.name else None
        kf, guess, last = plan_keyframes(np.concatenate([prev[:1], cur]), est.poses, est.ok,
                                         self.keyframe_m, np.radians(self.keyframe_deg), state)
        rows = np.flatnonzero(kf >= 0)
        ref, rcov = np.full((len(cur), 3), np.nan), np.full((len(cur), 3, 3), np.nan)
        if len(rows):
            k, j = kf[rows], cur[rows]
            ref[rows], rcov[rows] = self.keyframe_match(seq.ranges[k], seq.angles[k], seq.ranges[j], seq.angles[j],
                                                        guess[rows])
        if self.keyframe_fuse:
            ref, rcov = fuse_keyframe_matches(prev, kf, est.poses, est.cov, ref, rcov, self.keyframe_fuse, state,
                                              smooth=self.keyframe_smooth)
        poses = est.poses.copy()
        poses[rows] = keyframe_steps(prev, kf, ref, state)[rows]
        if last.keyframe != cur[-1]:
            last.pose, last.cov = ref[-1], rcov[-1]
        self._keyframe = (seq.name, last)
        return Estimates(poses, est.cov, est.ok)

    def _estimate_steps(self, seq: Sequence, prev, cur) -> Estimates:
        """``estimate`` without keyframes: each pair on its own, or searched along its chain (``motion_start``)."""
        if self.starts is None or not self.motion_start:
            return self.estimate_pairs(seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur])
        # the previous step: the pair of this batch that ends where this one starts, else the last batch's
        ends = {int(j): n for n, j in enumerate(cur)}
        follows = np.array([ends.get(int(i), -1) if int(i) != int(j) else -1 for i, j in zip(prev, cur)], np.int64)
        name, last = self._answers
        none = np.full(3, np.nan)
        prior = np.array([last.get(int(i), none) if name == seq.name else none for i in prev]).reshape(-1, 3)
        est = self.estimate_pairs(seq.ranges[prev], seq.angles[prev], seq.ranges[cur], seq.angles[cur],
                                  prior, follows)
        self._answers = (seq.name, {int(j): est.poses[n] for n, j in enumerate(cur) if est.ok[n]})
        return est


def _padded(scans: list[Scan]) -> tuple[np.ndarray, np.ndarray]:
    """(N, B) ranges and angles of N scans, NaN padded to the longest."""
    b = max(len(s.ranges) for s in scans)
    r = np.full((len(scans), b), np.nan, np.float32)
    a = np.full((len(scans), b), np.nan, np.float32)
    for k, s in enumerate(scans):
        r[k, : len(s.ranges)], a[k, : len(s.angles)] = s.ranges, s.angles
    return r, a


def _pair_arrays(ranges0, angles0, ranges1, angles1, what: str):
    """(M, B) float32 ranges / angles of M pairs, "no return" as NaN."""
    r0, a0, r1, a1 = (np.asarray(v, np.float32) for v in (ranges0, angles0, ranges1, angles1))
    if r0.ndim != 2 or r1.ndim != 2 or len(r0) != len(r1):
        raise ValidationError(f"{what}: need (M, B) arrays of equal M, got {r0.shape}, {r1.shape}")
    # raw driver arrays: 0 and inf also mean "no return" (a Scan has cleaned them, and max-range
    # returns too, which only the scan's own range limits can tell)
    r0, r1 = (np.where((r > 0) & np.isfinite(r), r, np.float32(np.nan)) for r in (r0, r1))
    return r0, a0, r1, a1


@dataclass
class KeyframeState:
    """Where a chain of steps stands: its keyframe, its last scan and that scan's pose in the keyframe's frame,
    chained from the steps (``guess``) and refined against the keyframe (``pose``, covariance ``cov``)."""

    keyframe: int
    scan: int
    guess: np.ndarray
    pose: np.ndarray
    cov: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((3, 3)))


def plan_keyframes(scans, steps, ok, reach_m: float, reach_rad: float,
                   state: KeyframeState | None = None) -> tuple[np.ndarray, np.ndarray, KeyframeState]:
    """The keyframe each scan of a chain is matched against, and where the steps put it.

    ``scans`` (M + 1,) ids along the chain, ``steps`` (M, 3) scan n + 1 in
    scan n's frame, ``ok`` (M,). Scan n + 1 is matched against the current
    keyframe, from the steps chained since it; once that puts it beyond
    ``reach_m`` or ``reach_rad`` it becomes the keyframe itself (so a pair
    spans at most the reach and one step). A failed step starts the chain
    again after it. ``state``: where an earlier part of the chain ended (used
    where its scan is ``scans[0]``; else ``scans[0]`` is the keyframe).
    Returns keyframe ids (M,; -1: no match, the step failed), the guesses
    (M, 3) and the state after the last scan (its ``pose`` left to the caller).
    """
    scans, steps, ok = np.asarray(scans, np.int64), np.asarray(steps, np.float64).reshape(-1, 3), np.asarray(ok, bool)
    if len(scans) != len(steps) + 1 or len(ok) != len(steps):
        raise ValidationError(f"plan_keyframes: need M + 1 scans for M steps, got {len(scans)} and {len(steps)}")
    if state is not None and state.scan == scans[0]:
        kf, chained = state.keyframe, np.asarray(state.guess, np.float64)
    else:
        kf, chained = int(scans[0]), np.zeros(3)
    out, guess = np.full(len(steps), -1, np.int64), np.zeros((len(steps), 3))
    for n in range(len(steps)):
        if not ok[n] or not np.all(np.isfinite(steps[n])):
            kf, chained = int(scans[n + 1]), np.zeros(3)
            continue
        chained = se2.compose(chained, steps[n])
        out[n], guess[n] = kf, chained
        if np.hypot(chained[0], chained[1]) > reach_m or abs(chained[2]) > reach_rad:
            kf, chained = int(scans[n + 1]), np.zeros(3)
    return out, guess, KeyframeState(kf, int(scans[-1]), chained, np.zeros(3))


def keyframe_steps(prev, kf, poses, state: KeyframeState | None = None) -> np.ndarray:
    """Steps (M, 3) from poses (M, 3) of scans 1 in their keyframes ``kf`` (M,; from ``plan_keyframes``).

    Step n is ``inv(K_n) * K_{n+1}`` where ``K_n``, the pose of scan ``prev[n]``,
    is the identity if that scan is the keyframe, the previous row's pose if it
    shares the keyframe, else ``state.pose`` (a chain going on from earlier).
    Rows with ``kf < 0`` come out NaN.
    """
    prev, kf, poses = np.asarray(prev, np.int64), np.asarray(kf, np.int64), np.asarray(poses, np.float64)
    before = np.zeros_like(poses)
    same = np.r_[False, (kf[1:] == kf[:-1]) & (kf[1:] >= 0)] & (kf != prev)
    before[same] = poses[np.flatnonzero(same) - 1]
    carried = (kf >= 0) & (kf != prev) & ~same
    if np.any(carried):
        if state is None or np.any(kf[carried] != state.keyframe):
            raise ValidationError("keyframe_steps: a row goes on from a keyframe chain that was not given")
        before[carried] = state.pose
    out = se2.relative(before, poses)
    out[kf < 0] = np.nan
    return out


def fuse_keyframe_matches(prev, kf, steps, step_cov, poses, cov, scale: float,
                          state: KeyframeState | None = None, smooth: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Poses (M, 3) of scans 1 in their keyframes ``kf`` (M,) from both the matches and the direct steps.

    A Kalman filter along each keyframe's scans: the previous scan's pose
    (as in ``keyframe_steps``: the identity with no uncertainty at the
    keyframe, else the previous row's or ``state``'s) composed with the direct
    step ``steps[n]`` (covariance ``scale * step_cov[n]``; a step's errors
    repeat from pair to pair, so they are worth less than it says) predicts
    the pose, and the match ``poses[n]`` (covariance ``cov[n]``) corrects it.
    Plain (x, y, theta) coordinates, first order. The keyframe match alone
    holds a pair's error once; the steps share out the part of it that varies
    from scan to scan. A row whose numbers are not finite keeps its match,
    and the next row goes on from it.
    ``smooth``: then a Rauch-Tung-Striebel pass runs back along each
    keyframe's rows of this call, so that a scan's pose hears the matches of
    the scans after it too (offline only: a stream cannot wait for them; rows
    going on from ``state`` leave the earlier call's rows as they were).
    Returns the fused poses and their covariances; rows with ``kf < 0`` are
    returned as given.
    """
    prev, kf = np.asarray(prev, np.int64), np.asarray(kf, np.int64)
    steps, step_cov = np.asarray(steps, np.float64), np.asarray(step_cov, np.float64)
    out, out_cov = np.array(poses, np.float64), np.array(cov, np.float64)
    x, p = np.zeros(3), np.zeros((3, 3))
    links = {}  # row n -> (its prediction, that's covariance, d prediction / d previous row's pose)
    for n in range(len(kf)):
        if kf[n] < 0:
            continue
        linked = False
        if kf[n] == prev[n]:
            x, p = np.zeros(3), np.zeros((3, 3))
        elif n == 0 or kf[n - 1] != kf[n]:
            if state is None or state.keyframe != kf[n]:
                raise ValidationError("fuse_keyframe_matches: a row goes on from a keyframe chain that was not given")
            x, p = np.asarray(state.pose, np.float64), np.asarray(state.cov, np.float64)
        else:
            linked = True  # predicted from row n - 1 of this call
        z, r, s, c = out[n], out_cov[n], steps[n], scale * step_cov[n]
        if not all(np.all(np.isfinite(v)) for v in (z, r, s, c, x, p)):
            x, p = z, r
            continue
        ja = _compose_left_jacobian(x[None], s[None])[0]
        jb = _adjoint(np.array([0.0, 0.0, x[2]]))  # d compose(x, s) / d s: the rotation by x's heading
        pred, pp = se2.compose(x, s), ja @ p @ ja.T + jb @ c @ jb.T
        innov = z - pred
        innov[2] = se2.wrap_angle(innov[2])
        gain = pp @ np.linalg.pinv(pp + r)
        x = pred + gain @ innov
        x[2] = se2.wrap_angle(x[2])
        p = (np.eye(3) - gain) @ pp
        p = 0.5 * (p + p.T)
        out[n], out_cov[n] = x, p
        if linked:
            links[n] = (pred, pp, ja)
    if smooth:
        for n in sorted(links, reverse=True):  # row n - 1 hears row n's smoothed pose
            pred, pp, ja = links[n]
            gain = out_cov[n - 1] @ ja.T @ np.linalg.pinv(pp)
            d = out[n] - pred
            d[2] = se2.wrap_angle(d[2])
            out[n - 1] = out[n - 1] + gain @ d
            out[n - 1, 2] = se2.wrap_angle(out[n - 1, 2])
            pc = out_cov[n - 1] + gain @ (out_cov[n] - pp) @ gain.T
            out_cov[n - 1] = 0.5 * (pc + pc.T)
    return out, out_cov


def _check_spans(model, encoder: Encoder, name: str) -> None:
    """CheckpointError unless a warping model's metres per grid match the encoder's grids, scale by scale."""
    grids = [encoder.spec.span_m] + ([encoder.context.span_m] if hasattr(encoder, "context") else [])
    if [float(v) for v in model.spans_m] != [float(v) for v in grids]:
        raise CheckpointError(f"{name}: the model warps grids of {list(model.spans_m)} m, the encoder draws "
                              f"{grids} m")


def own_proposer(ckpt: dict, search: SearchOptions) -> SearchOptions:
    """``search`` with its proposer replaced by the file beside the checkpoint that its ``proposers`` record names
    for it (``gridodom adapt`` adapts the shipped coarse proposer with the network); as it is where none does."""
    file = (ckpt.get("proposers") or {}).get(search.proposer)
    return search if file is None else search.replace(proposer=str(Path(ckpt["path"]).parent / file))


def _recorded_search(ckpt: dict) -> SearchOptions:
    """The search a loaded checkpoint's ``inference`` record asks for (none: the defaults); CheckpointError naming
    the file where the record has an unknown key or a bad value."""
    try:
        return SearchOptions.from_dict(ckpt.get("inference") or {})
    except (ConfigError, ValidationError) as e:
        raise CheckpointError(f"{ckpt.get('path', 'checkpoint')}: inference record: {e}") from e


def _snapped(poses: np.ndarray, step_m: float, step_rad: float) -> np.ndarray:
    """(M, 3) poses rounded to the nearest node of a lattice of ``step_m`` metres and ``step_rad`` radians."""
    p = np.asarray(poses, np.float64)
    return np.column_stack([np.round(p[:, :2] / step_m) * step_m, np.round(p[:, 2] / step_rad) * step_rad])


def _tiled(k: int, *arrays: np.ndarray) -> list[np.ndarray]:
    """Each (M, ...) array repeated ``k`` times along its first axis, (k * M, ...): k searches of M pairs as one."""
    return [np.concatenate([a] * k) for a in arrays]


def _distinct_best(poses: np.ndarray, score: np.ndarray, keep: int) -> np.ndarray:
    """(keep, M) indices into the K answers (K, M, 3) of M pairs: per pair the lowest ``score`` (K, M) first, then
    the lowest of those more than ``SAME_BASIN_M`` / ``SAME_BASIN_DEG`` from every answer taken (starts that fell
    into one basin are searched on once); where too few differ, the next lowest of the rest."""
    order = np.argsort(score, axis=0, kind="stable")  # (K, M)
    k, m = order.shape
    cols = np.arange(m)
    p = poses[order, cols]  # (K, M, 3), best first
    same = np.zeros((k, m), bool)  # a ranked answer lies in the basin of one taken
    taken = np.zeros((k, m), bool)
    picks = []
    for _ in range(min(keep, k)):
        free = ~taken & ~same
        pick = np.where(free.any(0), np.argmax(free, axis=0), np.argmax(~taken, axis=0))
        taken[pick, cols] = True
        d = p - p[pick, cols][None]
        same |= (np.hypot(d[..., 0], d[..., 1]) <= SAME_BASIN_M) & (
            np.abs(se2.wrap_angle(d[..., 2])) <= np.radians(SAME_BASIN_DEG))
        picks.append(pick)
    return order[np.stack(picks), cols]


def _best(poses, covs, score) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pair the answer of K that scores least: (K, M, 3) poses, (K, M, 3, 3) covariances, (K, M) scores in,
    (M, 3), (M, 3, 3), (M,) out; the first of equal scores (and where none scores)."""
    win, cols = np.argmin(score, axis=0), np.arange(score.shape[1])
    return poses[win, cols], covs[win, cols], score[win, cols]


def _logdet(cov: np.ndarray) -> np.ndarray:
    sign, val = np.linalg.slogdet(cov)
    return np.where(sign > 0, val, np.inf)


LOST_STEP_COV = (0.05**2, 0.05**2, float(np.radians(5.0)) ** 2)  # variances of a step the estimator failed


def _compose_left_jacobian(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """d compose(a, b) / d a for (M, 3) poses: (M, 3, 3), in plain (x, y, theta) coordinates."""
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    j = np.zeros((len(a), 3, 3))
    j[:, 0, 0] = j[:, 1, 1] = j[:, 2, 2] = 1.0
    j[:, 0, 2] = -s * b[:, 0] - c * b[:, 1]
    j[:, 1, 2] = c * b[:, 0] - s * b[:, 1]
    return j


def _inverse_jacobian(poses: np.ndarray) -> np.ndarray:
    """d inverse(pose) / d pose for (M, 3) poses: (M, 3, 3), in plain (x, y, theta) coordinates."""
    x, y, th = np.asarray(poses, np.float64).reshape(-1, 3).T
    c, s = np.cos(th), np.sin(th)
    j = np.zeros((len(th), 3, 3))
    j[:, 0, 0], j[:, 0, 1], j[:, 0, 2] = -c, -s, s * x - c * y
    j[:, 1, 0], j[:, 1, 1], j[:, 1, 2] = s, -c, c * x + s * y
    j[:, 2, 2] = -1.0
    return j


def _adjoint(pose: np.ndarray) -> np.ndarray:
    """SE(2) adjoint of (x, y, theta) acting on (vx, vy, omega) perturbations."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s, y], [s, c, -x], [0.0, 0.0, 1.0]])


def estimator_from_checkpoint(checkpoint, **kw) -> NetworkEstimator:
    """``NetworkEstimator.from_checkpoint`` under the name the comparison's factories use (``checkpoint=``)."""
    return NetworkEstimator.from_checkpoint(checkpoint, **kw)


@dataclass
class OdometerStats:
    """What an ``Odometer`` did with its stream since the last ``reset``."""

    scans: int = 0  # scans fed to ``step``
    unusable_scans: int = 0  # scans with fewer than ``min_returns`` returns: not matched
    lost_steps: int = 0  # matches the estimator flagged as failed (or returned non-finite)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class Odometer:
    """Streaming odometry: feed scans one by one, get the chained pose and its covariance.

    ``step(scan)`` returns ``(pose (3,), covariance (3, 3))``: the pose in the
    frame of the first scan (or ``start``), the covariance in world-aligned
    (x, y, theta) coordinates about it. Internally the uncertainty is a
    perturbation on the right, ``P_i = P^_i exp(xi)``, propagated as
    ``Sigma_i = Ad(inv(T^_i)) Sigma_{i-1} Ad(inv(T^_i))^T + C_i``.

    Unusable scans: a scan with fewer than ``min_returns`` valid returns
    (default: the estimator's ``min_returns``, else 1) is not matched. ``step``
    returns the pose of the last usable scan unchanged, its covariance grown by
    ``lost_step_cov`` per scan since, and counts the scan in
    ``stats.unusable_scans``; the next usable scan is matched against the last
    usable one. A robot streaming a lidar needs a pose at every scan and must
    not stop on one blank sweep, but has to see that it went blind (the grown
    covariance, ``last_step`` flagged not ok) and how often (the counter).
    A match the estimator flags as failed, or returns non-finite, counts in
    ``stats.lost_steps``: zero motion with ``lost_step_cov`` per scan since the
    last usable scan, and the current scan becomes the one matched next.
    ``stats`` (``OdometerStats``) is reset by ``reset``.

    With an estimator's ``keyframe_m``, each scan is matched against a
    keyframe too, as ``NetworkEstimator.estimate`` does along a chain: the
    pose is the keyframe's composed with the scan's pose in it, and the
    covariance the keyframe's carried through that one match's, so the scans
    between two keyframes add no uncertainty of their own. With its
    ``keyframe_fuse`` the scan's pose in the keyframe and its covariance are
    the match fused with the direct steps (``fuse_keyframe_matches``).
    """

    def __init__(self, estimator: NetworkEstimator, start=(0.0, 0.0, 0.0),
                 lost_step_cov=LOST_STEP_COV, min_returns: int | None = None, threads: int = 0):
        self.estimator = estimator
        # CPU threads: 0 follows the machine's load (a ThreadTuner over the matched steps: on a shared
        # machine OpenMP threads that outnumber the free cores wait on each other), n > 0 sets n
        self._tuner = None
        if int(threads) < 0:
            raise ValidationError(f"Odometer: threads must be >= 0, got {threads}")
        if getattr(estimator, "device", None) is None or estimator.device.type == "cpu":
            if int(threads) == 0:
                self._tuner = ThreadTuner(cpu_cores())
            else:
                set_cpu_threads(int(threads))
        self.lost_step_cov = np.diag(np.asarray(lost_step_cov, np.float64))
        if not (np.all(np.isfinite(self.lost_step_cov)) and np.all(np.diag(self.lost_step_cov) >= 0)):
            raise ValidationError(f"Odometer: lost_step_cov must be 3 finite variances >= 0, got {lost_step_cov}")
        self.min_returns = max(1, int(getattr(estimator, "min_returns", 1) if min_returns is None else min_returns))
        self.reset(start)

    @classmethod
    def from_checkpoint(cls, path, start=(0.0, 0.0, 0.0), threads: int = 0, **kw) -> Odometer:
        return cls(NetworkEstimator.from_checkpoint(path, **kw), start, threads=threads)

    @classmethod
    def from_pretrained(cls, start=(0.0, 0.0, 0.0), threads: int = 0, **kw) -> Odometer:
        """Streaming odometry with the shipped network: ``Odometer.from_pretrained().step(scan)``."""
        return cls(NetworkEstimator.from_pretrained(**kw), start, threads=threads)

    def reset(self, start=(0.0, 0.0, 0.0)) -> None:
        self.pose = se2.as_pose(start, "start").reshape(3).copy()
        self._sigma_body = np.zeros((3, 3))
        self.stats = OdometerStats()
        # the last usable scan (None: none yet), its covariance, and the scans since it
        self._prev: Scan | None = None
        self._prev_sigma = np.zeros((3, 3))
        self._since_prev = 0
        self.last_step: tuple[np.ndarray, np.ndarray, bool] | None = None  # (T, C, ok)
        # with keyframes: the keyframe scan, its pose and body covariance, and where the chain stands
        self._kf: tuple[Scan, np.ndarray, np.ndarray] | None = None
        self._kf_state: KeyframeState | None = None
        self._prev_id = 0  # the last usable scan's number (stats.scans when it came)

    @property
    def unusable_scans(self) -> int:
        """Scans so far with too few returns to be matched (``stats.unusable_scans``)."""
        return self.stats.unusable_scans

    @property
    def covariance(self) -> np.ndarray:
        R = _adjoint(np.array([0.0, 0.0, self.pose[2]]))  # the rotation by the heading
        cov = R @ self._sigma_body @ R.T
        return 0.5 * (cov + cov.T)  # exactly symmetric

    @property
    def threads(self) -> int | None:
        """The CPU thread count the tuner uses now (None: not tuning)."""
        return None if self._tuner is None else self._tuner.threads

    def step(self, scan: Scan) -> tuple[np.ndarray, np.ndarray]:
        """Take the next scan; returns the current pose and its covariance (see the class docstring)."""
        if self._tuner is None or self._prev is None:
            return self._step(scan)
        self._tuner.begin()
        t0 = time.perf_counter()
        lost = self.stats.unusable_scans
        out = self._step(scan)
        if self.stats.unusable_scans == lost:  # a scan matched: a step the tuner can time
            self._tuner.end(time.perf_counter() - t0)
        return out

    def _step(self, scan: Scan) -> tuple[np.ndarray, np.ndarray]:
        if not isinstance(scan, Scan):
            raise ValidationError(f"Odometer.step: expected a Scan, got {type(scan).__name__}")
        first = self.stats.scans == 0
        self.stats.scans += 1
        if not first:
            self._since_prev += 1
        lost = self._since_prev * self.lost_step_cov  # no measurement over these scans
        if scan.num_valid < self.min_returns:
            self.stats.unusable_scans += 1
            if not first:
                self._sigma_body = self._prev_sigma + lost
                self.last_step = (np.zeros(3), lost, False)
            return self.pose.copy(), self.covariance
        if self._prev is None:  # the first usable scan: nothing to match it with
            T, C, ok = np.zeros(3), lost, first
        else:
            T, C, ok = self._match(self._prev, scan)
            if not ok:
                self.stats.lost_steps += 1
                T, C = np.zeros(3), lost
        keyframes = bool(getattr(self.estimator, "keyframe_m", 0.0))
        if not first:
            if keyframes and self._prev is not None:
                T = self._keyframed(scan, T, C, ok)
            else:
                self._chain(self.pose, self._prev_sigma, T, C)
            self.last_step = (T, C, ok)
        if keyframes and (self._kf_state is None or self._kf_state.keyframe == self.stats.scans):
            self._kf = (scan, self.pose.copy(), self._sigma_body.copy())
        self._prev, self._prev_sigma, self._since_prev = scan, self._sigma_body, 0
        self._prev_id = self.stats.scans
        return self.pose.copy(), self.covariance

    def _keyframed(self, scan: Scan, T: np.ndarray, C: np.ndarray, ok: bool) -> np.ndarray:
        """Pose and covariance from the match against the keyframe (class docstring); returns the step made."""
        est, here = self.estimator, self.stats.scans
        kf, guess, state = plan_keyframes([self._prev_id, here], T[None], [ok], est.keyframe_m,
                                          np.radians(est.keyframe_deg), self._kf_state)
        ref = cref = None
        if kf[0] >= 0:
            r, a = _padded([self._kf[0], scan])
            ref, cref = (v[0] for v in est.keyframe_match(r[:1], a[:1], r[1:], a[1:], guess))
        if ref is None or not (np.all(np.isfinite(ref)) and np.all(np.isfinite(cref))):
            # a lost step (T zero motion, C the lost variances) or no refined match: the direct step, and this
            # scan the keyframe
            self._chain(self.pose, self._prev_sigma, T, C)
            self._kf_state = KeyframeState(here, here, np.zeros(3), np.zeros(3))
            return T
        if est.keyframe_fuse:
            fused = fuse_keyframe_matches([self._prev_id], kf, T[None], C[None], ref[None], cref[None],
                                          est.keyframe_fuse, self._kf_state)
            ref, cref = fused[0][0], fused[1][0]
        _, key_pose, key_sigma = self._kf
        step = keyframe_steps([self._prev_id], kf, ref[None], self._kf_state)[0]
        self._chain(key_pose, key_sigma, ref, cref)
        if state.keyframe != here:
            state.pose, state.cov = ref, cref
        self._kf_state = state
        return step

    def _chain(self, pose, sigma, T, C) -> None:
        """The pose ``pose * T`` and its body covariance ``Ad(inv(T)) sigma Ad(inv(T))^T + C`` (class docstring)."""
        ad = _adjoint(se2.inverse(T))
        out = ad @ sigma @ ad.T + C
        self._sigma_body = 0.5 * (out + out.T)
        self.pose = se2.compose(pose, T)

    def _match(self, p: Scan, scan: Scan) -> tuple[np.ndarray, np.ndarray, bool]:
        """The estimator on (previous usable scan, scan): (T (3,), C (3, 3), ok)."""
        r, a = _padded([p, scan])
        # the previous step's answer as a constant-velocity guess (an estimator with ``motion_start`` searches
        # from it too, as ``estimate`` does along consecutive pairs)
        guess = {}
        if getattr(self.estimator, "motion_start", False) and self.last_step is not None and self.last_step[2]:
            guess["prior"] = self.last_step[0][None]
        est = self.estimator.estimate_pairs(r[:1], a[:1], r[1:], a[1:], **guess)
        T, C = np.asarray(est.poses[0], np.float64), np.asarray(est.cov[0], np.float64)
        ok = bool(est.ok[0]) and bool(np.all(np.isfinite(T)))
        if not np.all(np.isfinite(C)):
            C = self._since_prev * self.lost_step_cov  # a pose without a covariance: assume the worst
        return T, C, ok
