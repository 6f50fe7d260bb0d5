"""gridwarp, the encode-once network: the warp's geometry, the trainer's drawn starts, the estimator's cached maps."""

import numpy as np
import pytest
import torch

from gridodom import se2
from gridodom.checkpoint import load_checkpoint
from gridodom.commands.train import resolve_config, train
from gridodom.encoders import GridContextEncoder, GridEncoder
from gridodom.errors import CheckpointError
from gridodom.io import load_dataset
from gridodom.models import get_model
from gridodom.models.gridnet import trunk_output_size
from gridodom.models.gridwarp import draw_starts, feature_centres_cells, move_grids
from gridodom.odometer import NetworkEstimator
from gridodom.presets import network_preset
from gridodom.search import SearchOptions
from gridodom.speed import count_passes
from tests.test_train import tiny_cfg

# a gridwarp for 64-cell grids: trunks 64 -> 30 -> 13, warped there, head 13 -> 5 -> 1
TINY = {"input_shape": (4, 64, 64), "spans_m": (15.0, 45.0), "channels": (4, 8, 8, 8), "context_channels": (2, 4),
        "warp_after": 2, "fuse": (4, 2), "head_hidden": (16,)}
TINY_SET = ["model.name=gridwarp", "model.encoder=grid-context", "model.encoder_args={context_span_m: 45.0}",
            "model.args={channels: [4, 8, 8, 8], context_channels: [2, 4], warp_after: 2, fuse: [4, 2], "
            "head_hidden: [16]}"]


def test_feature_centres_follow_the_unpadded_convolutions():
    c = feature_centres_cells(224, 3)
    assert len(c) == trunk_output_size(224, 3) == 25
    assert c[0] == 14.5 and np.all(np.diff(c) == 8.0)  # conv k sees cells 2i .. 2i + 4 of the layer before
    assert np.array_equal(feature_centres_cells(64, 0), np.arange(64) + 0.5)


@pytest.mark.parametrize("pose", [(0.5, -0.3, 0.2), (-1.0, 0.4, -0.9), (0.0, 0.0, 0.0)])
def test_warp_moves_scan_2s_maps_to_where_scan_1_sees_them(pose):
    """Maps that hold each cell's own metric position in scan 2's frame, warped by T, hold inv(T) p at the cell at
    p of scan 1's frame, for both scales (their own metres per cell)."""
    m = get_model("gridwarp", **TINY).eval()
    maps = []
    for k, width in enumerate(m.fuse_split):
        xy = m._cell_xy[k]  # (N, N, 2) metric positions of the cells of scale k
        maps += [xy[..., j % 2] for j in range(width)]
    out = m.warp(torch.stack(maps)[None], torch.tensor([pose]))[0].numpy()
    c, s = np.cos(pose[2]), np.sin(pose[2])
    at = 0
    for k, width in enumerate(m.fuse_split):
        p = m._cell_xy[k].numpy() - np.array(pose[:2])
        q = np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], -1)
        half = float(m._cell_xy[k][..., 0].max())
        inside = np.all(np.abs(q) < half, -1)  # sampled within the map, no zero padding mixed in
        assert inside.sum() > 20
        for j in range(width):
            np.testing.assert_allclose(out[at + j][inside], q[..., j % 2][inside], atol=1e-4)
        at += width


def test_drawn_starts_compose_to_the_labels_and_repeat_with_the_seed():
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-0.4, 0.4, (500, 2)), rng.uniform(-0.2, 0.2, 500)])
    starts, res, moves = draw_starts(poses, np.random.default_rng(7))
    assert not moves.any()
    np.testing.assert_allclose(se2.compose(res, starts), poses, atol=1e-12)
    zero = np.all(starts == 0, axis=1)
    assert 0.25 < zero.mean() < 0.45 and np.array_equal(res[zero], poses[zero])
    near = ~zero & (np.abs(res[:, 0]) < 0.12) & (np.abs(res[:, 2]) < np.radians(4))
    assert near.mean() > 0.3  # the last passes' residuals
    assert np.abs(res[~zero][:, :2]).max() <= 0.3 and np.abs(res[~zero][:, 2]).max() <= np.radians(12.0)
    again = draw_starts(poses, np.random.default_rng(7))
    assert all(np.array_equal(x, y) for x, y in zip(again, (starts, res, moves)))
    # moved: scan 2 drawn in a frame moved by inv(move), which the start carries; zero-motion starts never move
    starts, res, moves = draw_starts(poses, np.random.default_rng(7), move_share=0.5)
    zero = np.all(starts == 0, axis=1)
    moved = np.any(moves != 0, axis=1)
    assert not moved[zero].any() and 0.4 < moved[~zero].mean() < 0.6
    seen = se2.compose(poses, se2.inverse(moves))
    np.testing.assert_allclose(se2.compose(res[~zero], starts[~zero]), seen[~zero], atol=1e-12)
    assert np.abs(starts[moved, 2]).max() > np.radians(150) and np.abs(starts[moved, :2]).max() > 1.0


