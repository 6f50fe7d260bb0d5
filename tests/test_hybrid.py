"""Hybrid: a noisy proposal plus a small exact window recovers the motion."""

import numpy as np
import pytest

from baselines.csm.config import MatcherConfig
from baselines.hybrid import HybridOdometry
from gridodom import se2
from gridodom.evaluation import Estimates, evaluate
from tests.synthetic import make_sequence


class NoisyProposal:
    """Stands in for the network: reference motion plus a known error, honest covariance."""

    name = "proposal"

    def __init__(self, err=(0.03, -0.02, 0.0174533), fail=()):  # 1 deg
        self.err, self.fail = np.asarray(err), set(fail)

    def estimate(self, seq, prev, cur):
        poses = se2.compose(se2.relative(seq.poses[prev], seq.poses[cur]), self.err)
        cov = np.tile(np.diag([0.03**2, 0.03**2, np.radians(1.0) ** 2]), (len(prev), 1, 1))
        ok = ~np.isin(cur, list(self.fail))
        return Estimates(poses, cov, ok)


def test_window_from_covariance_is_clipped():
    h = HybridOdometry(NoisyProposal(), sigmas=3.0, min_window_m=0.05, max_window_m=0.2,
                       min_window_deg=1.0, max_window_deg=6.0)
    lin, ang = h.window(np.diag([0.02**2, 0.01**2, np.radians(1.0) ** 2]))
    assert lin == pytest.approx(0.06) and ang == pytest.approx(3.0)
    assert h.window(np.diag([1.0, 1.0, 1.0])) == (0.2, 6.0)
    assert h.window(np.diag([1e-8, 1e-8, 1e-8])) == (0.05, 1.0)
    assert h.window(np.full((3, 3), np.nan)) == (0.2, 6.0)


def test_hybrid_removes_the_proposal_error():
    seq = make_sequence(12, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.02, sigma_m=0.03)
    h = HybridOdometry(NoisyProposal(), matcher)
    ev = evaluate(h, [seq], progress=False)
    prop = evaluate(NoisyProposal(), [seq], progress=False)
    assert prop.summary["rms_trans_m"] > 0.03
    assert ev.summary["rms_trans_m"] < 0.01 and ev.summary["rms_rot_deg"] < 0.3
    assert h.fallbacks == 0


def test_hybrid_keeps_the_proposal_when_the_matcher_fails():
    seq = make_sequence(6, beams=360, seed=7)
    seq.ranges[3, 5:] = np.nan  # scan 3 has almost no returns: the matcher must fail
    h = HybridOdometry(NoisyProposal(), MatcherConfig(resolution_m=0.03))
    out = h.estimate(seq, np.array([2]), np.array([3]))
    assert out.ok[0] and h.fallbacks == 1
    expected = NoisyProposal().estimate(seq, np.array([2]), np.array([3])).poses
    np.testing.assert_allclose(out.poses, expected)


def test_small_window_is_on_the_full_lattice_and_border_optima_escalate():
    from baselines.csm.matcher import match

    seq = make_sequence(12, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.02, sigma_m=0.03)
    h = HybridOdometry(NoisyProposal(), matcher, min_window_m=0.04, max_window_m=0.04,
                       min_window_deg=1.0, max_window_deg=1.0)
    full = match(seq.scan(3), seq.scan(4), None, matcher)
    truth = se2.relative(seq.poses[3], seq.poses[4])
    init = h.snap(truth + np.array([0.013, -0.007, 0.004]), seq.scan(4))
    step = full.window.angular_step_rad
    # the snapped centre is a node of the full search's lattice
    assert np.allclose(np.array(init[:2]) / 0.02, np.round(np.array(init[:2]) / 0.02), atol=1e-9)
    assert abs(init[2] / step - round(init[2] / step)) < 1e-9
    # where the full optimum lies inside the small window, both searches return the same cell
    import dataclasses

    small = match(seq.scan(3), seq.scan(4), init, dataclasses.replace(matcher, linear_window_m=0.04,
                                                                      angular_window_deg=1.0,
                                                                      method="exhaustive"))
    np.testing.assert_allclose(small.lattice_pose, full.lattice_pose, atol=1e-9)
    assert small.lattice_score == full.lattice_score
    # a proposal 0.15 m off: the small window's best sits on its border, and the pair escalates
    far = HybridOdometry(NoisyProposal(err=(0.15, 0.0, 0.0)), matcher, min_window_m=0.04, max_window_m=0.04,
                         min_window_deg=1.0, max_window_deg=1.0)
    out = far.estimate(seq, np.array([3]), np.array([4]))
    assert far.escalations == 1 and far.pairs == 1
    err = se2.relative(truth, out.poses[0])
    assert np.hypot(err[0], err[1]) < 0.02
    off = HybridOdometry(NoisyProposal(err=(0.15, 0.0, 0.0)), matcher, min_window_m=0.04, max_window_m=0.04,
                         min_window_deg=1.0, max_window_deg=1.0, escalate=False)
    out = off.estimate(seq, np.array([3]), np.array([4]))
    assert np.hypot(*se2.relative(truth, out.poses[0])[:2]) > 0.08  # stuck at the border without it


