"""Input encoders: a batch of scan pairs -> the array a model takes as input.

The pair dataset, the trainer, the evaluator, the streaming odometer and the
exporter all handle scans as padded ``(M, B)`` range / angle arrays (NaN =
no return or padding) and leave the representation to an encoder, so a new
input (the second paper's 1D angle binning, say) plugs in by registering an
encoder class and a model that names it:

.. code-block:: python

    from gridodom.encoders import Encoder, register_encoder

    @register_encoder("bins1d")
    class Bins1D(Encoder):
        input_dtype = np.float32
        def __init__(self, bins: int = 360, max_range_m: float = 12.0): ...
        def args(self) -> dict: return {"bins": ..., "max_range_m": ...}
        @property
        def input_shape(self): return (2, self.bins)
        def encode(self, ranges0, angles0, ranges1, angles1, out=None): ...  # (M, 2, bins)

An encoder is rebuilt from ``{"name": ..., "args": enc.args()}`` (plain JSON
values, stored in every checkpoint), so ``args()`` must return exactly the
constructor's keyword arguments. Encoders are pure functions of their input:
no randomness (augmentation happens on the scans, before encoding).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from gridodom.errors import CheckpointError, ConfigError
from gridodom.grid import GridSpec
from gridodom.raster import rasterize, rasterize_pairs

__all__ = [
    "Encoder",
    "GridEncoder",
    "GridContextEncoder",
    "register_encoder",
    "get_encoder",
    "encoder_names",
    "encoder_from_dict",
    "encoder_to_dict",
    "build_encoder",
    "check_encoder",
]

_ENCODERS: dict[str, type[Encoder]] = {}


class Encoder(ABC):
    """Turns M scan pairs into a model input of shape ``(M, *input_shape)``."""

    name: ClassVar[str] = ""
    input_dtype: ClassVar[type] = np.float32  # dtype of ``encode``'s output

    @abstractmethod
    def args(self) -> dict:
        """The constructor's keyword arguments as plain JSON values."""

    @property
    @abstractmethod
    def input_shape(self) -> tuple[int, ...]:
        """Shape of one encoded pair, e.g. (2, 224, 224)."""

    @abstractmethod
    def encode(self, ranges0, angles0, ranges1, angles1, out=None) -> np.ndarray:
        """(M, B0) ranges/angles of the first scans and (M, B1) of the second -> (M, *input_shape).

        ``out``, when given, is a C-contiguous array of that shape and
        ``input_dtype`` to fill and return.
        """

    @classmethod
    def from_config(cls, grid: GridSpec, args: dict) -> Encoder:
        """Build from a training config's ``grid`` section and ``model.encoder_args``.

        The default ignores the grid; grid-based encoders override this.
        """
        return cls(**args)

    def to_dict(self) -> dict:
        return {"name": self.name, "args": self.args()}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.args()})"


def register_encoder(name: str):
    """Class decorator: make an ``Encoder`` subclass available by ``name``."""

    def deco(cls):
        if not (isinstance(cls, type) and issubclass(cls, Encoder)):
            raise TypeError(f"register_encoder({name!r}): {cls!r} is not an Encoder subclass")
        if name in _ENCODERS and _ENCODERS[name] is not cls:
            raise ConfigError(f"encoder {name!r} is already registered by {_ENCODERS[name].__module__}")
        cls.name = name
        _ENCODERS[name] = cls
        return cls

    return deco


def encoder_names() -> list[str]:
    return sorted(_ENCODERS)


def _encoder_class(name: str) -> type[Encoder]:
    if name not in _ENCODERS:
        raise ConfigError(f"unknown encoder {name!r}; registered: {encoder_names()}")
    return _ENCODERS[name]


def get_encoder(name: str, **args) -> Encoder:
    """The encoder registered as ``name``, built with ``args``."""
    cls = _encoder_class(name)
    try:
        return cls(**args)
    except TypeError as e:
        raise ConfigError(f"encoder {name!r}: bad arguments {args}: {e}") from e


def build_encoder(name: str, grid: GridSpec, args: dict | None = None) -> Encoder:
    """The encoder for a training config (grid section + encoder args)."""
    cls = _encoder_class(name)
    try:
        return cls.from_config(grid, dict(args or {}))
    except TypeError as e:
        raise ConfigError(f"encoder {name!r}: bad arguments {args}: {e}") from e


def encoder_to_dict(enc: Encoder) -> dict:
    return enc.to_dict()


def encoder_from_dict(d: dict) -> Encoder:
    """Rebuild an encoder from ``{"name": ..., "args": {...}}`` (as stored in a checkpoint)."""
    if not isinstance(d, dict) or "name" not in d:
        raise CheckpointError(f"encoder record must be a mapping with a name, got {d!r}")
    try:
        return get_encoder(d["name"], **dict(d.get("args") or {}))
    except ConfigError as e:
        raise CheckpointError(f"cannot rebuild encoder from checkpoint: {e}") from e


