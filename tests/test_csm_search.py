"""The CSM search: hand-worked scores, and exhaustive == branch and bound on many random pairs."""

import numpy as np
import pytest

from baselines.csm.lookup import QMAX, build_likelihood_field, max_pyramid
from baselines.csm.search import (
    auto_angular_step,
    best_of_volume,
    box_max,
    branch_and_bound,
    discretize,
    exhaustive_scores,
    search_window,
    volume_above,
)
from gridodom import se2
from tests.synthetic import make_sequence


def _setup(ref, qry, res=0.05, sigma=0.05, lin=0.3, ang=10.0, init=None, step=0.0, depth=0, gap=0.25,
           alev=-1):
    w = search_window(qry, res, lin, ang, step, init, depth, alev)
    f = build_likelihood_field(ref, res, sigma, w.pad_cells, 3.0, gap)
    return w, f, discretize(qry, w, f)


def _both(ref, qry, **kw):
    w, f, cells = _setup(ref, qry, **kw)
    vol = exhaustive_scores(f, cells, w)
    ex = best_of_volume(vol)
    pyr = max_pyramid(f.table, w.pyramid_depth)
    bb = branch_and_bound(pyr, qry, w, f)
    # the per-size boxes with per-range-class blur (what match uses) find the same optimum
    bx = branch_and_bound(box_max(f, w), qry, w, f)
    assert bx[:2] == bb[:2]
    return w, f, vol, pyr, cells, ex, bb, qry


def test_window_parameters_by_hand():
    # farthest point 10 m, 0.05 m cells: acos(1 - 0.0025 / 200) = 0.0050000 rad
    assert auto_angular_step(0.05, 10.0) == pytest.approx(0.005, rel=1e-4)
    w = search_window(np.array([[10.0, 0.0], [1.0, 1.0]]), 0.05, 0.5, 1.0)
    assert w.linear_cells == 10 and w.num_offsets == 21
    assert w.angular_steps == int(np.ceil(np.radians(1.0) / w.angular_step_rad))  # 4
    assert w.angular_steps == 4
    assert w.depth == 5  # top blocks of 16 >= 11 = half the 21 offsets
    assert w.num_candidates == 9 * 21 * 21
    np.testing.assert_allclose(w.pose(-1, 2, 3), [0.15, -0.10, -w.angular_step_rad])
    # heading blur: s steps of 0.005 rad move a point at 10 m by 2 * 10 * sin(s * 0.0025) m, ~s cells
    np.testing.assert_array_equal(w.angular_blur_cells(), np.arange(9))
    # auto heading blocks: the largest 2^a <= 9 headings whose blur (2^(a-1) cells) <= 8 = half a top block
    assert w.angular_levels == 3 and w.top_blur_cells == 4
    # the top bound then needs blocks of 16 + 2 * 4 = 24 -> 32 cells: pyramid level 5, 6 levels
    assert w.pyramid_depth == 6
    assert w.pad_cells == 2 * 10 + 2 * 4 + 32 + 1
    w0 = search_window(np.array([[1.0, 0.0]]), 0.05, 0.0, 0.0)
    assert (w0.linear_cells, w0.angular_steps, w0.depth, w0.num_candidates) == (0, 0, 1, 1)
    assert (w0.angular_levels, w0.pyramid_depth) == (0, 1)


def test_scores_worked_by_hand():
    # reference: one point at the origin; query: the same point and one far away (scores 0)
    ref = np.array([[0.0, 0.0]])
    qry = np.array([[0.0, 0.0], [3.0, 0.0]])
    w, f, vol, *_ = _both(ref, qry, res=0.1, sigma=0.1, lin=0.2, ang=0.0)
    assert vol.shape == (1, 5, 5)
    # the query point lands in the cell of the reference point at zero offset
    centre = vol[0, 2, 2]
    rc = np.floor(f.metres_to_cells(np.array([0.0, 0.0]))).astype(int)
    assert centre == f.table[rc[0], rc[1]]
    # moving the query by +1 column reads the table one column to the right
    assert vol[0, 2, 3] == f.table[rc[0], rc[1] + 1]
    assert vol[0, 1, 2] == f.table[rc[0] - 1, rc[1]]  # dr = -1: one row up (+y)
    score, idx = best_of_volume(vol)
    assert score == vol.max()


