"""Sequence odometry from the correlative matcher: a ``gridodom.evaluation.PairEstimator``.

Each pair (prev, cur) is matched with the previous scan as the reference, so
the estimate is ``T^ = inv(P_prev) * P_cur``. The default is pure
scan-to-scan with the window centred on zero motion; with
``use_odometry_prior`` the window is centred on the odometry increment, and with
``score_prior`` a prior enters the score: the odometry increment and its noise
model (only where the sequence has odometry), or the previous pair's estimate
(constant velocity, from the scans alone).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.csm.config import MatcherConfig
from baselines.csm.matcher import Match, PosePrior, lattice_step, match, match_points, scan_points
from baselines.fusion import odometry_covariance
from gridodom import interrupt, se2
from gridodom.evaluation import Estimates
from gridodom.scan import Sequence

__all__ = ["CSMOdometry", "CoarseToFineCSM", "SigmaSelectingCSM"]


class CSMOdometry:
    """``CSMOdometry(config).estimate(seq, prev, cur) -> Estimates``; ``name`` is csm-bnb / csm-exhaustive."""

    def __init__(self, config: MatcherConfig | None = None):
        self.config = config or MatcherConfig()
        self.name = self.config.name
        self.last_matches: list[Match] = []  # the Match objects of the last estimate() call
        self._last = None  # ((sequence, scan, gap), pose) of the last pair matched: the constant-velocity prior

    def initial_guess(self, seq: Sequence, i: int, j: int) -> np.ndarray | None:
        if self.config.use_odometry_prior and seq.odometry is not None:
            return se2.relative(seq.odometry[i], seq.odometry[j])
        return None

    def prior(self, seq: Sequence, i: int, j: int) -> PosePrior | None:
        """The ``score_prior`` of pair (i, j): the odometry increment (where the sequence has odometry) or
        the estimate of the pair just before, (i - (j - i), i) (where that was matched), with their noise."""
        cfg = self.config
        if cfg.score_prior == "odometry" and seq.odometry is not None:
            u, noise = se2.relative(seq.odometry[i], seq.odometry[j]), cfg.odometry_noise
        elif cfg.score_prior == "constant-velocity" and self._last is not None and self._last[0] == (seq.name, i, j - i):
            u, noise = self._last[1], cfg.velocity_noise
        else:
            return None
        q = odometry_covariance(u, noise)[0]
        return PosePrior(u, float(np.sqrt(q[0, 0])), float(np.sqrt(q[2, 2])))

    def _remember(self, seq: Sequence, i: int, j: int, m: Match) -> None:
        self._last = ((seq.name, j, j - i), m.pose.copy()) if m.ok else None

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        poses = np.zeros((len(prev), 3))
        cov = np.zeros((len(prev), 3, 3))
        ok = np.zeros(len(prev), bool)
        self.last_matches = []
        for n, (i, j) in enumerate(zip(prev, cur)):
            i, j = int(i), int(j)
            m = match(seq.scan(i), seq.scan(j), self.initial_guess(seq, i, j), self.config, self.prior(seq, i, j))
            interrupt.check()  # a stop whose raise the match's numba kernels dropped: stop within a pair
            self._remember(seq, i, j, m)
            poses[n], cov[n], ok[n] = m.pose, m.covariance, m.ok
            self.last_matches.append(m)
        return Estimates(poses, cov, ok)


class CoarseToFineCSM:
    """Two matches per pair: ``coarse`` (a wide window on a blurred likelihood field: it finds the basin of a
    large motion) centres ``fine`` (a small window on the sharp field: it gives the pose and covariance).
    A pair whose fine match fails keeps the coarse one; a failed coarse match is a failed pair.

    The coarse match's covariance is searched only for a pair that keeps it (its fine match failed): elsewhere the
    fine match's replaces it, so that search would be work thrown away.
    """

    def __init__(self, coarse: MatcherConfig, fine: MatcherConfig, name: str = "csm-coarse-to-fine"):
        self.coarse = CSMOdometry(coarse)
        self.fine = CSMOdometry(fine)
        self.name = name
        self.near_heading = self.widened = 0  # coarse searches near a seed's heading (``turn_deg``); widened of them

    def estimate(self, seq: Sequence, prev, cur, seeds=None, turn_deg: float = 0.0) -> Estimates:
        """``PairEstimator.estimate``; ``seeds`` (N, 3): a pose per pair believed near its answer (another
        method's), which the coarse search prunes against from the start: the same answers, sooner
        (``match_points``). ``turn_deg`` > 0 (with ``seeds``): the coarse search first scores only the headings
        within that many degrees of the seed's, and searches the whole window where that best lies on their
        border (``basin``)."""
        prev = np.asarray(prev, np.int64).reshape(-1)
        cur = np.asarray(cur, np.int64).reshape(-1)
        if seeds is not None:
            seeds = np.asarray(seeds, np.float64).reshape(len(prev), 3)
        poses = np.zeros((len(prev), 3))
        cov = np.zeros((len(prev), 3, 3))
        ok = np.zeros(len(prev), bool)
        for n, (i, j) in enumerate(zip(prev, cur)):
            i, j = int(i), int(j)
            first = self.basin(seq, i, j, None if seeds is None else seeds[n], turn_deg)
            poses[n], cov[n], ok[n] = self.settle(seq, i, j, first)
        return Estimates(poses, cov, ok)

    def basin(self, seq: Sequence, i: int, j: int, seed=None, turn_deg: float = 0.0) -> Match:
        """The coarse match of pair (i, j) (no covariance): the basin the fine match searches; ``seed`` as in
        ``estimate``.

        ``turn_deg`` > 0 (with a finite ``seed``): the headings of the coarse window within ``turn_deg`` of the
        seed's are searched first, over the window's whole translation, exhaustively (a fraction of the
        candidates: cheaper than branch and bound's max-pooled levels of the field); their best stands unless it
        lies on their heading border or fails, where the whole window is searched as without it. The candidates
        are a subset of the window's, so the answer is the window's wherever its optimum lies among them. For a
        seed whose heading the scans already fix (a corridor aliases a step along its length, not its turn)."""
        coarse = self.coarse
        cfg = coarse.config
        ref = scan_points(seq.scan(i), cfg, query=False, name="reference")  # prepared once for both searches
        qry = scan_points(seq.scan(j), cfg, query=True, name="query")
        init, prior = coarse.initial_guess(seq, i, j), coarse.prior(seq, i, j)
        first = None
        if turn_deg > 0 and seed is not None and np.all(np.isfinite(seed)):
            first = self._near_heading(ref, qry, init, prior, np.asarray(seed, np.float64).reshape(3), turn_deg)
        if first is None:
            first = match_points(ref, qry, init, cfg, prior=prior, covariance=False, seed=seed)
        interrupt.check()
        coarse._remember(seq, i, j, first)
        return first

    def _near_heading(self, ref, qry, init, prior, seed: np.ndarray, turn_deg: float) -> Match | None:
        """``basin``'s search of the headings near ``seed``'s (``ref``, ``qry``: the coarse config's prepared
        points); None where the whole window must decide."""
        cfg = dataclasses.replace(self.coarse.config, method="exhaustive")
        step = lattice_step(qry, cfg)
        centre = np.zeros(3) if init is None else np.asarray(init, np.float64).reshape(3).copy()
        k0 = round(float(se2.wrap_angle(seed[2] - centre[2])) / step)  # the seed's heading on the window's lattice
        reach, whole = (int(np.ceil(np.radians(d) / step - 1e-9)) for d in (turn_deg, cfg.angular_window_deg))
        if abs(k0) + reach >= whole:  # not a strict subset of the window's headings: search the window
            return None
        self.near_heading += 1
        centre[2] += k0 * step
        m = match_points(ref, qry, centre, cfg, size=(cfg.linear_window_m, reach * np.degrees(step)), prior=prior,
                         covariance=False)
        if not m.ok or abs(int(m.lattice_index[0]) - m.window.angular_steps) == m.window.angular_steps:
            self.widened += 1
            return None
        return m

    def settle(self, seq: Sequence, i: int, j: int, first: Match) -> tuple[np.ndarray, np.ndarray, bool]:
        """(pose, covariance, ok) of pair (i, j) from its coarse match ``first``: the fine match around it; where
        that fails, the coarse match with its covariance; a failed coarse match is a failed pair."""
        if not first.ok:
            return first.pose, first.covariance, False
        ref, qry = seq.scan(i), seq.scan(j)
        m = match(ref, qry, first.pose, self.fine.config, self.fine.prior(seq, i, j))
        if not m.ok:  # the pair keeps the coarse match: now its covariance is wanted
            coarse = self.coarse
            m = match(ref, qry, coarse.initial_guess(seq, i, j), coarse.config, coarse.prior(seq, i, j),
                      seed=first.lattice_pose)
        return m.pose, m.covariance, True


class SigmaSelectingCSM:
    """``CSMOdometry`` whose likelihood-field sigma is chosen per sequence from its own scans (no reference).

    For each candidate sigma the matcher runs on ``triplets`` random scan triplets
    (i, i+1, i+2) of the sequence; the sigma whose chained estimate
    ``T(i, i+1) * T(i+1, i+2)`` agrees best with the direct ``T(i, i+2)`` (least
    mean heading disagreement over the triplets all three matched) is used for the
    whole sequence. Its cost (3 matches per triplet and candidate) counts in the
    estimate's time. ``choices`` records each sequence's scores. The criterion was
    chosen on three public CARMEN logs (results/sigma-auto): check it on others.
    """

    # its sigma is chosen once per sequence (``choices``) and its pairs cost that choice's share: a comparison that
    # times pairs again in turns (gridodom/commands/compare/timing.py) would not repeat it, so it keeps its run's time
    per_sequence_setup = True

    def __init__(self, config: MatcherConfig, candidates=(0.015, 0.03, 0.05), triplets: int = 80, seed: int = 0,
                 name: str = ""):
        if not candidates or any(not (np.isfinite(c) and c > 0) for c in candidates):
            raise ValueError(f"SigmaSelectingCSM: candidates must be positive sigmas, got {candidates}")
        if triplets < 1:
            raise ValueError(f"SigmaSelectingCSM: triplets must be >= 1, got {triplets}")
        self.config = config
        self.candidates = tuple(float(c) for c in candidates)
        self.triplets, self.seed = int(triplets), int(seed)
        self.name = name or f"{config.name}-sigma-auto"
        self._matchers = {c: CSMOdometry(dataclasses.replace(config, sigma_m=c)) for c in self.candidates}
        self.choices: dict[str, tuple[float, dict[float, float]]] = {}  # sequence -> (sigma, {sigma: score})

    def choose(self, seq: Sequence) -> float:
        """The sigma for ``seq`` (remembered per sequence name)."""
        if seq.name in self.choices:
            return self.choices[seq.name][0]
        n = len(seq)
        if n < 3:
            sigma, scores = self.config.sigma_m, {}
        else:
            rng = np.random.default_rng(self.seed)
            i = np.sort(rng.choice(n - 2, size=min(self.triplets, n - 2), replace=False))
            scores = {}
            for c, est in self._matchers.items():
                a, b, d = est.estimate(seq, i, i + 1), est.estimate(seq, i + 1, i + 2), est.estimate(seq, i, i + 2)
                ok = a.ok & b.ok & d.ok
                gap = se2.relative(d.poses[ok], se2.compose(a.poses[ok], b.poses[ok]))
                scores[c] = float(np.mean(np.abs(gap[:, 2]))) if ok.any() else np.inf
            sigma = min(scores, key=lambda c: (scores[c], c))
            if not np.isfinite(scores[sigma]):
                sigma = self.config.sigma_m
        self.choices[seq.name] = (sigma, scores)
        return sigma

    def estimate(self, seq: Sequence, prev, cur) -> Estimates:
        sigma = self.choose(seq)
        est = self._matchers.get(sigma) or CSMOdometry(dataclasses.replace(self.config, sigma_m=sigma))
        return est.estimate(seq, prev, cur)

    def counts_note(self) -> str:
        return "; ".join(f"{k}: sigma {v[0]:g} m ({', '.join(f'{c:g}: {s:.3g} rad' for c, s in v[1].items())})"
                         for k, v in self.choices.items())