def check_encoder(expected: dict, enc: Encoder, where: str = "checkpoint") -> None:
    """CheckpointError unless ``enc`` makes the same input as the encoder record ``expected``."""
    got = enc.to_dict()
    if expected.get("name") != got["name"]:
        raise CheckpointError(
            f"{where}: model was trained on {expected.get('name')!r} input, not {got['name']!r}"
        )
    exp_args, got_args = dict(expected.get("args") or {}), got["args"]
    diff = sorted(k for k in set(exp_args) | set(got_args) if exp_args.get(k) != got_args.get(k))
    if diff:
        detail = ", ".join(f"{k}: trained {exp_args.get(k)!r}, given {got_args.get(k)!r}" for k in diff)
        raise CheckpointError(f"{where}: input made differently from training ({detail})")


@register_encoder("grid")
class GridEncoder(Encoder):
    """The first paper's input: two occupancy grids stacked as (M, 2, S, S) uint8 (0 / 1)."""

    input_dtype = np.uint8

    def __init__(self, size_cells: int = 224, span_m: float = 15.0, robot_radius_m: float = 0.2):
        self.spec = GridSpec(int(size_cells), float(span_m), float(robot_radius_m))

    @classmethod
    def from_config(cls, grid: GridSpec, args: dict) -> GridEncoder:
        return cls(**{**grid.to_dict(), **args})

    def args(self) -> dict:
        return self.spec.to_dict()

    @property
    def specs(self) -> tuple[GridSpec, ...]:
        """The grids each scan is drawn in, in channel order (channels 2k and 2k + 1 of a pair: its scans in grid k)."""
        return (self.spec,)

    @property
    def input_shape(self) -> tuple[int, int, int]:
        return (2 * len(self.specs), self.spec.size_cells, self.spec.size_cells)

    def encode(self, ranges0, angles0, ranges1, angles1, out=None) -> np.ndarray:
        return self._pairs(ranges0, angles0, ranges1, angles1, None, out, channels_last=False)

    def encode_channels_last(self, ranges0, angles0, ranges1, angles1, poses=None, out=None) -> np.ndarray:
        """``encode``'s pairs as (M, S, S, C) uint8, the layout the network runs in on a CPU, and with each second
        scan drawn through ``poses`` (M, 3) where given: its points ``p`` become ``R(theta) p + t``, the pair
        ``pairs.transform_scans`` would make, without the round trip through polar form (a non-finite pose draws
        nothing of its scan). ``out``: an optional C-contiguous array of that shape to fill."""
        return self._pairs(ranges0, angles0, ranges1, angles1, poses, out, channels_last=True)

    def _pairs(self, ranges0, angles0, ranges1, angles1, poses, out, channels_last: bool) -> np.ndarray:
        return rasterize_pairs(ranges0, angles0, ranges1, angles1, self.specs, out=out, poses=poses,
                               channels_last=channels_last, where=f"{self.name} encoder")

    def encode_scans(self, ranges, angles) -> np.ndarray:
        """M scans on their own, (M, B) -> (M, C / 2, S, S) uint8: the grids a model that encodes each scan once takes
        (channel k of a scan's grids is channel 2k of a pair's, the pair's two scans taking turns)."""
        return np.stack([rasterize(ranges, angles, spec) for spec in self.specs], 1)


@register_encoder("grid-context")
class GridContextEncoder(GridEncoder):
    """The pair grids plus a coarser pair over a wider span: (M, 4, S, S) uint8.

    Channels 0 and 1 are ``GridEncoder``'s (``span_m``, the first paper's
    15 m); channels 2 and 3 the same scans over ``context_span_m`` with the
    same number of cells. A corridor that holds nothing but two parallel
    walls within 7.5 m of the robot has its doors and its far end in the
    context grid: the first pair alone cannot tell how far the robot drove
    along it. A network trained on the plain grid takes this input with its
    first layer widened by zero weights (``train.init_widen``), so that it
    starts out computing exactly what it did.
    """

    def __init__(self, size_cells: int = 224, span_m: float = 15.0, robot_radius_m: float = 0.2,
                 context_span_m: float = 45.0):
        self.spec = GridSpec(int(size_cells), float(span_m), float(robot_radius_m))
        if not float(context_span_m) > self.spec.span_m:
            raise ConfigError(f"grid-context: context_span_m must exceed span_m {self.spec.span_m}, "
                              f"got {context_span_m}")
        self.context = GridSpec(int(size_cells), float(context_span_m), float(robot_radius_m))

    def args(self) -> dict:
        return {**self.spec.to_dict(), "context_span_m": self.context.span_m}

    @property
    def specs(self) -> tuple[GridSpec, ...]:
        return (self.spec, self.context)