def test_dense_points_merge_into_weighted_cells():
    # five points in one 0.1 m cell and one in the next: two entries, weights 5 and 1, same score
    ref = np.array([[0.0, 0.0], [0.5, 0.0]])
    qry = np.array([[0.01, 0.01], [0.02, 0.01], [0.03, 0.02], [0.04, 0.01], [0.05, 0.03], [0.55, 0.02]])
    w, f, cells = _setup(ref, qry, res=0.1, sigma=0.1, lin=0.1, ang=0.0, gap=0.0)
    assert cells.counts.tolist() == [2]
    assert cells.weights[0, :2].tolist() == [5, 1] and cells.num_points.tolist() == [6]
    # the cells are GridSpec's cells of the points
    expect = np.floor(f.metres_to_cells(qry[[0, 5]])).astype(int)
    np.testing.assert_array_equal(cells.cells(0), expect)
    vol = exhaustive_scores(f, cells, w)
    assert vol[0, 1, 1] == f.lookup(qry).sum()  # zero offset: the table at every point, duplicates counted
    assert vol[0, 1, 2] == f.lookup(qry + [0.1, 0.0]).sum()  # one column to the right = 0.1 m in +x


def test_tie_break_is_first_index():
    # the query sees nothing of the reference: every candidate scores 0, both pick index (0, 0, 0)
    ref = np.array([[0.0, 0.0], [0.05, 0.0]])
    qry = np.array([[5.0, 5.0], [5.0, 5.05]])
    *_, ex, bb, _ = _both(ref, qry)
    assert ex == (0, (0, 0, 0))
    assert bb[:2] == ex


def test_ties_along_a_wall_agree():
    # a long wall and a short query on it: shifting along the wall ties exactly
    x = np.arange(-3, 3.001, 0.05)
    ref = np.stack([x, np.full_like(x, 1.0)], 1)
    qry = ref[(np.abs(x) < 0.5)]
    w, f, vol, pyr, cells, ex, bb, q = _both(ref, qry, ang=0.0, lin=0.3)
    assert (vol[0] == ex[0]).sum() > 1  # several equal maxima
    assert bb[:2] == ex


def _random_pair(rng, seq):
    i = int(rng.integers(0, len(seq) - 3))
    j = i + int(rng.integers(1, 3))
    ref = seq.points(i)
    qry = seq.points(j)
    # an extra random offset so that optima are spread over the window
    extra = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05)])
    qry = se2.transform_points(se2.inverse(extra), qry)
    keep = rng.random(len(qry)) < 0.7  # subsample: different point sets, more ties
    return ref, qry[keep]


def test_exhaustive_and_bnb_agree_on_random_pairs():
    rng = np.random.default_rng(7)
    seqs = [make_sequence(n=12, beams=90, fov_deg=fov, noise_m=0.01, seed=s)
            for s, fov in ((0, 360.0), (1, 180.0), (2, 270.0))]
    n = 0
    for trial in range(60):
        seq = seqs[trial % 3]
        ref, qry = _random_pair(rng, seq)
        res = float(rng.choice([0.04, 0.05, 0.08]))
        kw = dict(res=res, sigma=float(rng.choice([0.5, 1.0, 2.0])) * res, lin=float(rng.uniform(0.1, 0.4)),
                  ang=float(rng.uniform(0.0, 20.0)), step=float(rng.choice([0.0, 0.0, 1.0])),
                  depth=int(rng.choice([0, 1, 2, 3])), gap=float(rng.choice([0.0, 0.3])),
                  alev=int(rng.choice([-1, 0, 1, 3])))
        w, f, vol, pyr, cells, ex, bb, q = _both(ref, qry, **kw)
        assert bb[:2] == ex, (trial, kw)
        assert vol.reshape(-1)[np.ravel_multi_index(ex[1], vol.shape)] == ex[0]
        n += 1
    assert n == 60