def test_a_poor_score_against_the_recent_pairs_escalates():
    seq = make_sequence(16, beams=360, seed=7)
    rng = np.random.default_rng(0)
    bad = rng.random(360) < 0.6  # scan 14: 60 % of the returns replaced by clutter
    seq.ranges[14, bad] = rng.uniform(0.5, 3.0, bad.sum())
    matcher = MatcherConfig(resolution_m=0.03, sigma_m=0.03)
    prev, cur = np.arange(13), np.arange(1, 14)
    for factor, want in ((0.6, 1), (0.0, 0)):
        h = HybridOdometry(NoisyProposal(), matcher, escalate_score_factor=factor)
        h.estimate(seq, prev, cur)  # 13 ordinary pairs: the history of scores
        assert h.escalations == 0 and len(h._scores) == 13
        h.estimate(seq, np.array([13]), np.array([14]))
        assert h.score_escalations == want and h.escalations == want
    # the history belongs to one sequence: another one starts afresh (no escalation from 1 pair)
    import dataclasses

    other = dataclasses.replace(make_sequence(3, beams=360, seed=8), name="other")
    h.estimate(other, np.array([0]), np.array([1]))
    assert len(h._scores) == 1
    with pytest.raises(ValueError, match="escalate_score_factor"):
        HybridOdometry(NoisyProposal(), escalate_score_factor=1.5)


def test_a_border_best_moves_the_window_before_the_full_search():
    from baselines.csm.matcher import match

    seq = make_sequence(12, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.02, sigma_m=0.03)
    full = match(seq.scan(3), seq.scan(4), None, matcher)
    kw = dict(min_window_m=0.04, max_window_m=0.04, min_window_deg=1.0, max_window_deg=1.0)
    # 0.07 m off with a +-0.04 m window: the first best sits on its face, moves reach the optimum
    h = HybridOdometry(NoisyProposal(err=(0.07, 0.0, 0.0)), matcher, **kw)
    out = h.estimate(seq, np.array([3]), np.array([4]))
    assert (h.walked_pairs, h.escalations) == (1, 0) and h.walks in (1, 2)
    np.testing.assert_allclose(out.poses[0], full.pose, atol=1e-9)
    assert f"1 of 1 pairs moved their small window ({h.walks} moves), 0 re-matched" in h.counts_note()
    # without moves the same pair needs the full window
    h0 = HybridOdometry(NoisyProposal(err=(0.07, 0.0, 0.0)), matcher, max_walks=0, **kw)
    out0 = h0.estimate(seq, np.array([3]), np.array([4]))
    assert (h0.walks, h0.escalations) == (0, 1)
    np.testing.assert_allclose(out0.poses[0], full.pose, atol=1e-9)


def test_the_pipelined_network_gives_the_same_estimates_in_the_same_order():
    seq = make_sequence(12, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.03, sigma_m=0.03)
    prev, cur = np.arange(11), np.arange(1, 12)
    got = [HybridOdometry(NoisyProposal(), matcher, pipeline=p, chunk=3).estimate(seq, prev, cur)
           for p in (False, True)]
    np.testing.assert_array_equal(got[0].poses, got[1].poses)
    np.testing.assert_array_equal(got[0].cov, got[1].cov)
    np.testing.assert_array_equal(got[0].ok, got[1].ok)


