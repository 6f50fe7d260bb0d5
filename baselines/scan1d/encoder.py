"""``bins1d``: a scan pair as the second paper's 2 x N panoramic range input.

Steps: bin each scan into N = 360 / beta angle bins over the full circle
(``gridodom.binning``: bin k covers [-pi + k beta, -pi + (k + 1) beta), the
minimum valid range per bin, 0 for an empty bin); drop returns at or beyond
``max_range_m`` (the bin keeps the nearest return below it, or becomes
empty), so that every sensor gives inputs in [0, max_range_m); scale to
metres (the paper: millimetres failed, metres worked) or, with
``normalise``, to ``range / max_range_m`` in [0, 1); stack the two scans as
channels: (M, 2, N) float32.

A 180 or 270 degree scanner leaves the bins it does not look at empty (0),
and irregular per-scan beam angles (RPLidar) need nothing special, since
every beam is binned by its own angle.
"""

from __future__ import annotations

import math

import numpy as np

from gridodom.binning import bin_scans, num_bins
from gridodom.encoders import Encoder, register_encoder
from gridodom.errors import ConfigError, ValidationError

__all__ = ["Bins1DEncoder"]


@register_encoder("bins1d")
class Bins1DEncoder(Encoder):
    """Scan pairs -> (M, 2, N) float32 per-bin minimum ranges (m, or / max_range_m), 0 = empty."""

    input_dtype = np.float32

    def __init__(self, beta_deg: float = 1.0, max_range_m: float = 12.0, normalise: bool = False):
        try:
            self.bins = num_bins(beta_deg)
        except ValidationError as e:
            raise ConfigError(f"bins1d encoder: {e}") from e
        if not (isinstance(max_range_m, (int, float)) and math.isfinite(max_range_m) and max_range_m > 0):
            raise ConfigError(f"bins1d encoder: max_range_m must be a positive number, got {max_range_m!r}")
        self.beta_deg = float(beta_deg)
        self.max_range_m = float(max_range_m)
        self.normalise = bool(normalise)

    def args(self) -> dict:
        return {"beta_deg": self.beta_deg, "max_range_m": self.max_range_m, "normalise": self.normalise}

    @property
    def input_shape(self) -> tuple[int, int]:
        return (2, self.bins)

    def bin(self, ranges, angles) -> np.ndarray:
        """(M, B) ranges (m) and angles (rad) -> (M, N) float32 model input of one scan per pair."""
        binned = bin_scans(ranges, angles, self.beta_deg)
        binned[binned >= self.max_range_m] = 0.0  # nearest return is beyond range: treat as none
        if self.normalise:
            binned *= np.float32(1.0 / self.max_range_m)
        return binned

    def encode(self, ranges0, angles0, ranges1, angles1, out=None) -> np.ndarray:
        r0 = np.asarray(ranges0)
        r1 = np.asarray(ranges1)
        if r0.ndim != 2 or r1.ndim != 2 or len(r0) != len(r1):
            raise ValidationError(f"bins1d encoder: need (M, B) scans of equal M, got ranges "
                                  f"{r0.shape} and {r1.shape}")
        shape = (len(r0), *self.input_shape)
        if out is None:
            out = np.empty(shape, np.float32)
        elif out.shape != shape or out.dtype != np.float32:
            raise ValidationError(f"bins1d encoder: out must be {shape} float32, got {out.shape} {out.dtype}")
        out[:, 0] = self.bin(r0, angles0)  # (M, N) first scan
        out[:, 1] = self.bin(r1, angles1)  # (M, N) second scan
        return out
