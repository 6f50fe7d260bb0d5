"""Batched network estimates, covariance conventions and the streaming odometer."""

import numpy as np
import pytest
import torch

from gridodom import se2
from gridodom.checkpoint import save_checkpoint
from gridodom.encoders import GridEncoder
from gridodom.errors import CheckpointError
from gridodom.evaluation import Estimates, PairEstimator
from gridodom.models import get_model
from gridodom.odometer import NetworkEstimator, Odometer, covariance_from_params
from tests.synthetic import make_sequence

ARGS = {"channels": [4, 8, 8], "head_hidden": [16], "input_shape": [2, 64, 64]}
STD = [0.1, 0.08, 0.05]


def tiny_checkpoint(path, cov_scale=2.0):
    torch.manual_seed(0)
    model = get_model("gridnet", **ARGS)
    save_checkpoint(path, {"model": {"name": "gridnet", "plugin": "", "args": ARGS},
                           "encoder": GridEncoder(64, 15.0, 0.2).to_dict(), "state_dict": model.state_dict(),
                           "scaling": {"mean": [0.05, 0.0, 0.0], "std": STD},
                           "calibration": {"cov_scale": cov_scale, "cov_const": None}})
    return path


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    return tiny_checkpoint(tmp_path_factory.mktemp("ckpt") / "tiny.pt")


def test_estimator_is_a_pair_estimator_with_covariances(ckpt):
    est = NetworkEstimator.from_checkpoint(ckpt)
    assert isinstance(est, PairEstimator) and est.name == "gridnet"
    seq = make_sequence(n=12, beams=180, seed=0)
    out = est.estimate(seq, np.arange(11), np.arange(1, 12))
    assert isinstance(out, Estimates) and out.poses.shape == (11, 3) and out.ok.all()
    np.testing.assert_allclose(out.cov, np.swapaxes(out.cov, 1, 2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(out.cov) > 0)


def test_batches_do_not_change_the_answer(ckpt):
    seq = make_sequence(n=10, beams=180, seed=1)
    whole = NetworkEstimator.from_checkpoint(ckpt, batch_size=256).estimate(seq, np.arange(9), np.arange(1, 10))
    ones = NetworkEstimator.from_checkpoint(ckpt, batch_size=1).estimate(seq, np.arange(9), np.arange(1, 10))
    np.testing.assert_allclose(whole.poses, ones.poses, atol=1e-6)
    np.testing.assert_allclose(whole.cov, ones.cov, rtol=1e-5, atol=1e-12)


def test_covariance_from_params_by_hand():
    # zero parameters: L = I, so Sigma = scale * diag(std^2), rotated by R(-theta) in x / y
    std = np.array([0.1, 0.2, 0.05])
    c0 = covariance_from_params(np.zeros((1, 6)), np.zeros((1, 3)), std, 2.0)[0]
    np.testing.assert_allclose(c0, np.diag([0.02, 0.08, 0.005]), atol=1e-15)
    c90 = covariance_from_params(np.zeros((1, 6)), np.array([[0.0, 0.0, np.pi / 2]]), std, 2.0)[0]
    np.testing.assert_allclose(c90, np.diag([0.08, 0.02, 0.005]), atol=1e-15)  # x and y trade places
    # an off-diagonal entry: L = [[1,0,0],[0.5,1,0],[0,0,1]] -> L L^T has 0.5 at (0, 1), 1.25 at (1, 1)
    p = np.array([[0, 0, 0, 0.5, 0, 0]], float)
    c = covariance_from_params(p, np.zeros((1, 3)), np.ones(3))[0]
    np.testing.assert_allclose(c, [[1, 0.5, 0], [0.5, 1.25, 0], [0, 0, 1]], atol=1e-15)


def test_streaming_equals_chained_batch(ckpt):
    seq = make_sequence(n=15, beams=180, seed=2)
    est = NetworkEstimator.from_checkpoint(ckpt)
    batch = est.estimate(seq, np.arange(14), np.arange(1, 15))
    chained = se2.accumulate(seq.poses[0], batch.poses)
    odo = Odometer(est, start=seq.poses[0])
    for i in range(15):
        pose, cov = odo.step(seq.scan(i))
        np.testing.assert_allclose(pose, chained[i], atol=1e-6)
        if i == 0:
            assert np.all(cov == 0)
    assert np.trace(cov) > np.trace(batch.cov[0])  # uncertainty grows along the way
    assert np.all(np.linalg.eigvalsh(cov) > 0)


class _Constant:
    """A fake estimator: always 1 m forward with covariance diag(a, b, c)."""

    name = "constant"

    def __init__(self, c):
        self.c = np.diag(c)

    def estimate_pairs(self, r0, a0, r1, a1):
        m = len(r0)
        return Estimates(np.tile([1.0, 0.0, 0.0], (m, 1)), np.tile(self.c, (m, 1, 1)), np.ones(m, bool))


def test_covariance_propagation_by_hand():
    a, b, c = 0.01, 0.02, 0.03
    odo = Odometer(_Constant([a, b, c]))
    scan = make_sequence(n=1, beams=30).scan(0)
    odo.step(scan)
    odo.step(scan)
    pose, cov = odo.step(scan)
    np.testing.assert_allclose(pose, [2.0, 0.0, 0.0], atol=1e-12)
    # Ad(inv(T)) for T = (1, 0, 0) is [[1, 0, 0], [0, 1, 1], [0, 0, 1]]: heading doubt becomes lateral doubt
    expected = np.array([[2 * a, 0, 0], [0, 2 * b + c, c], [0, c, 2 * c]])
    np.testing.assert_allclose(cov, expected, atol=1e-12)


def test_refuses_input_made_differently(ckpt):
    with pytest.raises(CheckpointError, match="size_cells"):
        NetworkEstimator.from_checkpoint(ckpt, encoder=GridEncoder(96, 15.0, 0.2))
    with pytest.raises(CheckpointError, match="robot_radius_m"):
        NetworkEstimator.from_checkpoint(ckpt, encoder=GridEncoder(64, 15.0, 0.3))
    est = NetworkEstimator.from_checkpoint(ckpt)
    with pytest.raises(CheckpointError, match="trained on"):
        est.predict_encoded(np.zeros((1, 2, 32, 32), np.uint8))


def test_weights_of_another_model_are_refused(tmp_path):
    path = tiny_checkpoint(tmp_path / "a.pt")
    doc = torch.load(path, weights_only=True)
    doc["model"]["args"] = {**ARGS, "head_hidden": [32]}
    torch.save(doc, tmp_path / "b.pt")
    with pytest.raises(CheckpointError, match="do not fit"):
        NetworkEstimator.from_checkpoint(tmp_path / "b.pt")


def test_scan_without_returns_is_flagged(ckpt):
    seq = make_sequence(n=3, beams=90, seed=0)
    r = seq.ranges.copy()
    r[1] = np.nan
    out = NetworkEstimator.from_checkpoint(ckpt).estimate_pairs(r[:2], seq.angles[:2], r[1:], seq.angles[1:])
    assert out.ok.tolist() == [False, False]
    ok = NetworkEstimator.from_checkpoint(ckpt).estimate_pairs(seq.ranges[:2], seq.angles[:2], seq.ranges[1:],
                                                               seq.angles[1:])
    assert ok.ok.all()
