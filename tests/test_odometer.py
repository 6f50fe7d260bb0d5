"""Batched network estimates, covariance conventions and the streaming odometer."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from gridodom import se2
from gridodom.checkpoint import save_checkpoint
from gridodom.encoders import GridEncoder
from gridodom.errors import CheckpointError, ValidationError
from gridodom.evaluation import Estimates, PairEstimator
from gridodom.models import get_model
from gridodom.odometer import NetworkEstimator, Odometer, covariance_from_params
from gridodom.pairs import transform_scans
from gridodom.scan import Scan
from tests.synthetic import make_sequence, room_segments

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


def _on_moved_scans(run):
    """A stand-in for ``NetworkEstimator._network_pass`` from one written for pairs as they are: scan 1 moved by the
    estimates so far first, as the grid encoder draws it."""
    def moved(r0, a0, r1, a1, poses=None):
        return run(r0, a0, r1, a1) if poses is None else run(r0, a0, *transform_scans(r1, a1, poses))
    return moved


def _kabsch_pass(shrink):
    """A stand-in network pass: the exact motion between index-matched points, times ``shrink`` (a biased net)."""
    def run(r0, a0, r1, a1):
        out = np.zeros((len(r0), 3))
        for k in range(len(r0)):
            ok = np.isfinite(r0[k]) & np.isfinite(r1[k])
            p0 = np.column_stack([r0[k] * np.cos(a0[k]), r0[k] * np.sin(a0[k])])[ok]
            p1 = np.column_stack([r1[k] * np.cos(a1[k]), r1[k] * np.sin(a1[k])])[ok]
            c0, c1 = p0.mean(0), p1.mean(0)
            h = (p1 - c1).T @ (p0 - c0)
            th = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
            rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
            t = c0 - rot @ c1
            out[k] = shrink * np.array([t[0], t[1], th])
        cov = np.broadcast_to(np.diag([1e-4, 1e-4, 1e-5]), (len(r0), 3, 3)).copy()
        return out, cov
    return _on_moved_scans(run)


def test_calls_of_any_size_give_what_the_network_gives(ckpt):
    """The input buffers kept between calls (``_network_input``): calls smaller, larger and again smaller than
    the batch each answer as the network on those grids alone."""
    est = NetworkEstimator.from_checkpoint(ckpt, batch_size=4)
    rng = np.random.default_rng(0)
    for n in (3, 4, 9, 2):
        x = (rng.random((n, *est.encoder.input_shape)) < 0.1).astype(np.uint8)
        mean, params = est.predict_encoded(x)
        with torch.inference_mode():
            want = est.net(torch.from_numpy(x).float()).numpy()
        np.testing.assert_allclose(mean, want[:, :3], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(params, want[:, 3:], rtol=1e-5, atol=1e-6)


def test_refinement_passes_shrink_a_proportional_bias(ckpt, monkeypatch):
    """Each pass re-draws scan 1 through the estimate: a net that finds half the motion converges as 1/2^passes."""
    rng = np.random.default_rng(3)
    world = rng.uniform(-6, 6, (200, 2))
    truth = np.array([[1.2, -0.4, np.radians(50.0)], [-0.5, 0.9, np.radians(-70.0)]])
    r0 = np.hypot(world[:, 0], world[:, 1])[None].repeat(2, 0)
    a0 = np.arctan2(world[:, 1], world[:, 0])[None].repeat(2, 0)
    p1 = np.stack([se2.transform_points(se2.inverse(t), world) for t in truth])
    r1, a1 = np.hypot(p1[..., 0], p1[..., 1]), np.arctan2(p1[..., 1], p1[..., 0])
    errors = []
    for passes in (1, 2, 4):
        est = NetworkEstimator.from_checkpoint(ckpt, passes=passes)
        monkeypatch.setattr(est, "_network_pass", _kabsch_pass(0.5))
        out = est.estimate_pairs(r0, a0, r1, a1)
        errors.append(np.abs(se2.relative(out.poses, truth)).max())
    assert errors[0] > 0.3 and errors[1] < 0.6 * errors[0] and errors[2] < 0.2 * errors[0]
    est = NetworkEstimator.from_checkpoint(ckpt, passes=1, symmetric=True)
    monkeypatch.setattr(est, "_network_pass", _kabsch_pass(1.0))
    out = est.estimate_pairs(r0, a0, r1, a1)  # an exact pass: forward and inverted backward agree
    np.testing.assert_allclose(se2.relative(out.poses, truth), 0.0, atol=1e-5)
    assert np.all(np.isfinite(out.cov)) and np.all(np.linalg.eigvalsh(out.cov) > 0)


def _short_sighted_pass(reach_m=0.4, reach_deg=20.0):
    """An exact pass (``_kabsch_pass(1)``) for residuals within reach; beyond it, a confident wrong answer."""
    exact = _kabsch_pass(1.0)

    def run(r0, a0, r1, a1):
        out, cov = exact(r0, a0, r1, a1)
        far = (np.hypot(out[:, 0], out[:, 1]) > reach_m) | (np.abs(out[:, 2]) > np.radians(reach_deg))
        out[far] = 0.0  # "no motion", where the scans do not overlap ...
        cov[far] = np.diag([1e-2, 1e-2, 1e-3])  # ... and less sure of it
        return out, cov
    return _on_moved_scans(run)


def test_search_from_starts_finds_a_step_beyond_the_reach_of_zero_motion(ckpt, monkeypatch):
    rng = np.random.default_rng(4)
    world = rng.uniform(-6, 6, (200, 2))
    truth = np.array([[1.0, 0.1, np.radians(40.0)], [0.9, -0.1, np.radians(-45.0)], [0.1, 0.0, np.radians(5.0)]])
    r0 = np.hypot(world[:, 0], world[:, 1])[None].repeat(3, 0)
    a0 = np.arctan2(world[:, 1], world[:, 0])[None].repeat(3, 0)
    p1 = np.stack([se2.transform_points(se2.inverse(t), world) for t in truth])
    r1, a1 = np.hypot(p1[..., 0], p1[..., 1]), np.arctan2(p1[..., 1], p1[..., 0])
    plain = NetworkEstimator.from_checkpoint(ckpt, passes=4)
    monkeypatch.setattr(plain, "_network_pass", _short_sighted_pass())
    lost = plain.estimate_pairs(r0, a0, r1, a1).poses
    assert np.abs(se2.relative(lost[:2], truth[:2])).max() > 0.5  # zero motion alone never reaches the turns
    starts = [(0, 0, 0), (0.7, 0, np.radians(35.0)), (0.7, 0, np.radians(-35.0))]
    est = NetworkEstimator.from_checkpoint(ckpt, passes=4, starts=starts, check_passes=2)
    monkeypatch.setattr(est, "_network_pass", _short_sighted_pass())
    out = est.estimate_pairs(r0, a0, r1, a1)
    np.testing.assert_allclose(se2.relative(out.poses, truth), 0.0, atol=1e-4)  # the small step too
    assert np.all(np.linalg.eigvalsh(out.cov) > 0)
    est.search = est.search.replace(symmetric=True)  # the backward average starts where the search ended
    both = est.estimate_pairs(r0, a0, r1, a1)
    np.testing.assert_allclose(se2.relative(both.poses, truth), 0.0, atol=1e-4)
    screened = NetworkEstimator.from_checkpoint(ckpt, passes=4, starts=starts, screen_keep=1, screen_passes=2)
    monkeypatch.setattr(screened, "_network_pass", _short_sighted_pass())
    calls = []
    monkeypatch.setattr(screened, "_candidate", _counted(screened._candidate, calls))
    out = screened.estimate_pairs(r0, a0, r1, a1)  # after 2 passes one start per pair goes on: the right one
    np.testing.assert_allclose(se2.relative(out.poses, truth), 0.0, atol=1e-4)
    assert len(calls) == 1
    with pytest.raises(ValidationError, match="screen_passes"):
        NetworkEstimator.from_checkpoint(ckpt, passes=2, starts=starts, screen_keep=1, screen_passes=2)
    with pytest.raises(ValidationError, match="starts"):
        NetworkEstimator.from_checkpoint(ckpt, starts=[(0.0, np.nan, 0.0)])
    with pytest.raises(ValidationError, match="starts"):
        NetworkEstimator.from_checkpoint(ckpt, starts=[(0.0, 1.0)])


def test_heading_proposals_turn_the_starts_towards_the_scans_turn(ckpt, monkeypatch):
    """Turns beyond the pass's reach: zero motion alone misses them; the same single start turned by the pairs'
    heading proposals (gridodom.headings) finds them, at one start per proposal."""
    u = np.linspace(0.0, 1.0, 25)[None, :, None]
    segs = room_segments(seed=1)
    world = (segs[:, None, :2] + u * (segs[:, None, 2:] - segs[:, None, :2])).reshape(-1, 2)  # wall by wall
    truth = np.array([[0.3, 0.1, np.radians(55.0)], [0.2, -0.1, np.radians(-40.0)]])
    r0 = np.hypot(world[:, 0], world[:, 1])[None].repeat(2, 0)
    a0 = np.arctan2(world[:, 1], world[:, 0])[None].repeat(2, 0)
    p1 = np.stack([se2.transform_points(se2.inverse(t), world) for t in truth])
    r1, a1 = np.hypot(p1[..., 0], p1[..., 1]), np.arctan2(p1[..., 1], p1[..., 0])
    kw = {"passes": 3, "starts": [(0.0, 0.0, 0.0)], "check_passes": 1}
    plain = NetworkEstimator.from_checkpoint(ckpt, **kw)
    monkeypatch.setattr(plain, "_network_pass", _short_sighted_pass())
    assert np.abs(se2.relative(plain.estimate_pairs(r0, a0, r1, a1).poses, truth)).max() > 0.5
    turned = NetworkEstimator.from_checkpoint(ckpt, **kw, heading_proposals=2)
    monkeypatch.setattr(turned, "_network_pass", _short_sighted_pass())
    inits = turned._starts(r0, a0, r1, a1)
    assert len(inits) == 2 and all(i.shape == (2, 3) for i in inits)
    out = turned.estimate_pairs(r0, a0, r1, a1)
    np.testing.assert_allclose(se2.relative(out.poses, truth), 0.0, atol=1e-3)


def _counted(fn, calls):
    def run(*a, **kw):
        calls.append(1)
        return fn(*a, **kw)
    return run


def _corridor_steps(truth):
    """A sequence-like object whose consecutive scans of one random world are ``truth`` (N, 3) steps apart."""
    rng = np.random.default_rng(5)
    world = rng.uniform(-8, 8, (300, 2))
    poses = se2.accumulate(np.zeros(3), truth)  # (N + 1, 3)
    pts = np.stack([se2.transform_points(se2.inverse(p), world) for p in poses])
    return SimpleNamespace(name="corridor", ranges=np.hypot(pts[..., 0], pts[..., 1]).astype(np.float32),
                           angles=np.arctan2(pts[..., 1], pts[..., 0]).astype(np.float32))


def test_the_previous_step_is_one_more_start_whatever_the_batches(ckpt, monkeypatch):
    truth = np.array([[0.3, 0.0, 0.0], [0.6, 0.0, 0.05], [0.9, 0.0, 0.0], [1.2, 0.05, 0.0], [1.5, 0.0, -0.05]])
    seq = _corridor_steps(truth)
    prev, cur = np.arange(5), np.arange(1, 6)

    def estimator(motion_start, motion_weight=0.0):
        est = NetworkEstimator.from_checkpoint(ckpt, passes=2, starts=[(0, 0, 0)], check_passes=1,
                                               motion_start=motion_start, motion_weight=motion_weight, agree_weight=0.0)
        monkeypatch.setattr(est, "_network_pass", _short_sighted_pass(reach_m=0.4))
        return est
    alone = estimator(False).estimate(seq, prev, cur).poses
    assert np.abs(se2.relative(alone[1:], truth[1:])).max() > 0.5  # zero motion reaches the first step only
    whole = estimator(True).estimate(seq, prev, cur)  # each step 0.3 m longer than the last: within reach of it
    np.testing.assert_allclose(se2.relative(whole.poses, truth), 0.0, atol=1e-4)
    split = estimator(True)
    parts = [split.estimate(seq, prev[s], cur[s]).poses for s in (slice(0, 2), slice(2, 5))]
    np.testing.assert_allclose(np.concatenate(parts), whole.poses, atol=1e-9)  # the last batch's answer carries over
    weighed = estimator(True, motion_weight=5.0)  # the motion model weighs every answer in the same rounds
    together = weighed.estimate(seq, prev, cur).poses
    weighed = estimator(True, motion_weight=5.0)
    apart = [weighed.estimate(seq, prev[s], cur[s]).poses for s in (slice(0, 2), slice(2, 5))]
    np.testing.assert_allclose(np.concatenate(apart), together, atol=1e-9)
    odo = Odometer(estimator(True))
    for r, a in zip(seq.ranges, seq.angles):
        odo.step(Scan(r, a))
    np.testing.assert_allclose(se2.relative(odo.pose, se2.accumulate(np.zeros(3), truth)[-1]), 0.0, atol=1e-4)
    est = estimator(True)
    with pytest.raises(ValidationError, match="prior"):
        est.estimate_pairs(seq.ranges[:2], seq.angles[:2], seq.ranges[1:3], seq.angles[1:3], prior=np.zeros((1, 3)))
    with pytest.raises(ValidationError, match="follows"):
        est.estimate_pairs(seq.ranges[:2], seq.angles[:2], seq.ranges[1:3], seq.angles[1:3], follows=[1, 1])


@_on_moved_scans
def _blind_pass(r0, a0, r1, a1):
    """A corridor's network: no residual anywhere, equally sure of it (forward and backward agree on any answer)."""
    return np.zeros((len(r0), 3)), np.broadcast_to(np.diag([1e-3, 1e-3, 1e-4]), (len(r0), 3, 3)).copy()


