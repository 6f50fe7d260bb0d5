"""``baselines.csm.match`` and ``CSMOdometry``: known motions recovered, failures flagged, covariance shape."""

import dataclasses

import numpy as np
import pytest

from baselines.csm import CSMOdometry, MatcherConfig, match
from baselines.csm.covariance import score_threshold, to_local_frame
from baselines.csm.lookup import QMAX
from gridodom import se2
from gridodom.errors import ConfigError, ValidationError
from gridodom.evaluation import PairEstimator, evaluate
from gridodom.scan import Scan
from tests.synthetic import make_sequence

FAST = MatcherConfig(resolution_m=0.03, sigma_m=0.03, linear_window_m=0.25, angular_window_deg=8.0)


@pytest.fixture(scope="module")
def seq():
    return make_sequence(n=12, beams=360, fov_deg=360.0, step_m=0.1, turn_deg=3.0, seed=4)


@pytest.mark.parametrize("method", ["bnb", "exhaustive"])
def test_known_motion_within_one_cell_and_one_step(seq, method):
    cfg = dataclasses.replace(FAST, method=method, refine=False)
    T = se2.relative_steps(seq.poses)
    for i in range(1, len(seq)):
        m = match(seq.scan(i - 1), seq.scan(i), None, cfg)
        assert m.ok, m.reason
        err = m.lattice_pose - T[i - 1]
        assert np.abs(err[:2]).max() <= cfg.resolution_m, (i, err)
        assert abs(err[2]) <= m.window.angular_step_rad, (i, err)


def test_refinement_goes_below_the_cell(seq):
    T = se2.relative_steps(seq.poses)
    err_l, err_r = [], []
    for i in range(1, len(seq)):
        m = match(seq.scan(i - 1), seq.scan(i), None, FAST)
        assert m.ok and m.refined
        err_l.append(np.linalg.norm(se2.relative(T[i - 1], m.lattice_pose)[:2]))
        err_r.append(np.linalg.norm(se2.relative(T[i - 1], m.pose)[:2]))
    assert np.mean(err_r) < 0.5 * np.mean(err_l)
    assert np.max(err_r) < 0.3 * FAST.resolution_m


def test_methods_give_same_match_and_covariance(seq):
    for i in (1, 5, 9):
        a = match(seq.scan(i - 1), seq.scan(i), None, dataclasses.replace(FAST, method="exhaustive"))
        b = match(seq.scan(i - 1), seq.scan(i), None, dataclasses.replace(FAST, method="bnb"))
        assert a.lattice_index == b.lattice_index and a.lattice_score == b.lattice_score
        np.testing.assert_allclose(a.pose, b.pose)
        np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-9, atol=1e-15)
        assert b.evaluated < a.evaluated


def test_points_and_scans_are_the_same_input(seq):
    a = match(seq.scan(2), seq.scan(3), None, FAST)
    b = match(seq.points(2), seq.points(3), None, FAST)
    np.testing.assert_array_equal(a.pose, b.pose)


def test_init_centres_the_window(seq):
    ref = seq.scan(0)
    motion = np.array([0.7, 0.3, 0.4])
    q = se2.transform_points(se2.inverse(motion), ref.points())
    assert not np.allclose(match(ref, q, None, FAST).pose, motion, atol=0.05)
    m = match(ref, q, motion + [0.08, -0.05, 0.05], FAST)
    np.testing.assert_allclose(m.pose, motion, atol=0.01)


def _corridor(length, spacing=0.05, half_width=1.01):
    # (1.01, not 1.0: walls exactly on cell edges would tie two rows and blur y by a cell)
    x = np.arange(-length / 2, length / 2 + 1e-9, spacing)
    return np.concatenate([np.stack([x, np.full_like(x, half_width)], 1),
                           np.stack([x, np.full_like(x, -half_width)], 1)])


