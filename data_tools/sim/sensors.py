"""Lidar sensor models: beam angles per scan and the range measurement model.

``beam_angles(profile, n, rng)`` gives each scan's beam angles:

- a rotating, unsynchronised scanner (``random_phase``; the RPLidar): the head
  turns at ``rate_hz * (1 + rate_jitter * N(0, 1))`` during a scan while
  samples come at ``samples_per_s``, so the beams are ``360 * rate /
  samples_per_s`` deg apart from a uniformly random first angle after the
  turn's start mark (``turn_start_deg``, the sensor's zero) round to the mark
  again (about ``samples_per_s / rate`` of them: the count changes from scan
  to scan), plus ``turn_overlap_samples`` samples past the mark (a scan closed
  late): those overlap the first beams at a random offset, which is where
  returns collide in fine angle bins; each sample's angle is
  jittered by ``angle_jitter_deg``; angles are wrapped to [-pi, pi) and
  sorted; a cropped field of view keeps the beams within +-fov/2 of straight
  ahead;
- a scanner with fixed angles (SICK, Hokuyo): ``-fov/2 + k * step``.

Scans of one sequence are padded to a common beam count with NaN angles.

``observe(true_ranges, cos_incidence, profile, rng)``: Gaussian range noise of
std ``noise_sigma_m + noise_sigma_per_m * r``, returns lost at random
(``dropout_prob``) or on surfaces met more obliquely than
``grazing_dropout_deg``; beyond the maximum range (or below the minimum)
there is no return (NaN).
"""

from __future__ import annotations

import math

import numpy as np

from data_tools.sim.config import SensorProfile
from gridodom.scan import SensorInfo

__all__ = ["beam_angles", "observe", "sensor_info"]


def beam_angles(profile: SensorProfile, n_scans: int, rng) -> np.ndarray:
    """(n_scans, B) float64 beam angles (rad) in the sensor frame; NaN pads shorter scans."""
    fov = math.radians(profile.fov_deg)
    full = profile.fov_deg >= 360.0 - 1e-9
    rows = []
    for _ in range(n_scans):
        if profile.samples_per_s is not None:
            # samples come at a fixed rate while the head turns at a slightly varying
            # rate; a scan is the samples of one turn, cut where the angle wraps, so the
            # step does not divide 360 deg and the gap across the cut is anywhere in (0, step]
            rate = profile.rate_hz * max(1.0 + profile.rate_jitter * rng.standard_normal(), 0.5)
            step = 2 * math.pi * rate / profile.samples_per_s
            phase = rng.uniform(0.0, step) if profile.random_phase else 0.0
            n = int(math.floor((2 * math.pi - phase) / step - 1e-12)) + 1 + profile.turn_overlap_samples
            a = math.radians(profile.turn_start_deg) + phase + step * np.arange(n)
        else:
            step = math.radians(profile.angular_step_deg)
            first = (-math.pi if full else -fov / 2) + (rng.uniform(0.0, step) if profile.random_phase else 0.0)
            a = first + step * np.arange(profile.nominal_beams)
        if profile.angle_jitter_deg > 0:
            a = a + math.radians(profile.angle_jitter_deg) * rng.standard_normal(len(a))
        a = np.mod(a + math.pi, 2 * math.pi) - math.pi
        a = np.sort(a)
        if not full:
            a = a[(a >= -fov / 2 - 1e-9) & (a <= fov / 2 + 1e-9)]
        rows.append(a)
    b = max(len(r) for r in rows)
    out = np.full((n_scans, b), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


def observe(true_ranges: np.ndarray, cos_incidence: np.ndarray, profile: SensorProfile, rng) -> np.ndarray:
    """Measured ranges (float32, NaN = no return) from exact ones (inf = nothing hit)."""
    r = np.asarray(true_ranges, np.float64)
    hit = np.isfinite(r)
    sigma = profile.noise_sigma_m + profile.noise_sigma_per_m * np.where(hit, r, 0.0)
    noise = rng.standard_normal(r.shape) * sigma
    drop = rng.random(r.shape) < profile.dropout_prob
    grazing = np.asarray(cos_incidence) < math.cos(math.radians(profile.grazing_dropout_deg)) - 1e-12
    out = np.where(hit & ~drop & ~grazing, r + noise, np.nan)
    with np.errstate(invalid="ignore"):
        out[(out < profile.min_range_m) | (out >= profile.max_range_m) | (out <= 0)] = np.nan
    return out.astype(np.float32)


def sensor_info(profile: SensorProfile, source: str, licence: str = "simulated, CC0") -> SensorInfo:
    """The ``SensorInfo`` of a simulated sequence."""
    return SensorInfo(name=profile.name, fov_rad=math.radians(profile.fov_deg), min_range_m=profile.min_range_m,
                      max_range_m=profile.max_range_m, rate_hz=profile.rate_hz, source=source, licence=licence)