def test_where_the_network_cannot_tell_the_scans_choose_the_start(ckpt, monkeypatch):
    from tests.synthetic import raycast, room_segments
    segs = room_segments(12.0, 4.0, seed=3, n_boxes=6)
    angles = np.radians(np.linspace(-90.0, 90.0, 181))
    truth = np.array([0.7, 0.0, 0.0])
    r0, r1 = (np.where(np.isfinite(r), r, np.nan)[None] for r in (raycast([0, 0, 0], angles, segs),
                                                                      raycast(truth, angles, segs)))
    starts = [(0, 0, 0), (0.7, 0, 0), (0.7, 0, np.radians(35.0))]
    for weight, want in ((0.0, starts[0]), (50.0, starts[1])):  # without the scans' vote the first start wins ties
        est = NetworkEstimator.from_checkpoint(ckpt, passes=2, starts=starts, agree_weight=weight)
        monkeypatch.setattr(est, "_network_pass", _blind_pass)
        np.testing.assert_allclose(est.estimate_pairs(r0, angles[None], r1, angles[None]).poses[0], want, atol=1e-9)
    with pytest.raises(ValidationError, match="agree_weight"):
        NetworkEstimator.from_checkpoint(ckpt, starts=starts, agree_weight=-1.0)


def test_the_motion_weight_pulls_answers_towards_the_previous_step(ckpt, monkeypatch):
    from tests.synthetic import raycast, room_segments
    segs = room_segments(12.0, 4.0, seed=3, n_boxes=6)
    angles = np.radians(np.linspace(-90.0, 90.0, 181))
    r0, r1 = (np.where(np.isfinite(r), r, np.nan)[None] for r in (raycast([0, 0, 0], angles, segs),
                                                                      raycast([0.7, 0, 0], angles, segs)))
    starts, previous = [(0, 0, 0), (0.7, 0, 0)], np.zeros((1, 3))  # the previous step: standing still
    answers = []
    for weight in (0.0, 5.0, 1000.0):
        est = NetworkEstimator.from_checkpoint(ckpt, passes=2, starts=starts, motion_start=True, motion_weight=weight)
        monkeypatch.setattr(est, "_network_pass", _blind_pass)  # each start's answer is the start itself
        answers.append(est.estimate_pairs(r0, angles[None], r1, angles[None], prior=previous).poses[0])
    # the scans' agreement picks the true 0.7 m; a weak motion model only breaks near-ties, a strong one outvotes them
    np.testing.assert_allclose(answers, [starts[1], starts[1], starts[0]], atol=1e-9)
    with pytest.raises(ValidationError, match="motion_weight"):
        NetworkEstimator.from_checkpoint(ckpt, starts=starts, motion_start=True, motion_weight=-1.0)
    with pytest.raises(ValidationError, match="needs motion_start"):
        NetworkEstimator.from_checkpoint(ckpt, starts=starts, motion_weight=5.0)