def test_corridor_has_large_variance_along_it():
    ref = _corridor(20.0)
    qry = _corridor(6.0)
    raw = dict(covariance_scale=1.0, covariance_floor_m=0.0, covariance_floor_deg=0.0)  # the score's shape
    cfg = MatcherConfig(resolution_m=0.05, sigma_m=0.05, linear_window_m=0.5, angular_window_deg=2.0,
                        refine=False, **raw)
    m = match(ref, qry, None, cfg)
    assert m.ok
    sx, sy = np.sqrt(m.covariance[0, 0]), np.sqrt(m.covariance[1, 1])
    # along the corridor the score is flat over the whole window: about uniform over 1.05 m
    assert sx > 0.2
    assert sx > 15 * sy and sy < 0.02
    # a room (walls across too) pins x down as well
    room = np.concatenate([ref, _corridor(2.0, half_width=3.0)[:, ::-1]])
    m2 = match(room, np.concatenate([qry, _corridor(2.0, half_width=3.0)[:, ::-1]]), None, cfg)
    assert np.sqrt(m2.covariance[0, 0]) < 0.2 * sx
    # the calibrated default keeps the shape: still far longer along the corridor
    cal = match(ref, qry, None, dataclasses.replace(cfg, **{k: getattr(MatcherConfig(), k) for k in raw}))
    assert np.sqrt(cal.covariance[0, 0]) > 5 * np.sqrt(cal.covariance[1, 1])


def test_covariance_frame_and_calibration():
    c = np.diag([4.0, 1.0, 0.5])
    local = to_local_frame(c, np.pi / 2)  # x of the parent is -y of a frame turned by 90 deg
    np.testing.assert_allclose(local, np.diag([1.0, 4.0, 0.5]), atol=1e-12)
    # beta = 1, truncation e^-2: keep candidates within 2 points of the best
    assert score_threshold(10 * QMAX, 1.0, np.exp(-2.0)) == 8 * QMAX
    seq = make_sequence(n=3, beams=180)
    base = match(seq.scan(0), seq.scan(1), None, dataclasses.replace(
        FAST, covariance_scale=1.0, covariance_floor_m=0.0, covariance_floor_deg=0.0))
    cal = match(seq.scan(0), seq.scan(1), None, dataclasses.replace(
        FAST, covariance_scale=4.0, covariance_floor_m=0.02, covariance_floor_deg=1.0))
    expect = 4.0 * base.covariance + np.diag([0.02**2, 0.02**2, np.radians(1.0) ** 2])
    np.testing.assert_allclose(cal.covariance, expect, rtol=1e-9)


@pytest.mark.parametrize("method", ["bnb", "exhaustive"])
def test_too_few_points_fails_cleanly(seq, method):
    cfg = dataclasses.replace(FAST, method=method)
    few = seq.points(1)[:5]
    for m in (match(seq.scan(0), few, None, cfg), match(few, seq.scan(0), None, cfg),
              match(np.zeros((0, 2)), np.zeros((0, 2)), None, cfg)):
        assert not m.ok and "too few" in m.reason
        assert np.all(np.isfinite(m.pose)) and np.all(np.isfinite(m.covariance))


@pytest.mark.parametrize("method", ["bnb", "exhaustive"])
def test_no_overlap_fails_cleanly(seq, method):
    cfg = dataclasses.replace(FAST, method=method)
    far = seq.points(1) + np.array([50.0, 0.0])
    m = match(seq.scan(0), far, None, cfg)
    assert not m.ok and "no overlap" in m.reason
    assert np.all(np.isfinite(m.pose)) and np.all(np.isfinite(m.covariance))


def test_empty_scan_object_fails_cleanly():
    empty = Scan(np.full(50, np.nan, np.float32), np.linspace(-1, 1, 50).astype(np.float32))
    m = match(empty, empty, None, FAST)
    assert not m.ok


def test_bad_shapes_raise():
    with pytest.raises(ValidationError, match="query"):
        match(np.zeros((10, 2)), np.zeros((10, 3)))
    with pytest.raises(ValidationError, match="init"):
        match(np.zeros((10, 2)), np.zeros((10, 2)), init=[0.0, np.nan, 0.0])
    with pytest.raises(ConfigError, match="method"):
        MatcherConfig(method="nope")
    with pytest.raises(ConfigError, match="resolution_m"):
        MatcherConfig(resolution_m=0.0)


