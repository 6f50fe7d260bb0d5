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
  sorted; a cropped field of view keeps the beams within +-fov/2 of its
  centre (``fov_centre_deg``, straight ahead by default);
- a scanner with fixed angles (SICK, Hokuyo): ``centre - fov/2 + k * step``.

Scans of one sequence are padded to a common beam count with NaN angles.

``observe(true_ranges, cos_incidence, profile, rng)``: Gaussian range noise of
std ``noise_sigma_m + noise_sigma_per_m * r``, returns lost at random
(``dropout_prob``) or on surfaces met more obliquely than
``grazing_dropout_deg``; beyond the maximum range (or below the minimum)
there is no return, reported as the profile's ``no_return`` (NaN, 0, the
maximum range or inf; ``gridodom.scan.Sequence`` reads every one as NaN).

``draw_sensor(base, cfg, rng)``: a random scanner for one trajectory
(``sensor.randomise``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from data_tools.sim.config import SensorProfile, SensorRandomConfig
from gridodom.scan import SensorInfo

__all__ = ["beam_angles", "observe", "sensor_info", "draw_sensor", "no_return_value"]

# what a drawn rotating scanner shares with the RPLidar A2 profile: unsynchronised turns
# whose rate wobbles by 1 %, a little angle jitter, one sample past the turn's mark
_ROTATING = {"random_phase": True, "rate_jitter": 0.01, "angle_jitter_deg": 0.05, "turn_overlap_samples": 1}
_FIXED = {"random_phase": False, "rate_jitter": 0.0, "angle_jitter_deg": 0.0, "turn_overlap_samples": 0}


def beam_angles(profile: SensorProfile, n_scans: int, rng) -> np.ndarray:
    """(n_scans, B) float64 beam angles (rad) in the sensor frame; NaN pads shorter scans."""
    fov = math.radians(profile.fov_deg)
    centre = math.radians(profile.fov_centre_deg)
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
            # (0.0 - x is -x exactly: a centred profile gives the angles it always gave)
            first = (-math.pi + centre if full else centre - fov / 2) + \
                (rng.uniform(0.0, step) if profile.random_phase else 0.0)
            a = first + step * np.arange(profile.nominal_beams)
        if profile.angle_jitter_deg > 0:
            a = a + math.radians(profile.angle_jitter_deg) * rng.standard_normal(len(a))
        a = np.mod(a + math.pi, 2 * math.pi) - math.pi
        a = np.sort(a)
        if not full:
            d = a if centre == 0.0 else np.mod(a - centre + math.pi, 2 * math.pi) - math.pi
            a = a[(d >= -fov / 2 - 1e-9) & (d <= fov / 2 + 1e-9)]
        rows.append(a)
    b = max(len(r) for r in rows)
    out = np.full((n_scans, b), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


def no_return_value(profile: SensorProfile) -> float:
    """The reading of a beam without return under the profile's ``no_return`` convention."""
    return {"nan": math.nan, "zero": 0.0, "max_range": profile.max_range_m, "inf": math.inf}[profile.no_return]


def observe(true_ranges: np.ndarray, cos_incidence: np.ndarray, profile: SensorProfile, rng) -> np.ndarray:
    """Measured ranges (float32) from exact ones (inf = nothing hit, NaN = no beam).

    A beam without return reads ``no_return_value(profile)``; a missing beam stays NaN.
    """
    r = np.asarray(true_ranges, np.float64)
    hit = np.isfinite(r)
    sigma = profile.noise_sigma_m + profile.noise_sigma_per_m * np.where(hit, r, 0.0)
    noise = rng.standard_normal(r.shape) * sigma
    drop = rng.random(r.shape) < profile.dropout_prob
    grazing = np.asarray(cos_incidence) < math.cos(math.radians(profile.grazing_dropout_deg)) - 1e-12
    out = np.where(hit & ~drop & ~grazing, r + noise, np.nan)
    with np.errstate(invalid="ignore"):
        out[(out < profile.min_range_m) | (out >= profile.max_range_m) | (out <= 0)] = np.nan
    if profile.no_return != "nan":
        out[np.isnan(out) & ~np.isnan(r)] = no_return_value(profile)
    return out.astype(np.float32)


def sensor_info(profile: SensorProfile, source: str, licence: str = "simulated, CC0") -> SensorInfo:
    """The ``SensorInfo`` of a simulated sequence."""
    return SensorInfo(name=profile.name, fov_rad=math.radians(profile.fov_deg), min_range_m=profile.min_range_m,
                      max_range_m=profile.max_range_m, rate_hz=profile.rate_hz, source=source, licence=licence)


def _log_uniform(rng, lo_hi) -> float:
    lo, hi = lo_hi
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi)))) if hi > lo else float(lo)


def _uniform(rng, lo_hi) -> float:
    lo, hi = lo_hi
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def draw_sensor(base: SensorProfile, cfg: SensorRandomConfig, rng) -> SensorProfile:
    """A random scanner for one trajectory: ``base`` with field of view, beams, range, noise redrawn.

    Kept from ``base``: ``rate_hz``, ``min_range_m``, ``grazing_dropout_deg``. Drawn:
    the field of view and its centre (uniform), the beams in it and the maximum
    range (log-uniform: as many short-range, sparse scanners as long-range, dense
    ones), a range noise that does not grow with range, a dropout rate, rotating
    (unsynchronised, RPLidar-like) or fixed angles, and the no-return convention.
    """
    fov = _uniform(rng, cfg.fov_deg)
    centre = _uniform(rng, cfg.fov_centre_deg)
    beams = max(2, int(round(_log_uniform(rng, cfg.beams))))
    max_range = _log_uniform(rng, cfg.max_range_m)
    noise = _uniform(rng, cfg.noise_sigma_m)
    dropout = _uniform(rng, cfg.dropout_prob)
    rotating = bool(rng.random() < cfg.rotating_share)
    no_return = cfg.no_return[int(rng.integers(len(cfg.no_return)))]
    turn_start = float(rng.uniform(-180.0, 180.0))
    full = fov >= 360.0 - 1e-9
    if rotating:
        # `beams` samples in the field of view; a turn takes 360 / step of them
        step = fov / beams
        timing = {"samples_per_s": base.rate_hz * 360.0 / step, "angular_step_deg": None,
                  "turn_start_deg": turn_start, **_ROTATING}
    else:
        # a full turn has no duplicate end beam; a partial one has beams at both ends
        step = fov / beams if full else fov / (beams - 1)
        timing = {"angular_step_deg": step, "samples_per_s": None, "turn_start_deg": 0.0, **_FIXED}
    kind = "rotating" if rotating else "fixed"
    return dataclasses.replace(
        base, name=f"random-{kind}", fov_deg=fov, fov_centre_deg=centre, max_range_m=max_range,
        noise_sigma_m=noise, noise_sigma_per_m=0.0, dropout_prob=dropout, no_return=no_return,
        description=(f"drawn from {base.name!r}: {kind}, {fov:.0f} deg centred at {centre:.0f} deg, "
                     f"{beams} beams, {max_range:.1f} m, noise {noise * 1000:.1f} mm, dropout "
                     f"{dropout * 100:.1f} %, no return = {no_return}"),
        **timing)