def test_the_previous_step_is_searched_from_a_lattice_node(ckpt, monkeypatch):
    """A guess starts its search from the nearest node of a 2 cm / 1 deg lattice: a previous answer that moved by
    less than that (a re-search round's typical change) gives the same answer, so it costs no round."""
    from gridodom.odometer import GUESS_SNAP_DEG, GUESS_SNAP_M
    from tests.synthetic import raycast, room_segments
    segs = room_segments(12.0, 4.0, seed=3, n_boxes=6)
    angles = np.radians(np.linspace(-90.0, 90.0, 181))
    r0, r1 = (np.where(np.isfinite(r), r, np.nan)[None] for r in (raycast([0, 0, 0], angles, segs),
                                                                      raycast([0.5, 0, 0], angles, segs)))
    est = NetworkEstimator.from_checkpoint(ckpt, passes=2, starts=[(0, 0, 0)], motion_start=True, motion_weight=1000.0)
    monkeypatch.setattr(est, "_network_pass", _blind_pass)  # each start's answer is the start itself
    node = np.array([[25 * GUESS_SNAP_M, -GUESS_SNAP_M, np.radians(2 * GUESS_SNAP_DEG)]])
    for moved in ([0.0, 0.0, 0.0], [0.004, -0.003, np.radians(0.3)], [-0.009, 0.009, -np.radians(0.45)]):
        got = est.estimate_pairs(r0, angles[None], r1, angles[None], prior=node + moved).poses
        np.testing.assert_allclose(got, node, atol=1e-12)  # the node, not the guess as it was
    far = est.estimate_pairs(r0, angles[None], r1, angles[None], prior=node + [0.011, 0.0, 0.0]).poses
    np.testing.assert_allclose(far, node + [GUESS_SNAP_M, 0.0, 0.0], atol=1e-12)