def test_serial_and_parallel_exhaustive_kernels_agree():
    from baselines.csm.search import _exhaustive, _exhaustive_serial

    rng = np.random.default_rng(3)
    seq = make_sequence(n=8, beams=120, noise_m=0.01, seed=4)
    for _ in range(6):
        ref, qry = _random_pair(rng, seq)
        w, f, cells = _setup(ref, qry, lin=float(rng.uniform(0.05, 0.3)), ang=float(rng.uniform(0.0, 8.0)))
        args = (f.table, cells.flat, cells.weights, cells.counts, w.linear_cells)
        np.testing.assert_array_equal(_exhaustive(*args), _exhaustive_serial(*args))


def test_quantised_scores_are_integers_and_bounded():
    seq = make_sequence(n=3, beams=120)
    w, f, vol, pyr, cells, ex, bb, q = _both(seq.points(0), seq.points(1))
    assert vol.dtype == np.int32
    assert vol.max() <= QMAX * cells.num_points.max()
    assert bb[2] < w.num_candidates  # branch and bound scored fewer nodes than candidates


def test_collected_leaves_match_volume():
    seq = make_sequence(n=3, beams=120, seed=3)
    w, f, vol, pyr, cells, ex, bb, q = _both(seq.points(0), seq.points(1), lin=0.2, ang=4.0)
    margin = 40 * QMAX
    a, ok_a = volume_above(vol, ex[0] - margin, 10**6)
    best, idx, _, b, ok_b = branch_and_bound(pyr, q, w, f, margin, 10**6)
    assert (best, idx) == ex
    assert ok_a and ok_b and len(a) > 1
    key = lambda x: sorted(map(tuple, x.tolist()))  # noqa: E731
    assert key(a) == key(b)
    # the box levels, one pass or two (first the optimum, then the leaves): the same optimum and leaves
    for two_pass in (False, True):
        best, idx, _, c, ok_c = branch_and_bound(box_max(f, w), q, w, f, margin, 10**6, two_pass)
        assert (best, idx) == ex and ok_c and key(c) == key(a)
    # too many to keep: flagged incomplete, and the optimum is still exact
    best, idx, _, _, complete = branch_and_bound(pyr, q, w, f, margin, len(a) - 1)
    assert not complete and (best, idx) == ex
    _, complete = volume_above(vol, ex[0] - margin, len(a) - 1)
    assert not complete


def test_init_moves_the_window():
    seq = make_sequence(n=3, beams=120)
    ref = seq.points(0)
    motion = np.array([0.6, -0.4, 0.3])  # far outside a +-0.2 m / +-5 deg window around zero
    qry = se2.transform_points(se2.inverse(motion), ref)
    init = motion + np.array([0.05, -0.05, 0.02])
    w, f, vol, pyr, cells, ex, bb, q = _both(ref, qry, lin=0.2, ang=5.0, init=init)
    k, dr, dc = ex[1][0] - w.angular_steps, ex[1][1] - w.linear_cells, ex[1][2] - w.linear_cells
    pose = w.pose(k, dr, dc)
    assert np.abs(pose[:2] - motion[:2]).max() <= 0.05 + 1e-9
    assert abs(pose[2] - motion[2]) <= w.angular_step_rad + 1e-9
    assert bb[:2] == ex


def test_prior_in_the_score_exhaustive_and_bnb_agree():
    """Score minus the prior's penalty: the same optimum and the same leaves in both searches, whatever the
    prior's mean (inside or outside the window) and strength."""
    from baselines.csm.search import score_prior

    rng = np.random.default_rng(11)
    seqs = [make_sequence(n=12, beams=90, fov_deg=fov, noise_m=0.01, seed=s) for s, fov in ((0, 360.0), (1, 180.0))]
    moved = 0
    for trial in range(40):
        ref, qry = _random_pair(rng, seqs[trial % 2])
        kw = dict(res=float(rng.choice([0.04, 0.05])), sigma=0.05, lin=float(rng.uniform(0.1, 0.4)),
                  ang=float(rng.uniform(0.0, 15.0)), depth=int(rng.choice([0, 2, 3])), alev=int(rng.choice([-1, 0, 2])))
        w, f, cells = _setup(ref, qry, **kw)
        mean = rng.normal(0.0, [0.2, 0.2, 0.1])
        if trial % 5 == 4:  # a heading prior about half a turn away: the penalty must stay unimodal
            mean[2] += np.pi * rng.choice([-1.0, 1.0]) + rng.normal(0.0, 0.3)
        prior = score_prior(w, mean, float(rng.uniform(0.02, 0.3)), float(rng.uniform(0.01, 0.2)),
                            float(rng.choice([1.0, 10.0, 100.0])))
        plain = exhaustive_scores(f, cells, w)
        vol = plain.astype(np.int64) - prior.volume()
        ex = best_of_volume(vol)
        moved += ex[1] != best_of_volume(plain)[1]
        for pyr in (max_pyramid(f.table, w.pyramid_depth), box_max(f, w)):
            best, idx, _, leaves, ok = branch_and_bound(pyr, qry, w, f, 5 * QMAX, 10**6, prior=prior)
            assert (best, idx) == ex, (trial, kw)
            want, _ = volume_above(vol, ex[0] - 5 * QMAX, 10**6)
            assert ok and sorted(map(tuple, leaves.tolist())) == sorted(map(tuple, want.tolist()))
        assert prior.penalty(ex[1]) == int(prior.volume()[ex[1]])
    assert moved >= 10  # the prior did change the answer in many trials