def test_small_windows_search_every_second_heading_of_the_full_lattice():
    from baselines.csm.matcher import lattice_step, match_points, scan_points

    seq = make_sequence(6, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.02, sigma_m=0.03)
    h = HybridOdometry(NoisyProposal(), matcher)
    qry = scan_points(seq.scan(4), matcher, query=True)
    step = lattice_step(qry, matcher)
    m = match_points(scan_points(seq.scan(3), matcher, query=False), qry, h.snap(np.zeros(3), qry),
                     h._small, (0.04, 1.0, float(np.degrees(h.angular_step_factor * step))))
    assert h.angular_step_factor == 2
    assert m.window.angular_step_rad == pytest.approx(2 * step, rel=1e-12)
    headings = m.window.init[2] + m.window.angles
    np.testing.assert_allclose(headings / step, np.round(headings / step), atol=1e-6)  # full-lattice nodes
    with pytest.raises(ValueError, match="angular_step_factor"):
        HybridOdometry(NoisyProposal(), angular_step_factor=1.5)


def test_with_every_heading_the_answer_does_not_depend_on_where_in_the_window_the_proposal_lies():
    """Every heading of the full lattice: proposals a fraction of a cell and of a heading step apart (a pass more or
    less of the network) search windows that share the optimum, and return the same pose."""
    from baselines.csm.matcher import match

    seq = make_sequence(10, beams=360, seed=7)
    matcher = MatcherConfig(resolution_m=0.02, sigma_m=0.03)
    prev, cur = np.arange(9), np.arange(1, 10)
    got = [HybridOdometry(NoisyProposal(err), matcher, angular_step_factor=1).estimate(seq, prev, cur).poses
           for err in ((0.013, -0.006, np.radians(0.31)), (0.004, 0.009, np.radians(-0.42)))]
    np.testing.assert_allclose(got[0], got[1], atol=1e-9)
    # ... the full window's answers (matched around zero motion)
    for n, (i, j) in enumerate(zip(prev, cur)):
        np.testing.assert_allclose(got[0][n], match(seq.scan(int(i)), seq.scan(int(j)), None, matcher).pose, atol=1e-9)


class _Recorder:
    """A fallback matcher that answers the reference motion and counts its calls."""

    name = "fallback"

    def __init__(self):
        self.calls = 0

    def estimate(self, seq, prev, cur):
        self.calls += len(prev)
        poses = se2.relative(seq.poses[prev], seq.poses[cur])
        return Estimates(poses, np.tile(np.eye(3) * 1e-4, (len(prev), 1, 1)), np.ones(len(prev), bool))


class _OffAt(NoisyProposal):
    """Accurate but at the pairs ending in ``off``, whose poses ``wrong`` changes (default: 0.8 m / 30 deg off)."""

    def __init__(self, off, wrong=lambda p: se2.compose(p, np.array([0.8, 0.3, np.radians(30.0)]))):
        super().__init__(err=(0.0, 0.0, 0.0))
        self.off, self.wrong = set(off), wrong

    def estimate(self, seq, prev, cur):
        est = super().estimate(seq, prev, cur)
        bad = np.isin(cur, list(self.off))
        est.poses[bad] = self.wrong(est.poses[bad])
        return est


def test_escalated_pairs_go_to_the_fallback_matcher():
    """Proposals far off: the small windows hold a poor optimum, the fallback (a wide matcher) decides."""
    seq = make_sequence(20, beams=360, seed=5, step_m=0.1, turn_deg=3.0)
    fallback = _Recorder()
    off = [15, 18]
    h = HybridOdometry(_OffAt(off), MatcherConfig(resolution_m=0.03), max_walks=1, fallback=fallback, pipeline=False)
    out = h.estimate(seq, np.arange(19), np.arange(1, 20))
    truth = se2.relative(seq.poses[:-1], seq.poses[1:])
    assert h.escalations == fallback.calls >= len(off)
    err = np.abs(se2.relative(out.poses, truth))
    assert err[:, :2].max() < 0.03 and np.degrees(err[:, 2]).max() < 1.0 and out.ok.all()