def test_compose_jacobians_match_finite_differences():
    from gridodom.odometer import _compose_left_jacobian, _inverse_jacobian
    a, b = np.array([[0.3, -0.2, 0.7]]), np.array([[1.1, 0.4, -0.3]])
    eps = 1e-6
    num = np.zeros((3, 3))
    num_inv = np.zeros((3, 3))
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        num[:, i] = (se2.compose(a[0] + d, b[0]) - se2.compose(a[0] - d, b[0])) / (2 * eps)
        num_inv[:, i] = (se2.inverse(a[0] + d) - se2.inverse(a[0] - d)) / (2 * eps)
    np.testing.assert_allclose(_compose_left_jacobian(a, b)[0], num, atol=1e-6)
    np.testing.assert_allclose(_inverse_jacobian(a)[0], num_inv, atol=1e-6)


def test_passes_must_be_positive(ckpt):
    with pytest.raises(Exception, match="passes"):
        NetworkEstimator.from_checkpoint(ckpt, passes=0)


def test_raw_zero_and_inf_ranges_mean_no_return(ckpt):
    est = NetworkEstimator.from_checkpoint(ckpt)
    seq = make_sequence(n=2, beams=180, seed=4)
    r0, a0, r1, a1 = seq.ranges[:1].copy(), seq.angles[:1], seq.ranges[1:].copy(), seq.angles[1:]
    clean = est.estimate_pairs(r0, a0, r1, a1).poses
    r0[0, ::3], r1[0, 1::3] = np.nan, np.nan
    ref = est.estimate_pairs(r0, a0, r1, a1).poses
    r0[0, ::3], r1[0, 1::3] = 0.0, np.inf  # what a driver writes for a lost beam
    np.testing.assert_array_equal(est.estimate_pairs(r0, a0, r1, a1).poses, ref)
    assert clean.shape == ref.shape


