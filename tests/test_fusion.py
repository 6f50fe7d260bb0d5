"""Fusion with wheel odometry: information-weighted means worked out by hand, failed matches, missing odometry."""

import numpy as np
import pytest

from baselines.fusion import (
    FusedOdometry,
    OdometryNoise,
    fit_odometry_noise,
    fuse,
    odometry_covariance,
    odometry_slip_share,
)
from gridodom import se2
from gridodom.evaluation import Estimates
from tests.synthetic import make_sequence


def test_equal_covariances_give_the_midpoint_and_half_the_covariance():
    z, u = np.array([[1.0, 0.0, 0.1]]), np.array([[1.2, 0.2, 0.3]])
    R = Q = np.diag([0.04, 0.04, 0.01])[None]
    x, P = fuse(z, R, u, Q)
    np.testing.assert_allclose(x, [[1.1, 0.1, 0.2]])
    np.testing.assert_allclose(P, R / 2)


def test_a_corridor_match_takes_the_wheels_along_it_and_the_scan_across():
    z, u = np.array([[1.0, 0.0, 0.0]]), np.array([[1.3, 0.1, 0.0]])
    R = np.diag([1.0, 1e-4, 1e-4])[None]  # long along x: the corridor says little there
    Q = np.diag([1e-2, 1e-2, 1e-2])[None]
    x, _ = fuse(z, R, u, Q)
    assert x[0, 0] == pytest.approx(1.0 + 0.3 * 1.0 / 1.01)  # K_xx = 1 / (1 + 0.01)
    assert x[0, 1] == pytest.approx(0.1 * 1e-4 / (1e-4 + 1e-2))


def test_the_angle_difference_is_wrapped():
    x, _ = fuse(np.array([[0, 0, np.pi - 0.1]]), np.eye(3)[None], np.array([[0, 0, -np.pi + 0.1]]), np.eye(3)[None])
    assert abs(abs(x[0, 2]) - np.pi) < 1e-9  # the midpoint across +-pi, not 0


def test_odometry_covariance_by_hand():
    noise = OdometryNoise(trans_floor_m=0.01, trans_per_m=0.1, rot_floor_deg=1.0, rot_per_deg=0.1, rot_deg_per_m=2.0)
    c = odometry_covariance(np.array([[3.0, 4.0, np.radians(10.0)]]), noise)[0]
    assert c[0, 0] == pytest.approx((0.01 + 0.5) ** 2) and c[1, 1] == c[0, 0]
    assert c[2, 2] == pytest.approx(np.radians(1.0 + 1.0 + 10.0) ** 2)
    with pytest.raises(ValueError):
        OdometryNoise(trans_floor_m=0.0)


class _Fixed:
    name = "fixed"

    def __init__(self, ok):
        self.ok = ok

    def estimate(self, seq, prev, cur):
        poses = se2.relative(seq.poses[prev], seq.poses[cur])
        return Estimates(poses, np.tile(np.eye(3) * 1e-4, (len(prev), 1, 1)), np.full(len(prev), self.ok))


def test_a_failed_match_takes_the_odometry_and_no_odometry_passes_through():
    seq = make_sequence(n=6, beams=60, seed=0)
    prev, cur = np.arange(5), np.arange(1, 6)
    assert seq.odometry is None
    out = FusedOdometry(_Fixed(True)).estimate(seq, prev, cur)
    np.testing.assert_allclose(out.poses, se2.relative(seq.poses[prev], seq.poses[cur]))
    odo = seq.poses + np.array([0.05, -0.02, 0.01])  # a rigidly shifted odometry frame
    seq2 = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps, seq.sensor, seq.poses, odo)
    out = FusedOdometry(_Fixed(False)).estimate(seq2, prev, cur)
    assert out.ok.all()
    np.testing.assert_allclose(out.poses, se2.relative(odo[prev], odo[cur]))
    np.testing.assert_allclose(out.cov, odometry_covariance(out.poses, OdometryNoise()))


def test_fit_recovers_the_noise_it_was_simulated_with():
    rng = np.random.default_rng(0)
    seq = make_sequence(n=3000, beams=8, seed=1, step_m=0.3, turn_deg=5.0)
    steps = se2.relative_steps(seq.poses)
    truth = OdometryNoise(trans_floor_m=0.02, trans_per_m=0.1, rot_floor_deg=0.5, rot_per_deg=0.0, rot_deg_per_m=0.0)
    sd = np.sqrt(odometry_covariance(steps, truth)[:, [0, 1, 2], [0, 1, 2]])
    noisy = np.array([se2.compose(t, e) for t, e in zip(steps, rng.normal(0.0, sd))])
    odo = se2.accumulate(seq.poses[0], noisy)
    seq = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps, seq.sensor, seq.poses, odo)
    fit = fit_odometry_noise([seq])
    total = lambda n: n.trans_floor_m + n.trans_per_m * 0.3  # noqa: E731 - sigma at the simulated step
    assert total(fit) == pytest.approx(total(truth), rel=0.1)
    assert fit.rot_floor_deg + fit.rot_per_deg * 5 + fit.rot_deg_per_m * 0.3 == pytest.approx(0.5, rel=0.15)


def test_slip_share_counts_the_steps_far_beyond_the_noise():
    rng = np.random.default_rng(2)
    seq = make_sequence(n=1001, beams=8, seed=3, step_m=0.2, turn_deg=2.0)
    steps = se2.relative_steps(seq.poses)
    noise = OdometryNoise(trans_floor_m=0.01, trans_per_m=0.0, rot_floor_deg=0.5, rot_per_deg=0.0, rot_deg_per_m=0.0)
    err = rng.normal(0.0, [0.01, 0.01, np.radians(0.5)], size=(len(steps), 3))
    err[::50, 0] += 0.3  # 20 slips of 30 sigma along x
    odo = se2.accumulate(seq.poses[0], np.array([se2.compose(t, e) for t, e in zip(steps, err)]))
    seq = type(seq)(seq.name, seq.ranges, seq.angles, seq.timestamps, seq.sensor, seq.poses, odo)
    assert odometry_slip_share([seq], noise) == pytest.approx(20 / 1000, abs=0.003)
    assert odometry_slip_share([seq], OdometryNoise(trans_floor_m=1.0, rot_floor_deg=30.0)) == 0.0