@pytest.mark.parametrize("move", [(0.6, -0.4, 0.6), (-1.0, 0.3, -2.0)])
def test_moved_grids_are_the_grids_of_the_moved_scans(move):
    from gridodom.pairs import transform_scans
    from tests.synthetic import make_sequence
    seq = make_sequence(n=2, beams=360, seed=3)
    enc = GridContextEncoder(64, 15.0, 0.2, 45.0)
    r, a = seq.ranges[:1], seq.angles[:1]

    def iou(x, y):
        return (x & y).sum() / (x | y).sum()
    got = move_grids(torch.from_numpy(enc.encode_scans(r, a)), np.array([move]), (15.0, 45.0)).numpy()[0]
    want = enc.encode_scans(*transform_scans(r, a, np.array([move])))[0]
    wrong = move_grids(torch.from_numpy(enc.encode_scans(r, a)), se2.inverse(np.array([move])),
                       (15.0, 45.0)).numpy()[0]
    for k in range(2):
        assert iou(got[k], want[k]) > 0.5 > 0.2 > iou(wrong[k], want[k])


def _estimator(seed=0, **kw) -> NetworkEstimator:
    torch.manual_seed(seed)
    model = get_model("gridwarp", **TINY).eval()
    return NetworkEstimator(model, GridContextEncoder(64, 15.0, 0.2, 45.0), np.zeros(3), np.full(3, 0.1), **kw)


def test_a_plain_pass_through_cached_maps_is_the_stacked_forward(tiny_data):
    seq = load_dataset(tiny_data).load("room5")
    est = _estimator()
    r, a = seq.ranges[:9], seq.angles[:9]
    poses, cov = est._pass(r[:-1], a[:-1], r[1:], a[1:])
    x = est.encoder.encode(r[:-1], a[:-1], r[1:], a[1:])
    want, wcov = est.outputs_to_estimates(*est.predict_encoded(x))
    np.testing.assert_allclose(poses, want, atol=1e-6)
    np.testing.assert_allclose(cov, wcov, rtol=1e-4, atol=1e-12)


def test_a_search_encodes_each_scan_once_and_answers_alike_in_any_batch(tiny_data, monkeypatch):
    seq = load_dataset(tiny_data).load("room5")
    # the keyframe search with this network's own passes throughout (no proposer network)
    own = {"passes": 4, "check_passes": 2, "screen_passes": 2, "proposer_passes": 0, "proposer_checks": False}
    est = _estimator(search=SearchOptions.from_dict({**network_preset("keyframe-search"), **own}))
    encoded = []
    inner = est.net.encode
    monkeypatch.setattr(est.net, "encode", lambda g: (encoded.append(len(g)), inner(g))[1])
    seen = count_passes(est)
    n = 12
    whole = est.estimate(seq, np.arange(n), np.arange(1, n + 1))
    assert sum(encoded) == n + 1  # consecutive pairs share a scan: 13 scans, whatever the passes
    assert seen["rows"] / n > 20  # ... though the search ran > 20 passes a pair
    est._maps.clear()
    est._maps_of.clear()
    parts = np.concatenate([est.estimate(seq, np.arange(k, k + 4), np.arange(k + 1, k + 5)).poses
                            for k in range(0, n, 4)])
    np.testing.assert_allclose(parts, whole.poses, atol=1e-6)


def test_a_warping_model_on_other_grids_is_refused():
    torch.manual_seed(0)
    model = get_model("gridwarp", **TINY).eval()
    with pytest.raises(CheckpointError, match=r"warps grids of \[15.0, 45.0\] m.*\[15.0, 30.0\]"):
        NetworkEstimator(model, GridContextEncoder(64, 15.0, 0.2, 30.0), np.zeros(3), np.ones(3))
    with pytest.raises(CheckpointError, match="warps grids"):
        NetworkEstimator(get_model("gridwarp", **{**TINY, "input_shape": (2, 64, 64), "spans_m": (20.0,), "fuse": (4,)}),
                         GridEncoder(64, 15.0, 0.2), np.zeros(3), np.ones(3))