def _biased_pass(bias):
    """An exact pass (``_kabsch_pass(1)``) that adds ``bias`` (3,) to every answer: a network whose error repeats."""
    exact = _kabsch_pass(1.0)

    def run(r0, a0, r1, a1):
        out, cov = exact(r0, a0, r1, a1)
        return out + np.asarray(bias), cov
    return _on_moved_scans(run)


def test_plan_keyframes_by_hand():
    from gridodom.odometer import KeyframeState, keyframe_steps, plan_keyframes

    steps = np.tile([0.4, 0.0, 0.0], (6, 1))
    ok = np.array([True, True, True, False, True, True])
    kf, guess, last = plan_keyframes(np.arange(10, 17), steps, ok, 1.0, np.radians(30.0))
    # scans 11, 12 and 13 (1.2 m: beyond the reach, so it becomes the keyframe) against 10; step 3 failed,
    # so scan 14 starts again; 15 and 16 against it
    np.testing.assert_array_equal(kf, [10, 10, 10, -1, 14, 14])
    np.testing.assert_allclose(guess[:3, 0], [0.4, 0.8, 1.2])
    np.testing.assert_allclose(guess[4:, 0], [0.4, 0.8])
    assert (last.keyframe, last.scan) == (14, 16) and np.allclose(last.guess, [0.8, 0.0, 0.0])
    turn = np.array([[0.0, 0.0, np.radians(20.0)], [0.0, 0.0, np.radians(20.0)], [0.1, 0.0, 0.0]])
    kf, _, _ = plan_keyframes([0, 1, 2, 3], turn, np.ones(3, bool), 1.0, np.radians(30.0))
    np.testing.assert_array_equal(kf, [0, 0, 2])  # 40 deg from scan 0: scan 2 is the next keyframe
    carried = KeyframeState(keyframe=5, scan=7, guess=np.array([0.5, 0.0, 0.0]), pose=np.zeros(3))
    kf, guess, _ = plan_keyframes([7, 8], steps[:1], [True], 1.0, np.radians(30.0), carried)
    assert kf[0] == 5 and np.isclose(guess[0, 0], 0.9)  # the chain goes on from where it stood
    kf, _, _ = plan_keyframes([9, 10], steps[:1], [True], 1.0, np.radians(30.0), carried)
    assert kf[0] == 9  # another chain: its first scan is the keyframe
    with pytest.raises(ValidationError, match="plan_keyframes"):
        plan_keyframes([0, 1], steps, np.ones(6, bool), 1.0, 0.5)
    # steps from poses in the keyframes: scan 8 goes on from the carried chain (scan 7 at 0.5 m from keyframe 5)
    carried.pose = np.array([0.5, 0.0, 0.0])  # scan 7 refined against keyframe 5
    np.testing.assert_allclose(keyframe_steps([7, 8], [5, 5], [[0.9, 0, 0], [1.2, 0, 0]], carried),
                               [[0.4, 0, 0], [0.3, 0, 0]], atol=1e-12)
    with pytest.raises(ValidationError, match="keyframe_steps"):
        keyframe_steps([7], [5], [[0.9, 0, 0]])  # a chain from earlier, not given