def test_prior_penalty_by_hand():
    from baselines.csm.search import score_prior

    w = search_window(np.array([[1.0, 0.0], [0.0, 2.0]]), 0.1, 0.2, 0.0, 1.0, init=[0.1, 0.0, 0.0])
    p = score_prior(w, [0.0, 0.0, 0.0], 0.1, 0.1, 2.0)
    # x = 0.1 + dc * 0.1 for dc = -2..2: 0.5 * (x / 0.1)^2 nats, 2 points each, QMAX units
    np.testing.assert_array_equal(p.cols, np.rint(QMAX * 2.0 * 0.5 * np.array([1, 0, 1, 4, 9])).astype(np.int64))
    np.testing.assert_array_equal(p.rows, np.rint(QMAX * 2.0 * 0.5 * np.array([4, 1, 0, 1, 4])).astype(np.int64))
    assert p.heading.tolist() == [0]


def test_a_seed_leaves_the_answer_and_prunes_when_good():
    seq = make_sequence(n=3, beams=120, seed=5)
    motion = np.array([0.12, -0.08, 0.05])
    ref = seq.points(0)
    qry = se2.transform_points(se2.inverse(motion), ref)
    w, f, vol, pyr, cells, ex, bb, q = _both(ref, qry, lin=0.3, ang=6.0)
    boxes = box_max(f, w)
    plain = branch_and_bound(boxes, q, w, f)
    assert plain[:2] == ex
    rng = np.random.default_rng(0)
    corners = [(0, 0, 0), (w.num_angles - 1, w.num_offsets - 1, w.num_offsets - 1)]
    randoms = [tuple(int(rng.integers(0, n)) for n in (w.num_angles, w.num_offsets, w.num_offsets)) for _ in range(20)]
    for seed in [ex[1], *corners, *randoms]:
        seeded = branch_and_bound(boxes, q, w, f, seed=seed)
        assert seeded[:2] == ex, seed  # the same best and the same index, whatever the seed
    # seeded with the optimum, fewer nodes are bounded than from no seed
    assert branch_and_bound(boxes, q, w, f, seed=ex[1])[2] < plain[2]
    with pytest.raises(ValueError, match="seed"):
        branch_and_bound(boxes, q, w, f, seed=(w.num_angles, 0, 0))


def test_index_of_inverts_pose():
    w = search_window(np.array([[10.0, 0.0], [1.0, 1.0]]), 0.05, 0.5, 1.0, init=np.array([0.3, -0.2, 0.1]))
    for k, dr, dc in [(-4, 10, -10), (0, 0, 0), (3, -2, 7)]:
        p = w.pose(k, dr, dc)
        assert w.index_of(p) == (k + w.angular_steps, dr + w.linear_cells, dc + w.linear_cells)
        # off the node by less than half a step: the same node
        assert w.index_of(p + [0.02, -0.02, 0.4 * w.angular_step_rad]) == w.index_of(p)
    assert w.index_of(w.pose(0, 0, 0) + [0.6, 0.0, 0.0]) is None  # beyond the window
    assert w.index_of(w.pose(0, 0, 0) + [0.0, 0.0, 2 * np.pi]) == w.index_of(w.pose(0, 0, 0))  # turns wrap
    assert w.index_of([np.nan, 0.0, 0.0]) is None