class _Wrong(_Recorder):
    """A fallback that answers 0.6 m / 25 deg away from the reference motion."""

    def estimate(self, seq, prev, cur):
        est = super().estimate(seq, prev, cur)
        return Estimates(se2.compose(est.poses, np.array([0.6, -0.4, np.radians(25.0)])), est.cov, est.ok)


class _Failing(_Recorder):
    """A fallback that finds nothing."""

    def estimate(self, seq, prev, cur):
        est = super().estimate(seq, prev, cur)
        return Estimates(est.poses, est.cov, np.zeros(len(prev), bool))


def test_a_wide_window_asks_the_fallback_and_the_scans_decide():
    """No escalation: the small windows around two far-off proposals hold a poor optimum. Asked where the
    window is wide enough, the fallback's answer (the reference motion) wins on the scans' agreement; a
    fallback that answers wrongly is not taken; above every window nothing is asked."""
    seq = make_sequence(20, beams=360, seed=5, step_m=0.1, turn_deg=3.0)
    off = np.array([15, 18])
    truth = se2.relative(seq.poses[:-1], seq.poses[1:])

    def run(fallback, threshold):
        h = HybridOdometry(_OffAt(off), MatcherConfig(resolution_m=0.03), escalate=False, fallback=fallback,
                           pipeline=False, arbitrate_window_m=threshold)
        out = h.estimate(seq, np.arange(19), np.arange(1, 20))
        return h, np.hypot(*se2.relative(out.poses, truth)[:, :2].T)
    plain = run(_Recorder(), 0.0)[1]
    assert plain[off - 1].min() > 0.3  # the poor optimum stands
    h, asked = run(_Recorder(), 0.05)  # the proposals' windows: 4 x 0.03 m = 0.12 m, so every pair is asked
    assert h.arbitrations == 19 and h.arbitration_swaps >= len(off) and "took its answer" in h.counts_note()
    assert asked[off - 1].max() < 1e-9 and asked.max() < 0.03
    right = ~np.isin(np.arange(1, 20), off)
    h, wrong = run(_Wrong(), 0.05)
    np.testing.assert_allclose(wrong[right], plain[right])  # the scans reject the wrong answers
    h, above = run(_Recorder(), 0.5)  # above the largest window (0.3 m): nothing asked
    assert h.arbitrations == 0
    np.testing.assert_allclose(above, plain)
    # a pair the fallback has matched already (escalated, and it failed) is not asked again
    failing = _Failing()
    h = HybridOdometry(_OffAt(off), MatcherConfig(resolution_m=0.03), max_walks=1, fallback=failing, pipeline=False,
                       arbitrate_window_m=0.05)
    h.estimate(seq, np.arange(19), np.arange(1, 20))
    assert h.escalations >= len(off) and failing.calls == h.escalations + h.arbitrations == 19
    with pytest.raises(ValueError, match="fallback"):
        HybridOdometry(NoisyProposal(), arbitrate_window_m=0.2)
    with pytest.raises(ValueError, match="arbitrate_window_m"):
        HybridOdometry(NoisyProposal(), fallback=_Recorder(), arbitrate_window_m=-1.0)


def test_a_step_much_shorter_than_the_recent_ones_goes_to_the_fallback():
    """Along a corridor the small window around a stalled proposal holds the alias; the short-step rule escalates."""
    seq = make_sequence(30, beams=360, seed=5, step_m=0.3, turn_deg=0.0, width=40.0, height=2.4, max_range=8.0)
    stall = np.array([14, 20, 26])
    truth = se2.relative(seq.poses[:-1], seq.poses[1:])
    errs = {}
    for factor in (0.0, 0.7):
        stalls = _OffAt(stall, wrong=lambda p: 0.1 * p)  # a tenth of the motion: the corridor alias
        h = HybridOdometry(stalls, MatcherConfig(resolution_m=0.03), fallback=_Recorder(), pipeline=False,
                           escalate_short_factor=factor)
        out = h.estimate(seq, np.arange(29), np.arange(1, 30))
        errs[factor] = np.hypot(*se2.relative(out.poses, truth)[stall - 1, :2].T)
        assert (h.short_escalations > 0) == (factor > 0)
    assert errs[0.0].min() > 0.2  # without the rule the alias stands
    assert errs[0.7].max() < 1e-9  # with it the fallback (here: the reference motion) decides
    assert "short step" in h.counts_note()
    with pytest.raises(ValueError, match="escalate_short_factor"):
        HybridOdometry(NoisyProposal(), escalate_short_factor=1.0)