def test_fuse_keyframe_matches_by_hand():
    """Straight along x (heading 0): x is a scalar Kalman filter, the chained steps predicting, the matches
    correcting; a carried chain, rows without a match and a non-finite row."""
    from gridodom.odometer import KeyframeState, fuse_keyframe_matches

    steps = np.tile([0.1, 0.0, 0.0], (3, 1))
    step_cov = np.tile(np.diag([0.01**2, 0.01**2, 1e-4]), (3, 1, 1))
    matches = np.array([[0.12, 0.0, 0.0], [0.19, 0.0, 0.0], [0.33, 0.0, 0.0]])
    match_cov = np.tile(np.diag([0.02**2, 0.02**2, 1e-4]), (3, 1, 1))
    out, cov = fuse_keyframe_matches([0, 1, 2], [0, 0, 0], steps, step_cov, matches, match_cov, 2.0)
    x, p = 0.0, 0.0
    for n in range(3):
        x, p = x + 0.1, p + 2.0 * 0.01**2  # predict: the previous pose and the step (covariance x2)
        k = p / (p + 0.02**2)
        x, p = x + k * (matches[n, 0] - x), (1 - k) * p  # correct with the match
        assert np.isclose(out[n, 0], x) and np.isclose(cov[n, 0, 0], p)
    np.testing.assert_allclose(out[:, 1:], 0.0, atol=1e-12)
    # a chain going on from an earlier batch: the carried pose and covariance take the first row's place
    carried = KeyframeState(keyframe=0, scan=1, guess=np.zeros(3), pose=out[0], cov=cov[0])
    rest, rest_cov = fuse_keyframe_matches([1, 2], [0, 0], steps[1:], step_cov[1:], matches[1:], match_cov[1:],
                                           2.0, carried)
    np.testing.assert_allclose(rest, out[1:], atol=1e-12)
    np.testing.assert_allclose(rest_cov, cov[1:], atol=1e-15)
    with pytest.raises(ValidationError, match="fuse_keyframe_matches"):
        fuse_keyframe_matches([1], [0], steps[:1], step_cov[:1], matches[:1], match_cov[:1], 2.0)
    # no match (-1) is passed through, and the next row starts again at its keyframe; a row without a finite
    # step keeps its match
    bad = steps.copy()
    bad[2] = np.nan
    out2, _ = fuse_keyframe_matches([0, 1, 2], [0, -1, 2], bad, step_cov, matches, match_cov, 2.0)
    np.testing.assert_allclose(out2[0], out[0])
    np.testing.assert_allclose(out2[1:], matches[1:])