def test_range_cap_and_decimation(seq):
    cap = dataclasses.replace(FAST, max_range_m=2.0)
    m = match(seq.scan(0), seq.scan(1), None, cap)
    full = match(seq.scan(0), seq.scan(1), None, FAST)
    assert m.num_points < full.num_points
    assert np.max(np.hypot(*seq.points(1).T)) > 2.0
    vox = match(seq.scan(0), seq.scan(1), None, dataclasses.replace(FAST, voxel_m=0.2))
    stride = match(seq.scan(0), seq.scan(1), None, dataclasses.replace(FAST, beam_stride=3))
    assert vox.num_points < full.num_points and stride.num_points == -(-full.num_points // 3)
    T = se2.relative_steps(seq.poses)[0]
    for r in (m, vox, stride):
        assert r.ok
        assert np.linalg.norm(r.pose[:2] - T[:2]) < 0.03


def test_odometry_estimator_through_evaluate(seq):
    est = CSMOdometry(FAST)
    assert isinstance(est, PairEstimator) and est.name == "csm-bnb"
    assert CSMOdometry(dataclasses.replace(FAST, method="exhaustive")).name == "csm-exhaustive"
    ev = evaluate(est, [seq], progress=False)
    s = ev.summary
    assert s["steps"] == len(seq) - 1
    assert s["fail_rate"] == 0.0
    assert s["rms_trans_m"] < 0.01 and s["rms_rot_deg"] < 0.3
    assert np.isfinite(s["nees_mean"])
    # a failed pair inside a sequence is flagged, not raised
    bad = seq.subset(slice(0, 4), name="holes")
    r = bad.ranges.copy()
    r[2, :] = np.nan
    holes = dataclasses.replace(bad, ranges=r)
    ev2 = evaluate(est, [holes], progress=False)
    assert ev2.results[0].flagged.tolist() == [False, True, True]


def test_odometry_prior_is_used_only_when_asked(seq):
    odo = seq.poses + np.array([0.0, 0.0, 0.0])
    s2 = dataclasses.replace(seq, odometry=odo)
    assert CSMOdometry(FAST).initial_guess(s2, 0, 1) is None
    g = CSMOdometry(dataclasses.replace(FAST, use_odometry_prior=True)).initial_guess(s2, 0, 1)
    np.testing.assert_allclose(g, se2.relative(odo[0], odo[1]))


def test_coarse_to_fine_finds_a_large_motion_and_refines_it_with_the_fine_match():
    from baselines.csm import CoarseToFineCSM

    seq = make_sequence(n=3, beams=360, seed=5, step_m=0.6, turn_deg=15.0)  # a keyframe-like step
    coarse = MatcherConfig(resolution_m=0.03, sigma_m=0.08, linear_window_m=1.0, angular_window_deg=30.0)
    fine = MatcherConfig(linear_window_m=0.15, angular_window_deg=5.0)
    est = CoarseToFineCSM(coarse, fine)
    out = est.estimate(seq, np.array([0, 1]), np.array([1, 2]))
    truth = se2.relative(seq.poses[:2], seq.poses[1:])
    err = se2.relative(truth, out.poses)
    assert out.ok.all() and np.abs(err[:, :2]).max() < 0.02 and np.degrees(np.abs(err[:, 2])).max() < 0.5
    rough = CSMOdometry(coarse).estimate(seq, np.array([0]), np.array([1]))
    again = match(seq.scan(0), seq.scan(1), rough.poses[0], fine)  # the fine match at the coarse pose
    np.testing.assert_allclose(out.poses[0], again.pose)
    np.testing.assert_allclose(out.cov[0], again.covariance)


def _keyframe_steps():
    """Three keyframe-like steps, a coarse-to-fine matcher and its plain estimates of them."""
    from baselines.csm import CoarseToFineCSM

    seq = make_sequence(n=4, beams=360, seed=5, step_m=0.6, turn_deg=15.0)
    coarse = MatcherConfig(resolution_m=0.03, sigma_m=0.08, linear_window_m=1.0, angular_window_deg=30.0)
    est = CoarseToFineCSM(coarse, MatcherConfig(linear_window_m=0.15, angular_window_deg=5.0))
    prev, cur = np.arange(3), np.arange(1, 4)
    return seq, coarse, est, prev, cur, est.estimate(seq, prev, cur)


def test_coarse_to_fine_seeded_with_any_guess_gives_the_same_estimates():
    seq, coarse, est, prev, cur, plain = _keyframe_steps()
    near = plain.poses + [0.02, -0.01, 0.005]  # another method's answer, close
    far = np.array([[0.9, -0.9, 0.5], [5.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])  # wrong, outside, not finite
    for seeds in (near, far):
        out = est.estimate(seq, prev, cur, seeds=seeds)
        np.testing.assert_array_equal(out.poses, plain.poses)
        np.testing.assert_array_equal(out.cov, plain.cov)
        np.testing.assert_array_equal(out.ok, plain.ok)
    # the seeded coarse search bounds fewer nodes
    guess = plain.poses[0]
    bare, seeded = (match(seq.scan(0), seq.scan(1), None, coarse, covariance=False, seed=g) for g in (None, guess))
    assert seeded.lattice_index == bare.lattice_index and seeded.evaluated < bare.evaluated


def test_coarse_to_fine_near_a_seeds_heading_gives_the_whole_windows_estimates():
    seq, _, est, prev, cur, plain = _keyframe_steps()
    near = plain.poses + [0.3, -0.2, np.radians(2.0)]  # right heading, the step off along the way
    off = plain.poses - [0.0, 0.0, np.radians(12.0)]  # the answer's heading past the searched ones
    edge = np.zeros((3, 3)) + [0.0, 0.0, np.radians(28.0)]  # too near the window's edge to narrow
    for seeds, narrowed, widened in ((near, 3, 0), (off, 3, 3), (edge, 0, 0)):
        est.near_heading = est.widened = 0
        out = est.estimate(seq, prev, cur, seeds=seeds, turn_deg=5.0)
        # the same lattice node, its heading summed in another order: equal to rounding
        np.testing.assert_allclose(out.poses, plain.poses, rtol=0, atol=1e-12)
        np.testing.assert_allclose(out.cov, plain.cov, rtol=1e-9, atol=1e-15)
        assert (est.near_heading, est.widened) == (narrowed, widened)


@pytest.mark.parametrize("search", ["window", "neighbourhood"])
def test_a_match_without_its_covariance_finds_the_same_pose(search):
    seq = make_sequence(n=2, beams=360, seed=5, step_m=0.6, turn_deg=15.0)
    cfg = MatcherConfig(resolution_m=0.03, sigma_m=0.08, linear_window_m=1.0, angular_window_deg=30.0,
                        covariance_search=search)
    full, bare = (match(seq.scan(0), seq.scan(1), None, cfg, covariance=c) for c in (True, False))
    assert full.ok and bare.ok and full.lattice_index == bare.lattice_index
    np.testing.assert_array_equal(full.pose, bare.pose)
    assert np.all(np.diag(bare.covariance) > np.diag(full.covariance))  # the window's "don't know"


def test_coarse_to_fine_keeps_the_coarse_covariance_where_the_fine_match_fails():
    from baselines.csm import CoarseToFineCSM

    seq = make_sequence(n=2, beams=360, seed=5, step_m=0.6, turn_deg=15.0)
    coarse = MatcherConfig(resolution_m=0.03, sigma_m=0.08, linear_window_m=1.0, angular_window_deg=30.0)
    fine = MatcherConfig(linear_window_m=0.15, angular_window_deg=5.0, min_score_ratio=0.999)  # never accepts
    out = CoarseToFineCSM(coarse, fine).estimate(seq, np.array([0]), np.array([1]))
    want = match(seq.scan(0), seq.scan(1), None, coarse)
    assert out.ok[0]
    np.testing.assert_array_equal(out.poses[0], want.pose)
    np.testing.assert_array_equal(out.cov[0], want.covariance)  # searched, not the window's uniform one


@pytest.mark.parametrize("method", ["bnb", "exhaustive"])
def test_prior_in_the_score_decides_along_a_corridor(method):
    """Along a corridor the score is flat: the prior picks the place and the covariance along it is the
    prior's, while across it the scan still wins."""
    from baselines.csm.matcher import PosePrior

    ref, qry = _corridor(20.0), _corridor(6.0)
    raw = dict(covariance_scale=1.0, covariance_floor_m=0.0, covariance_floor_deg=0.0, refine=False)
    cfg = MatcherConfig(method=method, resolution_m=0.05, sigma_m=0.05, linear_window_m=0.5,
                        angular_window_deg=2.0, **raw)
    wheels = PosePrior(np.array([0.3, 0.04, 0.0]), 0.1, np.radians(1.0))  # the wheels: 0.3 m along, 4 cm off
    m = match(ref, qry, None, cfg, wheels)
    assert m.ok
    assert abs(m.pose[0] - 0.3) <= 0.05 + 1e-9  # along: the prior's place, to a cell
    assert abs(m.pose[1]) <= 0.025  # across: the walls', not the prior's 4 cm
    sx = np.sqrt(m.covariance[0, 0])
    assert 0.05 < sx < 0.15  # the prior's 0.1 m (on a 5 cm lattice), not the flat window's ~0.3 m
    plain = match(ref, qry, None, cfg)
    assert np.sqrt(plain.covariance[0, 0]) > 2 * sx
    assert m.score == pytest.approx(plain.score, abs=0.02)  # the reported score is the likelihood's part


def test_prior_comes_from_the_odometry_only_when_asked(seq):
    noise = dataclasses.replace(FAST.odometry_noise, trans_floor_m=0.05)
    s2 = dataclasses.replace(seq, odometry=seq.poses.copy())
    assert CSMOdometry(FAST).prior(s2, 0, 1) is None
    cfg = dataclasses.replace(FAST, score_prior="odometry", odometry_noise=noise)
    p = CSMOdometry(cfg).prior(s2, 0, 1)
    np.testing.assert_allclose(p.mean, se2.relative(seq.poses[0], seq.poses[1]))
    assert p.std_m >= 0.05
    assert CSMOdometry(cfg).prior(seq, 0, 1) is None  # no odometry: no prior
    out = CSMOdometry(cfg).estimate(s2, np.arange(5), np.arange(1, 6))
    truth = se2.relative(seq.poses[:5], seq.poses[1:6])
    assert out.ok.all() and np.abs(se2.relative(truth, out.poses)[:, :2]).max() < 0.03


@pytest.mark.parametrize("with_prior", [False, True])
def test_neighbourhood_covariance_equals_the_windows(seq, with_prior):
    """A pose-only search plus the basin's box gives the same pose and covariance as collecting every
    candidate above the cut over the window, here where the basin is the only region above it."""
    from baselines.csm.matcher import PosePrior

    wide = dataclasses.replace(FAST, linear_window_m=0.6, angular_window_deg=20.0, covariance_beta=0.3)
    basin = dataclasses.replace(wide, covariance_search="neighbourhood")
    for i in range(0, 10, 3):
        prior = PosePrior(se2.relative(seq.poses[i], seq.poses[i + 1]) + 0.02, 0.05, 0.03) if with_prior else None
        a = match(seq.scan(i), seq.scan(i + 1), None, wide, prior)
        b = match(seq.scan(i), seq.scan(i + 1), None, basin, prior)
        assert a.ok and b.ok and a.lattice_index == b.lattice_index
        np.testing.assert_allclose(b.pose, a.pose)
        np.testing.assert_allclose(b.covariance, a.covariance, rtol=1e-9, atol=1e-15)
        assert b.evaluated < a.evaluated


def test_neighbourhood_covariance_grows_along_a_corridor():
    ref, qry = _corridor(20.0), _corridor(6.0)
    raw = dict(covariance_scale=1.0, covariance_floor_m=0.0, covariance_floor_deg=0.0, refine=False)
    cfg = MatcherConfig(resolution_m=0.05, sigma_m=0.05, linear_window_m=0.5, angular_window_deg=2.0, **raw)
    a = match(ref, qry, None, cfg)
    b = match(ref, qry, None, dataclasses.replace(cfg, covariance_search="neighbourhood"))
    np.testing.assert_allclose(b.covariance, a.covariance, rtol=1e-9, atol=1e-15)  # grown, then the window
    with pytest.raises(ConfigError, match="covariance_search"):
        MatcherConfig(covariance_search="box")


def test_constant_velocity_prior_is_the_previous_pairs_estimate(seq):
    cfg = dataclasses.replace(FAST, score_prior="constant-velocity")
    est = CSMOdometry(cfg)
    assert est.prior(seq, 0, 1) is None  # nothing matched yet
    out = est.estimate(seq, np.array([0, 1]), np.array([1, 2]))
    p = est.prior(seq, 2, 3)  # follows pair (1, 2) with the same gap
    np.testing.assert_allclose(p.mean, out.poses[1])
    assert p.std_m >= cfg.velocity_noise.trans_floor_m
    assert est.prior(seq, 2, 4) is None and est.prior(seq, 3, 4) is None  # another gap, not the next pair
    truth = se2.relative(seq.poses[:2], seq.poses[1:3])
    assert out.ok.all() and np.abs(se2.relative(truth, out.poses)[:, :2]).max() < 0.03


def test_sigma_selection_picks_a_candidate_and_then_is_that_matcher():
    from baselines.csm.odometry import SigmaSelectingCSM

    seq = make_sequence(n=8, beams=180, seed=3, noise_m=0.01)
    cfg = MatcherConfig(resolution_m=0.03)
    est = SigmaSelectingCSM(cfg, candidates=(0.02, 0.06), triplets=4)
    out = est.estimate(seq, np.arange(7), np.arange(1, 8))
    sigma, scores = est.choices[seq.name]
    assert sigma in (0.02, 0.06) and set(scores) == {0.02, 0.06} and scores[sigma] == min(scores.values())
    plain = CSMOdometry(dataclasses.replace(cfg, sigma_m=sigma)).estimate(seq, np.arange(7), np.arange(1, 8))
    np.testing.assert_array_equal(out.poses, plain.poses)
    short = make_sequence(n=2, beams=180, seed=3, name="short")
    est.estimate(short, np.array([0]), np.array([1]))
    assert est.choices["short"][0] == cfg.sigma_m  # too short for a triplet: the configured sigma
    with pytest.raises(ValueError, match="candidates"):
        SigmaSelectingCSM(cfg, candidates=(0.0,))


def test_refinement_with_the_prior_follows_a_prior_sharper_than_a_cell(seq):
    """A prior of 2 mm, 1.5 cm off the scans' optimum: the likelihood-only refinement ignores it (the lattice
    cannot express it), the prior-weighing one moves toward it; with no prior the flag changes nothing."""
    from baselines.csm.matcher import PosePrior

    T = se2.relative_steps(seq.poses)
    cfg = dataclasses.replace(FAST, prior_outlier_weight=0.0)
    with_prior = dataclasses.replace(cfg, refine_with_prior=True)
    gaps_plain, gaps_weighed = [], []
    for i in range(1, 6):
        wheels = PosePrior(T[i - 1] + [0.015, 0.0, 0.0], 0.002, np.radians(0.05))
        plain = match(seq.scan(i - 1), seq.scan(i), wheels.mean, cfg, wheels)
        weighed = match(seq.scan(i - 1), seq.scan(i), wheels.mean, with_prior, wheels)
        assert plain.ok and weighed.ok
        gaps_plain.append(abs(plain.pose[0] - wheels.mean[0]))
        gaps_weighed.append(abs(weighed.pose[0] - wheels.mean[0]))
        alone = [match(seq.scan(i - 1), seq.scan(i), None, c).pose for c in (cfg, with_prior)]
        np.testing.assert_array_equal(alone[0], alone[1])
    assert np.mean(gaps_weighed) < 0.5 * np.mean(gaps_plain), (gaps_plain, gaps_weighed)