@pytest.mark.parametrize("stop_at", [8])
def test_gridwarp_trains_resumes_exactly_and_loads(tiny_data, tmp_path, stop_at):
    cfg = [*TINY_SET, "train.eval_test=false", "train.warp_move_share=0.5"]
    whole = train(tiny_cfg(tiny_data, tmp_path / "a", *cfg))
    cut = train(tiny_cfg(tiny_data, tmp_path / "b", *cfg), stop_after_step=stop_at)
    resumed = train(resolve_config(resume=cut.run_dir), resume=cut.run_dir)
    a, b = load_checkpoint(whole.last)["state_dict"], load_checkpoint(resumed.last)["state_dict"]
    for k in a:
        assert torch.equal(a[k], b[k]), k  # the starts and moves drawn again on resume are the same
    est = NetworkEstimator.from_checkpoint(whole.best, passes=3)
    assert est.warps
    seq = load_dataset(tiny_data).load("room5")
    got = est.estimate(seq, np.arange(5), np.arange(1, 6))
    assert got.poses.shape == (5, 3) and np.all(np.isfinite(got.poses)) and got.ok.all()


def test_moving_grids_is_refused_for_a_model_that_does_not_warp(tiny_data, tmp_path):
    from gridodom.errors import ConfigError
    with pytest.raises(ConfigError, match="does not warp"):
        train(tiny_cfg(tiny_data, tmp_path, "train.warp_move_share=0.5", "train.epochs=1"))
    with pytest.raises(ConfigError, match=r"warp_move_share must be in \[0, 1\]"):
        tiny_cfg(tiny_data, tmp_path, *TINY_SET, "train.warp_move_share=1.5")


def test_an_anchored_pass_warps_scan_2_redrawn_at_the_lattice_node_by_the_rest(tiny_data):
    """With warp_anchor_m, a pass from T sees scan 2 re-drawn through T's lattice node A and warped by T inv(A): at a
    node that is the plain pass on the re-drawn pair; off it, the warp of the re-drawn scan by what is left."""
    from gridodom.pairs import transform_scans
    seq = load_dataset(tiny_data).load("room5")
    r, a = seq.ranges[:5], seq.angles[:5]
    est = _estimator(search=SearchOptions(warp_anchor_m=0.25, warp_anchor_deg=10.0))
    node = np.array([[0.5, -0.25, np.radians(20.0)]] * 4)
    got, _ = est._pass(r[:-1], a[:-1], r[1:], a[1:], node)
    r2, a2 = transform_scans(r[1:], a[1:], node)
    plain = _estimator()
    want, _ = plain._pass(r[:-1], a[:-1], r2, a2)
    np.testing.assert_allclose(got, want, atol=1e-6)
    off = node + [0.06, 0.04, np.radians(3.0)]
    got, _ = est._pass(r[:-1], a[:-1], r[1:], a[1:], off)
    want, _ = plain._pass(r[:-1], a[:-1], r2, a2, se2.compose(off, se2.inverse(node)))
    np.testing.assert_allclose(got, want, atol=1e-6)
    seen = []
    est.predict_warped = lambda a0, b1, start: (seen.append(np.asarray(start)), plain.predict_warped(a0, b1, start))[1]
    est._pass(r[:-1], a[:-1], r[1:], a[1:], off)
    np.testing.assert_allclose(seen[0], se2.compose(off, se2.inverse(node)), atol=1e-6)  # the head warps the rest
    assert np.abs(seen[0]).max() < 0.1 < np.abs(off).max()


def test_a_warp_anchor_is_refused_for_a_model_that_redraws_scan_2():
    from gridodom.errors import ValidationError
    torch.manual_seed(0)
    model = get_model("gridnet", input_shape=(2, 64, 64), channels=(4, 8, 8), head_hidden=(16,)).eval()
    with pytest.raises(ValidationError, match="warp_anchor_m"):
        NetworkEstimator(model, GridEncoder(64, 15.0, 0.2), np.zeros(3), np.ones(3),
                         search=SearchOptions(warp_anchor_m=0.2))
    est = NetworkEstimator(model, GridEncoder(64, 15.0, 0.2), np.zeros(3), np.ones(3))
    with pytest.raises(ValidationError, match="warp_anchor_m"):
        est.search = est.search.replace(warp_anchor_m=0.2)
    with pytest.raises(ValidationError, match="warp_anchor_deg"):
        SearchOptions(warp_anchor_m=0.2, warp_anchor_deg=0.0)