def test_smoothed_keyframe_matches_are_the_least_squares_poses():
    """Straight along x: the smoother's poses are the chain's least-squares solution (each step and each match
    weighed by its variance); the last row keeps the filter's pose, a new keyframe cuts the chain, and the
    estimator refuses smoothing without fusion."""
    from gridodom.odometer import fuse_keyframe_matches

    rng = np.random.default_rng(3)
    steps = np.c_[0.1 + 0.01 * rng.standard_normal(5), np.zeros((5, 2))]
    matches = np.c_[np.cumsum(np.full(5, 0.1)) + 0.02 * rng.standard_normal(5), np.zeros((5, 2))]
    step_cov = np.tile(np.diag([0.01**2, 0.01**2, 1e-4]), (5, 1, 1))
    match_cov = np.tile(np.diag([0.02**2, 0.02**2, 1e-4]), (5, 1, 1))
    args = ([0, 1, 2, 3, 4], [0, 0, 0, 0, 0], steps, step_cov, matches, match_cov, 4.0)
    filtered, _ = fuse_keyframe_matches(*args)
    smoothed, cov = fuse_keyframe_matches(*args, smooth=True)
    # least squares over x_1..x_5 (x_0 = 0, the keyframe): (x_n - x_{n-1} - s_n)^2 / q + (x_n - z_n)^2 / r
    q, r = 4.0 * 0.01**2, 0.02**2
    d = np.eye(5) - np.eye(5, k=-1)
    a = np.r_[d / np.sqrt(q), np.eye(5) / np.sqrt(r)]
    b = np.r_[steps[:, 0] / np.sqrt(q), matches[:, 0] / np.sqrt(r)]
    np.testing.assert_allclose(smoothed[:, 0], np.linalg.lstsq(a, b, rcond=None)[0], atol=1e-12)
    np.testing.assert_allclose(np.diag(np.linalg.inv(a.T @ a)), cov[:, 0, 0], rtol=1e-9)
    np.testing.assert_allclose(smoothed[-1], filtered[-1], atol=1e-15)
    assert not np.allclose(smoothed[:-1, 0], filtered[:-1, 0], atol=1e-6)
    # scan 2 as a new keyframe: rows 0-1 and 2-4 are smoothed apart
    cut, _ = fuse_keyframe_matches([0, 1, 2, 3, 4], [0, 0, 2, 2, 2], steps, step_cov, matches, match_cov, 4.0,
                                   smooth=True)
    first, _ = fuse_keyframe_matches([0, 1], [0, 0], steps[:2], step_cov[:2], matches[:2], match_cov[:2], 4.0,
                                     smooth=True)
    np.testing.assert_allclose(cut[:2], first, atol=1e-15)
    with pytest.raises(ValidationError, match="keyframe_smooth"):
        NetworkEstimator.from_pretrained(keyframe_fuse=0.0, keyframe_smooth=True)