def test_short_and_unsure_wide_matches_near_the_answers_heading_give_the_same_estimates():
    """A coarse-to-fine fallback asked for short steps and unsure proposals: its coarse stage searching the headings
    near the answer so far first (``fallback_turn_deg``) gives the estimates of the whole window, with fewer candidates."""
    from baselines.csm import CoarseToFineCSM

    seq = make_sequence(16, beams=360, seed=5, step_m=0.3, turn_deg=0.0, width=40.0, height=2.4, max_range=8.0)
    coarse = MatcherConfig(resolution_m=0.03, sigma_m=0.08, linear_window_m=1.0, angular_window_deg=30.0)
    fine = MatcherConfig(linear_window_m=0.15, angular_window_deg=5.0)
    out, notes = {}, {}
    for turn in (0.0, 5.0):
        wide = CoarseToFineCSM(coarse, fine)
        h = HybridOdometry(_OffAt(np.array([12, 14]), wrong=lambda p: 0.1 * p), MatcherConfig(resolution_m=0.03),
                           fallback=wide, pipeline=False, escalate_short_factor=0.7, arbitrate_window_m=0.05,
                           fallback_turn_deg=turn)
        out[turn] = h.estimate(seq, np.arange(15), np.arange(1, 16))
        notes[turn] = h.counts_note()
        assert (wide.near_heading > wide.widened) == (turn > 0) and h.short_escalations > 0 and h.arbitrations > 0
    np.testing.assert_allclose(out[5.0].poses, out[0.0].poses, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(out[5.0].ok, out[0.0].ok)
    assert "within 5 deg" in notes[5.0] and "within" not in notes[0.0]
    with pytest.raises(ValueError, match="fallback_turn_deg"):
        HybridOdometry(NoisyProposal(), fallback=_Recorder(), fallback_turn_deg=5.0)  # not a coarse-to-fine matcher
    with pytest.raises(ValueError, match="fallback_turn_deg"):
        HybridOdometry(NoisyProposal(), fallback=CoarseToFineCSM(coarse, fine), fallback_turn_deg=-1.0)


def test_the_factory_gives_the_search_options_to_the_network(tmp_path):
    from baselines.hybrid import hybrid_from_checkpoint
    from gridodom.checkpoint import release_checkpoint
    from gridodom.search import SearchOptions
    from tests.test_odometer import tiny_checkpoint

    ckpt = release_checkpoint(tiny_checkpoint(tmp_path / "tiny.pt"), tmp_path / "rel.pt",
                              {"passes": 3, "keyframe_m": 1.0})
    # the checkpoint's record, without its keyframe matches (the CSM re-matches every pair); None: as recorded
    h = hybrid_from_checkpoint(ckpt, passes=None, screen_keep=0, sigmas=3.0)
    assert h.network.search == SearchOptions(passes=3) and h.sigmas == 3.0
    assert hybrid_from_checkpoint(ckpt, keyframe_m=0.5, symmetric=True).network.search == \
        SearchOptions(passes=3, keyframe_m=0.5, symmetric=True)
    # a whole record given: it replaces the checkpoint's, keyframes and all
    given = SearchOptions(passes=2, keyframe_m=2.0)
    assert hybrid_from_checkpoint(ckpt, search=given).network.search == given
    assert hybrid_from_checkpoint(ckpt, search=given, passes=4).network.search == given.replace(passes=4)
    with pytest.raises(TypeError, match="pases"):  # not a search option: HybridOdometry refuses it
        hybrid_from_checkpoint(ckpt, pases=4)