def test_keyframes_keep_a_repeated_error_from_adding_up(ckpt, monkeypatch):
    """20 steps of 0.1 m, a network 0.1 deg off on every pair: chained, 2 deg; against keyframes 1 m apart, 0.2."""
    truth = np.tile([0.1, 0.0, 0.0], (20, 1))
    seq = _corridor_steps(truth)
    prev, cur = np.arange(20), np.arange(1, 21)
    end = se2.accumulate(np.zeros(3), truth)[-1]

    def estimator(keyframe_m, fuse=0.0, smooth=False):
        est = NetworkEstimator.from_checkpoint(ckpt, passes=2, keyframe_m=keyframe_m, keyframe_deg=30.0,
                                               keyframe_fuse=fuse, keyframe_smooth=smooth)
        monkeypatch.setattr(est, "_network_pass", _biased_pass([0.0, 0.0, np.radians(0.1)]))
        return est
    plain = estimator(0.0).estimate(seq, prev, cur)
    chained = se2.relative(end, se2.accumulate(np.zeros(3), plain.poses)[-1])
    np.testing.assert_allclose(np.degrees(chained[2]), 2.0, atol=1e-3)
    whole = estimator(1.0).estimate(seq, prev, cur)
    error = se2.relative(end, se2.accumulate(np.zeros(3), whole.poses)[-1])
    assert abs(np.degrees(error[2])) < 0.35 and np.hypot(error[0], error[1]) < 0.3 * np.hypot(chained[0], chained[1])
    np.testing.assert_allclose(whole.cov, plain.cov)  # each step keeps its own pair's covariance
    split = estimator(1.0)
    parts = [split.estimate(seq, prev[s], cur[s]).poses for s in (slice(0, 7), slice(7, 13), slice(13, 20))]
    np.testing.assert_allclose(np.concatenate(parts), whole.poses, atol=1e-9)  # the chain carries over batches
    skipped = estimator(1.0).estimate(seq, prev[::2], cur[::2])  # not a chain: the pairs on their own
    np.testing.assert_allclose(skipped.poses, plain.poses[::2], atol=1e-9)
    odo, blind = Odometer(estimator(1.0)), Odometer(estimator(0.0))
    for r, a in zip(seq.ranges, seq.angles):
        pose, cov = odo.step(Scan(r, a))
        blind.step(Scan(r, a))
    np.testing.assert_allclose(pose, se2.accumulate(np.zeros(3), whole.poses)[-1], atol=1e-9)
    # two keyframe matches' uncertainty against twenty steps'
    assert np.trace(cov) < 0.3 * np.trace(blind.covariance) and np.all(np.linalg.eigvalsh(cov) > 0)
    # fused with the direct steps: still far below the chain's error; batches, split batches and the Odometer agree
    fused = estimator(1.0, fuse=4.0).estimate(seq, prev, cur)
    error = se2.relative(end, se2.accumulate(np.zeros(3), fused.poses)[-1])
    assert abs(np.degrees(error[2])) < 0.5 and not np.allclose(fused.poses, whole.poses, atol=1e-6)
    split = estimator(1.0, fuse=4.0)
    parts = [split.estimate(seq, prev[s], cur[s]).poses for s in (slice(0, 7), slice(7, 13), slice(13, 20))]
    np.testing.assert_allclose(np.concatenate(parts), fused.poses, atol=1e-9)
    odo = Odometer(estimator(1.0, fuse=4.0))
    for r, a in zip(seq.ranges, seq.angles):
        fused_pose, fused_cov = odo.step(Scan(r, a))
    np.testing.assert_allclose(fused_pose, se2.accumulate(np.zeros(3), fused.poses)[-1], atol=1e-9)
    assert np.trace(fused_cov) <= np.trace(cov) + 1e-12 and np.all(np.linalg.eigvalsh(fused_cov) > 0)
    # smoothed offline: the scans between keyframes move, the keyframes and the end stay where the filter put them
    smoothed = estimator(1.0, fuse=4.0, smooth=True).estimate(seq, prev, cur)
    assert not np.allclose(smoothed.poses, fused.poses, atol=1e-6)
    np.testing.assert_allclose(se2.accumulate(np.zeros(3), smoothed.poses)[-1],
                               se2.accumulate(np.zeros(3), fused.poses)[-1], atol=1e-9)
    with pytest.raises(ValidationError, match="keyframe_fuse"):
        NetworkEstimator.from_checkpoint(ckpt, keyframe_m=1.0, keyframe_fuse=float("nan"))
    with pytest.raises(ValidationError, match="keyframe"):
        NetworkEstimator.from_checkpoint(ckpt, keyframe_m=-1.0)
    with pytest.raises(ValidationError, match="keyframe_passes"):
        NetworkEstimator.from_checkpoint(ckpt, keyframe_m=1.0, keyframe_passes=0)


def test_the_odometer_tunes_its_threads_or_takes_the_count_given(ckpt):
    from gridodom.threads import cpu_cores
    seq = make_sequence(n=14, beams=180, seed=2)
    fixed = Odometer(NetworkEstimator.from_checkpoint(ckpt), threads=1)
    assert fixed.threads is None and torch.get_num_threads() == 1  # set once, not tuned
    tuned = Odometer.from_checkpoint(ckpt)  # threads=0: follows the machine's load
    for k in range(len(seq)):
        tuned.step(Scan(seq.ranges[k], seq.angles[k]))
    assert tuned.threads in range(1, cpu_cores() + 1) and tuned._tuner.probes >= 1
    with pytest.raises(ValidationError, match="threads must be >= 0"):
        Odometer(NetworkEstimator.from_checkpoint(ckpt), threads=-1)
